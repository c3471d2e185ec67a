"""A simulated KLEIYN behind the driver contract, engine-agnostic: what every simulated driver here shares.

The motor driver's PD loop, in torque mode, at its own rate (``pd_rate``, a whole fraction of the physics
rate; between its ticks the torque is held, as a real driver's loop holds it):
    tau = kp (q* - q) + kd (dq* - dq) + tau_ff, clipped at the torque limit
    (and, with motor_no_load_speed, at the motor's torque-speed line while it drives the joint).
A damping command (no position targets) sets kp = 0 and ignores any velocity target: damping is passive.
The equations are the contract's (efgcl_interface.actuator), which the training env's driver actuators
evaluate too.
The gains are the driver's own (parameters), like on a real robot; the policy node checks that they equal
the ones its artifact was trained with.

Also shared: the command latency (a queue in simulated time), the sensor side of the reality gap (noise,
gyro bias, IMU mounting tilt: the same draws from the same seed whatever the engine), the payload's
mass properties, and the clock: a count of physics steps, each a whole number of nanoseconds
(``time_ns``), so stamps built from it can only increase.

An engine (MuJoCo in efgcl_sim_bridge, PyBullet in efgcl_bullet_driver) subclasses ``Engine`` and
supplies the physics: the joints' true state, torques in, a physics step, the base's true IMU readings,
ground truth, link poses and feet. ``SUPPORTED_GAPS`` names the gap terms it models; a driver refuses the
others (one line) instead of ignoring them.
"""

from __future__ import annotations

from collections import deque
from dataclasses import field, fields, make_dataclass
from typing import FrozenSet, List, Optional, Sequence, Tuple

import numpy as np

from efgcl_interface.actuator import motor_torque, pd_decimation
from efgcl_interface.bodies import payload_inertia  # noqa: F401 (the engines' import of it)
from efgcl_interface.command import MotorCommand
from efgcl_interface.gaps import GAP_TERMS, GAPS, is_nominal, nominal
from efgcl_interface.timebase import ns_to_seconds, seconds_to_ns
from kleiyn_description import kinematics, robot
from kleiyn_description.kinematics import quat_multiply

