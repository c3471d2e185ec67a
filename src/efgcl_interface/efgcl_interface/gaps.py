"""The reality-gap vocabulary: every term a simulator driver can be told to differ by, with its size, unit
and physical range, and the one check of a value against it.

The names are the sim bridge's parameters and a campaign gap file's keys. A value outside its physical
range (a negative mass scale, a negative noise, a NaN) is refused here, in the same words wherever it
comes from (a bridge parameter at start, a parameter set while running, a campaign gap file), before it
reaches the physics; before this, such values crashed the next reset or gave NaN physics in silence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Tuple, Union

from .command import DEFAULT_DRIVER_NODE, FORMER_DRIVER_NODES

Value = Union[float, Tuple[float, ...]]


@dataclass(frozen=True)
class GapTerm:
    name: str
    size: int  # 0: a number; n: a vector of n numbers
    unit: str
    low: float  # physical range of a value (of each component), inclusive
    high: float
    description: str


GAP_TERMS: Tuple[GapTerm, ...] = (
    GapTerm("mass_scale", 0, "", 0.05, 10.0, "scale of every link's mass and inertia"),
    GapTerm("friction_scale", 0, "", 0.0, 10.0, "scale of the sliding friction"),
    GapTerm("motor_strength", 0, "", 0.0, 10.0, "scale of the torque limits"),
    GapTerm("command_latency", 0, "s", 0.0, 1.0, "from a command's arrival to the motors"),
    GapTerm("joint_pos_noise", 0, "rad", 0.0, 1.0, "std of joint position noise"),
    GapTerm("joint_vel_noise", 0, "rad/s", 0.0, 10.0, "std of joint velocity noise"),
    GapTerm("gyro_noise", 0, "rad/s", 0.0, 10.0, "std of gyro noise"),
    GapTerm("gyro_bias", 3, "rad/s", -10.0, 10.0, "gyro bias (x, y, z)"),
    GapTerm("accel_noise", 0, "m/s^2", 0.0, 50.0, "std of accelerometer noise"),
    GapTerm("link_mass_spread", 0, "", 0.0, 0.95, "each link's mass x uniform(1 -+ s)"),
    GapTerm("payload_mass", 0, "kg", 0.0, 50.0, "fixed to the front trunk"),
    GapTerm("payload_offset", 3, "m", -1.0, 1.0, "the payload's position in the base frame"),
    GapTerm("imu_tilt", 2, "rad", -1.5, 1.5, "(roll, pitch) IMU mounting error"),
    GapTerm("joint_friction_scale", 0, "", 0.0, 100.0, "scale of the joints' Coulomb friction"),
    GapTerm("initial_joint_offset", 0, "rad", 0.0, 1.0, "each reset starts the joints uniform(-+) off the keyframe"),
    # actuator models (issue 26): what a real motor adds to the ideal torque source the students trained with
    GapTerm("rotor_inertia_scale", 0, "", 0.0, 10.0, "scale of the motors' reflected rotor inertia (MJCF armature)"),
    GapTerm(
        "motor_no_load_speed",
        0,
        "rad/s",
        0.0,
        1000.0,
        "joint speed at which a motor's driving torque falls to 0, linearly from its limit at rest (0: no such limit)",
    ),
)
GAPS: Dict[str, GapTerm] = {t.name: t for t in GAP_TERMS}
# the value of a term that adds no gap (scales 1, the rest 0)
NOMINAL: Dict[str, float] = {
    "mass_scale": 1.0,
    "friction_scale": 1.0,
    "motor_strength": 1.0,
    "joint_friction_scale": 1.0,
    "rotor_inertia_scale": 1.0,
}


def nominal(term: GapTerm) -> Value:
    """A term's nominal value: a float, or a tuple of ``size`` floats (scales 1, the rest 0)."""
    value = float(NOMINAL.get(term.name, 0.0))
    return (value,) * term.size if term.size else value


SEED_RANGE = (0, 2**32 - 1)  # numpy's SeedSequence takes any non-negative integer; a uint32 fits every consumer


class GapError(ValueError):
    """A gap value or gap file outside the vocabulary; the message is one line."""


def is_nominal(name: str, value: Any) -> bool:
    """Whether a gap term's value (a number, or a vector's components) is its nominal one: no gap."""
    values = value if isinstance(value, (list, tuple)) else [value]
    return all(float(v) == NOMINAL.get(name, 0.0) for v in values)


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise GapError(f"gap {name}: {_short(value)} is not a number")
    v = float(value)
    if not math.isfinite(v):
        raise GapError(f"gap {name}: {_short(value)} is not finite")
    return v


def _term(name: str) -> GapTerm:
    term = GAPS.get(name)
    if term is None:
        raise GapError(f"unknown gap term {name!r}; valid: {sorted(GAPS)}")
    return term


