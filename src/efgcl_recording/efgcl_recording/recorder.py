"""ROS 2 node: record topics to MCAP (ros2 profile), straight from the wire, like `ros2 bag record`.

    ros2 run efgcl_recording mcap_recorder --ros-args -p output:=bags/run.mcap
    ros2 run efgcl_recording mcap_recorder --ros-args -p output:=bags/run.mcap \
        -p exclude:='^/rosout$|^/parameter_events$' -p max_bag_duration:=60.0

All topics by default (`/clock` too; in a namespace, the topics of that
namespace), or the `topics` listed; then the `include` / `exclude` regular
expressions. Topics that appear later are picked up while recording. Raw
subscriptions hand over the CDR bytes, which are written unchanged; each
wake-up of the executor takes every message already queued on that
subscription, and a writer thread (bag_writer.BagWriter) writes them in zstd
chunks with full ``ros2msg`` schemas, each channel's ``offered_qos_profiles``
and rosbag2's ``serialized_metadata`` record, so ``ros2 bag info/play`` and
Foxglove open the file. `max_bag_size` (bytes) / `max_bag_duration` (s) split
the bag into a rosbag2 bag folder. Setting `output` while recording finishes the
file so far and goes on in the new one (what a campaign does between trials:
`ros2 param set /mcap_recorder output:=next.mcap`); the new file starts with the
newest message of each transient-local topic (/tf_static, /robot_description),
as a recorder started then would have received them. SIGINT/SIGTERM finish the
file (summary and index). The header is on disk as soon as recording starts and the open chunk
is written out every `flush_period` s (default 1 s), so a SIGKILL loses that
last second and what the writer thread still had queued; `mcap_repair FILE`
turns what is left into a complete
file. A write error (full disk) ends the recorder with one line and exit
code 2, the file written so far left repairable.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from efgcl_interface.node_main import checked_executor, run_node
from efgcl_interface.node_params import MIN_SPLIT_SIZE, RECORDER_NODE
from efgcl_interface.outputs import OutputRefused

from .bag_writer import BagWriter, TopicFilter
from .mcap_io import qos_of_endpoint, ros2msg_schema

DISCOVER_PERIOD_NS = 100_000_000  # how often topics that appeared later are looked for (rosbag2 record: 100 ms)
TAKE_BATCH = 10_000  # messages taken from one subscription per executor wake-up, at most
DRAIN_LIMIT = 5_000  # messages a stop takes from one subscription, at most (Fast DDS caps a reader at 5000)


def message_class(type_name: str):
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _resolves(node, topic: str) -> bool:
    try:
        node.resolve_topic_name(topic)
        return True
    except Exception:
        return False


def _take_queued(sub, limit: int, batch=None) -> list:
    """``batch`` (a new list by default) with up to ``limit`` more of the messages queued on ``sub`` as
    (receive time ns, serialized bytes), taken under one lock."""
    batch = [] if batch is None else batch
    clock, take, msg_type = time.time_ns, sub.handle.take_message, sub.msg_type
    with sub.handle:
        for _ in range(limit):
            taken = take(msg_type, True)
            if taken is None:
                break
            batch.append((clock(), taken[0]))
    return batch


class McapRecorder(Node):
    def __init__(self):
        super().__init__("mcap_recorder")

        # the node's schema (efgcl_interface.node_params); the output's default is the start's date and time
        v = RECORDER_NODE.declare_all(self, defaults={"output": time.strftime(RECORDER_NODE.default("output"))})
        self.executor_kind = checked_executor(v["executor"])
        listed = v["topics"]
        try:
            names = [self.resolve_topic_name(t) for t in listed if t]
        except Exception as exc:  # rclpy's name validation: InvalidTopicNameException and its kin
            bad = next(t for t in listed if t and not _resolves(self, t))
            raise ValueError(f"topics: {bad!r} is not a valid topic name ({type(exc).__name__})") from None
        self.filter = TopicFilter(
            names,
            self.get_namespace(),
            v["include"],
            v["exclude"],
        )
        max_bag_size = int(v["max_bag_size"])
        if 0 < max_bag_size < MIN_SPLIT_SIZE:
            # rosbag2 refuses a split size below its storage's minimum too; 1 byte wrote a file per message
            raise ValueError(
                f"parameter max_bag_size:={max_bag_size} is below {MIN_SPLIT_SIZE} bytes (0: one file): a split "
                "file holds at least a chunk of messages"
            )
        self.bag_settings = dict(
            chunk_size=int(v["chunk_size"]),
            flush_period=float(v["flush_period"]),
            max_bag_size=max_bag_size,
            max_bag_duration=float(v["max_bag_duration"]),
            overwrite=bool(v["overwrite"]),
        )
        self.bag = BagWriter(Path(v["output"]), **self.bag_settings)
        self.path = self.bag.path
        self.exit_code = 0
        self.subs = {}
        self.channels = {}  # topic -> add_channel's arguments: a new output registers every channel again
        self.latched = {}  # transient-local topic -> its newest message: a new output starts with it
        self.finished = False
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self._last_discover_ns = 0
        self.discover()
        self.create_timer(DISCOVER_PERIOD_NS * 1e-9, self.discover)
        self.create_timer(0.5, self.check_writer)
        what = self.filter.topics or f"all topics under {self.filter.namespace}"
        self.get_logger().info(f"recording {what} to {self.bag.folder if self.bag.split else self.path}")

    def discover(self) -> None:
        self._last_discover_ns = time.monotonic_ns()
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or not self.filter(topic):
                continue
            type_name = types[0]
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            try:
                schema = ros2msg_schema(type_name)
                msg_type = message_class(type_name)
            except (OSError, ImportError, AttributeError, LookupError, ValueError) as exc:
                self.subs[topic] = None  # asked once
                self.get_logger().warn(f"not recording {topic}: no message definition for {type_name} ({exc})")
                continue
            profiles = [qos_of_endpoint(i.qos_profile) for i in infos]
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
            self.channels[topic] = (topic, type_name, schema, profiles, str(infos[0].topic_type_hash))
            self.bag.add_channel(*self.channels[topic])
            if latched:
                self.latched[topic] = None
            holder = []  # the callback takes the rest of the queue from its own subscription
            sub = self.create_subscription(
                msg_type, topic, lambda data, t=topic, h=holder: self.on_message(t, data, h[0]), qos, raw=True
            )
            holder.append(sub)
            self.subs[topic] = sub
            self.get_logger().info(f"recording {topic} [{type_name}]")

    def on_message(self, topic: str, data: bytes, sub) -> None:
        """One executor wake-up: this message, then every one already queued on the subscription (the
        executor's per-callback cost was the recorder's ceiling)."""
        if self.finished:
            return
        self.put_batch(topic, _take_queued(sub, TAKE_BATCH, [(time.time_ns(), data)]))
        # discovery is also driven from here: under a steady stream of messages the executor was seen
        # never to run the timers again (the policy's topics went unrecorded)
        if time.monotonic_ns() - self._last_discover_ns > DISCOVER_PERIOD_NS:
            self.discover()
            self.check_writer()

    def put_batch(self, topic: str, batch: list) -> None:
        self.bag.put_batch(topic, batch)
        if topic in self.latched:
            self.latched[topic] = batch[-1][1]

    def on_set_parameters(self, params):
        """`output` while recording: the file so far finished, the recording goes on in the new one (refused
        with the reason if it cannot be opened; the old file then goes on)."""
        for prm in params:
            if prm.name == "output" and self.finished:
                return SetParametersResult(successful=False, reason="the recorder has stopped recording")
            if prm.name == "output" and Path(prm.value) != self.path:
                try:
                    self.switch_output(Path(prm.value))
                except (OSError, OutputRefused) as exc:
                    return SetParametersResult(successful=False, reason=f"output {prm.value}: {exc}")
        return SetParametersResult(successful=True)

    def switch_output(self, path: Path) -> None:
        """Open ``path`` (the refusal comes before anything is finished), finish the current file with what
        is queued, then go on in the new one from the newest transient-local messages."""
        bag = BagWriter(path, **self.bag_settings)
        old = self.finish_file()
        self.bag, self.path = bag, bag.path
        for channel in self.channels.values():
            bag.add_channel(*channel)
        now = time.time_ns()
        for topic, data in self.latched.items():
            if data is not None:
                bag.put(topic, now, data)
        self.get_logger().info(f"recording to {bag.folder if bag.split else self.path} (after {old})")

    def check_writer(self) -> None:
        if self.bag.error is not None and not self.finished:
            self.fail(self.bag.error)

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
        raise SystemExit(2)

    def drain(self) -> None:
        """Into the bag, what the subscriptions hold that the executor had not taken yet: a stop ends the spin
        between two wake-ups, and what was queued then was lost with the process (a demo's recording once lacked
        the end of /clock and /policy/state)."""
        for topic, sub in self.subs.items():
            if sub is None:
                continue
            try:
                batch = _take_queued(sub, DRAIN_LIMIT)
            except Exception:  # the subscription or its context is gone: nothing more to take from it
                continue
            if batch:
                self.put_batch(topic, batch)

    def finish(self) -> None:
        if self.finished:
            return
        self.finished = True
        self.finish_file()

    def finish_file(self) -> str:
        """Into the current bag what the subscriptions hold, then its summary and index; says what it wrote
        (a write error: exit code 2 and the mcap_repair line). Returns the file's (or split folder's) name."""
        self.drain()
        self.bag.close()
        where = str(self.bag.folder if self.bag.split else self.path)
        if self.bag.error is not None:
            self.exit_code = 2
            print(
                f"mcap_recorder: cannot finish {self.path}: {self.bag.error.strerror or self.bag.error} "
                f"(mcap_repair {self.path} recovers the complete chunks)",
                file=sys.stderr,
                flush=True,
            )
            return where
        summary = ", ".join(f"{t}: {n}" for t, n in self.bag.per_topic.items())
        files = f" ({len(self.bag.files)} files)" if self.bag.split else ""
        print(f"mcap_recorder: wrote {where}{files} ({summary})", flush=True)
        return where


def main(argv=None) -> int:
    usage = "usage: ros2 run efgcl_recording mcap_recorder [--ros-args -p output:=FILE -p topics:=[...]]\n\n" + __doc__
    # SIGINT and SIGTERM both end in finish(): the file gets its summary and index
    return run_node(
        "mcap_recorder",
        usage,
        McapRecorder,
        argv,
        build_errors=(OSError, ValueError),
        on_exit=lambda node: node.finish(),
    )


if __name__ == "__main__":
    raise SystemExit(main())
