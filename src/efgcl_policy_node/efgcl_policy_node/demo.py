"""The full ROS 2 demo: sim bridge + policy node + MCAP recorder, each its own
process (started the way `ros2 run` starts them), running a committed student.

    ros2 run efgcl_policy_node demo --task jump --command 0.25
    ros2 run efgcl_policy_node demo --task backflip --paced --gap

Lockstep by default: the bridge steps one control period only once the
policy's command for that tick has arrived, so a run depends on the student,
the gap and the seed, not on the machine's load (`--paced`: the bridge follows
the wall clock instead, as a real robot does). Waits for the policy to finish
its motion (state HOLD) and half a second of simulated time more, stops the
recorder, reads the recording back and judges the motion with the student's
own success test (from the simulator's ground truth).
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
from typing import Dict, List, Optional

from ament_index_python.packages import get_package_prefix

TASKS = ("jump", "backflip", "lateral_flip")
LOCKSTEP_WATCHDOG_S = 5.0  # wall s without a control tick before the policy node faults, in lockstep


def student_path(root: Path, task: str) -> Path:
    """Where a task's committed student lives."""
    return root / "policies" / f"{task}_student.pt"


def ros2_run(package: str, executable: str, args, env, log):
    """Start <prefix>/lib/<package>/<executable>, as `ros2 run` resolves it."""
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    return subprocess.Popen(
        [str(path)] + list(args), env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )


def ros_env(domain: int) -> Dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")


def namespace_args(namespace: str) -> List[str]:
    """ROS arguments that put a node under a namespace; /clock and /diagnostics follow it, so robots in
    one ROS domain do not share a clock or a diagnostics stream."""
    if not namespace:
        return []
    return ["-r", f"__ns:=/{namespace.strip('/')}", "-r", "/clock:=clock", "-r", "/diagnostics:=diagnostics"]


def bridge_args(
    params_dir: Path, gap_files: List[Path], lockstep: bool, extra: Optional[Dict] = None, namespace: str = ""
) -> List[str]:
    args = ["--ros-args", *namespace_args(namespace), "--params-file", str(params_dir / "sim_bridge.yaml")]
    for f in gap_files:
        args += ["--params-file", str(f)]
    args += ["-p", f"lockstep:={str(lockstep).lower()}"]
    for key, value in (extra or {}).items():
        args += ["-p", f"{key}:={value}"]
    return args


def policy_args(
    params_dir: Path,
    policy: Path,
    command: float,
    lockstep: bool,
    rotation_task: bool,
    sensor_timeout_periods: float,
    auto_start: bool = True,
    namespace: str = "",
) -> List[str]:
    args = [
        "--ros-args",
        *namespace_args(namespace),
        "--params-file",
        str(params_dir / "policy_node.yaml"),
        "-p",
        f"policy:={policy}",
        "-p",
        f"command:={command}",
        "-p",
        f"auto_start:={str(auto_start).lower()}",
        "-p",
        f"sensor_timeout_periods:={sensor_timeout_periods}",
    ]
    if lockstep:  # the node ticks on the driver's stamps; the wall-clock watchdog only catches a dead driver
        args += [
            "-p",
            "tick_on_sensors:=true",
            "-p",
            "sensor_reliable:=true",
            "-p",
            f"sensor_watchdog_timeout:={LOCKSTEP_WATCHDOG_S}",
        ]
    if rotation_task:  # a flip turns the base over: no tilt limit while the motion runs
        args += ["-p", "max_tilt_running:=0.0"]
    return args


