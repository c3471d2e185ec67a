"""Lockstep speed of this checkout against another one, side by side (printed, never asserted): `demo` of each
committed student with the estimator (bridge + estimator + policy node + recorder, separate processes,
lockstep, sensors at 500 Hz), alternating between the two checkouts' installs round by round, so that both
see the same machine; the real-time factor of each is read from its recording (recorded_rtf). Each pair of runs is also held to the same recorded data (scripts/same_bags.py: every
message of every topic, decoded, floats exactly, over the messages both hold) and to the same verdicts.

    python benchmarks/lockstep_against.py OTHER_CHECKOUT [--rounds 2] [--tasks jump backflip lateral_flip]
        [--other-flags "--estimator"]

--other-flags: the other checkout's demo flags (default the same as this one's, --estimator). For issue 32's "as
fast as before the estimator": a checkout from before it (406d5ed^) with --other-flags "" (its demo: bridge,
policy node, recorder, TF, sensors at the control rate); the data then differ, and are not compared.

OTHER_CHECKOUT: a checkout with its own `bash scripts/setup.sh` done (e.g. `git worktree add ../base REV`).
Ends with RESULT lines: each side's median real-time factor, their ratio (this / other), and each node's
median CPU seconds a run (user + system, start-up included, from /proc).
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


NODES = ("sim_bridge", "policy_node", "state_estimator", "mcap_recorder")
NODE_CMD = re.compile(r"lib/efgcl_[a-z_]+/(" + "|".join(NODES) + ")\x00")
TICKS = os.sysconf("SC_CLK_TCK")


def node_cpu_seconds(seen: dict) -> None:
    """Into ``seen`` {(node, pid): CPU s (user + system)}, each graph node process running now (/proc)."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            m = NODE_CMD.search(Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace"))
            if m:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                seen[(m.group(1), pid)] = (int(fields[11]) + int(fields[12])) / TICKS
        except OSError:  # gone meanwhile
            continue


def recorded_rtf(bag: Path) -> float:
    """The real-time factor both checkouts are measured by, from the recording: the driver time between the
    policy's first and last command (their stamps) over the wall time between their arrivals at the recorder
    (log times). Start-up and shutdown are outside it, and neither side's own report decides."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from efgcl_recording.mcap_io import bag_files

    commands = []
    for f in bag_files(str(bag)):
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, _, message, msg in reader.iter_decoded_messages(topics=["/joint_commands"]):
                commands.append((message.log_time, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))
    commands.sort()
    (wall0, sim0), (wall1, sim1) = commands[0], commands[-1]
    return (sim1 - sim0) / (wall1 - wall0)


def run(checkout: Path, task: str, bag: Path, domain: int, flags: str = "--estimator"):
    """One demo from ``checkout``'s install (its env.sh): its real-time factor (recorded_rtf), the demo's verdict
    lines (ground truth, onboard estimate) and each node's CPU seconds (start-up included; /proc, sampled every
    0.1 s, so the last 0.1 s of each may be missed)."""
    cmd = (
        f". ./env.sh && export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST && exec install/efgcl_tools/lib/efgcl_tools/demo "
        f"--task {task} {flags} --bag {bag} --force --domain {domain}"
    )
    proc = subprocess.Popen(
        ["bash", "-c", cmd], cwd=checkout, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    seen = {}
    try:
        while proc.poll() is None:
            node_cpu_seconds(seen)
            time.sleep(0.1)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(30)
    if proc.returncode != 0:
        raise SystemExit(f"{checkout}: demo {task} failed (exit {proc.returncode}): {stderr[-500:]}")
    verdicts = [line for line in stdout.splitlines() if line.startswith(("[demo] ground truth", "[demo] onboard"))]
    cpu = {n: sum(v for (node, _), v in seen.items() if node == n) for n in NODES}
    return recorded_rtf(bag), verdicts, cpu


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("other", type=Path)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--tasks", nargs="+", default=["jump", "backflip", "lateral_flip"])
    ap.add_argument("--domain", type=int, default=150)
    ap.add_argument("--other-flags", default="--estimator", help="the other checkout's demo flags")
    args = ap.parse_args()
    other = args.other.resolve()
    if not (other / "install" / "efgcl_tools").is_dir() or args.rounds < 1:
        print(f"lockstep_against: {other} has no install (run its scripts/setup.sh) or --rounds < 1", file=sys.stderr)
        return 2
    out = ROOT / "out" / "bench" / "against"
    out.mkdir(parents=True, exist_ok=True)
    rates = {"this": [], "other": []}
    cpus = {"this": {}, "other": {}}
    differing = other_verdicts = 0
    for r in range(args.rounds):
        for task in args.tasks:
            bags, verdicts = {}, {}
            # alternate which goes first, so neither always runs on the warmer machine
            order = (("this", ROOT), ("other", other)) if r % 2 == 0 else (("other", other), ("this", ROOT))
            for side, checkout in order:
                bags[side] = out / f"{side}_{task}_{r}.mcap"
                flags = args.other_flags if side == "other" else "--estimator"
                rate, verdicts[side], cpu = run(checkout, task, bags[side], args.domain + (side == "other"), flags)
                rates[side].append(rate)
                for n, v in cpu.items():
                    cpus[side].setdefault(n, []).append(v)
                split = ", ".join(f"{n} {v:.2f}" for n, v in cpu.items())
                print(f"round {r} {task} {side}: {rate:.2f}x real time; CPU s {split}", flush=True)
            if args.other_flags != "--estimator":  # different graphs: different data, nothing to compare
                continue
            same = subprocess.run(
                [sys.executable, str(ROOT / "scripts" / "same_bags.py"), str(bags["this"]), str(bags["other"])],
                capture_output=True,
                text=True,
                env=os.environ,
            )
            differing += same.returncode != 0
            other_verdicts += verdicts["this"] != verdicts["other"]
            print(f"round {r} {task}: {same.stdout.strip().splitlines()[-3]}", flush=True)
            print(f"round {r} {task}: verdicts {'the same' if verdicts['this'] == verdicts['other'] else 'DIFFER'}:")
            print("  " + "\n  ".join(verdicts["this"]), flush=True)
    this, base = statistics.median(rates["this"]), statistics.median(rates["other"])
    print(f"RESULT lockstep_rtf_this={this:.2f}")
    print(f"RESULT lockstep_rtf_other={base:.2f}")
    print(f"RESULT lockstep_rtf_ratio={this / base:.2f}")
    for n in NODES:
        for side in ("this", "other"):
            print(f"RESULT cpu_s_{n}_{side}={statistics.median(cpus[side][n]):.2f}")
    if args.other_flags == "--estimator":
        print(f"RESULT runs_with_different_data={differing}")
        print(f"RESULT runs_with_different_verdicts={other_verdicts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
