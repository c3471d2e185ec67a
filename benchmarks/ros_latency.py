"""ROS 2 loop figures (printed, never asserted), with the committed Jump student.

Policy node, in RUNNING, from its /diagnostics (p50 / p99 / max over the motion's ticks):
- obs_to_command: timer mode (paced bridge): the newest joint state's arrival -> command out, i.e. the
  sensor's age at the 50 Hz tick plus compute; lockstep (tick_on_sensors): the sensor pair complete ->
  command out
- compute: one control tick (observation, history, forward pass, command message, publish)
- period: between RUNNING ticks (the driver's clock in lockstep, where it says nothing about wall time)
for each executor (SingleThreadedExecutor, EventsExecutor) and each format (TorchScript, ONNX), all in
one run. Then the sim bridge's real-time factor at 1 kHz physics, and flat out.

    python benchmarks/ros_latency.py [--motions 3] [--realtime] [--lockstep-only]

`--realtime`: the policy node with robot.launch.xml's real-time settings (SCHED_FIFO 50, memory locked).

Ends with one `RESULT name=value` line per figure.
"""

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from rosgraph_msgs.msg import Clock

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
from efgcl_testing.ros_harness import (  # noqa: E402  (the tests' process and listener helpers)
    Proc,
    RosTestNode,
    next_domain,
)

RESULTS = {}


def clock_rate(rtf, seconds=5.0):
    domain = next_domain()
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


def policy_run(executor: str, policy: Path, lockstep: bool, realtime: bool = False) -> dict:
    """One motion: bridge + policy node; the policy's last /diagnostics in HOLD. ``realtime``: the policy
    node's real-time settings on, as robot.launch.xml sets them (SCHED_FIFO 50, memory locked)."""
    domain = next_domain()
    params = {"policy": str(policy), "auto_start": True, "command": 0.25, "executor": executor}
    if realtime:
        params.update(thread_priority=50, lock_memory=True)
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"lockstep": lockstep})
    if lockstep:
        params.update(tick_on_sensors=True, sensor_reliable=True, sensor_watchdog_timeout=5.0)
    node = Proc("efgcl_policy_node", "policy_node", domain, params)
    listener = RosTestNode(domain, "efgcl_bench")
    diag = listener.policy_diagnostics()
    listener.spin_until(
        lambda: diag.get("state") == "HOLD" and "period_ms_p50" in diag, 120, "the policy node to finish its motion"
    )
    for proc in (node, bridge):
        proc.stop()
    listener.close()
    return diag


def main():
    from efgcl_tools import processes

    processes.exit_on_sigterm()  # a timeout's SIGTERM stops the nodes this benchmark started
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--motions", type=int, default=3, help="motions (100 RUNNING ticks each) per variant")
    parser.add_argument(
        "--realtime", action="store_true", help="the policy node's real-time settings on, as a robot would run it"
    )
    parser.add_argument("--lockstep-only", action="store_true", help="the lockstep variants only")
    args = parser.parse_args()
    keys = ("obs_to_command_ms", "compute_ms", "period_ms")
    variants = [
        (executor, fmt, lockstep)
        for lockstep in ((True,) if args.lockstep_only else (False, True))
        for fmt in ("pt", "onnx")
        for executor in ("single", "events")
    ]
    figures = {v: {k: [] for k in keys} for v in variants}
    for motion in range(args.motions):  # interleaved, so that a noisy minute spreads over all variants
        for executor, fmt, lockstep in variants:
            d = policy_run(executor, ROOT / "policies" / f"jump_student.{fmt}", lockstep, args.realtime)
            for k in keys:
                # p50/p99/max of one motion's 100 ticks; across motions the p99s' median and the max's max
                figures[(executor, fmt, lockstep)][k].append(
                    (float(d[k + "_p50"]), float(d[k + "_p99"]), float(d[k + "_max"]))
                )
    settings = "real-time settings on" if args.realtime else "no real-time settings"
    print(f"policy node in RUNNING ({args.motions} motions x 100 ticks per variant, {settings}; p50 / p99 / max in ms)")
    for (executor, fmt, lockstep), per_key in figures.items():
        mode = "lockstep" if lockstep else "timer"
        parts = []
        for k, runs in per_key.items():
            a = np.asarray(runs)
            p50, p99, mx = float(np.median(a[:, 0])), float(np.median(a[:, 1])), float(a[:, 2].max())
            parts.append(f"{k} {p50:.3f} / {p99:.3f} / {mx:.3f}")
            name = f"policy_{mode}_{executor}_{fmt}_{k[:-3]}"
            RESULTS[name + "_p50_ms"], RESULTS[name + "_p99_ms"], RESULTS[name + "_max_ms"] = p50, p99, mx
        print(f"  {mode:8s} {executor:6s} {fmt:4s}  " + "   ".join(parts))
    rtf, hz = clock_rate(1.0)
    print(f"sim bridge at 1 kHz physics, real_time_factor 1: real-time factor {rtf:.3f}, {hz:.0f} /clock msgs/s")
    fast, hz = clock_rate(0.0)
    print(f"sim bridge flat out (real_time_factor 0): {fast:.2f}x real time, {hz:.0f} /clock msgs/s")
    RESULTS["bridge_paced_real_time_factor"], RESULTS["bridge_free_running_x_real_time"] = rtf, fast
    for name, value in RESULTS.items():
        print(f"RESULT {name}={value:.4g}")


if __name__ == "__main__":
    sys.exit(main())
