"""MuJoCo stand-in for the real KLEIYN: motor-driver PD, torque limits and a
configurable reality gap. No ROS here: ``sim_bridge.py`` is the thin shell.

The motors run the driver's PD loop at the physics rate, in torque mode:
    tau = kp (q* - q) + kd (dq* - dq) + tau_ff, clipped at the torque limit.
A damping command (no position targets) sets kp = 0. The gains are the
driver's own (parameters), like on a real robot; the policy node checks that
they equal the ones its artifact was trained with.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import mujoco
import numpy as np

from kleiyn_description import robot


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


@dataclass
class MotorCommand:
    """Targets in policy joint order; position None = damping mode."""

    position: Optional[np.ndarray]
    velocity: np.ndarray
    effort: np.ndarray


class Simulator:
    def __init__(self, physics_dt: float = 0.001, gap: RealityGap = RealityGap(), kp: Sequence[float] = None,
                 kd: Sequence[float] = None, damping_kd: float = 1.0, seed: int = 0):
        self.model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
        m = self.model
        m.opt.timestep = physics_dt
        # the actuators become torque motors: the PD loop is the driver's (below)
        m.actuator_gainprm[:, :] = 0.0
        m.actuator_gainprm[:, 0] = 1.0
        m.actuator_biasprm[:, :] = 0.0
        m.actuator_ctrllimited[:] = 0
        m.actuator_forcerange[:] *= gap.motor_strength
        m.body_mass[:] *= gap.mass_scale
        m.body_inertia[:] *= gap.mass_scale
        m.geom_friction[:, 0] *= gap.friction_scale
        self.gap = gap
        self.data = mujoco.MjData(m)
        self.rng = np.random.default_rng(seed)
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
        self._pending: deque = deque()  # (apply_time, MotorCommand) for the latency
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))
        self.last_torque = np.zeros(robot.NUM_JOINTS)
        self.reset()

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def physics_dt(self) -> float:
        return float(self.model.opt.timestep)

    def reset(self) -> None:
        """Back to the standing keyframe, motors damping until the first command."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def command(self, cmd: MotorCommand) -> None:
        """A validated command; it reaches the motors after the configured latency."""
        self._pending.append((self.time + self.gap.command_latency_s, cmd))

    def set_damping(self) -> None:
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def step(self, n: int = 1) -> None:
        d = self.data
        for _ in range(n):
            while self._pending and self._pending[0][0] <= self.time + 1e-12:
                self.active = self._pending.popleft()[1]
            q = d.qpos[self.qpos_idx]
            dq = d.qvel[self.dof_idx]
            c = self.active
            if c.position is None:
                tau = self.damping_kd * (c.velocity - dq)
            else:
                tau = self.kp * (c.position - q) + self.kd * (c.velocity - dq) + c.effort
            tau = np.clip(tau, -self.torque_limit, self.torque_limit)
            d.ctrl[:] = tau  # actuators are in policy joint order
            self.last_torque = tau
            mujoco.mj_step(self.model, d)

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
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, self.data.qpos[3:7], self.model.site_quat[self.imu_site])
        gyro = self.data.qvel[3:6].copy() + np.asarray(self.gap.gyro_bias)  # base frame == IMU frame
        if self.gap.gyro_noise:
            gyro += self.rng.normal(0.0, self.gap.gyro_noise, 3)
        acc = self.data.sensordata[self.s_acc:self.s_acc + 3].copy()  # from the last step's forward pass
        if self.gap.accel_noise:
            acc += self.rng.normal(0.0, self.gap.accel_noise, 3)
        return quat, gyro, acc

    def ground_truth(self):
        """Base position, orientation (w-x-y-z), world linear velocity, base-frame angular velocity, CoM."""
        d = self.data  # a free joint's linear velocity is in the world frame, its angular one in the body's
        return d.qpos[0:3].copy(), d.qpos[3:7].copy(), d.qvel[0:3].copy(), d.qvel[3:6].copy(), d.subtree_com[self.base].copy()