def _component(term: GapTerm, value: Any) -> float:
    """One number of a term, finite and inside its physical range."""
    v = _number(term.name, value)
    if not term.low <= v <= term.high:
        unit = f" {term.unit}" if term.unit else ""
        raise GapError(
            f"gap {term.name}: {v:g}{unit} is outside its physical range [{term.low:g}, {term.high:g}]{unit}"
        )
    return v


def check_gap_value(name: str, value: Any) -> Value:
    """``value`` for the term ``name`` if it is one (a number, or ``size`` numbers), finite and in range."""
    term = _term(name)
    if not term.size:
        return _component(term, value)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != term.size:
        raise GapError(f"gap {name}: needs {term.size} numbers, got {_short(value)}")
    return tuple(_component(term, v) for v in value)


# The training environment's per-episode randomisation (efgcl_train.env.Randomization) in this vocabulary:
# each field names the gap term it draws, as a [low, high] range of the term's value or as a spread (the
# std of a zero-mean draw, in the term's unit). A training config and a campaign gap file are held to the
# same physical ranges. (kp, kd and latency_steps have no bridge term: the gains come from the student and
# the latency is a count of control periods, checked against command_latency in config.py.)
TRAINING_RANGES: Dict[str, str] = {
    "friction": "friction_scale",
    "mass": "mass_scale",
    "motor_strength": "motor_strength",
    "motor_no_load_speed": "motor_no_load_speed",  # the env's driver actuators only (efgcl_train.env)
    "rotor_inertia": "rotor_inertia_scale",
    "joint_friction": "joint_friction_scale",
    "payload_mass": "payload_mass",
}
# the terms only the training env's driver actuators model (EnvConfig.actuator: driver)
DRIVER_ACTUATOR_FIELDS = ("motor_no_load_speed",)
TRAINING_SPREADS: Dict[str, str] = {
    "joint_pos_noise": "joint_pos_noise",
    "joint_vel_noise": "joint_vel_noise",
    "gyro_noise": "gyro_noise",
    "gyro_bias": "gyro_bias",
}


def _extent(term: GapTerm, spec: Any) -> Tuple[float, float]:
    """The smallest and largest value a gap-file entry (value or [low, high], per component) can draw."""
    parts = spec if term.size else [spec]
    values = [v for part in parts for v in (part if isinstance(part, list) else [part])]
    return min(float(v) for v in values), max(float(v) for v in values)


def beyond_training(ranges: Dict[str, Any], training: Dict[str, Any], control_dt: float) -> Dict[str, str]:
    """The terms of a campaign gap file (``ranges``, checked) that draw values the student never trained under
    (``training``: the student's randomisation, as its artifact states it), each with why: outside the
    training range, or not randomised in training at all. A term at its nominal value is no excursion."""
    ranges_of = {gap: field for field, gap in TRAINING_RANGES.items()}
    spreads_of = {gap: field for field, gap in TRAINING_SPREADS.items()}
    out = {}
    for name, spec in ranges.items():
        term = _term(name)
        lo, hi = _extent(term, spec)
        if name in ranges_of and ranges_of[name] in training:
            t_lo, t_hi = (float(v) for v in training[ranges_of[name]])
        elif name in spreads_of and spreads_of[name] in training:
            t_lo, t_hi = -abs(float(training[spreads_of[name]])), abs(float(training[spreads_of[name]]))
        elif name == "command_latency" and ("latency_steps" in training or "command_latency" in training):
            # whole control periods, or the drivers' seconds (driver actuators): what either draws
            extents = [[float(v) * control_dt for v in training.get("latency_steps", (0, 0))]]
            if any(training.get("command_latency", (0.0, 0.0))):
                extents.append([float(v) for v in training["command_latency"]])
            t_lo, t_hi = min(e[0] for e in extents), max(e[1] for e in extents)
        else:
            if not is_nominal(name, (lo, hi)):
                out[name] = "not randomised in training"
            continue
        if lo < t_lo - 1e-12 or hi > t_hi + 1e-12:
            out[name] = f"[{lo:g}, {hi:g}] beyond training's [{t_lo:g}, {t_hi:g}]"
    return out


def check_gap_range(name: str, value: Any) -> Tuple[float, float]:
    """[low, high] of a scalar term (or of each component of a vector one), both ends in range, low <= high."""
    term = _term(name)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise GapError(f"gap {name}: needs [low, high], got {_short(value)}")
    lo, hi = (_component(term, v) for v in value)
    if lo > hi:
        raise GapError(f"gap {name}: range {_short(list(value))} has low > high")
    return lo, hi


def check_gap_spread(name: str, value: Any) -> float:
    """The std of a zero-mean draw of the term: a number >= 0, no larger than the term's range allows."""
    term = _term(name)
    v = _number(name, value)
    limit = max(abs(term.low), abs(term.high))
    if not 0.0 <= v <= limit:
        unit = f" {term.unit}" if term.unit else ""
        raise GapError(f"gap {name}: spread {v:g}{unit} is outside [0, {limit:g}]{unit}")
    return v


