"""MuJoCo stand-in for the real KLEIYN: motor-driver PD, torque limits and a
configurable reality gap. No ROS here: ``sim_bridge.py`` is the thin shell.

The motors run the driver's PD loop at the physics rate, in torque mode:
    tau = kp (q* - q) + kd (dq* - dq) + tau_ff, clipped at the torque limit.
A damping command (no position targets) sets kp = 0 and ignores any velocity
target: damping is passive. The gains are the driver's own (parameters), like
on a real robot; the policy node checks that they equal the ones its artifact
was trained with.

The clock is a count of physics steps, each a whole number of nanoseconds
(``time_ns``): stamps built from it can only increase.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import mujoco
import numpy as np

from efgcl_interface.timebase import ns_to_seconds, seconds_to_ns
from kleiyn_description import kinematics, robot

_CONJUGATE = np.array([1.0, -1.0, -1.0, -1.0])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise Hamilton products of (n, 4) w-x-y-z quaternions."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


@dataclass
class RealityGap:
    """What makes the simulated robot differ from the nominal model (defaults: none)."""

    mass_scale: float = 1.0
    friction_scale: float = 1.0
    motor_strength: float = 1.0  # scale of the torque limits
    command_latency_s: float = 0.0  # delay from a command's arrival to the motors
    joint_pos_noise: float = 0.0  # rad std
    joint_vel_noise: float = 0.0  # rad/s std
    gyro_noise: float = 0.0  # rad/s std
    gyro_bias: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # rad/s
    accel_noise: float = 0.0  # m/s^2 std
    link_mass_spread: float = 0.0  # each link's mass scaled by its own uniform(1 - s, 1 + s), drawn from the seed
    payload_mass: float = 0.0  # kg rigidly fixed to the front trunk (the base link), e.g. a battery or a camera
    payload_offset: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, payload position in the base frame
    imu_tilt: Tuple[float, float] = (0.0, 0.0)  # rad (roll, pitch): IMU mounting error, rotates all IMU readings
    joint_friction_scale: float = 1.0  # scale of the joints' Coulomb friction (MJCF frictionloss)
    initial_joint_offset: float = 0.0  # rad: each reset starts the joints uniform(+-) off the keyframe (seeded)


@dataclass
class MotorCommand:
    """Targets in policy joint order; position None = damping mode."""

    position: Optional[np.ndarray]
    velocity: np.ndarray
    effort: np.ndarray


class Simulator:
    def __init__(
        self,
        physics_dt: float = 0.001,
        gap: RealityGap = RealityGap(),
        kp: Sequence[float] = None,
        kd: Sequence[float] = None,
        damping_kd: float = 1.0,
        seed: int = 0,
    ):
        self.model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
        m = self.model
        m.opt.timestep = physics_dt
        # the actuators become torque motors: the PD loop is the driver's (below)
        m.actuator_gainprm[:, :] = 0.0
        m.actuator_gainprm[:, 0] = 1.0
        m.actuator_biasprm[:, :] = 0.0
        m.actuator_ctrllimited[:] = 0
        m.actuator_forcerange[:] *= gap.motor_strength
        self.rng = np.random.default_rng(seed)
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
        self.gap = gap
        self.data = mujoco.MjData(m)
        # IMU mounting error: readings are in a frame rotated by roll, then pitch, from the base frame
        r, pch = gap.imu_tilt
        q_roll = np.array([np.cos(r / 2), np.sin(r / 2), 0.0, 0.0])
        q_pitch = np.array([np.cos(pch / 2), 0.0, np.sin(pch / 2), 0.0])
        self.imu_mount = np.zeros(4)
        mujoco.mju_mulQuat(self.imu_mount, q_roll, q_pitch)
        self.imu_mount_rot = np.zeros(9)
        mujoco.mju_quat2Mat(self.imu_mount_rot, self.imu_mount)
        self.imu_mount_rot = self.imu_mount_rot.reshape(3, 3)  # IMU axes in base coordinates (columns)
        self.physics_dt_ns = seconds_to_ns(physics_dt)
        self.step_count = 0
        self.kp = np.asarray(kp if kp is not None else robot.KP, dtype=np.float64)
        self.kd = np.asarray(kd if kd is not None else robot.KD, dtype=np.float64)
        self.damping_kd = damping_kd
        self.torque_limit = robot.TORQUE_LIMITS * gap.motor_strength
        jids = [m.joint(n).id for n in robot.JOINT_NAMES]
        self.qpos_idx = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_idx = np.array([m.jnt_dofadr[j] for j in jids])
        self.imu_site = m.site("imu").id
        self.s_acc = m.sensor("imu_acc").adr[0]
        self.s_gyro = m.sensor("imu_gyro").adr[0]
        self.base = m.body(robot.BASE_LINK).id
        # TF edges: every moving joint of the URDF, as (parent body id, child body id, parent, child); the
        # URDF's links are the MJCF's bodies (the fixed feet and IMU frames are static transforms)
        moving = [j for j in kinematics.urdf_joints() if j.type != "fixed"]
        self._tf_parent = np.array([m.body(j.parent).id for j in moving])
        self._tf_child = np.array([m.body(j.child).id for j in moving])
        self._tf_names = [(j.parent, j.child) for j in moving]
        self.foot_geoms = [m.geom(foot).id for foot in robot.FOOT_NAMES]  # the foot collision spheres
        self._pending: deque = deque()  # (apply_time, MotorCommand) for the latency
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))
        self.last_torque = np.zeros(robot.NUM_JOINTS)
        self.reset()

    def _add_payload(self, body_name: str, mass: float, offset: np.ndarray) -> None:
        """A point mass rigidly added to a body: new mass, centre of mass and inertia (parallel axis)."""
        m = self.model
        b = m.body(body_name).id
        m0, c0 = float(m.body_mass[b]), m.body_ipos[b].copy()
        if not np.allclose(m.body_iquat[b], [1, 0, 0, 0]):
            raise ValueError(f"payload on {body_name}: its inertia frame is rotated, which this model does not expect")
        total = m0 + mass
        c = (m0 * c0 + mass * offset) / total
        inertia = np.diag(m.body_inertia[b].copy())
        for mi, ci in ((m0, c0), (mass, offset)):
            d = ci - c
            inertia += mi * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        m.body_mass[b], m.body_ipos[b] = total, c
        m.body_inertia[b] = np.diag(inertia)  # off-diagonal terms of a small payload are neglected

    @property
    def time_ns(self) -> int:
        """Simulated time since the last reset, integer nanoseconds."""
        return self.step_count * self.physics_dt_ns

    @property
    def time(self) -> float:
        return ns_to_seconds(self.time_ns)

    @property
    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    def reset(self) -> None:
        """Back to the standing keyframe, motors damping until the first command."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        if self.gap.initial_joint_offset:
            a = self.gap.initial_joint_offset
            self.data.qpos[self.qpos_idx] += self.rng.uniform(-a, a, len(self.qpos_idx))
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.step_count = 0
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def command(self, cmd: MotorCommand) -> None:
        """A validated command; it reaches the motors after the configured latency."""
        self._pending.append((self.time_ns + seconds_to_ns(self.gap.command_latency_s), cmd))

    def set_damping(self) -> None:
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def step(self, n: int = 1) -> None:
        d = self.data
        for _ in range(n):
            while self._pending and self._pending[0][0] <= self.time_ns:
                self.active = self._pending.popleft()[1]
            q = d.qpos[self.qpos_idx]
            dq = d.qvel[self.dof_idx]
            c = self.active
            if c.position is None:  # damping is passive: a velocity target cannot drive the joints
                tau = -self.damping_kd * dq
            else:
                tau = self.kp * (c.position - q) + self.kd * (c.velocity - dq) + c.effort
            tau = np.clip(tau, -self.torque_limit, self.torque_limit)
            d.ctrl[:] = tau  # actuators are in policy joint order
            self.last_torque = tau
            mujoco.mj_step(self.model, d)
            self.step_count += 1

    # -------------------------------------------------------------- sensors
    def joint_state(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = self.data.qpos[self.qpos_idx].copy()
        dq = self.data.qvel[self.dof_idx].copy()
        if self.gap.joint_pos_noise:
            q += self.rng.normal(0.0, self.gap.joint_pos_noise, q.shape)
        if self.gap.joint_vel_noise:
            dq += self.rng.normal(0.0, self.gap.joint_vel_noise, dq.shape)
        return q, dq, self.last_torque.copy()

    def imu(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(orientation w-x-y-z of the IMU in the world frame, gyro rad/s, accelerometer m/s^2), IMU frame."""
        # from the current state (site_xmat would be one physics step old after mj_step)
        site = np.zeros(4)
        mujoco.mju_mulQuat(site, self.data.qpos[3:7], self.model.site_quat[self.imu_site])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, site, self.imu_mount)
        # base frame == IMU site frame; a mounting error rotates the readings into the tilted frame
        gyro = self.imu_mount_rot.T @ self.data.qvel[3:6] + np.asarray(self.gap.gyro_bias)
        if self.gap.gyro_noise:
            gyro += self.rng.normal(0.0, self.gap.gyro_noise, 3)
        acc = (
            self.imu_mount_rot.T @ self.data.sensordata[self.s_acc : self.s_acc + 3]
        )  # from the last step's forward pass
        if self.gap.accel_noise:
            acc += self.rng.normal(0.0, self.gap.accel_noise, 3)
        return quat, gyro, acc

    def ground_truth(self):
        """Base position, orientation (w-x-y-z), world linear velocity, base-frame angular velocity, CoM."""
        d = self.data  # a free joint's linear velocity is in the world frame, its angular one in the body's
        return (
            d.qpos[0:3].copy(),
            d.qpos[3:7].copy(),
            d.qvel[0:3].copy(),
            d.qvel[3:6].copy(),
            d.subtree_com[self.base].copy(),
        )

    def link_transforms(self) -> List[kinematics.Transform]:
        """world -> base link and every moving joint's parent -> child link, from the current state (the
        true poses, as ground truth is): what a TF tree of the simulated robot holds now."""
        mujoco.mj_kinematics(self.model, self.data)  # link poses of the current qpos (mj_step leaves them a step old)
        x, q, mat = self.data.xpos, self.data.xquat, self.data.xmat
        p, c = self._tf_parent, self._tf_child
        # all edges at once (this runs with every ground-truth sample, 500 Hz when paced)
        rel_pos = np.einsum("nji,nj->ni", mat[p].reshape(-1, 3, 3), x[c] - x[p])  # R_parent^T (x_child - x_parent)
        rel_quat = _quat_mul(q[p] * _CONJUGATE, q[c])
        out = [("world", robot.BASE_LINK, x[self.base].copy(), q[self.base].copy())]
        out += [(parent, child, rel_pos[k], rel_quat[k]) for k, (parent, child) in enumerate(self._tf_names)]
        return out

    def foot_positions(self) -> np.ndarray:
        """(4, 3) world positions of the foot-sphere centres, leg order, of the current state."""
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.geom_xpos[self.foot_geoms].copy()
