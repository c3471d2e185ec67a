#!/usr/bin/env python3
"""identify's recovery check (issue 33): for each draw of a campaign run with config/identify/draws.yaml and
--record (the same seed for each task's campaign, so trial k of all has the same gap), run identify on trial k's
recordings (one per campaign given: two or three) stripped of /sim/* and compare with the drawn values. Prints a
table and RESULT lines.

    scripts/identify_recovery.py JUMP_CAMPAIGN_DIR BACKFLIP_CAMPAIGN_DIR [LATERAL_FLIP_CAMPAIGN_DIR] --out DIR
        [--trials 0,1,2,3,4]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

TOLERANCE = {  # term: (kind, tolerance) of issue 33
    "motor_strength": ("rel", 0.03),
    "command_latency": ("abs", 0.002),
    "rotor_inertia_scale": ("rel", 0.15),
    "joint_friction_scale": ("rel", 0.25),
    "motor_no_load_speed": ("rel", 0.10),
    "total_mass_kg": ("rel", 0.03),
}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("campaigns", nargs="+", help="campaign folders run with the same seed and gap file")
    ap.add_argument("--out", required=True)
    ap.add_argument("--trials", default="0,1,2,3,4")
    args = ap.parse_args()
    if not 2 <= len(args.campaigns) <= 3:
        ap.error("two or three campaign folders (issue 33: at most 3 recordings a draw)")
    from efgcl_recording.mcap_io import copy_recording, without_sim
    from kleiyn_description import robot

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, within, covered, total = [], 0, 0, 0
    walls = []
    for k in (int(t) for t in args.trials.split(",")):
        gaps = [json.loads((Path(d) / "summary.json").read_text())["records"][k]["gap"] for d in args.campaigns]
        gap = gaps[0]
        assert all(g == gap for g in gaps), f"trial {k}: the campaigns drew different gaps"
        truth = {n: gap[n] for n in TOLERANCE if n in gap}
        truth["total_mass_kg"] = robot.TOTAL_MASS * gap["mass_scale"] + gap.get("payload_mass", 0.0)
        bags = []
        for d in args.campaigns:
            dst = out / f"draw{k}_{Path(d).name}.mcap"
            copy_recording(str(Path(d) / "bags" / f"trial_{k:03d}.mcap"), str(dst), without_sim)
            bags.append(str(dst))
        res_dir = out / f"draw{k}"
        cmd = [sys.executable, "-m", "efgcl_tools.identify", *bags, "--out", str(res_dir), "--force"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode:
            print(proc.stdout[-2000:], proc.stderr[-2000:])
            return 1
        res = json.loads((res_dir / "identified.json").read_text())
        walls.append(res["wall_s"])
        found = dict(res["terms"])
        if res.get("total_mass_kg"):
            found["total_mass_kg"] = res["total_mass_kg"]
        for name, (kind, tol) in TOLERANCE.items():
            t = truth[name]
            f = found.get(name)
            if f is None:
                rows.append((k, name, t, None, None, None, False, False))
                total += 1
                continue
            err = f["value"] - t
            ok = abs(err) <= (tol if kind == "abs" else tol * abs(t))
            cov = f["low"] <= t <= f["high"]
            within += ok
            covered += cov
            total += 1
            rows.append((k, name, t, f["value"], f["low"], f["high"], ok, cov))
    print("| draw | term | true | identified | 95 % low | 95 % high | within tolerance | interval covers |")
    print("|---|---|---|---|---|---|---|---|")
    for k, name, t, v, lo, hi, ok, cov in rows:
        if v is None:
            print(f"| {k} | {name} | {t:.4g} | not identified | | | no | no |")
        else:
            print(
                f"| {k} | {name} | {t:.4g} | {v:.4g} | {lo:.4g} | {hi:.4g} | {'yes' if ok else 'NO'} | {'yes' if cov else 'no'} |"
            )
    print(f"RESULT identify_within_tolerance={within}/{total}")
    print(f"RESULT identify_interval_coverage={covered}/{total}")
    print(f"RESULT identify_wall_s_max={max(walls):.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
