"""The task success tests: one definition, carried by the exported student.

Training evaluation, the log analysis, compare, both demos and the transfer
campaign all judge a motion with ``SuccessTest.judge``; the student's metadata
holds the test it was trained for (``PolicyInterface.success``), so a run is
judged the same way wherever it happens.

The paper's tests, as this stack reads them:
- Jump: |h_max - h_target| < 0.1 m and |h_end| < 0.1 m, where h is the rise of
  the whole-robot centre of mass above its height while standing before the
  start, h_max its highest value while all four feet are off the ground; plus a
  flight phase of >= 0.05 s (standing tall is not a jump).
- Flips: |theta - 2 pi| < 0.3 rad and |h_end| < 0.1 m, theta the rotation
  accumulated from the base angular rate about the task axis (backflip: pitch,
  nose up; lateral flip: roll, right side up; both are negative rates about
  the base y / x axis in REP 103 axes).
- Both: the base lands upright (tilt of base z from world z < 0.35 rad at the
  end of the motion), which an episode that did not end in a trunk contact
  already implies in training.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Dict

import numpy as np

from .arrays import namespace

AXES = {"roll": 0, "pitch": 1}  # rotation axis -> component of the base angular rate
# The motion's deployment limits, owned by the task: the base tilt (rad) past which a policy node faults
# while the motion runs (a jump stays within 1.2 rad of upright; a flip turns the base over, so none: 0)
# and after it, in HOLD (a landing stumble below it is held, not damped into a fall).
RUNNING_TILT_LIMIT = {"jump_height": 1.2, "rotation": 0.0}
HOLD_TILT_LIMIT = 1.2
# Standing, judged from what a robot measures (IMU tilt; base height from the legs' kinematics with the feet
# on the ground): a policy node stands the robot up only from an upright base with every foot below it
# (STAND_UP_TILT_LIMIT: a robot lying on its belly gets up, one on its side or back stays down), and it is
# READY, and starts a motion, only upright at its standing height. Measured in MuJoCo at the default pose's PD
# targets: the legs' height estimate within 1.3 mm of the true base height; the robot stands 0.30-0.34 m under its
# own weight (mass x0.9-1.1, a 2 kg payload), and lies on its belly at 0.14-0.2 m.
STAND_UP_TILT_LIMIT = 0.35
STANDING_TILT_LIMIT = 0.2
STANDING_HEIGHT_TOLERANCE = 0.1  # m from the default pose's height (0.373 m; under its own weight 0.30-0.34 m)
ROTATION_SIGN = -1.0  # backflip = nose up = -y rate, lateral flip = right side up = -x rate


def tilt(quat_wxyz) -> np.ndarray:
    """Angle (rad) between the base z axis and world z, for (..., 4) w-x-y-z quaternions."""
    xp = namespace(quat_wxyz)
    q = xp.asarray(quat_wxyz, dtype=xp.float64)
    return xp.acos(xp.clip(1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2), -1.0, 1.0))


def airborne_apex(rise, airborne, axis: int = -1):
    """Jump's task variable: the highest CoM rise among the samples with all four feet off the ground, and
    0 before the first flight (standing tall is no jump). Training and the analysis of recordings both take it
    from here; they differ only in how they know a sample is airborne (training: the feet's touch sensors; a
    recording: the CoM in free fall, the same thing, as only contacts and gravity act on a robot left alone)."""
    xp = namespace(rise, airborne)
    if airborne.shape[axis] == 0:
        return xp.zeros(airborne.shape[:axis] + airborne.shape[axis:][1:], dtype=xp.float64)
    return xp.maximum(xp.max(xp.where(airborne, xp.asarray(rise, dtype=xp.float64), -np.inf), axis=axis), 0.0)


def airborne_time(airborne, dt, axis: int = -1):
    """Seconds with all four feet off the ground (the flight phase of the Jump test); ``dt``: each sample's
    duration (a number, or an array like ``airborne``)."""
    xp = namespace(airborne)
    return xp.sum(xp.astype(airborne, xp.float64) * dt, axis=axis)


@dataclass
class SuccessTest:
    kind: str  # "jump_height" or "rotation"
    target_tol: float  # |x - target| below this (m or rad)
    landing_tol: float  # |h_end| below this (m)
    upright_tilt: float = 0.35  # rad, tilt of the base at the end of the motion
    min_flight_time: float = 0.0  # s with all four feet off the ground (Jump)
    rotation_axis: str = ""  # "pitch" or "roll" (rotation tests)
    rotation_sign: float = ROTATION_SIGN  # theta = rotation_sign * integral of the base rate about the axis
    height_reference: str = "whole-robot CoM height minus its height while standing before the motion starts"

    def __post_init__(self):
        if self.kind not in ("jump_height", "rotation"):
            raise ValueError(f"success test kind {self.kind!r} is not 'jump_height' or 'rotation'")
        if self.kind == "rotation" and self.rotation_axis not in AXES:
            raise ValueError(f"rotation success test needs rotation_axis in {sorted(AXES)}, got {self.rotation_axis!r}")
        for name in ("target_tol", "landing_tol", "upright_tilt"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise ValueError(f"success test {name} must be a number > 0, got {v!r}")

    @property
    def running_tilt_limit(self) -> float:
        """rad of tilt that ends this motion in a FAULT while it runs (0: none)."""
        return RUNNING_TILT_LIMIT[self.kind]

    @property
    def hold_tilt_limit(self) -> float:
        return HOLD_TILT_LIMIT

    @property
    def stand_up_tilt_limit(self) -> float:
        """rad of tilt beyond which a robot is not stood up (it has fallen: it stays damped)."""
        return STAND_UP_TILT_LIMIT

    @property
    def standing_tilt_limit(self) -> float:
        """rad of tilt within which a robot counts as standing (READY, and the start of a motion)."""
        return STANDING_TILT_LIMIT

    @property
    def standing_height_tolerance(self) -> float:
        """m between the base height from the legs and the default pose's, within which it stands."""
        return STANDING_HEIGHT_TOLERANCE

    @property
    def axis_index(self) -> int:
        """Index of the base angular-rate component the rotation is integrated from."""
        return AXES[self.rotation_axis]

    def judge(self, target, x, h_end, tilt_end, flight_time=None):
        """Success (bool, or bool array for arrays: numpy, or torch on their device) of motions with task
        variable x (apex rise or rotation)."""
        xp = namespace(x, h_end, tilt_end, target)
        ok = (
            (xp.abs(xp.asarray(x) - target) < self.target_tol)
            & (xp.abs(xp.asarray(h_end)) < self.landing_tol)
            & (xp.asarray(tilt_end) < self.upright_tilt)
        )
        if self.min_flight_time > 0:
            if flight_time is None:
                raise ValueError("this success test needs the flight time")
            ok = ok & (xp.asarray(flight_time) >= self.min_flight_time)
        return bool(ok) if ok.ndim == 0 else ok

    def describe(self) -> str:
        what = (
            "apex of the CoM rise"
            if self.kind == "jump_height"
            else f"rotation about {self.rotation_axis} ({self.rotation_sign:+g} x base rate)"
        )
        flight = f", flight >= {self.min_flight_time:g} s" if self.min_flight_time > 0 else ""
        return (
            f"|{what} - target| < {self.target_tol:g}, |h_end| < {self.landing_tol:g} m, "
            f"tilt at the end < {self.upright_tilt:g} rad{flight}"
        )

    def to_dict(self) -> Dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Dict) -> "SuccessTest":
        if not isinstance(data, dict):
            raise ValueError(f"success test must be an object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"success test has unknown fields {unknown}")
        try:
            return cls(**data)
        except TypeError as exc:
            raise ValueError(f"success test is incomplete: {exc}") from None
