"""ROS 2 loop figures (printed, never asserted), with the committed Jump student.

- policy node: newest joint state -> command latency, compute time, 50 Hz period jitter (its /diagnostics)
- sim bridge: real-time factor at 1 kHz physics (/clock vs wall), and its speed with real_time_factor 0
"""

import os
import sys
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(ROOT / "tests"))
from ros_harness import Proc, RosTestNode  # noqa: E402  (the tests' process and listener helpers)


def clock_rate(domain, rtf, seconds=5.0):
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"real_time_factor": rtf})
    listener = RosTestNode(domain, "efgcl_bench")
    clocks = []
    listener.node.create_subscription(
        Clock, "/clock", lambda m: clocks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), 10
    )
    listener.spin_until(lambda: len(clocks) >= 10, 30, "/clock from the bridge")
    clocks.clear()
    listener.spin_for(seconds)
    bridge.stop()
    listener.close()
    (w0, s0), (w1, s1) = clocks[0], clocks[-1]
    return (s1 - s0) / (w1 - w0), len(clocks) / (w1 - w0)


def policy_timing(domain):
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain)
    policy = Proc(
        "efgcl_policy_node",
        "policy_node",
        domain,
        {"policy": str(ROOT / "policies" / "jump_student.pt"), "auto_start": True, "command": 0.25},
    )
    listener = RosTestNode(domain, "efgcl_bench")
    diag = {}

    def on_diag(msg):
        for status in msg.status:
            if status.name == "efgcl_policy_node":
                diag.clear()
                diag.update({kv.key: kv.value for kv in status.values})

    listener.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    listener.spin_until(
        lambda: diag.get("state") == "HOLD" and "period_ms_p50" in diag, 90, "the policy node to finish its motion"
    )
    for proc in (policy, bridge):
        proc.stop()
    listener.close()
    return diag


def main():
    d = policy_timing(91)
    print("policy node (RUNNING, %s ticks):" % d.get("period_ms_n"))
    for key in ("obs_to_command_ms", "compute_ms", "period_ms"):
        print(f"  {key:18s} p50 {d.get(key + '_p50')} ms   p99 {d.get(key + '_p99')} ms")
    rtf, hz = clock_rate(92, 1.0)
    print(
        f"sim bridge at 1 kHz physics, real_time_factor 1: achieved real-time factor {rtf:.3f}, {hz:.0f} state msgs/s"
    )
    fast, hz = clock_rate(93, 0.0)
    print(f"sim bridge as fast as possible (real_time_factor 0): {fast:.2f}x real time, {hz:.0f} state msgs/s")


if __name__ == "__main__":
    sys.exit(main())
