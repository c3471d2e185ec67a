"""The robot's state from what it measures (joint encoders and an IMU), without a simulator or ROS.

A linear Kalman filter in the manner of legged_control's and the MIT Cheetah 3 software's: the IMU's specific
force, turned into the world by the IMU's own orientation, predicts the base position and velocity (the mean
acceleration over a sample); while a foot is on the ground the legs' kinematics correct them: the base height
above the ground plane (the stance feet on it), its horizontal place (each stance foot stays where it touched
down) and its velocity (the stance feet do not move). In flight, prediction alone: ballistic. A body at rest
with no foot on the ground (a fall onto the belly) gets a zero-velocity update. Chosen over an EKF with leg
kinematics (Bloesch et al. 2013) or the contact-aided invariant EKF (Hartley et al. 2020) because the IMU already
gives the orientation (its AHRS), so what is left is linear, a few scalar updates a sample, and the verdicts
need the height, the flight phase and the rotation, which drift only as long as a flip lasts.

What it estimates, at each joint-state + IMU pair (the drivers stamp them alike):
- base orientation (the IMU's, with the mounting tilt calibrated away) and angular rate (gyro less its bias);
- the rotation accumulated about each base axis, unwrapped (the integral of the rate: no jump at +-pi);
- foot contacts: a foot the prediction puts on the ground plane (within ``contact_height``) and at rest in the
  world (below ``contact_speed``), from the legs' kinematics; the base's accelerometer cannot tell flight (in the
  air it reads the legs' swing, not free fall);
- the flight phase: no foot in contact, as "airborne" means in the success test (all four feet off the ground);
- base and whole-body centre-of-mass position and velocity (odom frame: x, y from 0 where it started, z above the
  ground plane).
Calibration while standing still on four feet (every foot in contact, joints and body at rest): the gyro bias is
the mean rate, and the IMU's mounting tilt is the rotation between gravity in the IMU frame and the ground plane's
normal that the four feet give in the base frame; both are running means over ``calibration_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

import numpy as np

from efgcl_interface.pairing import StampPairs
from kleiyn_description import kinematics, robot, spec

GRAVITY = 9.81
# the trunk as one box in the base frame: the URDF's two halves with the waist straight (an approximation: a bent
# waist moves the rear half's far corner; standing, the feet reach ~0.3 m below the base, lying ~0.05 m)
TRUNK_CENTRE = np.array([-spec.HALF_LENGTH / 2, 0.0, 0.0])
TRUNK_HALF_EXTENTS = np.array([spec.HALF_LENGTH, spec.BODY_WIDTH / 2, spec.BODY_HEIGHT / 2])
CALIBRATION_STRIDE = 5  # a still stand's samples the calibration looks at: every 5th (its means move slowly)


@dataclass
class EstimatorConfig:
    # a foot is on the ground plane where the prediction puts it at rest (below contact_speed in the world) and
    # within contact_height of the plane; or within contact_recover of it while the body is supported (specific
    # force above free_fall_accel): a prediction that drifted up in a flight finds the ground again
    contact_height: float = 0.015  # m
    contact_recover: float = 0.08  # m
    contact_speed: float = 0.5  # m/s
    free_fall_accel: float = 3.0  # m/s^2
    accel_noise: float = 0.5  # m/s^2, the prediction's process noise
    height_noise: float = 0.003  # m, the legs' height measurement
    velocity_noise: float = 0.1  # m/s, the legs' velocity measurement
    velocity_gate: float = 4.0  # standard deviations beyond which a stance foot's velocity is not taken
    foot_position_noise: float = 0.005  # m: a stance foot's place, from the legs (0.005 rad encoder noise)
    # standing still: the body's rate (less the bias) and the joints' RMS speed below these (rad/s; the encoders'
    # and gyro's noise of a campaign, 0.1 and 0.02 rad/s, stay below them)
    still_rate: float = 0.1
    still_joint_speed: float = 0.3
    still_accel: float = 0.5  # m/s^2 from g: the body's specific force while at rest
    still_samples: int = 10  # samples in a row of a body at rest before its velocity is taken as zero
    still_velocity_noise: float = 0.005  # m/s: firm, so that a minute of standing drifts millimetres
    calibration_s: float = 1.0  # s of standing still a calibration averages over
    calibration_min_height: float = 0.25  # m: the base at least this high on its legs (standing, not lying)
    calibration_flatness: float = 0.005  # m: the four feet this close to one plane (flat ground)
    rest_margin: float = 0.01  # m: the feet this much below the trunk's lowest corner carry a body at rest
    max_pair_age_s: float = 0.05  # a pair further from the last than this restarts the filter (a gap, a reset)


@dataclass
class Estimate:
    stamp_ns: int
    position: np.ndarray  # base in odom (m)
    velocity: np.ndarray  # base in odom (m/s)
    orientation: np.ndarray  # base in odom, w-x-y-z
    angular_velocity: np.ndarray  # base frame, rad/s
    rotation: np.ndarray  # rad accumulated about base x, y, z
    contacts: List[bool]
    flight: bool
    com: np.ndarray  # whole-body centre of mass in odom (m)
    com_velocity: np.ndarray
    position_variance: np.ndarray  # (3,) of the base position
    velocity_variance: np.ndarray  # (3,)
    calibrated: bool  # gyro bias and mounting tilt measured on a stand
    orientation_matrix: np.ndarray = field(default_factory=lambda: np.eye(3))  # the same as a rotation matrix
    foot_heights: np.ndarray = field(default_factory=lambda: np.zeros(4))  # m above the ground plane
    foot_speeds: np.ndarray = field(default_factory=lambda: np.zeros(4))  # m/s in the world
    gyro_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mount_tilt: float = 0.0  # rad between the IMU's frame and the base's (calibrated)


def _quat_matrix(w, x, y, z) -> np.ndarray:
    return kinematics.quat_to_rotation((w, x, y, z))


def _cross(w, p: np.ndarray) -> np.ndarray:
    """w x p for a 3-vector w and a 3-vector or (n, 3) rows p: p times the transposed cross-product matrix (np.cross
    costs ~40 us a call on small arrays, and stacking the three components ~8 us)."""
    w0, w1, w2 = float(w[0]), float(w[1]), float(w[2])
    return p @ np.array(((0.0, w2, -w1), (-w2, 0.0, w0), (w1, -w0, 0.0)))


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a to unit vector b."""
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3)
    k = v / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx


