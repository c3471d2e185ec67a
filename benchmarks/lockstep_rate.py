"""Lockstep speed (printed, never asserted): each committed student through `demo` (bridge + policy node +
recorder as separate processes, lockstep), the bridge's own real-time factor from the policy's first
command to the end, and the run's verdict; then bridge + policy alone (sim.launch.xml with record:=false),
the pair the lockstep speed is made of.

    python benchmarks/lockstep_rate.py            # ends with RESULT lines, one figure each
"""

import os
import re
from pathlib import Path

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
from efgcl_testing.ros_harness import next_domain, run_demo  # noqa: E402

from efgcl_interface.command import DEFAULT_DRIVER_NODE  # noqa: E402


def main() -> int:
    from efgcl_tools import processes

    processes.exit_on_sigterm()  # a timeout's SIGTERM stops the nodes this benchmark started
    results, without = {}, {}
    # the graph with the onboard estimator (the default) and without it, side by side in one run, alternating
    for task in ("jump", "backflip", "lateral_flip"):
        for estimator in (False, True):
            bag = ROOT / "out" / "bench" / f"lockstep_{task}{'' if estimator else '_no_estimator'}.mcap"
            bag.parent.mkdir(parents=True, exist_ok=True)
            extra = ("--estimator",) if estimator else ()
            proc = run_demo(bag, task, "--force", *extra)  # the benchmark's own output, replaced each run
            log = (ROOT / "out" / "demo_logs" / bag.stem / f"{DEFAULT_DRIVER_NODE}.log").read_text()
            m = re.search(r"lockstep ended at ([0-9.]+) s simulated, (\d+) missed ticks, .*?([0-9.]+)x real time", log)
            verdict = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-300:]
            print(
                f"{task} ({'with' if estimator else 'without'} the estimator): {m.group(1)} s simulated, "
                f"{m.group(2)} missed ticks, {m.group(3)}x real time; {verdict}"
            )
            (results if estimator else without)[task] = float(m.group(3))
    alone = bridge_and_policy_alone("backflip")
    print(f"backflip, bridge + policy without a recorder: {alone:.2f}x real time")
    for task, rate in results.items():
        print(f"RESULT lockstep_real_time_factor_{task}={rate:.2f}")
        print(f"RESULT lockstep_real_time_factor_{task}_no_estimator={without[task]:.2f}")
    print(f"RESULT lockstep_real_time_factor_min={min(results.values()):.2f}")
    print(f"RESULT lockstep_real_time_factor_min_no_estimator={min(without.values()):.2f}")
    print(f"RESULT lockstep_real_time_factor_no_recorder_backflip={alone:.2f}")
    return 0


def bridge_and_policy_alone(task: str) -> float:
    from efgcl_interface.artifact import load_artifact
    from efgcl_tools import graph

    share = graph.share_dir()
    policy = graph.student_path(share, task)
    iface = load_artifact(str(policy)).interface
    domain = next_domain()
    logs = ROOT / "out" / "bench" / "alone"
    logs.mkdir(parents=True, exist_ok=True)
    args = graph.launch_arguments(task, policy, sum(iface.command_range) / 2, True, record=False)
    procs = graph.start_graph(share / "launch" / "sim.launch.xml", args, graph.ros_env(domain), logs)
    watcher = graph.GraphWatcher(domain)
    try:
        watcher.spin_until(
            lambda: watcher.states and watcher.states[-1] in ("HOLD", "FAULT"), 120, list(procs.values())
        )
    finally:
        watcher.close()
        graph.stop(procs)
    log = (logs / f"{DEFAULT_DRIVER_NODE}.log").read_text()
    return float(re.search(r"([0-9.]+)x real time", log).group(1))


if __name__ == "__main__":
    raise SystemExit(main())
