"""The estimate of a recording made without the estimator: a copy with the estimated topics added.

    ros2 run efgcl_estimator estimate IN.mcap --out OUT.mcap [--force]

Reads only what a robot records (joint_states and imu/data, in their namespace) and runs the same estimator,
pairing and checks as the node (efgcl_estimator.estimator.SensorPairs); the estimated topics (topics.ESTIMATED:
odom, estimate/com, estimate/rotation, estimate/contacts) are written beside every record of the input, stamped
and logged at the sensor pair's stamp, as rosbag2 jazzy writes them (ros2msg schemas, QoS and type hashes in the
channels, the rosbag2 metadata record). A recording stripped of /sim/* gives the same estimate. An input that
already holds estimated topics is refused (its estimate would be written twice).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Dict, List

from efgcl_interface import topics
from efgcl_interface.timebase import stamp_ns

from .estimator import SensorPairs, StateEstimator

TYPE_NAMES = {
    topics.ODOM: "nav_msgs/msg/Odometry",
    topics.ESTIMATE_COM: "geometry_msgs/msg/PointStamped",
    topics.ESTIMATE_ROTATION: "geometry_msgs/msg/Vector3Stamped",
    topics.ESTIMATE_CONTACTS: "sensor_msgs/msg/JointState",
}


def type_hash(type_name: str) -> str:
    """RIHS01 hash of a message type, from its package's rosidl .json (what publishers announce)."""
    from ament_index_python.packages import get_package_share_directory

    pkg, _, name = type_name.split("/")
    data = json.loads((Path(get_package_share_directory(pkg)) / "msg" / f"{name}.json").read_text())
    return next(h["hash_string"] for h in data["type_hashes"] if h["type_name"] == type_name)


def estimate_recording(src: str, dst: str) -> Dict[str, int]:
    """Write dst: src's records plus the estimate; returns messages written per estimated topic."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    from mcap_ros2.decoder import DecoderFactory

    from efgcl_recording.bag_writer import Channel as BagChannel
    from efgcl_recording.bag_writer import FileInfo, rosbag2_metadata, rosbag2_record
    from efgcl_recording.mcap_io import parse_qos_metadata, qos_dict, qos_metadata, ros2msg_schema

    from .messages import EstimateMessages

    with open(src, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            raise ValueError(f"{src} has no summary (a recording cut short: mcap_repair it first)")
        present = {c.topic for c in summary.channels.values()}
        namespace = ""
        for topic in present:
            if topics.base_name(topic) == topics.JOINT_STATES:
                namespace = topic[: -len(topics.JOINT_STATES)].rstrip("/")
        already = sorted(t for t in present if topics.base_name(t) in topics.ESTIMATED)
        if already:
            raise ValueError(f"{src} already holds an estimate ({', '.join(already)})")
        js_topic, imu_topic = f"{namespace}/{topics.JOINT_STATES}", f"{namespace}/{topics.IMU}"
        missing = [t for t in (js_topic, imu_topic) if t not in present]
        if missing:
            raise ValueError(f"{src} has no {', '.join(missing)}: nothing to estimate from")
        pairs = SensorPairs(StateEstimator())
        msgs = EstimateMessages()
        out: Dict[str, List] = {t: [] for t in TYPE_NAMES}
        for _, channel, _, msg in reader.iter_decoded_messages(topics=[js_topic, imu_topic], log_time_order=False):
            stamp = stamp_ns(msg.header.stamp)
            if channel.topic == js_topic:
                estimate, _ = pairs.joint_state(msg.name, msg.position, msg.velocity, stamp)
            else:
                o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
                estimate, _ = pairs.imu((o.w, o.x, o.y, o.z), (w.x, w.y, w.z), (a.x, a.y, a.z), stamp)
            if estimate is None:
                continue
            for topic, data in msgs.serialized(estimate).items():
                if topic in out:
                    out[topic].append((estimate.stamp_ns, data))
    with open(src, "rb") as f, open(dst, "wb") as sink:
        reader = make_reader(f)
        summary = reader.get_summary()
        writer = Writer(sink, compression=CompressionType.ZSTD)
        header = reader.get_header()
        writer.start(profile=header.profile, library="efgcl_estimator estimate")
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
        channel_ids, bag_channels, counts = {}, {}, {}
        for cid, c in summary.channels.items():
            channel_ids[cid] = writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
            )
            schema = summary.schemas.get(c.schema_id)
            bag_channels[c.topic] = BagChannel(
                c.topic,
                schema.name if schema else "",
                "",
                parse_qos_metadata(c.metadata.get("offered_qos_profiles", "")),
                c.metadata.get("topic_type_hash", ""),
            )
        qos = [qos_dict(depth=100)]
        new_ids = {}
        for topic, type_name in TYPE_NAMES.items():
            name = f"{namespace}/{topic}"
            sid = writer.register_schema(type_name, "ros2msg", ros2msg_schema(type_name).encode())
            new_ids[topic] = writer.register_channel(
                name, "cdr", sid, {"offered_qos_profiles": qos_metadata(qos), "topic_type_hash": type_hash(type_name)}
            )
            bag_channels[name] = BagChannel(name, type_name, "", qos, type_hash(type_name))
        times = []
        for _, channel, message in reader.iter_messages(log_time_order=True):
            writer.add_message(
                channel_ids[channel.id], message.log_time, message.data, message.publish_time, message.sequence
            )
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            times.append(message.log_time)
        written = {}
        for topic, rows in out.items():
            for seq, (stamp, data) in enumerate(rows):
                writer.add_message(new_ids[topic], stamp, data, stamp, seq)
                times.append(stamp)
            counts[f"{namespace}/{topic}"] = written[topic] = len(rows)
        for md in reader.iter_metadata():
            if md.name != "rosbag2":
                writer.add_metadata(md.name, md.metadata)
        info = FileInfo(Path(dst), min(times) if times else None, max(times) if times else None, sum(counts.values()))
        writer.add_metadata("rosbag2", rosbag2_record(rosbag2_metadata(bag_channels, [info], counts)))
        writer.finish()
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="estimate", description=__doc__.splitlines()[0])
    parser.add_argument("input", help="a recording (.mcap) with joint_states and imu/data")
    parser.add_argument("--out", required=True, help="the copy with the estimate (.mcap)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    from efgcl_interface.outputs import OutputRefused, check_output

    src = Path(args.input)
    try:
        if not src.is_file():
            raise ValueError(f"{src} does not exist")
        check_output(args.out, [src], args.force)
        written = estimate_recording(str(src), str(args.out))
    except (ValueError, OutputRefused, OSError) as exc:
        print(f"estimate: {exc}", file=sys.stderr)
        return 2
    print(f"estimate: wrote {args.out}: " + ", ".join(f"{t}: {n}" for t, n in written.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
