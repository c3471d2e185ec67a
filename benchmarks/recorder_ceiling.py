"""MCAP recorder throughput (printed, never asserted): 3 reliable topics published at a paced total rate,
against what the recorder wrote, for each offered rate; the highest with no message lost.

    python benchmarks/recorder_ceiling.py [--rates 12500 25000 50000 75000] [--seconds 10]

The publisher sends pre-serialised JointState messages (628 bytes of CDR each) in 1 ms bursts from this
process; the recorder is the installed `mcap_recorder` with its defaults (all topics, 1 MiB zstd chunks).
Ends with `RESULT` lines: per rate recorded / offered, and recorder_no_drop_msgs_per_s.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src" / "kleiyn_description")]
from efgcl_testing.ros_harness import (  # noqa: E402  (the tests' process and listener helpers)
    Proc,
    RosTestNode,
    next_domain,
)

from kleiyn_description import robot  # noqa: E402

TOPICS = ("/bench/a", "/bench/b", "/bench/c")


def trial(total_rate: float, seconds: float) -> tuple:
    domain = next_domain()
    out = Path(tempfile.mkdtemp()) / "ceiling.mcap"
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(out), "include": "^/bench/"})
    listener = RosTestNode(domain, "ceiling")
    # the writer keeps up to 5000 unacknowledged samples (Fast DDS's cap): a recorder that falls behind
    # by more loses messages, which is what this measures
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [listener.node.create_publisher(JointState, t, qos) for t in TOPICS]
    listener.spin_until(
        lambda: all(listener.node.count_subscribers(p.topic_name) for p in pubs), 30, "the recorder's subscriptions"
    )
    data = serialize_message(
        JointState(name=list(robot.JOINT_NAMES), position=[0.1] * 13, velocity=[0.2] * 13, effort=[0.3] * 13)
    )
    per_topic = total_rate / len(pubs)
    n = int(per_topic * seconds)
    sent, t0 = 0, time.monotonic()
    while sent < n:
        due = min(n, int((time.monotonic() - t0) * per_topic) + 1)
        for _ in range(due - sent):
            for p in pubs:
                p.publish(data)
        sent = due
        time.sleep(0.001)
    achieved = len(pubs) * n / (time.monotonic() - t0)
    listener.spin_for(3.0)
    rec.stop(timeout=60)
    listener.close()
    with open(out, "rb") as f:
        stats = make_reader(f).get_summary().statistics
    recorded = sum(c for ch, c in stats.channel_message_counts.items())
    return len(pubs) * n, achieved, recorded


def main():
    from efgcl_tools import processes

    processes.exit_on_sigterm()  # a timeout's SIGTERM stops the nodes this benchmark started
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", type=float, nargs="+", default=[12500, 25000, 50000, 75000], help="msg/s, total")
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    best = 0.0
    results = []
    for rate in args.rates:
        published, achieved, recorded = trial(rate, args.seconds)
        lost = published - recorded
        print(
            f"offered {rate:7.0f} msg/s on 3 topics for {args.seconds:.0f} s (achieved {achieved:7.0f}): "
            f"published {published}, recorded {recorded}, lost {lost}"
        )
        results.append((rate, recorded / published))
        if lost == 0:
            best = max(best, achieved)
    for rate, ratio in results:
        print(f"RESULT recorder_recorded_over_offered_at_{rate:.0f}={ratio:.4f}")
    print(f"RESULT recorder_no_drop_msgs_per_s={best:.0f}")


if __name__ == "__main__":
    main()
