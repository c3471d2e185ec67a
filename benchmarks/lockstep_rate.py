"""Lockstep speed (printed, never asserted): each committed student through `demo` (bridge + policy node +
recorder as separate processes, lockstep), the bridge's own real-time factor from the policy's first
command to the end, and the run's verdict.

    python benchmarks/lockstep_rate.py            # ends with RESULT lines, one figure each
"""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(ROOT / "tests"))
from ros_harness import executable, next_domain  # noqa: E402


def main() -> int:
    results = {}
    for task in ("jump", "backflip", "lateral_flip"):
        bag = ROOT / "out" / "bench" / f"lockstep_{task}.mcap"
        bag.parent.mkdir(parents=True, exist_ok=True)
        proc = subprocess.run(
            [
                executable("efgcl_policy_node", "demo"),
                "--task",
                task,
                "--bag",
                str(bag),
                "--domain",
                str(next_domain()),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        log = (ROOT / "out" / "demo_logs" / bag.stem / "sim_bridge.log").read_text()
        m = re.search(r"lockstep ended at ([0-9.]+) s simulated, (\d+) missed ticks, ([0-9.]+)x real time", log)
        verdict = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-300:]
        print(f"{task}: {m.group(1)} s simulated, {m.group(2)} missed ticks, {m.group(3)}x real time; {verdict}")
        results[task] = float(m.group(3))
    for task, rate in results.items():
        print(f"RESULT lockstep_real_time_factor_{task}={rate:.2f}")
    print(f"RESULT lockstep_real_time_factor_min={min(results.values()):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
