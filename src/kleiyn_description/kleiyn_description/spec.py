"""The KLEIYN robot as data: the single source of every physical number.

No CAD of KLEIYN is public, so this is an informed approximation. Each number
names its source (``[paper]``, ``[project page]``, ``[MEVIUS]``) or says
``[assumed]`` with the reason. ``generate.py`` writes the MJCF and the URDF from
this file; tests check that both files agree with it and with each other.

Sources:
  [paper]        EFGCL paper (shared/paper/efgcl_paper.tex): 18 kg, 13 DoF
                 (3 per leg + 1 waist), leg motors 24.8 Nm peak QDD, waist
                 48 Nm, IMU + joint encoders, height 600 mm.
  [project page] KLEIYN project page as quoted in DESIGN.md: body about
                 0.76 m long, standing height 0.40 m.
  [MEVIUS]       the open MEVIUS quadruped the legs derive from, as quoted in
                 DESIGN.md: thigh 0.25 m, calf 0.235 m, foot sphere r 0.019 m,
                 per-leg masses 0.79 / 1.28 / 0.15 kg (scapula/thigh/calf).

Conventions: x forward, y left, z up (REP 103). Legs are FL, FR, BL, BR
(front/back, left/right, as the paper names them). Joint angles are zero with
the leg straight down; positive thigh angle swings the foot backward, the
knee (calf) bends negative, as on Unitree-style robots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Tuple

TOTAL_MASS = 18.0  # kg [paper]

# --- Legs [MEVIUS] ---------------------------------------------------------
SCAPULA_MASS = 0.79  # kg [MEVIUS]
THIGH_MASS = 1.28  # kg [MEVIUS]
CALF_MASS = 0.15  # kg [MEVIUS], foot included
THIGH_LENGTH = 0.25  # m [MEVIUS]
CALF_LENGTH = 0.235  # m [MEVIUS], knee axis to foot-sphere centre
FOOT_RADIUS = 0.019  # m [MEVIUS]
LEG_MASS = SCAPULA_MASS + THIGH_MASS + CALF_MASS

# --- Body -------------------------------------------------------------------
# Two near-identical halves joined by the waist pitch joint [paper]. Their mass
# is what remains of 18 kg after four legs [assumed: split evenly].
BODY_LENGTH = 0.76  # m [project page], both halves together
HALF_LENGTH = BODY_LENGTH / 2
BODY_WIDTH = 0.20  # m [assumed: MEVIUS-like trunk width]
BODY_HEIGHT = 0.10  # m [assumed: fits the 0.40 m standing height]
HALF_MASS = (TOTAL_MASS - 4 * LEG_MASS) / 2  # kg, 4.56 each
# Scapula (abduction) axis position in its half's frame, from the half's centre
HIP_X = 0.12  # m [assumed: hips 0.62 m apart, inside the 0.76 m body]
HIP_Y = 0.08  # m [assumed]
# Lateral offset from the scapula axis to the thigh axis
SCAPULA_OFFSET_Y = 0.07  # m [assumed: QDD motor width, as MEVIUS/Unitree]
SCAPULA_LENGTH = 0.08  # m along x, for the collision capsule [assumed]

# --- Actuators ----------------------------------------------------------------
LEG_TORQUE_LIMIT = 24.8  # Nm [paper]
WAIST_TORQUE_LIMIT = 48.0  # Nm [paper]
# Reflected rotor inertia: a ~6e-5 kg m^2 rotor through a ~9:1 QDD gearbox
# gives about 0.005-0.01 kg m^2 [assumed]; the waist motor is larger.
LEG_ARMATURE = 0.008  # kg m^2
WAIST_ARMATURE = 0.02  # kg m^2
LEG_DAMPING = 0.05  # Nm s/rad viscous joint damping [assumed]
WAIST_DAMPING = 0.1  # Nm s/rad [assumed]
LEG_FRICTIONLOSS = 0.05  # Nm dry friction of gearbox [assumed]
WAIST_FRICTIONLOSS = 0.1  # Nm [assumed]
# Joint speed limit of a QDD leg motor at 24 V, written to the URDF [assumed]
LEG_VELOCITY_LIMIT = 30.0  # rad/s
WAIST_VELOCITY_LIMIT = 20.0  # rad/s

# PD gains the policy is trained and deployed with [assumed: in the range
# peers deploy on 12-20 kg quadrupeds; measured here: kp 30 sagged the standing
# base 7 cm and pitched it 0.15 rad, kp 40 sags 4.5 cm and 0.06 rad; a 0.62 rad
# error saturates a leg motor].
LEG_KP = 40.0  # Nm/rad
LEG_KD = 1.0  # Nm s/rad
WAIST_KP = 60.0
WAIST_KD = 1.5

# --- Joint ranges (rad) [assumed: wide enough for flips, within what a
# Unitree-style leg with a backward knee can reach without self-collision] ----
SCAPULA_RANGE = (-0.8, 0.8)
THIGH_RANGE = (-1.6, 3.2)
CALF_RANGE = (-2.7, -0.5)
WAIST_RANGE = (-0.8, 0.8)

# Default standing pose (rad) [assumed: knee under hip, 0.35 m leg height]
DEFAULT_SCAPULA = 0.0
DEFAULT_THIGH = 0.8
DEFAULT_CALF = -1.5
DEFAULT_WAIST = 0.0

# --- Contact ------------------------------------------------------------------
FOOT_FRICTION = 0.8  # [assumed: rubber on floor]
FLOOR_FRICTION = 0.8

# --- Simulation ---------------------------------------------------------------
PHYSICS_DT = 0.005  # s, training physics step (4 substeps per 20 ms control)
CONTROL_DT = 0.02  # s, 50 Hz policy [paper setup, peers' convention]

LEGS: Tuple[str, ...] = ("FL", "FR", "BL", "BR")
LEG_SEGMENTS: Tuple[str, ...] = ("scapula", "thigh", "calf")


@dataclass(frozen=True)
class JointSpec:
    name: str
    parent: str  # parent body name
    child: str  # child body name
    axis: Tuple[float, float, float]
    range: Tuple[float, float]
    torque_limit: float
    velocity_limit: float
    armature: float
    damping: float
    frictionloss: float
    kp: float
    kd: float
    default: float


@dataclass(frozen=True)
class BodySpec:
    """A link: pose of its frame in the parent frame, mass and inertia at com."""

    name: str
    parent: str  # "" for the floating base
    pos: Tuple[float, float, float]
    mass: float
    com: Tuple[float, float, float]
    inertia: Tuple[float, float, float]  # principal, axes aligned with frame
    # collision geom: ("box", half sizes) / ("capsule", (radius, fromto...))
    geom: Tuple[str, Tuple[float, ...]]


# The waist axis in trunk_front's frame: the rear edge of the front half
WAIST_AXIS_IN_FRONT = (-HALF_LENGTH / 2, 0.0, 0.0)


def box_inertia(m: float, sx: float, sy: float, sz: float) -> Tuple[float, float, float]:
    """Solid box of full side lengths sx, sy, sz."""
    return (m / 12 * (sy**2 + sz**2), m / 12 * (sx**2 + sz**2), m / 12 * (sx**2 + sy**2))


def rod_inertia(m: float, length: float, radius: float, axis: int) -> Tuple[float, float, float]:
    """Solid cylinder about its centre, long axis along ``axis`` (0=x, 2=z)."""
    along = 0.5 * m * radius**2
    across = m / 12 * (3 * radius**2 + length**2)
    out = [across, across, across]
    out[axis] = along
    return tuple(out)


def _r(values, nd=6):
    return tuple(round(float(v), nd) for v in values)


def _leg_sign(leg: str) -> Tuple[float, float]:
    """(x sign of the hip in its half, y sign) for a leg."""
    return (1.0 if leg[0] == "F" else -1.0, 1.0 if leg[1] == "L" else -1.0)


def build_bodies() -> List[BodySpec]:
    bodies: List[BodySpec] = []
    half_inertia = _r(box_inertia(HALF_MASS, HALF_LENGTH, BODY_WIDTH, BODY_HEIGHT))
    half_geom = ("box", (HALF_LENGTH / 2, BODY_WIDTH / 2, BODY_HEIGHT / 2))
    # trunk_front is the floating base; the waist axis sits at its rear edge.
    bodies.append(BodySpec("trunk_front", "", (0.0, 0.0, 0.0), HALF_MASS, (0.0, 0.0, 0.0), half_inertia, half_geom))
    # Every link frame sits on its parent joint's axis (the URDF convention),
    # so trunk_rear's frame is on the waist axis and its centre lies behind it.
    rear_centre = (-HALF_LENGTH / 2, 0.0, 0.0)
    bodies.append(
        BodySpec("trunk_rear", "trunk_front", WAIST_AXIS_IN_FRONT, HALF_MASS, rear_centre, half_inertia, half_geom)
    )
    for leg in LEGS:
        sx, sy = _leg_sign(leg)
        half = "trunk_front" if leg[0] == "F" else "trunk_rear"
        hip_x = sx * HIP_X + (0.0 if leg[0] == "F" else -HALF_LENGTH / 2)
        # Scapula: motor block; com halfway to the thigh motor [assumed]
        bodies.append(
            BodySpec(
                f"{leg}_scapula",
                half,
                (hip_x, sy * HIP_Y, 0.0),
                SCAPULA_MASS,
                (0.0, sy * SCAPULA_OFFSET_Y / 2, 0.0),
                _r(rod_inertia(SCAPULA_MASS, SCAPULA_LENGTH, 0.045, 0)),
                ("capsule", (0.045, -SCAPULA_LENGTH / 2, 0.0, 0.0, SCAPULA_LENGTH / 2, 0.0, 0.0)),
            )
        )
        # Thigh: carries the knee motor near the hip, so com sits high [assumed]
        bodies.append(
            BodySpec(
                f"{leg}_thigh",
                f"{leg}_scapula",
                (0.0, sy * SCAPULA_OFFSET_Y, 0.0),
                THIGH_MASS,
                (0.0, 0.0, -0.04),
                _r(rod_inertia(THIGH_MASS, THIGH_LENGTH, 0.03, 2)),
                ("capsule", (0.022, 0.0, 0.0, -0.03, 0.0, 0.0, -THIGH_LENGTH + 0.02)),
            )
        )
        # Calf: a light tube; the foot sphere is its own collision geom,
        # excluded from the 14 collision links of the reward [paper]
        bodies.append(
            BodySpec(
                f"{leg}_calf",
                f"{leg}_thigh",
                (0.0, 0.0, -THIGH_LENGTH),
                CALF_MASS,
                (0.0, 0.0, -0.09),
                _r(rod_inertia(CALF_MASS, CALF_LENGTH, 0.012, 2)),
                ("capsule", (0.013, 0.0, 0.0, -0.02, 0.0, 0.0, -CALF_LENGTH + 0.04)),
            )
        )
    return bodies


MOTOR_FIELDS = ("torque_limit", "velocity_limit", "armature", "damping", "frictionloss", "kp", "kd")


def motor_kw(prefix: str) -> dict:
    """A joint's motor and gains from this module's constants: ``motor_kw("LEG")`` is
    {torque_limit: LEG_TORQUE_LIMIT, ..., kd: LEG_KD}."""
    return {name: globals()[f"{prefix}_{name.upper()}"] for name in MOTOR_FIELDS}


def build_joints() -> List[JointSpec]:
    """Joints in policy order: FL, FR, BL, BR x (scapula, thigh, calf), waist."""
    joints: List[JointSpec] = []
    leg_kw = motor_kw("LEG")
    for leg in LEGS:
        # each link hangs from the one before it: the trunk half, the scapula (roll about x), the thigh (pitch)
        parent = "trunk_front" if leg[0] == "F" else "trunk_rear"
        for link, axis, limits, default in (
            ("scapula", (1.0, 0.0, 0.0), SCAPULA_RANGE, DEFAULT_SCAPULA),
            ("thigh", (0.0, 1.0, 0.0), THIGH_RANGE, DEFAULT_THIGH),
            ("calf", (0.0, 1.0, 0.0), CALF_RANGE, DEFAULT_CALF),
        ):
            child = f"{leg}_{link}"
            joints.append(JointSpec(f"{child}_joint", parent, child, axis, limits, default=default, **leg_kw))
            parent = child
    joints.append(
        JointSpec(
            "waist_joint",
            "trunk_front",
            "trunk_rear",
            (0.0, 1.0, 0.0),
            WAIST_RANGE,
            default=DEFAULT_WAIST,
            **motor_kw("WAIST"),
        )
    )
    return joints


BODIES: List[BodySpec] = build_bodies()
JOINTS: List[JointSpec] = build_joints()
BODY_BY_NAME: Dict[str, BodySpec] = {b.name: b for b in BODIES}
IMU_POS = (0.0, 0.0, 0.0)  # IMU at the front half's centre [assumed]
# The 14 links whose floor contact the reward penalises [paper]
COLLISION_LINKS: Tuple[str, ...] = ("trunk_front", "trunk_rear") + tuple(
    f"{leg}_{seg}" for leg in LEGS for seg in LEG_SEGMENTS
)
TRUNK_LINKS: Tuple[str, ...] = ("trunk_front", "trunk_rear")
FOOT_NAMES: Tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)


def standing_base_height() -> float:
    """Height of the base frame when the default pose stands on flat ground."""
    import math

    t, c = DEFAULT_THIGH, DEFAULT_CALF
    knee_drop = THIGH_LENGTH * math.cos(t)
    foot_drop = CALF_LENGTH * math.cos(t + c)
    return round(knee_drop + foot_drop + FOOT_RADIUS, 4)
