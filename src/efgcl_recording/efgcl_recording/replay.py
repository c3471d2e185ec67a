"""ROS 2 node: publish an MCAP recording back into the graph with its original timing.

    ros2 run efgcl_recording mcap_replay --ros-args -p bag:=bags/demo_jump.mcap -p rate:=1.0

Serialized messages are published as recorded (no decoding), each topic with
the QoS its publishers offered when it was recorded. Options: `rate` (time
factor), `start_offset` (s into the recording), `topics` (empty: all),
`loop`, `publish_clock` (/clock from the recording's log times),
`wait_for_subscribers` (start once each topic has that many subscribers).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Dict, List, Tuple

import yaml
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from efgcl_interface.node_main import run_node
from efgcl_interface.node_params import REPLAY_NODE

from .mcap_io import bag_files, parse_qos_metadata
from .recorder import message_class


class ReplayError(ValueError):
    """The recording cannot be replayed; the message says why."""


class ReplaySchedule:
    """Which recorded messages are due after ``elapsed`` s of replay at ``rate``: those whose log time is
    at most ``rate * elapsed`` past the first one's. Plain logic (tested without a clock)."""

    def __init__(self, log_times: List[int], rate: float):
        if rate <= 0:
            raise ReplayError("rate must be > 0")
        self.log_times, self.rate, self.index = log_times, rate, 0

    def restart(self) -> None:
        self.index = 0

    def due(self, elapsed: float) -> range:
        """Indices of the messages due now and not yet handed out."""
        limit = self.log_times[0] + int(elapsed * self.rate * 1e9)
        start = self.index
        while self.index < len(self.log_times) and self.log_times[self.index] <= limit:
            self.index += 1
        return range(start, self.index)

    @property
    def finished(self) -> bool:
        return self.index >= len(self.log_times)


def read_messages(path: str, topics: List[str]) -> Tuple[List, Dict[str, Tuple[str, str]]]:
    """All (log_time_ns, topic, data) in order, and per topic (type, qos yaml); a bag folder's files in turn."""
    from mcap.reader import make_reader

    out, channels = [], {}
    try:
        files = bag_files(path)
    except ValueError as exc:
        raise ReplayError(str(exc)) from None
    try:
        for file in files:
            with open(file, "rb") as f:
                reader = make_reader(f)
                for schema, channel, message in reader.iter_messages(topics=topics or None, log_time_order=True):
                    if channel.message_encoding != "cdr" or schema is None or schema.encoding != "ros2msg":
                        raise ReplayError(f"{file}: channel {channel.topic} is not a ROS 2 (cdr/ros2msg) channel")
                    try:
                        message_class(schema.name)
                    except (ImportError, AttributeError, ValueError):
                        raise ReplayError(
                            f"{file}: no message type {schema.name} here (channel {channel.topic})"
                        ) from None
                    channels[channel.topic] = (schema.name, channel.metadata.get("offered_qos_profiles", ""))
                    out.append((message.log_time, channel.topic, message.data))
        out.sort(key=lambda m: m[0])
    except FileNotFoundError:
        raise ReplayError(f"recording {path} does not exist") from None
    except ReplayError:
        raise
    except Exception as exc:  # the mcap reader raises many kinds on a corrupt chunk (zstd, struct, CRC, ...)
        first = (str(exc).strip().splitlines() or [""])[0][:160]
        hint = "; mcap_repair recovers the intact chunks" if Path(path).is_file() else ""
        raise ReplayError(f"recording {path} is corrupt or truncated ({type(exc).__name__}: {first}){hint}") from None
    if not out:
        raise ReplayError(f"recording {path} holds no messages" + (f" on {topics}" if topics else ""))
    return out, channels