class GraphWatcher:
    """A node of the launcher's own: follows /policy/state and /clock."""

    def __init__(self, domain: int, namespace: str = ""):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String

        from efgcl_interface import topics
        from efgcl_interface.timebase import stamp_ns

        self.context = rclpy.Context()
        self.context.init(domain_id=domain)
        ns = "/" + namespace.strip("/") if namespace else None
        self.node = rclpy.create_node("efgcl_demo", context=self.context, namespace=ns)
        self.states: List[str] = []
        self.clock_ns = None
        self.node.create_subscription(
            String,
            topics.POLICY_STATE,
            lambda m: self.states.append(m.data),
            topics.qos_profile(topics.STATE_QOS, depth=10),
        )

        self._clock_sub = None
        clock = "clock" if namespace else topics.CLOCK  # a namespaced robot's /clock is remapped under it
        self._clock_args = (Clock, clock, topics.qos_profile(topics.DEFAULT_QOS), stamp_ns)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def watch_clock(self, on: bool) -> None:
        """Follow /clock (500 Hz: only while needed, it costs this process a share of a core)."""
        if on and self._clock_sub is None:
            msg_type, topic, qos, to_ns = self._clock_args

            def on_clock(m):
                self.clock_ns = to_ns(m.clock)

            self._clock_sub = self.node.create_subscription(msg_type, topic, on_clock, qos)
        elif not on and self._clock_sub is not None:
            self.node.destroy_subscription(self._clock_sub)
            self._clock_sub, self.clock_ns = None, None

    def wait_sim_time(self, seconds: float, timeout: float, procs=()) -> bool:
        """Let `seconds` of simulated time pass (by /clock)."""
        self.watch_clock(True)
        self.spin_until(lambda: self.clock_ns is not None, timeout, procs)
        if self.clock_ns is None:
            return False
        end = self.clock_ns + int(seconds * 1e9)
        ok = self.spin_until(lambda: self.clock_ns >= end, timeout, procs)
        self.watch_clock(False)
        return ok

    def spin_until(self, condition, timeout: float, procs=()) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.02)
            if any(p.poll() is not None for p in procs):
                return condition()
        return condition()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def stop(procs: Dict[str, subprocess.Popen], order=("policy_node", "sim_bridge", "recorder")) -> None:
    for name in order:
        p = procs.get(name)
        if p and p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump", choices=TASKS)
    parser.add_argument("--command", type=float, default=None, help="target height (m) / angle (rad)")
    parser.add_argument("--policy", default=None, help="student artifact (default policies/<task>_student.pt)")
    parser.add_argument("--bag", default=None, help="recording (default bags/demo_<task>.mcap)")
    parser.add_argument("--gap", action="store_true", help="the shipped reality gap (config/nodes/sim_bridge_gap.yaml)")
    parser.add_argument("--gap-file", action="append", default=[], help="a bridge parameter file with gap values")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--lockstep",
        dest="lockstep",
        action="store_true",
        default=True,
        help="bridge and policy in lockstep (default): the run does not depend on machine load",
    )
    mode.add_argument("--paced", dest="lockstep", action="store_false", help="the bridge follows the wall clock")
    parser.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "17")))
    parser.add_argument("--namespace", default="", help="put the whole graph under this namespace (several robots)")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument(
        "--sensor-timeout-periods",
        type=float,
        default=2.0,
        help="the policy node's stale-sensor limit in control periods",
    )
    args = parser.parse_args(argv)
    root = Path(os.environ.get("EFGCL_ROOT", Path.cwd()))
    policy = Path(args.policy) if args.policy else student_path(root, args.task)
    if not policy.exists():
        print(f"no student for {args.task} at {policy}: distil one first (efgcl_train distill)")
        return 2
    from efgcl_interface.artifact import ArtifactError, load_artifact

    try:
        iface = load_artifact(str(policy)).interface
    except ArtifactError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    test = iface.success_test()
    command = args.command if args.command is not None else sum(iface.command_range) / 2
    bag = Path(args.bag) if args.bag else root / "bags" / f"demo_{args.task}.mcap"
    bag.parent.mkdir(parents=True, exist_ok=True)
    logs = root / "out" / "demo_logs" / bag.stem
    logs.mkdir(parents=True, exist_ok=True)
    env = ros_env(args.domain)
    params = root / "config" / "nodes"
    gaps = ([params / "sim_bridge_gap.yaml"] if args.gap else []) + [Path(f) for f in args.gap_file]
    procs: Dict[str, subprocess.Popen] = {}
    watcher = GraphWatcher(args.domain, args.namespace)
    seen: List[str] = []
    try:
        procs["recorder"] = ros2_run(
            "efgcl_policy_node",
            "mcap_recorder",
            ["--ros-args", *namespace_args(args.namespace), "-p", f"output:={bag}"],
            env,
            open(logs / "recorder.log", "w"),
        )
        procs["sim_bridge"] = ros2_run(
            "efgcl_sim_bridge",
            "sim_bridge",
            bridge_args(params, gaps, args.lockstep, namespace=args.namespace),
            env,
            open(logs / "sim_bridge.log", "w"),
        )
        procs["policy_node"] = ros2_run(
            "efgcl_policy_node",
            "policy_node",
            policy_args(
                params,
                policy,
                command,
                args.lockstep,
                test.kind == "rotation",
                args.sensor_timeout_periods,
                namespace=args.namespace,
            ),
            env,
            open(logs / "policy_node.log", "w"),
        )
        print(
            f"[demo] {args.task}, command {command:.4g}, {'lockstep' if args.lockstep else 'paced'}, policy {policy}, "
            f"recording {bag} (logs in {logs})"
        )
        live = list(procs.values())
        watcher.spin_until(lambda: watcher.states and watcher.states[-1] in ("HOLD", "FAULT"), args.timeout, live)
        seen = list(watcher.states)
        print(f"[demo] policy states: {' -> '.join(dict.fromkeys(seen))}")
        if seen and seen[-1] == "HOLD":  # the landing's aftermath: half a second more of simulated time
            watcher.wait_sim_time(0.5, 30.0, live)
    finally:
        watcher.close()
        stop(procs)
    if not seen or seen[-1] != "HOLD":
        print(f"[demo] the motion did not complete (last state {seen[-1] if seen else None}); see {logs}")
        return 1
    from .analysis import RecordingError, describe_metrics, load_run, motion_metrics

    try:
        m = motion_metrics(load_run(str(bag)), test, command, iface.episode_length_s)
    except RecordingError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    print(f"[demo] {describe_metrics(m)}")
    (bag.with_suffix(".json")).write_text(json.dumps(m, indent=2))
    return 0 if m["success"] else 1


if __name__ == "__main__":
    sys.exit(main())