GRAVITY = 9.81  # m/s^2: both engines' (MuJoCo's default, pb.setGravity)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit w-x-y-z quaternions, (4,) -> (3, 3) or (n, 4) -> (n, 3, 3) (the frame's axes
    in the parent frame, as columns), in the form and operation order of MuJoCo's mju_quat2Mat."""
    w, x, y, z = np.asarray(q, dtype=float).T
    ww, wx, wy, wz = w * w, w * x, w * y, w * z
    xx, xy, xz, yy, yz, zz = x * x, x * y, x * z, y * y, y * z, z * z
    rows = [
        [ww + xx - yy - zz, 2 * (xy - wz), 2 * (xz + wy)],
        [2 * (xy + wz), ww - xx + yy - zz, 2 * (yz - wx)],
        [2 * (xz - wy), 2 * (yz + wx), ww - xx - yy + zz],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _differs_in(self) -> List[str]:
    """The gap terms this gap sets away from their nominal value."""
    return [f.name for f in fields(self) if not is_nominal(f.name, getattr(self, f.name))]


def _gap_field(term):
    """A RealityGap field of a vocabulary term: its name, a float (or a tuple of ``size`` floats) at its nominal
    value (scales 1, the rest 0), its unit and description as the field's metadata."""
    kind = Tuple[(float,) * term.size] if term.size else float
    return term.name, kind, field(default=nominal(term), metadata={"unit": term.unit, "description": term.description})


# What makes the simulated robot differ from the nominal model (defaults: none): one field per term of the
# contract's gap vocabulary (efgcl_interface.gaps.GAP_TERMS), named as the term is (a driver parameter, a gap
# file's key), built from it: the vocabulary is the one list of the terms
RealityGap = make_dataclass("RealityGap", [_gap_field(t) for t in GAP_TERMS], namespace={"differs_in": _differs_in})
RealityGap.__module__ = __name__  # (make_dataclass takes module= from Python 3.12): pickled across processes


class Engine:
    """The shared driver model; subclasses supply the physics (the methods that raise NotImplementedError)."""

    NAME = "engine"
    SUPPORTED_GAPS: FrozenSet[str] = frozenset(GAPS)

    def __init__(
        self,
        physics_dt: float = 0.001,
        gap: RealityGap = RealityGap(),
        kp: Sequence[float] = None,
        kd: Sequence[float] = None,
        damping_kd: float = 1.0,
        seed: int = 0,
        pd_rate: Optional[float] = None,
    ):
        unsupported = sorted(set(gap.differs_in()) - self.SUPPORTED_GAPS)
        if unsupported:
            raise ValueError(f"{self.NAME} does not model the gap term(s) {unsupported}")
        self.gap = gap
        self.rng = np.random.default_rng(seed)
        # the sensor noise of samples a lockstep driver sends between its ticks (for an estimator at the sensor
        # rate): a stream of its own, so that the ticks' samples, and the run, are the same with or without them
        self.between_rng = np.random.default_rng([seed, 1])
        self._physics_dt = float(physics_dt)
        self.physics_dt_ns = seconds_to_ns(physics_dt)
        self.pd_decimation = pd_decimation(physics_dt, pd_rate)
        self.step_count = 0
        self._clear_rotation()
        self.kp = np.asarray(kp if kp is not None else robot.KP, dtype=np.float64)
        self.kd = np.asarray(kd if kd is not None else robot.KD, dtype=np.float64)
        self.damping_kd = damping_kd
        self.torque_limit = robot.TORQUE_LIMITS * gap.motor_strength
        # IMU mounting error: readings are in a frame rotated by roll, then pitch, from the base frame
        r, pch = gap.imu_tilt
        q_roll = np.array([np.cos(r / 2), np.sin(r / 2), 0.0, 0.0])
        q_pitch = np.array([np.cos(pch / 2), 0.0, np.sin(pch / 2), 0.0])
        self.imu_mount = self.compose(q_roll, q_pitch)
        self.imu_mount_rot = self.rotation(self.imu_mount)  # IMU axes in base coordinates (columns)
        self._pending: deque = deque()  # (apply_time, MotorCommand) for the latency
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))
        self.last_torque = np.zeros(robot.NUM_JOINTS)
        self.build()
        self.reset()

    # ------------------------------------------------------------ the engine's part
    # quaternion product and rotation matrix of the IMU's mounting (an engine may use its own library's, so
    # that its readings stay bit-identical to what it computed before this base class existed)
    compose = staticmethod(quat_multiply)
    rotation = staticmethod(quat_to_matrix)

    def build(self) -> None:
        """Make the physics of this gap (self.gap, self.rng, self.physics_dt); reset() follows."""
        raise NotImplementedError

    def true_joints(self) -> Tuple[np.ndarray, np.ndarray]:
        """(q, dq) of the joints in the robot's order, without noise."""
        raise NotImplementedError

    def apply_torque(self, tau: np.ndarray) -> None:
        """The motors' torques (robot joint order) for the next physics step."""
        raise NotImplementedError

    def physics_step(self) -> None:
        raise NotImplementedError

    def reset_physics(self, joint_offset: np.ndarray) -> None:
        """The standing keyframe, joints at DEFAULT_POSE + joint_offset, at rest."""
        raise NotImplementedError

    def true_imu(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The IMU site (at the base origin, base axes): orientation in the world (w-x-y-z), angular velocity
        and specific force (m/s^2, +g at rest) in that frame."""
        raise NotImplementedError

    def true_origin_velocity(self) -> np.ndarray:
        """World velocity of the IMU site (the base frame's origin). An engine may read it more cheaply."""
        return np.asarray(self.ground_truth()[2], dtype=np.float64)

    def ground_truth(self):
        """Base position, orientation (w-x-y-z), world linear velocity, base-frame angular velocity, CoM."""
        raise NotImplementedError

    def link_transforms(self) -> List[kinematics.Transform]:
        """world -> base link and every moving joint's parent -> child link, of the current state."""
        raise NotImplementedError

    def foot_positions(self) -> np.ndarray:
        """(4, 3) world positions of the foot-sphere centres, leg order, of the current state."""
        raise NotImplementedError

    # ------------------------------------------------------------ shared
    @property
    def time_ns(self) -> int:
        """Simulated time since the last reset, integer nanoseconds."""
        return self.step_count * self.physics_dt_ns

    @property
    def time(self) -> float:
        return ns_to_seconds(self.time_ns)

    @property
    def physics_dt(self) -> float:
        return self._physics_dt

    @property
    def pd_rate(self) -> float:
        return 1e9 / (self.physics_dt_ns * self.pd_decimation)

    def reset(self) -> None:
        """Back to the standing keyframe, motors damping until the first command."""
        offset = np.zeros(robot.NUM_JOINTS)
        if self.gap.initial_joint_offset:
            a = self.gap.initial_joint_offset
            offset = self.rng.uniform(-a, a, robot.NUM_JOINTS)
        self.reset_physics(offset)
        self.step_count = 0
        self._clear_rotation()
        self._accel_since = None  # (time_ns, origin velocity) of the last IMU reading; none since the reset
        self._accel_mean = None
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def command(self, cmd: MotorCommand) -> None:
        """A validated command; it reaches the motors after the configured latency."""
        self._pending.append((self.time_ns + seconds_to_ns(self.gap.command_latency), cmd))

    def set_damping(self) -> None:
        self._pending.clear()
        self.active = MotorCommand(None, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS))

    def pd_torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        c = self.active
        return motor_torque(
            q,
            dq,
            c.position,
            c.velocity,
            c.effort,
            self.kp,
            self.kd,
            self.damping_kd,
            self.torque_limit,
            self.gap.motor_no_load_speed,
        )

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            while self._pending and self._pending[0][0] <= self.time_ns:
                self.active = self._pending.popleft()[1]
            if self.step_count % self.pd_decimation == 0:  # the PD loop's tick; between them, the torque holds
                self.last_torque = self.pd_torque(*self.true_joints())
            self.apply_torque(self.last_torque)
            self.physics_step()
            self.step_count += 1
            # ground truth of a flip: the base's rate integrated at the physics rate (trapezoid; the 100 Hz ground
            # truth sampled and integrated afterwards was 0.03 rad off it on PyBullet's impacts, p95)
            rate = self.true_base_rate()
            self.base_rotation += (0.5 * self._physics_dt) * (rate + self._last_rate)
            self._last_rate = rate

    def _clear_rotation(self) -> None:
        self.base_rotation = np.zeros(3)  # rad the base turned about its own x, y, z since the (re)start
        self._last_rate = np.zeros(3)  # the standing keyframe is at rest

    def true_base_rate(self) -> np.ndarray:
        """The base's angular velocity in its own frame (ground truth)."""
        return self.ground_truth()[3]

    def joint_state(self, rng=None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, effort) as the encoders read them; ``rng``: the noise stream (default: the engine's)."""
        rng = self.rng if rng is None else rng
        q, dq = (v.copy() for v in self.true_joints())
        if self.gap.joint_pos_noise:
            q += rng.normal(0.0, self.gap.joint_pos_noise, q.shape)
        if self.gap.joint_vel_noise:
            dq += rng.normal(0.0, self.gap.joint_vel_noise, dq.shape)
        return q, dq, self.last_torque.copy()

    def _mean_specific_force(self, site_quat: np.ndarray, instantaneous: np.ndarray) -> np.ndarray:
        """The accelerometer's reading: the mean specific force over the time since the previous reading, in the
        IMU site's frame at this one (the change of the site's world velocity over that time, less gravity). A real
        IMU filters its accelerometer to its output rate; a sample of the engine's one physics step is not what it
        reports: a landing's impact of ~1 ms read as 50-100 m/s^2 for a whole 2 ms sensor period, and an estimator
        integrating the samples gained 0.9 m/s that the robot never had (results/estimator.md). The first reading
        after a reset is the instantaneous one; a second reading at the same instant repeats the first."""
        t, v = self.time_ns, self.true_origin_velocity()
        if self._accel_since is not None and t == self._accel_since[0]:
            return self._accel_mean
        if self._accel_since is None:
            mean = np.asarray(instantaneous, dtype=np.float64)
        else:
            world = (v - self._accel_since[1]) / ns_to_seconds(t - self._accel_since[0])
            world[2] += GRAVITY
            mean = self.rotation(site_quat).T @ world
        self._accel_since, self._accel_mean = (t, np.array(v, dtype=np.float64)), mean
        return mean

    def imu(self, rng=None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(orientation w-x-y-z of the IMU in the world frame, gyro rad/s, accelerometer m/s^2), IMU frame."""
        rng = self.rng if rng is None else rng
        site_quat, site_gyro, site_acc = self.true_imu()
        site_acc = self._mean_specific_force(site_quat, site_acc)
        quat = self.compose(site_quat, self.imu_mount)
        # a mounting error rotates the readings into the tilted frame
        gyro = self.imu_mount_rot.T @ site_gyro + np.asarray(self.gap.gyro_bias)
        if self.gap.gyro_noise:
            gyro += rng.normal(0.0, self.gap.gyro_noise, 3)
        acc = self.imu_mount_rot.T @ site_acc
        if self.gap.accel_noise:
            acc += rng.normal(0.0, self.gap.accel_noise, 3)
        return quat, gyro, acc