def qos_from_metadata(text: str) -> QoSProfile:
    """A QoS that matches what the recorded publishers offered (rosbag2's offered_qos_profiles, either form):
    reliable / transient local only if every recorded publisher offered it, as rosbag2's player adapts."""
    try:
        profiles = parse_qos_metadata(text)
    except (ValueError, yaml.YAMLError) as exc:
        raise ReplayError(f"unreadable offered_qos_profiles: {exc}") from None
    reliable = all(p.get("reliability") == "reliable" for p in profiles)
    latched = bool(profiles) and all(p.get("durability") == "transient_local" for p in profiles)
    return QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class McapReplay(Node):
    def __init__(self):
        super().__init__("mcap_replay")

        v = REPLAY_NODE.declare_all(self)  # the node's schema (efgcl_interface.node_params)
        self.path = v["bag"]
        self.rate = float(v["rate"])
        self.start_offset = float(v["start_offset"])
        topics = [t for t in v["topics"] if t]
        self.loop = v["loop"]
        self.publish_clock = v["publish_clock"]
        # like rosbag2's delay: do not start before this many subscribers matched each topic (10 s at most)
        self.wait_for_subscribers = int(v["wait_for_subscribers"])
        self.messages, channels = read_messages(self.path, topics)
        t0 = self.messages[0][0] + int(self.start_offset * 1e9)
        self.messages = [m for m in self.messages if m[0] >= t0]
        if not self.messages:
            raise ReplayError(f"start_offset {self.start_offset} s is past the end of {self.path}")
        self.pubs = {
            topic: self.create_publisher(message_class(type_name), topic, qos_from_metadata(qos))
            for topic, (type_name, qos) in channels.items()
        }
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if self.publish_clock else None
        self.schedule = ReplaySchedule([m[0] for m in self.messages], self.rate)
        self.published = 0
        self.done = False
        self.created, self.waited = time.monotonic(), 0.0
        self._restart()
        self.timer = self.create_timer(0.001, self.tick)
        span = (self.messages[-1][0] - self.messages[0][0]) * 1e-9
        self.get_logger().info(
            f"replaying {len(self.messages)} messages ({span:.1f} s) of {sorted(self.pubs)} "
            f"from {self.path} at rate {self.rate}"
        )

    def _restart(self) -> None:
        self.schedule.restart()
        self.wall0 = time.monotonic()

    def tick(self) -> None:
        if self.wait_for_subscribers and self.waited < 10.0:
            if any(pub.get_subscription_count() < self.wait_for_subscribers for pub in self.pubs.values()):
                self.waited = time.monotonic() - self.created
                self._restart()
                return
            self.wait_for_subscribers = 0
        for index in self.schedule.due(time.monotonic() - self.wall0):
            log_time, topic, data = self.messages[index]
            if self.clock_pub is not None:
                c = Clock()
                c.clock.sec, c.clock.nanosec = divmod(log_time, 1_000_000_000)
                self.clock_pub.publish(c)
            self.pubs[topic].publish(data)  # serialized CDR, published as recorded
            self.published += 1
        if self.schedule.finished:
            if self.loop:
                self._restart()
            elif not self.done:
                unacked = self._wait_for_acks(2.0)
                self.get_logger().info(
                    f"replay finished: {self.published} messages"
                    + (f" ({', '.join(unacked)} not acknowledged by every reader within 2 s)" if unacked else "")
                )
                self.done = True

    def _wait_for_acks(self, timeout_s: float):
        """Before the process exits: the reliable publishers' last samples acknowledged by their readers (an
        exiting writer takes unacknowledged samples with it, e.g. the final /clock). Returns the topics not acked."""
        pubs = [*self.pubs.values(), *([self.clock_pub] if self.clock_pub is not None else [])]
        reliable = [pub for pub in pubs if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE]
        return [pub.topic_name for pub in reliable if not pub.wait_for_all_acked(Duration(seconds=timeout_s))]


def main(argv=None) -> int:
    usage = "usage: ros2 run efgcl_recording mcap_replay --ros-args -p bag:=FILE [-p rate:=1.0 ...]\n\n" + __doc__
    return run_node(
        "mcap_replay", usage, McapReplay, argv, build_errors=(ReplayError, ValueError), until=lambda node: node.done
    )


if __name__ == "__main__":
    raise SystemExit(main())