def check_seed(value: Any, what: str = "seed") -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not SEED_RANGE[0] <= value <= SEED_RANGE[1]:
        raise GapError(f"{what} {_short(value)} is not an integer in [{SEED_RANGE[0]}, {SEED_RANGE[1]}]")
    return value


def check_gap_spec(name: str, spec: Any) -> None:
    """A campaign gap file's entry: a value, or [low, high] (per component for a vector), each end in range."""
    term = _term(name)
    if term.size and (not isinstance(spec, list) or len(spec) != term.size):
        raise GapError(f"gap {name}: needs {term.size} components (each a value or [low, high]), got {_short(spec)}")
    for part in spec if term.size else [spec]:
        if not isinstance(part, list):
            _component(term, part)
            continue
        if len(part) != 2:
            raise GapError(f"gap {name}: {_short(part)} is neither a value nor [low, high]")
        lo, hi = (_component(term, v) for v in part)
        if lo > hi:
            raise GapError(f"gap {name}: range {_short(part)} has low > high")


# a gap file: a ROS 2 parameters file's node key (the simulated driver's; its former name is read as well), and the
# terms drawn beyond training
GAP_FILE_KEYS = (DEFAULT_DRIVER_NODE, "beyond_training")


def load_gap_file(path: str):
    """A gap file's ``driver:`` ranges, every entry checked against the vocabulary before any process starts,
    and the terms its optional ``beyond_training:`` names (drawn knowingly beyond the students' training
    randomisation): (ranges, named). A file keyed by a former node name of the driver (FORMER_DRIVER_NODES:
    ``sim_bridge:``, ``bullet_driver:``) reads the same."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise GapError(f"gap file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise GapError(f"gap file {path}: not UTF-8 text (byte {exc.start})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise GapError(
            f"gap file {path}: not valid YAML{where} ({getattr(exc, 'problem', None) or type(exc).__name__})"
        ) from None
    keys = set(data) if isinstance(data, dict) else set()
    unknown = sorted(keys - set(GAP_FILE_KEYS) - set(FORMER_DRIVER_NODES))
    if unknown:
        raise GapError(f"gap file {path}: unknown key {unknown}; valid: {list(GAP_FILE_KEYS)}")
    named_by = sorted(keys & {DEFAULT_DRIVER_NODE, *FORMER_DRIVER_NODES})
    if len(named_by) > 1:
        raise GapError(
            f"gap file {path}: {named_by} all name the driver (former names: {', '.join(FORMER_DRIVER_NODES)})"
        )
    ranges = data.get(named_by[0]) if named_by else None
    if not isinstance(ranges, dict):
        raise GapError(
            f"gap file {path}: needs a '{DEFAULT_DRIVER_NODE}:' mapping of driver parameter -> value or [low, high]"
        )
    for name, spec in ranges.items():
        try:
            check_gap_spec(name, spec)
        except GapError as exc:
            raise GapError(f"gap file {path}: {exc}") from None
    named = data.get("beyond_training") or []
    if not isinstance(named, list) or not all(isinstance(n, str) and n in ranges for n in named):
        raise GapError(f"gap file {path}: beyond_training must list terms of its {named_by[0]}: mapping")
    return ranges, named


def training_randomization(
    ranges: Dict[str, Any], control_dt: float, latency_in_seconds: bool = False
) -> Tuple[Dict[str, Any], List[str]]:
    """The training randomisation (efgcl_train.env.Randomization fields) that covers a gap file's ``ranges``
    (checked): each TRAINING_RANGES term as its [low, high], each spread as the largest magnitude it draws,
    command_latency as whole control periods around it, or (``latency_in_seconds``: an env with the drivers'
    actuators) as its own [low, high] in s; and the terms training does not randomise (drawn away from nominal by
    a campaign only)."""
    ranges_of = {gap: f for f, gap in TRAINING_RANGES.items()}
    spreads_of = {gap: f for f, gap in TRAINING_SPREADS.items()}
    out: Dict[str, Any] = {}
    missing: List[str] = []
    for name, spec in ranges.items():
        lo, hi = _extent(_term(name), spec)
        if name in ranges_of:
            out[ranges_of[name]] = [lo, hi]
        elif name in spreads_of:
            out[spreads_of[name]] = max(abs(lo), abs(hi))
        elif name == "command_latency" and latency_in_seconds:
            out["command_latency"] = [lo, hi]
            out["latency_steps"] = [0, 0]  # the env takes one of the two (a config's whole periods cleared)
        elif name == "command_latency":
            out["latency_steps"] = [int(math.floor(lo / control_dt + 1e-9)), int(math.ceil(hi / control_dt - 1e-9))]
        elif not is_nominal(name, (lo, hi)):
            missing.append(name)
    return out, missing
