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

import yaml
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


# rosbag2 (jazzy) writes a QoS duration as {sec, nsec}; an unset one is RMW_DURATION_INFINITE
INFINITE_NS = 9223372036854775807
QOS_KEYS = (  # rosbag2_storage/src/rosbag2_storage/qos.cpp, convert<rclcpp::QoS>::encode, in its order
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)


def duration(ns: int) -> Dict:
    return {"sec": int(ns) // 1_000_000_000, "nsec": int(ns) % 1_000_000_000}


def qos_dict(
    history: str = "keep_last",
    depth: int = 10,
    reliability: str = "reliable",
    durability: str = "volatile",
    liveliness: str = "automatic",
    deadline_ns: int = INFINITE_NS,
    lifespan_ns: int = INFINITE_NS,
    lease_ns: int = INFINITE_NS,
    avoid_ros_namespace_conventions: bool = False,
) -> Dict:
    """One offered QoS profile as rosbag2 (metadata version 9) writes it: policies by name."""
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": duration(deadline_ns),
        "lifespan": duration(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": duration(lease_ns),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def qos_of_endpoint(qos) -> Dict:
    """The rosbag2 form of an rclpy QoSProfile (e.g. a publisher's, from get_publishers_info_by_topic)."""
    return qos_dict(
        qos.history.short_key,
        qos.depth,
        qos.reliability.short_key,
        qos.durability.short_key,
        qos.liveliness.short_key,
        min(qos.deadline.nanoseconds, INFINITE_NS),
        min(qos.lifespan.nanoseconds, INFINITE_NS),
        min(qos.liveliness_lease_duration.nanoseconds, INFINITE_NS),
        qos.avoid_ros_namespace_conventions,
    )


def qos_metadata(profiles: List[Dict]) -> str:
    """A channel's ``offered_qos_profiles``: the YAML sequence of the profiles, as rosbag2 jazzy writes it."""
    if not profiles:
        return ""
    return yaml.safe_dump([{k: p[k] for k in QOS_KEYS} for p in profiles], sort_keys=False)


# metadata version <= 8 wrote the policies as rmw's integer enums
_LEGACY = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": ("system_default", "automatic", "manual_by_node", "manual_by_topic", "unknown", "best_available"),
}


def parse_qos_metadata(text: str) -> List[Dict]:
    """The profiles of an ``offered_qos_profiles`` string, in either form rosbag2 reads (names or integers)."""
    profiles = yaml.safe_load(text) if text else []
    if not isinstance(profiles, list):
        raise ValueError(f"offered_qos_profiles is not a YAML sequence: {text[:80]!r}")
    out = []
    for p in profiles:
        p = dict(p)
        for key, names in _LEGACY.items():
            if isinstance(p.get(key), int) and not isinstance(p.get(key), bool):
                p[key] = names[p[key]]
        out.append(p)
    return out


def bag_files(path: str) -> List[Path]:
    """The MCAP files of a recording: the file itself, or a rosbag2 bag folder's files in its metadata's order."""
    p = Path(path)
    if not p.is_dir():
        return [p]
    meta = p / "metadata.yaml"
    if not meta.is_file():
        raise ValueError(f"{p} is a folder without a rosbag2 metadata.yaml: not a bag folder")
    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return [p / rel for rel in info["relative_file_paths"]]
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise ValueError(f"{meta}: unreadable rosbag2 metadata ({type(exc).__name__})") from None


def copy_recording(src: str, dst: str, keep_topic=lambda topic: True, keep_time=lambda log_time_ns: True) -> int:
    """A copy of an MCAP file with only the channels whose topic ``keep_topic`` accepts and the messages logged at
    times ``keep_time`` accepts (schemas and metadata records as they were; rosbag2's metadata record is dropped,
    its counts would be wrong). For example a simulated recording without ``/sim/*`` (``without_sim``), what a
    real robot's recording holds. Returns the messages written."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    written = 0
    with open(src, "rb") as f, open(dst, "wb") as sink:
        reader = make_reader(f)
        summary = reader.get_summary()
        writer = Writer(sink, compression=CompressionType.ZSTD)
        writer.start(profile=reader.get_header().profile, library="efgcl copy_recording")
        schemas = {k: writer.register_schema(v.name, v.encoding, v.data) for k, v in summary.schemas.items()}
        channels = {
            k: writer.register_channel(v.topic, v.message_encoding, schemas.get(v.schema_id, 0), v.metadata)
            for k, v in summary.channels.items()
            if keep_topic(v.topic)
        }
        for _, channel, message in reader.iter_messages(log_time_order=True):
            if channel.id in channels and keep_time(message.log_time):
                writer.add_message(
                    channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence
                )
                written += 1
        for md in reader.iter_metadata():
            if md.name != "rosbag2":
                writer.add_metadata(md.name, md.metadata)
        writer.finish()
    return written


def without_sim(topic: str) -> bool:
    """copy_recording's filter for what a real robot records: every topic but the simulator's ``sim/*``."""
    return "/sim/" not in "/" + topic.lstrip("/")
