"""MCAP recorder throughput (printed): messages published on 3 topics at a paced rate,
reliable QoS, against what the recorder wrote. Reports the highest rate with no drops."""
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "kleiyn_description"))
from kleiyn_description import robot  # noqa: E402


def trial(rate_hz: float, seconds: float, domain: int) -> tuple:
    out = Path(tempfile.mkdtemp()) / "ceiling.mcap"
    exe = Path(get_package_prefix("efgcl_policy_node")) / "lib" / "efgcl_policy_node" / "mcap_recorder"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    rec = subprocess.Popen([str(exe), "--ros-args", "-p", f"output:={out}", "-p", "topics:=[/a,/b,/c]"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    ctx = rclpy.Context()
    ctx.init(domain_id=domain)
    node = rclpy.create_node("ceiling", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [node.create_publisher(JointState, "/a", qos), node.create_publisher(Imu, "/b", qos),
            node.create_publisher(JointState, "/c", qos)]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not all(node.count_subscribers(p.topic_name) for p in pubs):
        ex.spin_once(timeout_sec=0.05)
    js = JointState(name=list(robot.JOINT_NAMES), position=[0.1] * 13, velocity=[0.2] * 13, effort=[0.3] * 13)
    n = int(rate_hz * seconds)
    t0 = time.monotonic()
    for i in range(n):
        while time.monotonic() < t0 + i / rate_hz:
            pass
        for p in pubs:
            p.publish(js if p.msg_type is JointState else Imu())
    achieved = n / (time.monotonic() - t0)
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    rec.send_signal(signal.SIGINT)
    rec.wait(20)
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    with open(out, "rb") as f:
        stats = make_reader(f).get_summary().statistics
    return n, achieved, stats.message_count


def main():
    for k, rate in enumerate((500, 1000, 2000, 4000, 8000, 16000)):
        n, achieved, recorded = trial(rate, 3.0, 120 + k)
        print(f"{rate:5d} Hz x 3 topics (achieved {achieved:6.0f} Hz): published {3 * n}, recorded {recorded}, "
              f"dropped {3 * n - recorded}")


if __name__ == "__main__":
    main()
