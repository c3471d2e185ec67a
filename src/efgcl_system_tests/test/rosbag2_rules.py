"""rosbag2 (jazzy)'s rules for a bag's metadata, written from its sources, to judge our recordings by them.

rosbags (the independent reader the other tests use) accepts forms that ``ros2 bag info`` / ``play`` refuse,
so it cannot be the judge. These functions read a bag the way rosbag2 jazzy does, and raise
``Rosbag2Error`` where rosbag2 would throw. Sources (github ros2/rosbag2, branch jazzy):

- ``rosbag2_storage/include/rosbag2_storage/yaml.hpp``: ``convert<BagMetadata>::decode`` (keys by
  version: compression 3+, files 5+, custom_data 6+, type_description_hash 7+, ros_distro 8+;
  offered_qos_profiles a sequence from 9, a YAML string for 4..8), ``TopicInformation``,
  ``TopicMetadata``, ``FileInformation``, the duration and time-point forms.
- ``rosbag2_storage/src/rosbag2_storage/qos.cpp``: ``convert<rclcpp::QoS>::decode`` (integer policies
  mean the <= 8 form, names the 9 form; depth read for keep_last; durations ``{sec, nsec}``),
  ``to_rclcpp_qos_vector`` (a sequence, or the empty string).
- ``rosbag2_storage/src/rosbag2_storage/metadata_io.cpp``: a bag folder's ``metadata.yaml`` under
  ``rosbag2_bagfile_information``.
- ``rosbag2_storage_mcap/src/mcap_storage.cpp``: ``MCAPStorage::read_metadata`` (the ``rosbag2``
  metadata record's ``serialized_metadata``, else version 8; the Statistics record; a schema for every
  channel; each channel's ``offered_qos_profiles`` decoded with that version).

yaml-cpp types a scalar only when it is converted (``as<T>``), so the YAML is composed, not loaded:
``int`` ``'5'`` and ``5`` read alike, a null is not a string, a missing key is an error.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List

import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

# the names rosbag2's encoder writes (rmw_qos_*_to_str, and "unknown": discovery does not carry a
# publisher's history, so a recorded history is "unknown" with depth 0, which the player replaces).
# rmw_qos_*_from_str maps any other text to UNKNOWN in silence, and no publisher can be created with an
# unknown reliability or durability: such a name is refused here.
POLICY_NAMES = {
    "history": {"system_default", "keep_last", "keep_all", "unknown"},
    "reliability": {"system_default", "reliable", "best_effort", "best_available", "unknown"},
    "durability": {"system_default", "transient_local", "volatile", "best_available", "unknown"},
    "liveliness": {"system_default", "automatic", "manual_by_topic", "best_available", "unknown"},
}
HISTORY_INT_RANGE = range(0, 4)  # RMW_QOS_POLICY_HISTORY_SYSTEM_DEFAULT .. _UNKNOWN: the <= 8 form
_NULL = "tag:yaml.org,2002:null"


class Rosbag2Error(ValueError):
    """What rosbag2 jazzy would throw on reading this metadata."""


def _where(path: str, msg: str) -> Rosbag2Error:
    return Rosbag2Error(f"{path}: {msg}")


def _key(node, key: str, path: str):
    if not isinstance(node, MappingNode):
        raise _where(path, "not a map")
    for k, v in node.value:
        if isinstance(k, ScalarNode) and k.value == key:
            return v
    raise _where(f"{path}.{key}", "missing (yaml-cpp: bad conversion of an undefined node)")


def _has(node, key: str) -> bool:
    return isinstance(node, MappingNode) and any(isinstance(k, ScalarNode) and k.value == key for k, _ in node.value)


def _scalar(node, path: str) -> str:
    if not isinstance(node, ScalarNode) or node.tag == _NULL:
        raise _where(path, f"expected a scalar, found {type(node).__name__.replace('Node', '').lower() or 'null'}")
    return node.value


def as_string(node, path: str) -> str:
    return _scalar(node, path)


def as_int(node, path: str, unsigned: bool = False) -> int:
    text = _scalar(node, path).strip()
    if not re.fullmatch(r"\+?\d+" if unsigned else r"[-+]?\d+", text):
        raise _where(path, f"{text!r} is not an {'unsigned ' if unsigned else ''}integer")
    return int(text)


def as_bool(node, path: str) -> bool:
    text = _scalar(node, path)
    # yaml-cpp's convert<bool>: y/yes/true/on and n/no/false/off, in lower, UPPER or Capital case
    for value, words in ((True, ("y", "yes", "true", "on")), (False, ("n", "no", "false", "off"))):
        if any(text in (w, w.upper(), w.capitalize()) for w in words):
            return value
    raise _where(path, f"{text!r} is not a boolean")


def as_string_list(node, path: str) -> List[str]:
    if not isinstance(node, SequenceNode):
        raise _where(path, "expected a sequence")
    return [as_string(v, f"{path}[{i}]") for i, v in enumerate(node.value)]


def _rmw_time(node, path: str) -> Dict:
    return {
        "sec": as_int(_key(node, "sec", path), path + ".sec", True),
        "nsec": as_int(_key(node, "nsec", path), path + ".nsec", True),
    }


def decode_qos(node, path: str) -> Dict:
    """``convert<rclcpp::QoS>::decode``: the form is told by ``history`` (an integer: <= 8, a name: 9)."""
    history_node = _key(node, "history", path)
    text = _scalar(history_node, path + ".history")
    legacy = re.fullmatch(r"[-+]?\d+", text.strip()) is not None and int(text) in HISTORY_INT_RANGE
    out = {}
    for policy in ("history", "reliability", "durability", "liveliness"):
        p = f"{path}.{policy}"
        value_node = _key(node, policy, path)
        if legacy:
            out[policy] = as_int(value_node, p)
        else:
            name = as_string(value_node, p)
            if name not in POLICY_NAMES[policy]:
                raise _where(p, f"{name!r} is not an rmw {policy} policy name (it would be UNKNOWN)")
            out[policy] = name
    if out["history"] in ("keep_last", 1):
        out["depth"] = as_int(_key(node, "depth", path), path + ".depth")
    for duration in ("deadline", "lifespan", "liveliness_lease_duration"):
        out[duration] = _rmw_time(_key(node, duration, path), f"{path}.{duration}")
    key = "avoid_ros_namespace_conventions"
    out[key] = as_bool(_key(node, key, path), f"{path}.{key}")
    out["form"] = 8 if legacy else 9
    return out


def decode_qos_vector(node, path: str) -> List[Dict]:
    if not isinstance(node, SequenceNode):
        raise _where(path, "offered_qos_profiles must be a YAML sequence of QoS maps here (version >= 9)")
    return [decode_qos(v, f"{path}[{i}]") for i, v in enumerate(node.value)]


def qos_vector_from_string(text: str, path: str) -> List[Dict]:
    """``to_rclcpp_qos_vector``: the empty string is no profiles, else a YAML sequence."""
    if text == "":
        return []
    return decode_qos_vector(yaml.compose(text, Loader=yaml.SafeLoader), path)


def decode_topic_metadata(node, version: int, path: str) -> Dict:
    out = {
        "name": as_string(_key(node, "name", path), path + ".name"),
        "type": as_string(_key(node, "type", path), path + ".type"),
        "serialization_format": as_string(_key(node, "serialization_format", path), path + ".serialization_format"),
    }
    q = path + ".offered_qos_profiles"
    if version >= 9:
        out["offered_qos_profiles"] = decode_qos_vector(_key(node, "offered_qos_profiles", path), q)
    elif version >= 4:
        out["offered_qos_profiles"] = qos_vector_from_string(as_string(_key(node, "offered_qos_profiles", path), q), q)
    if version >= 7:
        out["type_description_hash"] = as_string(
            _key(node, "type_description_hash", path), path + ".type_description_hash"
        )
    return out


def _nanoseconds(node, key: str, path: str) -> int:
    return as_int(_key(node, key, path), f"{path}.{key}", unsigned=True)


def decode_bag_metadata(node, path: str = "metadata") -> Dict:
    """``convert<BagMetadata>::decode``."""
    version = as_int(_key(node, "version", path), path + ".version")
    out = {
        "version": version,
        "storage_identifier": as_string(_key(node, "storage_identifier", path), path + ".storage_identifier"),
        "duration": _nanoseconds(_key(node, "duration", path), "nanoseconds", path + ".duration"),
        "starting_time": _nanoseconds(
            _key(node, "starting_time", path), "nanoseconds_since_epoch", path + ".starting_time"
        ),
        "message_count": as_int(_key(node, "message_count", path), path + ".message_count", True),
    }
    topics = _key(node, "topics_with_message_count", path)
    if not isinstance(topics, SequenceNode):
        raise _where(path + ".topics_with_message_count", "expected a sequence")
    out["topics_with_message_count"] = [
        {
            "topic_metadata": decode_topic_metadata(
                _key(t, "topic_metadata", f"{path}.topics[{i}]"), version, f"{path}.topics[{i}].topic_metadata"
            ),
            "message_count": as_int(
                _key(t, "message_count", f"{path}.topics[{i}]"), f"{path}.topics[{i}].message_count", True
            ),
        }
        for i, t in enumerate(topics.value)
    ]
    out["relative_file_paths"] = as_string_list(_key(node, "relative_file_paths", path), path + ".relative_file_paths")
    if version >= 3:
        for key in ("compression_format", "compression_mode"):
            out[key] = as_string(_key(node, key, path), f"{path}.{key}")
    if version >= 5:
        files = _key(node, "files", path)
        if not isinstance(files, SequenceNode):
            raise _where(path + ".files", "expected a sequence")
        out["files"] = [
            {
                "path": as_string(_key(f, "path", f"{path}.files[{i}]"), f"{path}.files[{i}].path"),
                "starting_time": _nanoseconds(
                    _key(f, "starting_time", f"{path}.files[{i}]"),
                    "nanoseconds_since_epoch",
                    f"{path}.files[{i}].starting_time",
                ),
                "duration": _nanoseconds(
                    _key(f, "duration", f"{path}.files[{i}]"), "nanoseconds", f"{path}.files[{i}].duration"
                ),
                "message_count": as_int(
                    _key(f, "message_count", f"{path}.files[{i}]"), f"{path}.files[{i}].message_count", True
                ),
            }
            for i, f in enumerate(files.value)
        ]
    if version >= 6:
        custom = _key(node, "custom_data", path)
        if not isinstance(custom, MappingNode):
            raise _where(path + ".custom_data", "expected a map")
        out["custom_data"] = {
            as_string(k, path + ".custom_data"): as_string(v, path + ".custom_data") for k, v in custom.value
        }
    if version >= 8:
        out["ros_distro"] = as_string(_key(node, "ros_distro", path), path + ".ros_distro")
    return out


def read_metadata_yaml(folder: Path) -> Dict:
    """``MetadataIo::read_metadata``: a bag folder's metadata.yaml."""
    text = (Path(folder) / "metadata.yaml").read_text()
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    where = f"{folder}/metadata.yaml"
    return decode_bag_metadata(_key(root, "rosbag2_bagfile_information", where), where + ":rosbag2_bagfile_information")


