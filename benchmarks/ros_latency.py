"""ROS 2 loop figures (printed, never asserted), with the committed Jump student.

- policy node: newest joint state -> command latency, compute time, 50 Hz period jitter (its /diagnostics)
- sim bridge: real-time factor at 1 kHz physics (/clock vs wall), and its speed with real_time_factor 0
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))


def start(pkg, exe, params, domain):
    args = [str(Path(get_package_prefix(pkg)) / "lib" / pkg / exe), "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def listener(domain):
    ctx = rclpy.Context()
    ctx.init(domain_id=domain)
    node = rclpy.create_node("efgcl_bench", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    return ctx, node, ex


def clock_rate(domain, rtf, seconds=5.0):
    bridge = start("efgcl_sim_bridge", "sim_bridge", {"real_time_factor": rtf}, domain)
    ctx, node, ex = listener(domain)
    clocks = []
    node.create_subscription(Clock, "/clock", lambda m: clocks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), 10)
    deadline = time.monotonic() + 30
    while len(clocks) < 10 and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    clocks.clear()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    bridge.send_signal(signal.SIGINT)
    bridge.wait(10)
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    (w0, s0), (w1, s1) = clocks[0], clocks[-1]
    return (s1 - s0) / (w1 - w0), len(clocks) / (w1 - w0)


def policy_timing(domain):
    bridge = start("efgcl_sim_bridge", "sim_bridge", {}, domain)
    policy = start("efgcl_policy_node", "policy_node",
                   {"policy": str(ROOT / "policies" / "jump_student.pt"), "auto_start": "true", "command": 0.25}, domain)
    ctx, node, ex = listener(domain)
    diag = {}

    def on_diag(msg):
        for status in msg.status:
            if status.name == "efgcl_policy_node":
                diag.clear()
                diag.update({kv.key: kv.value for kv in status.values})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not (diag.get("state") == "HOLD" and "period_ms_p50" in diag):
        ex.spin_once(timeout_sec=0.05)
    for p in (policy, bridge):
        p.send_signal(signal.SIGINT)
        p.wait(10)
    ex.shutdown()
    node.destroy_node()
    ctx.try_shutdown()
    return diag


def main():
    rclpy.init()
    d = policy_timing(91)
    print("policy node (RUNNING, %s ticks):" % d.get("period_ms_n"))
    for key in ("obs_to_command_ms", "compute_ms", "period_ms"):
        print(f"  {key:18s} p50 {d.get(key + '_p50')} ms   p99 {d.get(key + '_p99')} ms")
    rtf, hz = clock_rate(92, 1.0)
    print(f"sim bridge at 1 kHz physics, real_time_factor 1: achieved real-time factor {rtf:.3f}, {hz:.0f} state msgs/s")
    fast, hz = clock_rate(93, 0.0)
    print(f"sim bridge as fast as possible (real_time_factor 0): {fast:.2f}x real time, {hz:.0f} state msgs/s")
    rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