class StateEstimator:
    def __init__(self, joint_names: Sequence[str] = robot.JOINT_NAMES, cfg: Optional[EstimatorConfig] = None):
        self.cfg = cfg or EstimatorConfig()
        self.joint_names = list(joint_names)
        self.body = kinematics.BodyKinematics(self.joint_names, robot.FOOT_NAMES, robot.BASE_LINK)
        self.foot_radius = robot.FOOT_RADIUS
        self.reset()

    def reset(self) -> None:
        """Forget the state (a driver reset, a long gap); the calibration is kept: it belongs to the robot."""
        self.t_ns: Optional[int] = None
        # the filter's state in plain floats (a numpy scalar costs ~10x a float's arithmetic at this size)
        self.x = [0.0, 0.0, 0.0]  # base position
        self.v = [0.0, 0.0, 0.0]
        self.P = [[1.0, 0.0, 1.0] for _ in range(3)]  # per axis: (position, velocity) covariance as p00, p01, p11
        self.rotation = np.zeros(3)
        self._last_rate = None
        self._last_acc = None
        self._still = 0
        self._samples = 0
        self.anchors = [None] * len(robot.FOOT_NAMES)  # world x, y of each stance foot since it touched down
        self.flight = False
        self.started = False
        if not hasattr(self, "bias"):
            self.bias = np.zeros(3)
            self.mount = np.eye(3)  # base-from-IMU rotation
            self._still_gyro = None
            self._still_up_imu = None
            self._still_up_base = None
            self._still_n = 0

    @property
    def calibrated(self) -> bool:
        # half a window of stillness at 500 Hz, every CALIBRATION_STRIDE-th sample counted
        return self._still_n * 0.002 * CALIBRATION_STRIDE >= 0.5 * self.cfg.calibration_s

    def step(self, stamp_ns: int, q, dq, quat_wxyz, gyro, accel) -> Estimate:
        """One joint-state + IMU pair (the joints in ``joint_names`` order); returns the estimate at its stamp."""
        cfg = self.cfg
        if self.t_ns is not None and not 0 < stamp_ns - self.t_ns <= cfg.max_pair_age_s * 1e9:
            self.reset()  # a gap or a clock that went back: start again from the legs
        dt = 0.0 if self.t_ns is None else (stamp_ns - self.t_ns) * 1e-9
        self.t_ns = stamp_ns
        r_wi = _quat_matrix(*quat_wxyz)
        r_wb = r_wi @ self.mount.T
        gyro = np.asarray(gyro, dtype=float)
        rate = self.mount @ (gyro - self.bias)
        if self._last_rate is not None and dt > 0:
            self.rotation += 0.5 * (rate + self._last_rate) * dt
        self._last_rate = rate
        feet, feet_v, com_b, com_vb = self.body.evaluate(q, dq)
        feet = np.asarray(feet)
        # prediction: the specific force in the world, plus gravity (the base's own acceleration, whatever the
        # legs do: in flight the base is no free body, its IMU reads the legs' swing)
        acc = r_wi @ np.asarray(accel, dtype=float) - np.array([0.0, 0.0, GRAVITY])
        depth = -(feet @ r_wb[2])  # each foot's depth below the base along gravity
        rel_v = (_cross(rate, feet) + np.asarray(feet_v)) @ r_wb.T  # each foot's velocity relative to the base
        if not self.started:
            # the first pair (a start, a reset, a gap): the lowest foot on the ground and at rest, whatever the
            # body does (a node started beside a robot already moving began at 0 m/s while it fell at 1 m/s)
            low = int(np.argmax(depth))
            self.x = [0.0, 0.0, float(depth[low]) + self.foot_radius]
            self.v = [-float(c) for c in rel_v[low]]
            self.started = True
        elif dt > 0:
            # the acceleration over the sample: the mean of its two ends (the current one alone lagged the
            # velocity by dt a / 2, 0.015 m/s at a jump's push-off)
            self._predict(acc if self._last_acc is None else 0.5 * (acc + self._last_acc), dt)
        self._last_acc = acc
        # a foot is on the ground where the prediction puts it on the ground plane and at rest
        height = self.x[2] - depth - self.foot_radius
        foot_v = rel_v + self.v
        speed = np.sqrt(np.einsum("ij,ij->i", foot_v, foot_v))
        supported = math.sqrt(accel[0] ** 2 + accel[1] ** 2 + accel[2] ** 2) > cfg.free_fall_accel
        at_rest = speed < cfg.contact_speed
        # a foot the prediction puts below the ground plane is on it, whatever its speed (no foot goes through)
        contacts = (at_rest & ((height < cfg.contact_height) | (supported & (height < cfg.contact_recover)))) | (
            height < -cfg.contact_height
        )
        # the body at rest (gyro still, specific force g): the velocity is zero, whatever rests on the ground (a
        # belly after a fall). An impact that the 500 Hz accelerometer samples only in part leaves a velocity
        # error that nothing else would take out when no foot is on the ground (seen: a damped robot's collapse
        # left 0.8 m/s, and the estimate rose 1.7 m in 2 s)
        still = (
            float(np.dot(rate, rate)) < cfg.still_rate**2
            and abs(math.sqrt(float(np.dot(accel, accel))) - GRAVITY) < cfg.still_accel
        )
        self._still = self._still + 1 if still else 0
        if self._still >= cfg.still_samples and not contacts.any():  # at rest, and on no foot the filter sees
            for k in range(3):
                self._update(k, 1, 0.0, cfg.still_velocity_noise**2)
            # a body at rest lies on its lowest points: where the legs reach below the trunk's lowest corner it
            # stands on its lowest feet. After a flip's landing impact the velocity can be off by more than a
            # stance foot may move (PyBullet Backflip: 0.8 m/s), so no foot was found again, and the still body's
            # zero velocity alone held a base 0.2 m too high: that landing read as a failure
            trunk = TRUNK_HALF_EXTENTS @ np.abs(r_wb[2]) - TRUNK_CENTRE @ r_wb[2]  # its lowest corner's depth
            lowest = float(depth.max())
            if lowest + self.foot_radius > trunk + cfg.rest_margin:
                contacts = depth > lowest - cfg.contact_height
        self.flight = not contacts.any()
        feet_w = (feet @ r_wb.T).tolist()  # each foot relative to the base, in the world
        in_contact = contacts.tolist()
        if any(in_contact):
            idx = np.nonzero(contacts)[0]
            # the base height above the ground plane: the stance feet on it
            self._update(2, 0, float(depth[idx].sum()) / len(idx) + self.foot_radius, cfg.height_noise**2)
            # and its horizontal place: each stance foot stays where it touched down (a base that creeps over
            # planted feet is seen; a base at rest does not drift)
            anchored = [i for i in idx if self.anchors[i] is not None]
            if anchored:
                for k in range(2):
                    value = sum(self.anchors[i][k] - feet_w[i][k] for i in anchored) / len(anchored)
                    self._update(k, 0, value, cfg.foot_position_noise**2)
            # the stance feet stand still: the base moves as -(w x p + dp/dt) of them, in the world
            v_meas = rel_v[idx].sum(axis=0) * (-1.0 / len(idx))
            for k in range(3):
                self._update(k, 1, float(v_meas[k]), cfg.velocity_noise**2, gate=cfg.velocity_gate)
        for i, touching in enumerate(in_contact):  # touch-down: the foot's place in the world; lift-off: none
            if not touching:
                self.anchors[i] = None
            elif self.anchors[i] is None:
                self.anchors[i] = (self.x[0] + feet_w[i][0], self.x[1] + feet_w[i][1])
        self._samples += 1
        if (
            self._samples % CALIBRATION_STRIDE == 0
            and contacts.all()
            and float(depth.max()) + self.foot_radius > cfg.calibration_min_height
        ):
            self._calibrate(gyro, r_wi, feet, dq)
        position, velocity = np.array(self.x), np.array(self.v)
        com_b = np.asarray(com_b)
        com = position + r_wb @ com_b
        com_v = velocity + r_wb @ (_cross(rate, com_b) + np.asarray(com_vb))
        w, x, y, z = kinematics.rotation_to_quat(r_wb)
        return Estimate(
            stamp_ns=stamp_ns,
            position=position,
            velocity=velocity,
            orientation=np.array([w, x, y, z]),
            angular_velocity=rate,
            rotation=self.rotation.copy(),
            contacts=in_contact,
            flight=self.flight,
            com=com,
            com_velocity=com_v,
            position_variance=np.array([p[0] for p in self.P]),
            velocity_variance=np.array([p[2] for p in self.P]),
            calibrated=self.calibrated,
            orientation_matrix=r_wb,
            foot_heights=position[2] - depth - self.foot_radius,
            foot_speeds=speed,
            gyro_bias=self.bias.copy(),
            mount_tilt=float(math.acos(min(1.0, max(-1.0, self.mount[2, 2])))),
        )

    def _predict(self, acc: np.ndarray, dt: float) -> None:
        q_acc = self.cfg.accel_noise**2
        g0, g1 = 0.5 * dt * dt, dt
        x, v = self.x, self.v
        for k in range(3):
            a = float(acc[k])
            x[k] += v[k] * dt + a * g0
            v[k] += a * dt
            p00, p01, p11 = self.P[k]
            self.P[k] = [
                p00 + dt * (2 * p01 + dt * p11) + q_acc * g0 * g0,
                p01 + dt * p11 + q_acc * g0 * g1,
                p11 + q_acc * g1 * g1,
            ]

    def _update(self, axis: int, which: int, value: float, variance: float, gate: float = 0.0) -> None:
        """A scalar measurement of the position (which 0) or velocity (1) along one axis; with ``gate``, one more
        than that many standard deviations from the prediction is not taken (a foot that began to move)."""
        p00, p01, p11 = self.P[axis]
        # the covariance's column of the measured state (it is symmetric: also its row)
        c0, c1 = (p00, p01) if which == 0 else (p01, p11)
        s = (p00 if which == 0 else p11) + variance
        innovation = value - (self.x if which == 0 else self.v)[axis]
        if gate and innovation * innovation > gate * gate * s:
            return
        k0, k1 = c0 / s, c1 / s
        self.x[axis] += k0 * innovation
        self.v[axis] += k1 * innovation
        self.P[axis] = [p00 - k0 * c0, p01 - k0 * c1, p11 - k1 * c1]

    def _calibrate(self, gyro: np.ndarray, r_wi: np.ndarray, feet: np.ndarray, dq) -> None:
        """Standing still on four feet: the gyro bias and the mounting tilt, as running means."""
        joint_speed = math.sqrt(float(np.dot(dq, dq)) / len(dq))
        off = gyro - self.bias
        if joint_speed > self.cfg.still_joint_speed or math.sqrt(float(np.dot(off, off))) > self.cfg.still_rate:
            return
        n = feet  # FL, FR, BL, BR: the plane's normal from its diagonals, pointing from the feet to the body
        normal = _cross(n[1] - n[2], n[0] - n[3])
        normal /= math.sqrt(float(np.dot(normal, normal)))
        if float(np.ptp(n @ normal)) > self.cfg.calibration_flatness:
            return  # the four feet on no one plane: not standing on flat ground
        if normal[2] < 0:
            normal = -normal
        up_imu = r_wi[2]  # world z in the IMU frame
        alpha = 1.0 / max(1.0, min(self._still_n + 1, self.cfg.calibration_s / (0.002 * CALIBRATION_STRIDE)))
        if self._still_gyro is None:
            self._still_gyro, self._still_up_imu, self._still_up_base = gyro.copy(), up_imu.copy(), normal.copy()
        else:
            self._still_gyro += alpha * (gyro - self._still_gyro)
            self._still_up_imu += alpha * (up_imu - self._still_up_imu)
            self._still_up_base += alpha * (normal - self._still_up_base)
        self._still_n += 1
        if self.calibrated and self._still_n % 5 == 0:  # the means move slowly: taken over every 50 ms
            self.bias = self._still_gyro.copy()
            self.mount = _rotation_between(
                self._still_up_imu / np.linalg.norm(self._still_up_imu),
                self._still_up_base / np.linalg.norm(self._still_up_base),
            )


