"""The URDF's kinematic tree as data, and the transforms ROS's TF tree carries (numpy only, no ROS).

What ``robot_state_publisher`` computes from a URDF and ``/joint_states``: for each joint the transform
from its parent link to its child link, ``origin`` then a rotation of ``q`` about ``axis`` (revolute), or
``origin`` alone (fixed: published once, on ``/tf_static``). Quaternions are (w, x, y, z) here; a TF
message wants (x, y, z, w).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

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


def quat_to_rotation(q) -> np.ndarray:
    """Rotation matrix of a w-x-y-z quaternion."""
    w, x, y, z = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def urdf_inertials(urdf: Optional[str] = None) -> Dict[str, Tuple[float, Tuple[float, float, float]]]:
    """Each link's mass and centre of mass in its own frame (URDF <inertial>), for links that have one."""
    root = ET.fromstring(urdf if urdf is not None else Path(URDF_PATH).read_text())
    out = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None or inertial.find("mass") is None:
            continue
        origin = inertial.find("origin")
        out[link.get("name")] = (
            float(inertial.find("mass").get("value")),
            _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0)),
        )
    return out


class BodyKinematics:
    """Every link's frame, the feet and the whole-body centre of mass in the base frame, with their velocities,
    from joint positions and velocities: the URDF's tree in plain floats (no numpy per joint), fast enough for a
    500 Hz estimator. It takes the trees KLEIYN's URDF has: joint origins without rotation and joint axes
    along x, y or z (anything else is refused)."""

    def __init__(self, joint_names: Sequence[str], feet: Sequence[str], base: str, urdf: Optional[str] = None) -> None:
        joints = urdf_joints(urdf)
        index = {name: i for i, name in enumerate(joint_names)}
        children: Dict[str, List[UrdfJoint]] = {}
        for j in joints:
            children.setdefault(j.parent, []).append(j)
        self._steps = []  # parent first: (parent link, child link, offset, axis index or -1, q index or -1)
        todo = [base]
        while todo:
            link = todo.pop(0)
            for j in children.get(link, []):
                if any(abs(v) > 1e-12 for v in j.rpy):
                    raise ValueError(f"URDF joint {j.name!r}: a rotated origin (BodyKinematics takes none)")
                axis, qi = -1, -1
                if j.type in ("revolute", "continuous"):
                    nonzero = [k for k, v in enumerate(j.axis) if abs(v) > 1e-12]
                    if len(nonzero) != 1 or abs(abs(j.axis[nonzero[0]]) - 1.0) > 1e-9 or j.axis[nonzero[0]] < 0:
                        raise ValueError(f"URDF joint {j.name!r}: axis {j.axis} is not +x, +y or +z")
                    if j.name not in index:
                        raise ValueError(f"URDF joint {j.name!r} is not among the joint names given")
                    axis, qi = nonzero[0], index[j.name]
                elif j.type != "fixed":
                    raise ValueError(f"URDF joint {j.name!r}: type {j.type} is not supported")
                self._steps.append((j.parent, j.child, tuple(float(v) for v in j.xyz), axis, qi))
                todo.append(j.child)
        reached = {base} | {s[1] for s in self._steps}
        missing = [f for f in feet if f not in reached]
        if missing:
            raise ValueError(f"URDF: no chain from the base {base!r} to {missing}")
        self.base, self.feet = base, list(feet)
        # a fixed joint (no rotation) moves nothing: each link is its moving ancestor's frame plus an offset, and
        # only the moving joints are evaluated (13 of KLEIYN's 18); the feet and masses are placed from them
        anchor = {base: (base, (0.0, 0.0, 0.0))}
        self._moving = []  # parent first: (anchor link, child link, origin in the anchor's frame, axis, q index)
        for parent, child, o, axis, qi in self._steps:
            a, d = anchor[parent]
            at = (d[0] + o[0], d[1] + o[1], d[2] + o[2])
            if axis < 0:
                anchor[child] = (a, at)
            else:
                anchor[child] = (child, (0.0, 0.0, 0.0))
                self._moving.append((a, child, at, axis, qi))
        self._feet = [anchor[f] for f in self.feet]
        merged: Dict[str, List[float]] = {}  # anchor link -> [mass, mass x centre of mass in its frame]
        for link, (m, c) in urdf_inertials(urdf).items():
            if link in reached:
                a, d = anchor[link]
                acc = merged.setdefault(a, [0.0, 0.0, 0.0, 0.0])
                acc[0] += m
                for k in range(3):
                    acc[k + 1] += m * (d[k] + c[k])
        self._masses = [(a, m, (mx / m, my / m, mz / m)) for a, (m, mx, my, mz) in merged.items() if m > 0]
        self.mass = sum(m for _, m, _ in self._masses)

    def foot_positions(self, q) -> np.ndarray:
        """(n_feet, 3): each foot-sphere centre in the base frame at joint positions ``q`` (in the order of the
        joint names given): what a robot with encoders knows of where its feet are."""
        return np.asarray(self.evaluate(q, [0.0] * len(q))[0])

    def evaluate(self, q, dq):
        """(feet (n, 3), feet velocities (n, 3), centre of mass (3,), its velocity (3,)), base frame, relative to
        the base (its own motion not included)."""
        eye = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        zero = (0.0, 0.0, 0.0)
        frames = {self.base: (eye, zero, zero, zero)}  # rotation (row-major), origin, angular and linear velocity
        q = q.tolist() if isinstance(q, np.ndarray) else q  # a float from a list: no numpy scalar per joint
        dq = dq.tolist() if isinstance(dq, np.ndarray) else dq
        for parent, child, (ox, oy, oz), axis, qi in self._moving:
            r, p, w, v = frames[parent]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
            # origin: p + R o; its velocity: v + w x (R o)
            ro = (r00 * ox + r01 * oy + r02 * oz, r10 * ox + r11 * oy + r12 * oz, r20 * ox + r21 * oy + r22 * oz)
            pc = (p[0] + ro[0], p[1] + ro[1], p[2] + ro[2])
            vc = (
                v[0] + w[1] * ro[2] - w[2] * ro[1],
                v[1] + w[2] * ro[0] - w[0] * ro[2],
                v[2] + w[0] * ro[1] - w[1] * ro[0],
            )
            c, s = math.cos(q[qi]), math.sin(q[qi])
            rate = float(dq[qi])
            if axis == 0:  # R Rx: columns 1 and 2 turn
                rc = (r00, r01 * c + r02 * s, -r01 * s + r02 * c, r10, r11 * c + r12 * s, -r11 * s + r12 * c,
                      r20, r21 * c + r22 * s, -r21 * s + r22 * c)  # fmt: skip
                a = (r00, r10, r20)
            elif axis == 1:  # R Ry: columns 0 and 2
                rc = (r00 * c - r02 * s, r01, r00 * s + r02 * c, r10 * c - r12 * s, r11, r10 * s + r12 * c,
                      r20 * c - r22 * s, r21, r20 * s + r22 * c)  # fmt: skip
                a = (r01, r11, r21)
            else:  # R Rz: columns 0 and 1
                rc = (r00 * c + r01 * s, -r00 * s + r01 * c, r02, r10 * c + r11 * s, -r10 * s + r11 * c, r12,
                      r20 * c + r21 * s, -r20 * s + r21 * c, r22)  # fmt: skip
                a = (r02, r12, r22)
            frames[child] = (rc, pc, (w[0] + a[0] * rate, w[1] + a[1] * rate, w[2] + a[2] * rate), vc)
        feet, feet_v = [], []
        for link, (x, y, z) in self._feet:  # p + R d, v + w x (R d)
            r, p, w, v = frames[link]
            rd = (r[0] * x + r[1] * y + r[2] * z, r[3] * x + r[4] * y + r[5] * z, r[6] * x + r[7] * y + r[8] * z)
            feet.append((p[0] + rd[0], p[1] + rd[1], p[2] + rd[2]))
            feet_v.append(
                (
                    v[0] + w[1] * rd[2] - w[2] * rd[1],
                    v[1] + w[2] * rd[0] - w[0] * rd[2],
                    v[2] + w[0] * rd[1] - w[1] * rd[0],
                )
            )
        cx = cy = cz = vx = vy = vz = 0.0
        for link, m, (x, y, z) in self._masses:
            r, p, w, v = frames[link]
            rc = (r[0] * x + r[1] * y + r[2] * z, r[3] * x + r[4] * y + r[5] * z, r[6] * x + r[7] * y + r[8] * z)
            cx += m * (p[0] + rc[0])
            cy += m * (p[1] + rc[1])
            cz += m * (p[2] + rc[2])
            vx += m * (v[0] + w[1] * rc[2] - w[2] * rc[1])
            vy += m * (v[1] + w[2] * rc[0] - w[0] * rc[2])
            vz += m * (v[2] + w[0] * rc[1] - w[1] * rc[0])
        k = 1.0 / self.mass
        return feet, feet_v, (cx * k, cy * k, cz * k), (vx * k, vy * k, vz * k)


def rotation_to_quat(r) -> Tuple[float, float, float, float]:
    """A w-x-y-z quaternion (w >= 0) of a rotation matrix (Shepperd's method)."""
    m00, m01, m02 = r[0]
    m10, m11, m12 = r[1]
    m20, m21, m22 = r[2]
    tr = m00 + m11 + m22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    w, x, y, z = (float(v) for v in q)
    return (w, x, y, z) if w >= 0 else (-w, -x, -y, -z)
