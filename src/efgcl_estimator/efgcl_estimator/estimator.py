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
from typing import List, Optional, Sequence, Tuple

import numpy as np

from efgcl_interface.pairing import StampPairs
from kleiyn_description import kinematics, robot, spec

GRAVITY = 9.81
# the trunk as one box in the base frame: the URDF's two halves with the waist straight (an approximation: a bent
# waist moves the rear half's far corner; standing, the feet reach ~0.3 m below the base, lying ~0.05 m)
TRUNK_CENTRE = (-spec.HALF_LENGTH / 2, 0.0, 0.0)
TRUNK_HALF_EXTENTS = (spec.HALF_LENGTH, spec.BODY_WIDTH / 2, spec.BODY_HEIGHT / 2)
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


def _floats(values):
    """A sample's numbers as Python floats (an array's tolist is the quick way)."""
    return values.tolist() if isinstance(values, np.ndarray) else [float(v) for v in values]


def _unit(v) -> Tuple[float, float, float]:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return v[0] / n, v[1] / n, v[2] / n


def _rotation_between(a, b) -> List[List[float]]:
    """The smallest rotation taking unit vector a to unit vector b, as rows of plain floats: Rodrigues'
    I + s K + (1 - c) K K, with K K = k k^T - I for the unit axis k. (On numpy, np.cross alone cost ~40 us: the
    calibration's update, every 25th sample of a stand, was the estimator's p99.)"""
    a0, a1, a2 = a
    b0, b1, b2 = b
    v0, v1, v2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    c = a0 * b0 + a1 * b1 + a2 * b2
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if s < 1e-12:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    k0, k1, k2 = v0 / s, v1 / s, v2 / s
    d = 1.0 - c
    return [
        [1.0 + d * (k0 * k0 - 1.0), -s * k2 + d * k0 * k1, s * k1 + d * k0 * k2],
        [s * k2 + d * k1 * k0, 1.0 + d * (k1 * k1 - 1.0), -s * k0 + d * k1 * k2],
        [-s * k1 + d * k2 * k0, s * k0 + d * k2 * k1, 1.0 + d * (k2 * k2 - 1.0)],
    ]