class SensorPairs:
    """The estimator fed as a node and the offline tool feed it: joint states and IMU samples paired by stamp
    (the drivers stamp both alike; either may come first), each checked first. A bad sample is refused with its
    reason (counted) and never used: a NaN or non-unit quaternion, NaN rates, joint names that are not the
    robot's, a stamp before zero. A pair completes one estimator step; pairs whose stamps go back restart it."""

    PENDING = 200  # unpaired samples kept per topic

    def __init__(self, estimator: StateEstimator):
        from efgcl_interface.joints import JointOrder

        self.estimator = estimator
        self.order = JointOrder(estimator.joint_names)
        self.pairs = StampPairs(self.PENDING)
        self.rejected = {"js": 0, "imu": 0}
        self.last_stamp: Optional[int] = None

    def joint_state(self, names, position, velocity, stamp_ns: int):
        """(estimate or None, why the sample was refused or None)."""
        reason = self.order.mismatch(list(names), "the estimator")
        if reason is None:
            q, dq = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
            n = len(self.order)
            if q.shape != (len(names),) or dq.shape != (len(names),):
                reason = f"{q.size} positions and {dq.size} velocities for {len(names)} names"
            elif not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
                reason = "positions or velocities not finite"
            elif stamp_ns < 0:
                reason = f"stamped {stamp_ns * 1e-9:.3f} s, before zero"
            else:
                idx = self.order.positions_of(list(names))
                qq, dd = np.empty(n), np.empty(n)
                qq[idx], dd[idx] = q, dq
                return self._arrived("js", (qq, dd), stamp_ns), None
        self.rejected["js"] += 1
        return None, f"joint_states: {reason}"

    def imu(self, quat_wxyz, gyro, accel, stamp_ns: int):
        quat = np.asarray(quat_wxyz, dtype=float)
        norm = float(np.linalg.norm(quat))
        if not np.isfinite(norm) or abs(norm - 1.0) > 0.05:
            reason = f"orientation is not a unit quaternion (norm {norm:.3f})"
        elif not (np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))):
            reason = "angular velocity or acceleration not finite"
        elif stamp_ns < 0:
            reason = f"stamped {stamp_ns * 1e-9:.3f} s, before zero"
        else:
            return self._arrived(
                "imu", (quat / norm, np.asarray(gyro, float), np.asarray(accel, float)), stamp_ns
            ), None
        self.rejected["imu"] += 1
        return None, f"imu/data: {reason}"

    def _arrived(self, kind: str, data, stamp_ns: int) -> Optional[Estimate]:
        pair = self.pairs.add(kind, data, stamp_ns)
        if pair is None:
            return None
        js, imu = pair
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            self.estimator.reset()  # the driver's clock restarted (a reset): from the legs again
        self.last_stamp = stamp_ns
        return self.estimator.step(stamp_ns, js[0], js[1], *imu)
