"""MCAP with the ros2 profile, without rosbag2: full ``ros2msg`` schemas and QoS metadata.

A ros2msg schema is the top-level .msg text followed by every message it
depends on, each after a line of 80 '=' and ``MSG: pkg/Type`` (the format
rosbag2 writes). The .msg files come from ``<prefix>/share/<pkg>/msg/``,
found through the ament index.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List

from ament_index_python.packages import get_package_share_directory

PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
SEPARATOR = "=" * 80


def _msg_path(pkg: str, name: str) -> Path:
    return Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"


def _dependencies(text: str, pkg: str) -> List[str]:
    """Non-primitive field types of a .msg text, as 'pkg/Type'."""
    deps = []
    for raw in text.splitlines():
        parts = raw.split("#", 1)[0].split()
        if len(parts) < 2:
            continue
        if "=" in parts[1] or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # a constant
        base = re.sub(r"\[[^\]]*\]$", "", parts[0])  # arrays
        base = re.sub(r"<=\d+$", "", base)  # bounded strings
        if base in PRIMITIVES:
            continue
        if base == "Header":
            base = "std_msgs/Header"
        deps.append(base if "/" in base else f"{pkg}/{base}")
    return deps


def ros2msg_schema(type_name: str) -> str:
    """The full ros2msg schema text of e.g. 'sensor_msgs/msg/JointState'."""
    pkg, _, name = type_name.split("/")
    root = _msg_path(pkg, name).read_text()
    out = [root.rstrip("\n")]
    seen = set()
    queue = _dependencies(root, pkg)
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dpkg, dname = dep.split("/")[0], dep.split("/")[-1]
        text = _msg_path(dpkg, dname).read_text()
        out.append(f"{SEPARATOR}\nMSG: {dpkg}/{dname}\n{text.rstrip(chr(10))}")
        queue += _dependencies(text, dpkg)
    return "\n".join(out) + "\n"


def qos_metadata(profiles: List[Dict]) -> str:
    """rosbag2's offered_qos_profiles YAML for a channel."""
    lines = []
    for p in profiles:
        lines += [
            f"- history: {p['history']}",
            f"  depth: {p['depth']}",
            f"  reliability: {p['reliability']}",
            f"  durability: {p['durability']}",
            "  deadline:\n    sec: 2147483647\n    nsec: 4294967295",
            "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295",
            f"  liveliness: {p.get('liveliness', 1)}",
            "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295",
            "  avoid_ros_namespace_conventions: false",
        ]
    return "\n".join(lines) + ("\n" if lines else "")
