"""The full ROS 2 demo: sim bridge + policy node + MCAP recorder, each its own
process (started the way `ros2 run` starts them), running a committed student.

    ros2 run efgcl_tools demo --task jump --command 0.25
    ros2 run efgcl_tools demo --task backflip --paced --gap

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
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

from efgcl_interface.command import PHYSICS_RATE_HZ
from efgcl_policy_node.controller import State

from . import processes
from .graph import (
    DRIVERS,
    MOTIONS,
    GraphWatcher,
    check_pd_rate,
    launch_arguments,
    ros_env,
    share_dir,
    start_graph,
    stop,
    student_path,
)


# SIGTERM (a timeout, a kill) ends like SIGINT: the graph's processes are stopped, none is orphaned on the domain
@processes.sigterm_ends_with_its_code
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump", choices=MOTIONS)
    parser.add_argument("--command", type=float, default=None, help="target height (m) / angle (rad)")
    parser.add_argument(
        "--policy",
        default=None,
        help="student artifact (default policies/<task>_student.pt; the excitation: policies/excitation.pt)",
    )
    parser.add_argument("--bag", default=None, help="recording (default bags/demo_<task>.mcap, replaced each run)")
    parser.add_argument("--force", action="store_true", help="replace an existing --bag")
    parser.add_argument("--gap", action="store_true", help="the shipped reality gap (config/nodes/driver_gap.yaml)")
    parser.add_argument("--gap-file", default=None, help="a bridge parameter file with gap values (instead of --gap)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--lockstep",
        dest="lockstep",
        action="store_true",
        default=True,
        help="bridge and policy in lockstep (default): the run does not depend on machine load",
    )
    mode.add_argument("--paced", dest="lockstep", action="store_false", help="the bridge follows the wall clock")
    parser.add_argument("--driver", default="mujoco", choices=DRIVERS, help="the simulated driver's engine")
    parser.add_argument("--estimator", action="store_true", help="the onboard state estimator node in the graph")
    parser.add_argument(
        "--sensors-between-ticks",
        action="store_true",
        help="lockstep: the driver's sensors at every publish period (the estimate's rate), not only at the ticks",
    )
    parser.add_argument("--pd-rate", type=float, default=PHYSICS_RATE_HZ, help="Hz of the driver's PD loop")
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
    from efgcl_interface.topics import check_namespace

    try:  # before anything starts
        args.namespace = check_namespace(args.namespace)
        if not 0 <= args.domain <= 232:
            raise ValueError(f"--domain {args.domain}: a ROS domain id in [0, 232]")
        if not (math.isfinite(args.timeout) and args.timeout > 0):
            raise ValueError(f"--timeout {args.timeout}: a positive number of seconds")
        check_pd_rate(args.pd_rate)
    except ValueError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    root = Path(os.environ.get("EFGCL_ROOT", Path.cwd()))
    share = share_dir()
    policy = Path(args.policy) if args.policy else student_path(share, args.task)
    if not policy.exists():
        print(f"no student for {args.task} at {policy}: distil one first (efgcl_train distill)")
        return 2
    from efgcl_interface.artifact import ArtifactError, load_artifact
    from efgcl_interface.outputs import OutputRefused, check_output

    try:
        iface = load_artifact(str(policy)).interface
    except ArtifactError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    test = iface.success_test()
    command = args.command if args.command is not None else sum(iface.command_range) / 2
    lo, hi = iface.command_range
    if not (math.isfinite(command) and lo <= command <= hi):
        print(f"demo: --command {command:g}: outside the student's trained range [{lo:g}, {hi:g}]", file=sys.stderr)
        return 2
    bag = Path(args.bag) if args.bag else root / "bags" / f"demo_{args.task}.mcap"
    overwrite = args.force or not args.bag  # the default bag is the demo's own scratch file, replaced each run
    try:  # before anything starts: the recorder would refuse it inside the graph, and the bridge wait for it
        check_output(bag, [policy], overwrite)
        check_output(bag.with_suffix(".json"), [policy], overwrite)
    except OutputRefused as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    bag.parent.mkdir(parents=True, exist_ok=True)
    logs = root / "out" / "demo_logs" / bag.stem
    logs.mkdir(parents=True, exist_ok=True)
    env = ros_env(args.domain)
    gap = (
        Path(args.gap_file) if args.gap_file else (share / "config" / "nodes" / "driver_gap.yaml" if args.gap else None)
    )
    launch = share / "launch" / "sim.launch.xml"
    arguments = launch_arguments(
        args.task,
        policy,
        command,
        args.lockstep,
        gap,
        args.namespace,
        True,
        bag.resolve(),
        args.sensor_timeout_periods,
        overwrite,
        realtime=not args.lockstep,
        driver=args.driver,
        pd_rate=args.pd_rate,
        estimator=args.estimator,
        sensors_between_ticks=args.estimator or args.sensors_between_ticks,
    )
    procs: Dict[str, subprocess.Popen] = {}
    watcher = GraphWatcher(args.domain, args.namespace)
    seen: List[str] = []
    try:
        procs = start_graph(launch, arguments, env, logs)
        print(
            f"[demo] {args.task}, command {command:.4g}, {'lockstep' if args.lockstep else 'paced'}, policy {policy}, "
            f"recording {bag} (logs in {logs})"
        )
        live = list(procs.values())
        watcher.spin_until(
            lambda: watcher.states and watcher.states[-1] in (State.HOLD, State.FAULT), args.timeout, live
        )
        seen = list(watcher.states)
        print(f"[demo] policy states: {' -> '.join(dict.fromkeys(seen))}")
        if seen and seen[-1] == State.HOLD:  # the landing's aftermath: half a second more of simulated time
            watcher.wait_sim_time(0.5, 30.0, live)
            if args.estimator and not watcher.wait_for_estimate(60.0, live):
                print("[demo] the state estimator did not catch up with the driver within 60 s")
    finally:
        watcher.close()
        stop(procs)
        processes.stop_all()
    if not seen or seen[-1] != State.HOLD:
        print(f"[demo] the motion did not complete (last state {seen[-1] if seen else None}); see {logs}")
        # the reason, here: the logs folder is the next run's too
        log = logs / "policy_node.log"
        faults = [x for x in log.read_text(errors="replace").splitlines() if "FAULT" in x] if log.exists() else []
        if faults:
            print(f"[demo] policy node: {faults[-1][-400:]}")
        return 1
    from .analysis import RecordingError, describe_metrics, judge_run, load_run

    try:
        m = judge_run(load_run(str(bag)), test, command, iface.episode_length_s)
    except RecordingError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 2
    print(f"[demo] {m['source']}: {describe_metrics(m)}")
    if "estimate" in m and m["source"] != "onboard estimate":
        agree = "the same verdict" if m.get("verdicts_agree") else "a DIFFERENT verdict"
        print(f"[demo] onboard estimate: {describe_metrics(m['estimate'])} ({agree})")
    (bag.with_suffix(".json")).write_text(json.dumps(m, indent=2))
    return 0 if m["success"] else 1


if __name__ == "__main__":
    sys.exit(main())
