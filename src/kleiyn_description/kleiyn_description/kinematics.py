"""The URDF's kinematic tree as data, and the transforms ROS's TF tree carries (numpy only, no ROS).

What ``robot_state_publisher`` computes from a URDF and ``/joint_states``: for each joint the transform
from its parent link to its child link, ``origin`` then a rotation of ``q`` about ``axis`` (revolute), or
``origin`` alone (fixed: published once, on ``/tf_static``). Quaternions are (w, x, y, z) here; a TF
message wants (x, y, z, w).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .generate import URDF_PATH

Transform = Tuple[str, str, np.ndarray, np.ndarray]  # (parent frame, child frame, xyz, quaternion wxyz)


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str  # revolute | continuous | prismatic | fixed
    parent: str
    child: str
    xyz: Tuple[float, float, float]
    rpy: Tuple[float, float, float]
    axis: Tuple[float, float, float]


def _floats(text: Optional[str], default) -> Tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else default


def urdf_joints(urdf: Optional[str] = None) -> List[UrdfJoint]:
    """The joints of a URDF text (default: the shipped kleiyn.urdf), in file order."""
    root = ET.fromstring(urdf if urdf is not None else Path(URDF_PATH).read_text())
    joints = []
    for j in root.findall("joint"):
        origin = j.find("origin")
        axis = j.find("axis")
        joints.append(
            UrdfJoint(
                j.get("name"),
                j.get("type"),
                j.find("parent").get("link"),
                j.find("child").get("link"),
                _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0)),
                _floats(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0)),
                _floats(axis.get("xyz") if axis is not None else None, (1.0, 0.0, 0.0)),
            )
        )
    return joints


def urdf_links(urdf: Optional[str] = None) -> List[str]:
    root = ET.fromstring(urdf if urdf is not None else Path(URDF_PATH).read_text())
    return [link.get("name") for link in root.findall("link")]


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of w-x-y-z quaternions: of two 4-vectors, or row by row of (n, 4) arrays."""
    w1, x1, y1, z1 = np.asarray(a).T
    w2, x2, y2, z2 = np.asarray(b).T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return quat_multiply(quat_multiply(q, np.array([0.0, *v])), quat_conjugate(q))[1:]


def quat_from_rpy(rpy) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (0.5 * float(v) for v in rpy)
    qx = np.array([np.cos(r), np.sin(r), 0.0, 0.0])
    qy = np.array([np.cos(p), 0.0, np.sin(p), 0.0])
    qz = np.array([np.cos(y), 0.0, 0.0, np.sin(y)])
    return quat_multiply(qz, quat_multiply(qy, qx))


def quat_from_axis_angle(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.array([np.cos(0.5 * angle), *(np.sin(0.5 * angle) * a)])


def joint_transform(joint: UrdfJoint, q: float = 0.0) -> Transform:
    """Parent link -> child link at joint position ``q`` (ignored for a fixed joint)."""
    rot = quat_from_rpy(joint.rpy)
    xyz = np.asarray(joint.xyz, dtype=float)
    if joint.type in ("revolute", "continuous"):
        rot = quat_multiply(rot, quat_from_axis_angle(joint.axis, q))
    elif joint.type == "prismatic":
        xyz = xyz + quat_rotate(rot, float(q) * np.asarray(joint.axis, dtype=float))
    return joint.parent, joint.child, xyz, rot


def relative_transform(parent_pos, parent_quat, child_pos, child_quat) -> Tuple[np.ndarray, np.ndarray]:
    """The child's pose in the parent's frame, from both poses in the world (quaternions wxyz)."""
    inv = quat_conjugate(np.asarray(parent_quat, dtype=float))
    return quat_rotate(inv, np.asarray(child_pos, dtype=float) - parent_pos), quat_multiply(inv, child_quat)


def compose(
    chain: Dict[str, Tuple[str, np.ndarray, np.ndarray]], frame: str, root: str
) -> Tuple[np.ndarray, np.ndarray]:
    """A frame's pose in ``root`` from child -> (parent, xyz, quat) edges, as a TF listener resolves it."""
    pos, rot = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    while frame != root:
        if frame not in chain:
            raise KeyError(f"no transform path from {frame!r} to {root!r}")
        parent, xyz, q = chain[frame]
        pos, rot = xyz + quat_rotate(q, pos), quat_multiply(q, rot)
        frame = parent
    return pos, rot


def fixed_transforms(joints: Optional[List[UrdfJoint]] = None) -> List[Transform]:
    """The fixed joints' transforms (/tf_static)."""
    return [joint_transform(j) for j in (joints if joints is not None else urdf_joints()) if j.type == "fixed"]


def moving_transforms(positions: Dict[str, float], joints: Optional[List[UrdfJoint]] = None) -> List[Transform]:
    """The moving joints' transforms at these joint positions (name -> q), as robot_state_publisher sends them
    on /tf; a joint with no position is left out."""
    joints = joints if joints is not None else urdf_joints()
    return [joint_transform(j, positions[j.name]) for j in joints if j.type != "fixed" and j.name in positions]
