"""The KLEIYN robot description as a small Python API (no MuJoCo, no ROS).

Everything a consumer needs to agree with training: model paths, joint names
in policy order, default standing pose, PD gains, torque limits, the links the
assist forces act on. All values come from ``spec.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, Tuple

import numpy as np

from . import spec
from .generate import MJCF_PATH, URDF_PATH

ROBOT_NAME = "kleiyn"
NUM_JOINTS = len(spec.JOINTS)  # 13
# Policy order: FL, FR, BL, BR x (scapula, thigh, calf), then waist.
JOINT_NAMES: Tuple[str, ...] = tuple(j.name for j in spec.JOINTS)
DEFAULT_POSE = np.array([j.default for j in spec.JOINTS], dtype=np.float64)
KP = np.array([j.kp for j in spec.JOINTS], dtype=np.float64)
KD = np.array([j.kd for j in spec.JOINTS], dtype=np.float64)
TORQUE_LIMITS = np.array([j.torque_limit for j in spec.JOINTS], dtype=np.float64)
VELOCITY_LIMITS = np.array([j.velocity_limit for j in spec.JOINTS], dtype=np.float64)
JOINT_LOWER = np.array([j.range[0] for j in spec.JOINTS], dtype=np.float64)
JOINT_UPPER = np.array([j.range[1] for j in spec.JOINTS], dtype=np.float64)
TOTAL_MASS = spec.TOTAL_MASS
FOOT_RADIUS = spec.FOOT_RADIUS
PHYSICS_DT = spec.PHYSICS_DT
CONTROL_DT = spec.CONTROL_DT
STANDING_BASE_HEIGHT = spec.standing_base_height()
BASE_LINK = "trunk_front"
IMU_SITE = "imu"
COLLISION_LINKS = spec.COLLISION_LINKS
TRUNK_LINKS = spec.TRUNK_LINKS
FOOT_NAMES = spec.FOOT_NAMES
LEGS = spec.LEGS


def scapula_links(*legs: str) -> Tuple[str, ...]:
    """Scapula link names of the given legs (all four by default)."""
    return tuple(f"{leg}_scapula" for leg in (legs or LEGS))


def leg_links(segment: str, *legs: str) -> Tuple[str, ...]:
    """Link names of one segment ('scapula', 'thigh', 'calf') of the given legs."""
    if segment not in spec.LEG_SEGMENTS:
        raise ValueError(f"unknown leg segment {segment!r}; expected one of {spec.LEG_SEGMENTS}")
    return tuple(f"{leg}_{segment}" for leg in (legs or LEGS))


def mjcf_path() -> Path:
    return MJCF_PATH


def urdf_path() -> Path:
    return URDF_PATH


def description() -> Dict[str, object]:
    """The robot's interface as plain data, as an exported policy carries it."""
    return {
        "robot": ROBOT_NAME,
        "joint_names": list(JOINT_NAMES),
        "default_pose": DEFAULT_POSE.tolist(),
        "kp": KP.tolist(),
        "kd": KD.tolist(),
        "torque_limits": TORQUE_LIMITS.tolist(),
        "joint_lower": JOINT_LOWER.tolist(),
        "joint_upper": JOINT_UPPER.tolist(),
    }
