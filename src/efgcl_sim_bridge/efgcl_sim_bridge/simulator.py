"""MuJoCo stand-in for the real KLEIYN: the shared driver model (efgcl_driver_shell.engine: the motor
driver's PD at its rate, torque limits, latency, sensor gaps) on MuJoCo physics, from the same MJCF the
students were trained on. No ROS here: ``sim_bridge.py`` is the thin shell.
"""

from __future__ import annotations

from typing import List, Tuple

import mujoco
import numpy as np
from efgcl_driver_shell.engine import Engine, RealityGap, payload_inertia

from efgcl_interface.actuator import as_torque_motors
from efgcl_interface.command import MotorCommand
from kleiyn_description import kinematics, robot
from kleiyn_description.kinematics import quat_conjugate, quat_multiply

__all__ = ["MotorCommand", "RealityGap", "Simulator"]


def _mju_quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    return out


def _mju_rotation(q: np.ndarray) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, dtype=np.float64))
    return out.reshape(3, 3)


class Simulator(Engine):
    NAME = "MuJoCo"
    compose = staticmethod(_mju_quat_mul)
    rotation = staticmethod(_mju_rotation)

    def build(self) -> None:
        gap = self.gap
        self.model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
        m = self.model
        m.opt.timestep = self.physics_dt
        as_torque_motors(m)  # the PD loop is the driver's (efgcl_driver_shell.engine)
        m.actuator_forcerange[:] *= gap.motor_strength
        m.body_mass[:] *= gap.mass_scale
        m.body_inertia[:] *= gap.mass_scale
        if gap.link_mass_spread:
            scale = self.rng.uniform(1.0 - gap.link_mass_spread, 1.0 + gap.link_mass_spread, m.nbody)
            scale[0] = 1.0  # the world body
            m.body_mass[:] *= scale
            m.body_inertia[:] *= scale[:, None]
        if gap.payload_mass:
            self._add_payload(robot.BASE_LINK, gap.payload_mass, np.asarray(gap.payload_offset, dtype=np.float64))
        m.geom_friction[:, 0] *= gap.friction_scale
        m.dof_frictionloss[:] *= gap.joint_friction_scale
        m.dof_armature[:] *= gap.rotor_inertia_scale
        self.data = mujoco.MjData(m)
        jids = [m.joint(n).id for n in robot.JOINT_NAMES]
        self.qpos_idx = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_idx = np.array([m.jnt_dofadr[j] for j in jids])
        self.imu_site = m.site("imu").id
        self.s_acc = m.sensor("imu_acc").adr[0]
        self.s_gyro = m.sensor("imu_gyro").adr[0]
        self.base = m.body(robot.BASE_LINK).id
        # MuJoCo's subtree_com divides by body_subtreemass, a constant of the compiled model that the gap's masses
        # above (mass_scale, link_mass_spread, payload) do not update; the physics does not use it (the com-based
        # frame's origin is arbitrary), but the reported CoM was the true one x mass_scale. mj_setConst would
        # refresh it and also the constraint weights (invweight0), i.e. change the motion: this rescales the readout
        robot_bodies = m.body_rootid == m.body_rootid[self.base]
        self._com_factor = float(m.body_subtreemass[self.base] / m.body_mass[robot_bodies].sum())
        # TF edges: every moving joint of the URDF, as (parent body id, child body id, parent, child); the
        # URDF's links are the MJCF's bodies (the fixed feet and IMU frames are static transforms)
        moving = [j for j in kinematics.urdf_joints() if j.type != "fixed"]
        self._tf_parent = np.array([m.body(j.parent).id for j in moving])
        self._tf_child = np.array([m.body(j.child).id for j in moving])
        self._tf_names = [(j.parent, j.child) for j in moving]
        self.foot_geoms = [m.geom(foot).id for foot in robot.FOOT_NAMES]  # the foot collision spheres

    def _add_payload(self, body_name: str, mass: float, offset: np.ndarray) -> None:
        """A point mass rigidly added to a body: new mass, centre of mass and inertia (parallel axis)."""
        m = self.model
        b = m.body(body_name).id
        if not np.allclose(m.body_iquat[b], [1, 0, 0, 0]):
            raise ValueError(f"payload on {body_name}: its inertia frame is rotated, which this model does not expect")
        m.body_mass[b], m.body_ipos[b], m.body_inertia[b] = payload_inertia(
            float(m.body_mass[b]), m.body_ipos[b].copy(), m.body_inertia[b].copy(), mass, offset
        )

    # ------------------------------------------------------------ the engine's part
    def reset_physics(self, joint_offset: np.ndarray) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        self.data.qpos[self.qpos_idx] += joint_offset
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def true_joints(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.data.qpos[self.qpos_idx], self.data.qvel[self.dof_idx]

    def apply_torque(self, tau: np.ndarray) -> None:
        self.data.ctrl[:] = tau  # actuators are in policy joint order

    def physics_step(self) -> None:
        mujoco.mj_step(self.model, self.data)

    def true_imu(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        # from the current state (site_xmat would be one physics step old after mj_step)
        site = np.zeros(4)
        mujoco.mju_mulQuat(site, self.data.qpos[3:7], self.model.site_quat[self.imu_site])
        # base frame == IMU site frame; the accelerometer is the last step's forward pass
        return site, self.data.qvel[3:6].copy(), self.data.sensordata[self.s_acc : self.s_acc + 3].copy()

    def true_base_rate(self) -> np.ndarray:
        # the rate alone, each physics step (ground_truth() copies the pose and the centre of mass too)
        return self.data.qvel[3:6].copy()

    def true_origin_velocity(self) -> np.ndarray:
        return self.data.qvel[0:3].copy()  # a free joint's linear velocity: its body's origin, world frame

    def ground_truth(self):
        """Base position, orientation (w-x-y-z), world linear velocity, base-frame angular velocity, CoM."""
        d = self.data  # a free joint's linear velocity is in the world frame, its angular one in the body's
        return (
            d.qpos[0:3].copy(),
            d.qpos[3:7].copy(),
            d.qvel[0:3].copy(),
            d.qvel[3:6].copy(),
            d.subtree_com[self.base] * self._com_factor,
        )

    def link_transforms(self) -> List[kinematics.Transform]:
        """world -> base link and every moving joint's parent -> child link, from the current state (the
        true poses, as ground truth is): what a TF tree of the simulated robot holds now."""
        mujoco.mj_kinematics(self.model, self.data)  # link poses of the current qpos (mj_step leaves them a step old)
        x, q, mat = self.data.xpos, self.data.xquat, self.data.xmat
        p, c = self._tf_parent, self._tf_child
        # all edges at once (this runs with every ground-truth sample, 500 Hz when paced)
        rel_pos = np.einsum("nji,nj->ni", mat[p].reshape(-1, 3, 3), x[c] - x[p])  # R_parent^T (x_child - x_parent)
        rel_quat = quat_multiply(quat_conjugate(q[p]), q[c])
        out = [("world", robot.BASE_LINK, x[self.base].copy(), q[self.base].copy())]
        out += [(parent, child, rel_pos[k], rel_quat[k]) for k, (parent, child) in enumerate(self._tf_names)]
        return out

    def foot_positions(self) -> np.ndarray:
        """(4, 3) world positions of the foot-sphere centres, leg order, of the current state."""
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.geom_xpos[self.foot_geoms].copy()
