"""The full ROS 2 demo: sim bridge + policy node + MCAP recorder, each its own
process (started the way `ros2 run` starts them), running a committed student.

    ros2 run efgcl_policy_node demo --task jump --command 0.25

Waits for the policy to finish its motion (state HOLD), stops the recorder,
reads the recording back with mcap's reader and prints apex height vs target
and whether the robot landed upright (from the simulator's ground truth).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ament_index_python.packages import get_package_prefix

POLICIES = {"jump": "jump_student.pt", "backflip": "backflip_student.pt", "lateral_flip": "lateral_flip_student.pt"}


def ros2_run(package: str, executable: str, args, env, log):
    """Start <prefix>/lib/<package>/<executable>, as `ros2 run` resolves it."""
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    return subprocess.Popen([str(path)] + list(args), env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def wait_for_state(domain: int, wanted: str, timeout: float, procs) -> list:
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    ctx = rclpy.Context()
    ctx.init(domain_id=domain)
    node = rclpy.create_node("efgcl_demo", context=ctx)
    seen = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, "/policy/state", lambda m: seen.append(m.data), qos)
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and (not seen or seen[-1] not in (wanted, "FAULT")):
            ex.spin_once(timeout_sec=0.05)
            if any(p.poll() is not None for p in procs):
                break
    finally:
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    return seen


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump", choices=sorted(POLICIES))
    parser.add_argument("--command", type=float, default=None, help="target height (m) / angle (rad)")
    parser.add_argument("--policy", default=None, help="student artifact (default policies/<task>_student.pt)")
    parser.add_argument("--bag", default=None, help="recording (default bags/demo_<task>.mcap)")
    parser.add_argument("--gap", action="store_true", help="turn the bridge's reality-gap parameters on")
    parser.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "17")))
    parser.add_argument("--timeout", type=float, default=90.0)
    parser.add_argument("--sensor-timeout-periods", type=float, default=2.0,
                        help="the policy node's stale-sensor limit in control periods (tests on a loaded machine raise it)")
    args = parser.parse_args(argv)
    root = Path(os.environ.get("EFGCL_ROOT", Path.cwd()))
    policy = Path(args.policy or root / "policies" / POLICIES[args.task])
    if not policy.exists():
        print(f"no student for {args.task} at {policy}: distil one first (efgcl_train distill)")
        return 2
    from .artifact import load_artifact

    iface = load_artifact(str(policy)).interface
    command = args.command if args.command is not None else sum(iface.command_range) / 2
    bag = Path(args.bag or root / "bags" / f"demo_{args.task}.mcap")
    bag.parent.mkdir(parents=True, exist_ok=True)
    logs = root / "out" / "demo_logs" / bag.stem
    logs.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    params = root / "config" / "nodes"
    bridge_args = ["--ros-args", "--params-file", str(params / "sim_bridge.yaml")]
    if args.gap:
        bridge_args += ["--params-file", str(params / "sim_bridge_gap.yaml")]
    procs = {}
    try:
        procs["recorder"] = ros2_run("efgcl_policy_node", "mcap_recorder", ["--ros-args", "-p", f"output:={bag}"], env,
                                     open(logs / "recorder.log", "w"))
        procs["sim_bridge"] = ros2_run("efgcl_sim_bridge", "sim_bridge", bridge_args, env,
                                       open(logs / "sim_bridge.log", "w"))
        procs["policy_node"] = ros2_run(
            "efgcl_policy_node", "policy_node",
            ["--ros-args", "--params-file", str(params / "policy_node.yaml"), "-p", f"policy:={policy}",
             "-p", f"command:={command}", "-p", "auto_start:=true",
             "-p", f"sensor_timeout_periods:={args.sensor_timeout_periods}"]
            # a flip turns the base over: no tilt limit while the motion runs
            + ([] if args.task == "jump" else ["-p", "max_tilt_running:=0.0"]),
            env, open(logs / "policy_node.log", "w"))
        print(f"[demo] {args.task}, command {command:.4g}, policy {policy}, recording {bag} (logs in {logs})")
        seen = wait_for_state(args.domain, "HOLD", args.timeout, list(procs.values()))
        print(f"[demo] policy states: {' -> '.join(dict.fromkeys(seen))}")
        time.sleep(1.0)  # record the landing's aftermath on the driver clock's next second
    finally:
        for name in ("policy_node", "sim_bridge", "recorder"):
            p = procs.get(name)
            if p and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
    if not seen or seen[-1] != "HOLD":
        print(f"[demo] the motion did not complete (last state {seen[-1] if seen else None}); see {logs}")
        return 1
    from .analysis import flip_metrics, jump_metrics, load_run

    run = load_run(str(bag))
    if args.task == "jump":
        m = jump_metrics(run, command, iface.episode_length_s)
        what = f"apex {m['apex_m']:.3f} m vs target {command:.3f} m (error {m['apex_error_m']:+.3f} m)"
    else:
        m = flip_metrics(run, "pitch" if args.task == "backflip" else "roll", command, iface.episode_length_s)
        what = f"rotation {m['rotation_rad']:.2f} rad vs target {command:.2f} rad (error {m['rotation_error_rad']:+.2f})"
    print(f"[demo] {what}, landing height error {m['landing_height_error_m']:+.3f} m, "
          f"{'landed upright' if m['landed_upright'] else 'did NOT land upright'} "
          f"(tilt {m['tilt_at_end_rad']:.2f} rad): {'SUCCESS' if m['success'] else 'FAILURE'}")
    (bag.with_suffix(".json")).write_text(json.dumps(m, indent=2))
    return 0 if m["success"] else 1


if __name__ == "__main__":
    sys.exit(main())
