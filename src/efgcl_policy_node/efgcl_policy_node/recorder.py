"""ROS 2 node: record topics to MCAP (ros2 profile), straight from the wire.

    ros2 run efgcl_policy_node mcap_recorder --ros-args -p output:=bags/run.mcap

Raw subscriptions hand over the CDR bytes, which are written unchanged (no
deserialise/serialise round trip), in zstd-compressed chunks, with full
``ros2msg`` schemas and each channel's ``offered_qos_profiles``, so
``ros2 bag info/play`` and Foxglove open the file. SIGINT/SIGTERM finish the
file (summary and index). The header is on disk as soon as recording starts
and the open chunk is written out every `flush_period` s (default 1 s), so a
SIGKILL loses at most that last second; `mcap_repair FILE` turns what is left
into a complete file. A write error (full disk) ends the recorder with one
line and exit code 2, the file written so far left repairable.
Topics that appear later are picked up while recording.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path
from typing import Dict

from mcap.writer import CompressionType, Writer
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from efgcl_interface import topics

from .mcap_io import qos_metadata, ros2msg_schema
from .node_main import run_node

DISCOVER_PERIOD_NS = 500_000_000  # how often topics that appeared later are looked for
DEFAULT_TOPICS = list(topics.RECORDED)  # relative names resolve in the recorder's namespace


def message_class(type_name: str):
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


class McapRecorder(Node):
    def __init__(self):
        super().__init__("mcap_recorder")
        self.topics = [self.resolve_topic_name(t) for t in self.declare_parameter("topics", DEFAULT_TOPICS).value]
        out = self.declare_parameter("output", f"bags/run_{time.strftime('%Y%m%d_%H%M%S')}.mcap").value
        chunk = int(self.declare_parameter("chunk_size", 256 * 1024).value)
        self.path = Path(out)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = open(self.path, "wb")
        self.writer = Writer(self.stream, chunk_size=chunk, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="efgcl_policy_node mcap_recorder")
        self.writer.flush()  # the header reaches the disk now: a recorder killed at once leaves a valid start
        self.exit_code = 0
        flush_period = float(self.declare_parameter("flush_period", 1.0).value)
        self._flush_period_ns = int(flush_period * 1e9)
        self._last_discover_ns = self._last_flush_ns = self.get_clock().now().nanoseconds
        self.create_timer(flush_period, self.flush)
        self.schemas: Dict[str, int] = {}
        self.channels: Dict[str, int] = {}
        self.counts: Dict[str, int] = {}
        self.subs = {}
        self.finished = False
        self.discover()
        self.create_timer(DISCOVER_PERIOD_NS * 1e-9, self.discover)
        self.get_logger().info(f"recording {self.topics} to {self.path}")

    def discover(self) -> None:
        self._last_discover_ns = self.get_clock().now().nanoseconds
        types = dict(self.get_topic_names_and_types())
        for topic in self.topics:
            if topic in self.subs or topic not in types:
                continue
            type_name = types[topic][0]
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            profiles = [
                {
                    "history": int(i.qos_profile.history),
                    "depth": int(i.qos_profile.depth),
                    "reliability": int(i.qos_profile.reliability),
                    "durability": int(i.qos_profile.durability),
                    "liveliness": int(i.qos_profile.liveliness),
                }
                for i in infos
            ]
            # subscribe so that every publisher matches: best effort if any offers only that,
            # transient local only if all offer it; a deep queue so bursts are not dropped
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=4000,  # a deep queue: bursts are not dropped (Fast DDS caps a reader at 5000 samples)
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            if type_name not in self.schemas:
                self.schemas[type_name] = self.writer.register_schema(
                    name=type_name, encoding="ros2msg", data=ros2msg_schema(type_name).encode()
                )
            self.channels[topic] = self.writer.register_channel(
                topic=topic,
                message_encoding="cdr",
                schema_id=self.schemas[type_name],
                metadata={"offered_qos_profiles": qos_metadata(profiles)},
            )
            self.counts[topic] = 0
            self.subs[topic] = self.create_subscription(
                message_class(type_name), topic, lambda data, t=topic: self.on_message(t, data), qos, raw=True
            )
            self.get_logger().info(f"recording {topic} [{type_name}]")

    def on_message(self, topic: str, data: bytes) -> None:
        if self.finished:
            return
        now = self.get_clock().now().nanoseconds
        try:
            self.writer.add_message(
                self.channels[topic], log_time=now, data=data, publish_time=now, sequence=self.counts[topic]
            )
        except OSError as exc:
            self.fail(exc)
            return
        self.counts[topic] += 1
        # discovery and flushing are also driven from here: under a steady stream of messages the
        # executor was seen never to run the timers again (the policy's topics went unrecorded)
        if now - self._last_discover_ns > DISCOVER_PERIOD_NS:
            self.discover()
        if now - self._last_flush_ns > self._flush_period_ns:
            self.flush()

    def flush(self) -> None:
        self._last_flush_ns = self.get_clock().now().nanoseconds
        if not self.finished:
            try:
                self.writer.flush()
            except OSError as exc:
                self.fail(exc)

    def fail(self, exc: OSError) -> None:
        """A write failed (full disk, device gone): stop recording, say so once, exit 2."""
        self.finished = True
        self.exit_code = 2
        print(
            f"mcap_recorder: cannot write {self.path}: {exc.strerror or exc}; recording stopped "
            f"(what reached the disk can be recovered: mcap_repair {self.path})",
            file=sys.stderr,
            flush=True,
        )
        try:
            self.stream.close()
        except OSError:
            pass
        raise SystemExit(2)

    def finish(self) -> None:
        if not self.finished:
            self.finished = True
            try:
                self.writer.finish()
                self.stream.close()
            except OSError as exc:
                self.exit_code = 2
                print(
                    f"mcap_recorder: cannot finish {self.path}: {exc.strerror or exc} "
                    f"(mcap_repair {self.path} recovers the complete chunks)",
                    file=sys.stderr,
                    flush=True,
                )
                return
            summary = ", ".join(f"{t}: {n}" for t, n in self.counts.items())
            print(f"mcap_recorder: wrote {self.path} ({summary})", flush=True)


def main(argv=None) -> int:
    usage = (
        "usage: ros2 run efgcl_policy_node mcap_recorder [--ros-args -p output:=FILE -p topics:=[...]]\n\n" + __doc__
    )
    # SIGINT and SIGTERM both end in finish(): the file gets its summary and index
    return run_node(
        "mcap_recorder",
        usage,
        McapRecorder,
        argv,
        build_errors=(OSError, ValueError),
        on_exit=lambda node: node.finish(),
        clean_signals=True,  # a signal must not land inside a half-written record
    )


if __name__ == "__main__":
    raise SystemExit(main())