def read_mcap_metadata(path: Path) -> Dict:
    """``MCAPStorage::read_metadata``: what ``ros2 bag info FILE.mcap`` shows, or the error it stops on."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
    if summary is None:
        raise _where(str(path), "no summary section (rosbag2 reads the summary; a file with no footer needs a reindex)")
    metadata: Dict = {"version": 8}  # no serialized metadata: rosbag2 takes the file as version <= 8
    for record in records:
        text = record.metadata.get("serialized_metadata", "")
        if text:
            metadata = decode_bag_metadata(yaml.compose(text, Loader=yaml.SafeLoader), f"{path}:serialized_metadata")
    if summary.statistics is None:
        raise _where(str(path), "no Statistics record (rosbag2 reads message counts and times from it)")
    topics = []
    for channel_id, channel in summary.channels.items():
        schema = summary.schemas.get(channel.schema_id)
        if schema is None:
            raise _where(str(path), f"could not find schema for topic {channel.topic}")
        info = {"name": channel.topic, "type": schema.name, "serialization_format": channel.message_encoding}
        if "offered_qos_profiles" in channel.metadata:
            where = f"{path}:channel {channel.topic}.offered_qos_profiles"
            # the QoS decoder tells the form by its history value, whatever the version
            info["offered_qos_profiles"] = qos_vector_from_string(channel.metadata["offered_qos_profiles"], where)
        info["type_description_hash"] = channel.metadata.get("topic_type_hash", "")
        topics.append(
            {"topic_metadata": info, "message_count": summary.statistics.channel_message_counts.get(channel_id, 0)}
        )
    metadata["file_topics"] = topics
    metadata["file_message_count"] = summary.statistics.message_count
    return metadata


def read_bag(uri: Path) -> Dict:
    """What ``ros2 bag info URI`` reads: a bag folder (metadata.yaml, then each file) or a single .mcap."""
    uri = Path(uri)
    if uri.is_dir():
        meta = read_metadata_yaml(uri)
        meta["file_metadata"] = [read_mcap_metadata(uri / rel) for rel in meta["relative_file_paths"]]
        return meta
    return read_mcap_metadata(uri)


def _strip_form(profiles: List[Dict]) -> List[Dict]:
    return [{k: v for k, v in p.items() if k != "form"} for p in profiles]


def check_recording(uri: Path) -> Dict:
    """A recording of ours, judged: rosbag2 jazzy reads it, it is written as rosbag2 jazzy writes (version 9,
    QoS by name), and the file record, the channels and a folder's metadata.yaml agree. Returns what was read."""
    meta = read_bag(uri)
    files = meta.get("file_metadata", [meta])
    for i, file_meta in enumerate(files):
        where = f"{uri} file {i}"
        if file_meta["version"] != 9 or file_meta.get("ros_distro") != "jazzy":
            raise Rosbag2Error(
                f"{where}: metadata version {file_meta['version']} / {file_meta.get('ros_distro')}, not jazzy's 9"
            )
        if file_meta["message_count"] != file_meta["file_message_count"]:
            raise Rosbag2Error(
                f"{where}: the record counts {file_meta['message_count']} messages, the file holds {file_meta['file_message_count']}"
            )
        recorded = {t["topic_metadata"]["name"]: t for t in file_meta["topics_with_message_count"]}
        for t in file_meta["file_topics"]:
            name = t["topic_metadata"]["name"]
            if name not in recorded:
                raise Rosbag2Error(f"{where}: channel {name} missing from the metadata record")
            r = recorded[name]
            for key in ("type", "serialization_format", "type_description_hash"):
                if t["topic_metadata"][key] != r["topic_metadata"][key]:
                    raise Rosbag2Error(f"{where}: {name} {key} differs between channel and record")
            channel_qos, record_qos = (
                t["topic_metadata"]["offered_qos_profiles"],
                r["topic_metadata"]["offered_qos_profiles"],
            )
            if any(p["form"] != 9 for p in channel_qos + record_qos):
                raise Rosbag2Error(f"{where}: {name} QoS written with integer policies (rosbag2 jazzy writes names)")
            if _strip_form(channel_qos) != _strip_form(record_qos) or not channel_qos:
                raise Rosbag2Error(f"{where}: {name} offered QoS differ between channel and record, or are empty")
            if r["message_count"] != t["message_count"]:
                raise Rosbag2Error(f"{where}: {name} counted {r['message_count']}, holds {t['message_count']}")
    if "file_metadata" in meta:
        if meta["version"] != 9 or sum(f["message_count"] for f in files) != meta["message_count"]:
            raise Rosbag2Error(f"{uri}/metadata.yaml: version {meta['version']}, or counts disagree with the files")
        for t in meta["topics_with_message_count"]:
            name = t["topic_metadata"]["name"]
            in_files = [x for f in files for x in f["topics_with_message_count"] if x["topic_metadata"]["name"] == name]
            if not in_files or any(
                _strip_form(x["topic_metadata"]["offered_qos_profiles"])
                != _strip_form(t["topic_metadata"]["offered_qos_profiles"])
                for x in in_files
            ):
                raise Rosbag2Error(f"{uri}/metadata.yaml: {name} QoS differ from the files'")
            if sum(x["message_count"] for x in in_files) != t["message_count"]:
                raise Rosbag2Error(f"{uri}/metadata.yaml: {name} count differs from the files'")
    return meta