class StateEstimator:
    def __init__(self, joint_names: Sequence[str] = robot.JOINT_NAMES, cfg: Optional[EstimatorConfig] = None):
        self.cfg = cfg or EstimatorConfig()
        self.joint_names = list(joint_names)
        self.body = kinematics.BodyKinematics(self.joint_names, robot.FOOT_NAMES, robot.BASE_LINK)
        self.foot_radius = robot.FOOT_RADIUS
        self.reset()

    def reset(self, calibration: bool = False) -> None:
        """Forget the state (a long gap, a driver reset). The calibration is kept over a gap (the same robot
        standing); with ``calibration`` (a driver clock that restarts: in simulation a new episode, with its own
        IMU bias and mounting tilt) it is made again from the next stand. Kept across a campaign's resets, the
        previous trial's calibration and how long its aftermath stood (wall timing) moved the next trial's
        estimate (the same campaign twice: apex estimates 0.27499 / 0.27496 m)."""
        self.t_ns: Optional[int] = None
        # the filter's state in plain floats (a numpy scalar costs ~10x a float's arithmetic at this size)
        self.x = [0.0, 0.0, 0.0]  # base position
        self.v = [0.0, 0.0, 0.0]
        self.P = [[1.0, 0.0, 1.0] for _ in range(3)]  # per axis: (position, velocity) covariance as p00, p01, p11
        self.rotation = [0.0, 0.0, 0.0]
        self._last_rate = None
        self._last_acc = None
        self._still = 0
        self._samples = 0
        self.anchors = [None] * len(robot.FOOT_NAMES)  # world x, y of each stance foot since it touched down
        self.flight = False
        self.started = False
        if calibration or not hasattr(self, "bias"):
            self._set_calibration(np.zeros(3), np.eye(3))
            self._still_gyro = None
            self._still_up_imu = None
            self._still_up_base = None
            self._still_n = 0

    @property
    def calibrated(self) -> bool:
        # half a window of stillness at 500 Hz, every CALIBRATION_STRIDE-th sample counted
        return self._still_n * 0.002 * CALIBRATION_STRIDE >= 0.5 * self.cfg.calibration_s

    def step(self, stamp_ns: int, q, dq, quat_wxyz, gyro, accel) -> Estimate:
        """One joint-state + IMU pair (the joints in ``joint_names`` order); returns the estimate at its stamp.
        The arithmetic is on plain floats, a foot at a time (numpy's per-call overhead on 3-vectors was most of
        the update's time); the arrays of the estimate are made once, at the end."""
        cfg = self.cfg
        if self.t_ns is not None and not 0 < stamp_ns - self.t_ns <= cfg.max_pair_age_s * 1e9:
            # a gap or a clock that went back: start again from the legs (went back: calibrate again too)
            self.reset(calibration=stamp_ns <= self.t_ns)
        dt = 0.0 if self.t_ns is None else (stamp_ns - self.t_ns) * 1e-9
        self.t_ns = stamp_ns
        qw, qx, qy, qz = _floats(quat_wxyz)
        # the IMU's orientation in the world (rows), and the base's: R_wi M^T (M: base-from-IMU)
        i00, i01, i02 = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)
        i10, i11, i12 = 2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)
        i20, i21, i22 = 2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)
        (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = self._mount_rows
        rows = [
            [ia * m00 + ib * m01 + ic * m02, ia * m10 + ib * m11 + ic * m12, ia * m20 + ib * m21 + ic * m22]
            for ia, ib, ic in ((i00, i01, i02), (i10, i11, i12), (i20, i21, i22))
        ]
        (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = rows
        g0, g1, g2 = _floats(gyro)
        a0, a1, a2 = _floats(accel)
        o0, o1, o2 = g0 - self._bias[0], g1 - self._bias[1], g2 - self._bias[2]
        w0 = m00 * o0 + m01 * o1 + m02 * o2  # the base's rate: the gyro less its bias, turned into the base frame
        w1 = m10 * o0 + m11 * o1 + m12 * o2
        w2 = m20 * o0 + m21 * o1 + m22 * o2
        rot = self.rotation
        if self._last_rate is not None and dt > 0:
            lw = self._last_rate
            rot[0] += 0.5 * (w0 + lw[0]) * dt
            rot[1] += 0.5 * (w1 + lw[1]) * dt
            rot[2] += 0.5 * (w2 + lw[2]) * dt
        self._last_rate = (w0, w1, w2)
        feet, feet_v, com_b, com_vb = self.body.evaluate(q, dq)
        # prediction: the specific force in the world, plus gravity (the base's own acceleration, whatever the
        # legs do: in flight the base is no free body, its IMU reads the legs' swing)
        acc = (i00 * a0 + i01 * a1 + i02 * a2, i10 * a0 + i11 * a1 + i12 * a2, i20 * a0 + i21 * a1 + i22 * a2 - GRAVITY)
        depth, rel_v, feet_w = [], [], []
        for (px, py, pz), (vx, vy, vz) in zip(feet, feet_v):
            depth.append(-(px * b20 + py * b21 + pz * b22))  # the foot's depth below the base along gravity
            feet_w.append((b00 * px + b01 * py + b02 * pz, b10 * px + b11 * py + b12 * pz))  # x, y in the world
            # its velocity relative to the base, in the world: R (w x p + dp/dt)
            ux, uy, uz = w1 * pz - w2 * py + vx, w2 * px - w0 * pz + vy, w0 * py - w1 * px + vz
            rel_v.append(
                (b00 * ux + b01 * uy + b02 * uz, b10 * ux + b11 * uy + b12 * uz, b20 * ux + b21 * uy + b22 * uz)
            )
        n_feet = len(depth)
        if not self.started:
            # the first pair (a start, a reset, a gap): the lowest foot on the ground and at rest, whatever the
            # body does (a node started beside a robot already moving began at 0 m/s while it fell at 1 m/s)
            low = max(range(n_feet), key=depth.__getitem__)
            self.x = [0.0, 0.0, depth[low] + self.foot_radius]
            self.v = [-c for c in rel_v[low]]
            self.started = True
        elif dt > 0:
            # the acceleration over the sample: the mean of its two ends (the current one alone lagged the
            # velocity by dt a / 2, 0.015 m/s at a jump's push-off)
            last = self._last_acc
            self._predict(acc if last is None else [0.5 * (acc[k] + last[k]) for k in range(3)], dt)
        self._last_acc = acc
        # a foot is on the ground where the prediction puts it on the ground plane and at rest
        x, v = self.x, self.v
        height = [x[2] - d - self.foot_radius for d in depth]
        speed = [math.sqrt((rv[0] + v[0]) ** 2 + (rv[1] + v[1]) ** 2 + (rv[2] + v[2]) ** 2) for rv in rel_v]
        accel_norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        supported = accel_norm > cfg.free_fall_accel
        # a foot the prediction puts below the ground plane is on it, whatever its speed (no foot goes through)
        contacts = [
            (sp < cfg.contact_speed and (h < cfg.contact_height or (supported and h < cfg.contact_recover)))
            or h < -cfg.contact_height
            for h, sp in zip(height, speed)
        ]
        # the body at rest (gyro still, specific force g): the velocity is zero, whatever rests on the ground (a
        # belly after a fall). An impact that the 500 Hz accelerometer samples only in part leaves a velocity
        # error that nothing else would take out when no foot is on the ground (seen: a damped robot's collapse
        # left 0.8 m/s, and the estimate rose 1.7 m in 2 s)
        still = w0 * w0 + w1 * w1 + w2 * w2 < cfg.still_rate**2 and abs(accel_norm - GRAVITY) < cfg.still_accel
        self._still = self._still + 1 if still else 0
        if self._still >= cfg.still_samples and not any(contacts):  # at rest, and on no foot the filter sees
            for k in range(3):
                self._update(k, 1, 0.0, cfg.still_velocity_noise**2)
            # a body at rest lies on its lowest points: where the legs reach below the trunk's lowest corner it
            # stands on its lowest feet. After a flip's landing impact the velocity can be off by more than a
            # stance foot may move (PyBullet Backflip: 0.8 m/s), so no foot was found again, and the still body's
            # zero velocity alone held a base 0.2 m too high: that landing read as a failure
            (hx, hy, hz), (cx, cy, cz) = TRUNK_HALF_EXTENTS, TRUNK_CENTRE
            trunk = hx * abs(b20) + hy * abs(b21) + hz * abs(b22) - (cx * b20 + cy * b21 + cz * b22)  # lowest corner
            lowest = max(depth)
            if lowest + self.foot_radius > trunk + cfg.rest_margin:
                contacts = [d > lowest - cfg.contact_height for d in depth]
        self.flight = not any(contacts)
        idx = [i for i in range(n_feet) if contacts[i]]
        if idx:
            # the base height above the ground plane: the stance feet on it
            self._update(2, 0, sum(depth[i] for i in idx) / len(idx) + self.foot_radius, cfg.height_noise**2)
            # and its horizontal place: each stance foot stays where it touched down (a base that creeps over
            # planted feet is seen; a base at rest does not drift)
            anchored = [i for i in idx if self.anchors[i] is not None]
            if anchored:
                for k in range(2):
                    value = sum(self.anchors[i][k] - feet_w[i][k] for i in anchored) / len(anchored)
                    self._update(k, 0, value, cfg.foot_position_noise**2)
            # the stance feet stand still: the base moves as -(w x p + dp/dt) of them, in the world
            for k in range(3):
                v_meas = sum(rel_v[i][k] for i in idx) * (-1.0 / len(idx))
                self._update(k, 1, v_meas, cfg.velocity_noise**2, gate=cfg.velocity_gate)
        for i, touching in enumerate(contacts):  # touch-down: the foot's place in the world; lift-off: none
            if not touching:
                self.anchors[i] = None
            elif self.anchors[i] is None:
                self.anchors[i] = (self.x[0] + feet_w[i][0], self.x[1] + feet_w[i][1])
        self._samples += 1
        if (
            self._samples % CALIBRATION_STRIDE == 0
            and len(idx) == n_feet
            and max(depth) + self.foot_radius > cfg.calibration_min_height
        ):
            self._calibrate((g0, g1, g2), (i20, i21, i22), feet, dq)
        x, v = self.x, self.v
        cbx, cby, cbz = com_b
        cvx, cvy, cvz = com_vb
        ux, uy, uz = w1 * cbz - w2 * cby + cvx, w2 * cbx - w0 * cbz + cvy, w0 * cby - w1 * cbx + cvz
        com = [x[k] + rows[k][0] * cbx + rows[k][1] * cby + rows[k][2] * cbz for k in range(3)]
        com_v = [v[k] + rows[k][0] * ux + rows[k][1] * uy + rows[k][2] * uz for k in range(3)]
        position = np.array(x)
        return Estimate(
            stamp_ns=stamp_ns,
            position=position,
            velocity=np.array(v),
            orientation=np.array(kinematics.rotation_to_quat(rows)),
            angular_velocity=np.array((w0, w1, w2)),
            rotation=np.array(rot),
            contacts=contacts,
            flight=self.flight,
            com=np.array(com),
            com_velocity=np.array(com_v),
            position_variance=np.array([p[0] for p in self.P]),
            velocity_variance=np.array([p[2] for p in self.P]),
            calibrated=self.calibrated,
            orientation_matrix=np.array(rows),
            foot_heights=np.array([x[2] - d - self.foot_radius for d in depth]),
            foot_speeds=np.array(speed),
            gyro_bias=self.bias.copy(),
            mount_tilt=float(math.acos(min(1.0, max(-1.0, self._mount_rows[2][2])))),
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

    def _calibrate(self, gyro, up_imu, feet, dq) -> None:
        """Standing still on four feet: the gyro bias and the mounting tilt, as running means (``up_imu``: world z
        in the IMU frame, the last row of the IMU's orientation; ``feet``: FL, FR, BL, BR in the base frame). Plain
        floats, as in step."""
        cfg = self.cfg
        joint_speed = math.sqrt(float(np.dot(dq, dq)) / len(dq))
        b = self._bias
        o0, o1, o2 = gyro[0] - b[0], gyro[1] - b[1], gyro[2] - b[2]
        if joint_speed > cfg.still_joint_speed or math.sqrt(o0 * o0 + o1 * o1 + o2 * o2) > cfg.still_rate:
            return
        # the plane's normal from its diagonals (FR - BL) x (FL - BR), pointing from the feet to the body
        fl, fr, bl, br = feet
        w0, w1, w2 = fr[0] - bl[0], fr[1] - bl[1], fr[2] - bl[2]
        p0, p1, p2 = fl[0] - br[0], fl[1] - br[1], fl[2] - br[2]
        normal = _unit((w1 * p2 - w2 * p1, w2 * p0 - w0 * p2, w0 * p1 - w1 * p0))
        along = [f[0] * normal[0] + f[1] * normal[1] + f[2] * normal[2] for f in feet]
        if max(along) - min(along) > cfg.calibration_flatness:
            return  # the four feet on no one plane: not standing on flat ground
        if normal[2] < 0:
            normal = (-normal[0], -normal[1], -normal[2])
        alpha = 1.0 / max(1.0, min(self._still_n + 1, cfg.calibration_s / (0.002 * CALIBRATION_STRIDE)))
        if self._still_gyro is None:
            self._still_gyro, self._still_up_imu, self._still_up_base = list(gyro), list(up_imu), list(normal)
        else:
            for mean, value in ((self._still_gyro, gyro), (self._still_up_imu, up_imu), (self._still_up_base, normal)):
                for k in range(3):
                    mean[k] += alpha * (value[k] - mean[k])
        self._still_n += 1
        if self.calibrated and self._still_n % 5 == 0:  # the means move slowly: taken over every 50 ms
            self._set_calibration(
                np.array(self._still_gyro),
                np.array(_rotation_between(_unit(self._still_up_imu), _unit(self._still_up_base))),
            )

    def _set_calibration(self, bias: np.ndarray, mount: np.ndarray) -> None:
        """The gyro bias and the base-from-IMU rotation (``mount``), and their plain-float copies for step."""
        self.bias, self.mount = bias, mount
        self._bias, self._mount_rows = bias.tolist(), mount.tolist()


def finite_and_stamped(what: str, values, stamp_ns: int) -> Optional[str]:
    """Why a sample's ``values`` (``what`` they are) or its stamp cannot be used, or None."""
    if not all(np.all(np.isfinite(v)) for v in values):
        return f"{what} not finite"
    if stamp_ns < 0:
        return f"stamped {stamp_ns * 1e-9:.3f} s, before zero"
    return None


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

    def joint_state(self, names, position, velocity, stamp_ns: int):
        """(estimate or None, why the sample was refused or None)."""
        reason = self.order.mismatch(list(names), "the estimator")
        if reason is None:
            q, dq = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
            n = len(self.order)
            if q.shape != (len(names),) or dq.shape != (len(names),):
                reason = f"{q.size} positions and {dq.size} velocities for {len(names)} names"
            else:
                reason = finite_and_stamped("positions or velocities", (q, dq), stamp_ns)
            if reason is None:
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
        else:
            reason = finite_and_stamped("angular velocity or acceleration", (gyro, accel), stamp_ns)
        if reason is None:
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
        # a pair stamped at or before the last one (the driver's clock restarted) restarts the estimator from
        # scratch in step, its calibration too
        return self.estimator.step(stamp_ns, js[0], js[1], *imu)
