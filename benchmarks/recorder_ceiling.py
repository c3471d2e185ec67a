"""MCAP recorder throughput (printed): messages published on 3 topics at a paced rate,
reliable QoS, against what the recorder wrote. Reports the highest rate with no drops."""

import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src" / "kleiyn_description"), str(ROOT / "tests")]
from kleiyn_description import robot  # noqa: E402
from ros_harness import Proc, RosTestNode  # noqa: E402  (the tests' process and listener helpers)


def trial(rate_hz: float, seconds: float, domain: int) -> tuple:
    out = Path(tempfile.mkdtemp()) / "ceiling.mcap"
    rec = Proc("efgcl_policy_node", "mcap_recorder", domain, {"output": str(out), "topics": ["/a", "/b", "/c"]})
    listener = RosTestNode(domain, "ceiling")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [
        listener.node.create_publisher(JointState, "/a", qos),
        listener.node.create_publisher(Imu, "/b", qos),
        listener.node.create_publisher(JointState, "/c", qos),
    ]
    listener.spin_until(
        lambda: all(listener.node.count_subscribers(p.topic_name) for p in pubs), 30, "the recorder's subscriptions"
    )
    js = JointState(name=list(robot.JOINT_NAMES), position=[0.1] * 13, velocity=[0.2] * 13, effort=[0.3] * 13)
    n = int(rate_hz * seconds)
    t0 = time.monotonic()
    for i in range(n):
        while time.monotonic() < t0 + i / rate_hz:
            pass
        for p in pubs:
            p.publish(js if p.msg_type is JointState else Imu())
    achieved = n / (time.monotonic() - t0)
    listener.spin_for(2.0)
    rec.stop(timeout=20)
    listener.close()
    with open(out, "rb") as f:
        stats = make_reader(f).get_summary().statistics
    return n, achieved, stats.message_count


def main():
    for k, rate in enumerate((500, 1000, 2000, 4000, 8000, 16000)):
        n, achieved, recorded = trial(rate, 3.0, 120 + k)
        print(
            f"{rate:5d} Hz x 3 topics (achieved {achieved:6.0f} Hz): published {3 * n}, recorded {recorded}, "
            f"dropped {3 * n - recorded}"
        )


if __name__ == "__main__":
    main()
