"""State in a student's artifact what a driver must give it, from transfer campaigns on the simulated drivers.

    ros2 run efgcl_tools driver_requirements --policy policies/backflip_student.pt [policies/backflip_student.onnx] \
        --campaigns 'results/campaign/engines/*/summary.json' [--min-success 0.9] [--dry-run]

The minimum PD loop rate is the lowest rate at which every campaign of this student with the plain gap file
(no --gap-set), on any engine, at that rate or faster, reached --min-success; a rate no campaign measured is
never stated. The artifact's ``conventions.driver_requirements`` gets that rate, the campaigns behind it,
and the actuator campaigns (those with --gap-set) with their outcome. The policy node and driver_conformance
then refuse a slower driver by it (efgcl_interface.gains.required_pd_rate) instead of by the training step.
Only the metadata entry is rewritten (efgcl_interface.artifact.edit_metadata, into a new file that then
replaces the old one); the weights are kept byte for byte.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
from pathlib import Path
from typing import Dict

from efgcl_interface.artifact import ArtifactError, edit_metadata, load_artifact


def campaign_entry(path: str, summary: Dict, min_success: float) -> Dict:
    return {
        "driver": summary.get("driver", "mujoco"),
        "pd_rate_hz": float(summary.get("pd_rate_hz", 1000.0)),
        "gaps": Path(summary["gaps"]).name,
        "gap_set": list(summary.get("gap_set", [])),
        "trials": summary["trials"],
        "successes": summary["successes"],
        "success_rate": summary["success_rate"],
        "ci95": summary["ci95"],
        "meets": summary["success_rate"] >= min_success,
        "summary": path,
    }


def requirements(task: str, summaries: Dict[str, Dict], min_success: float) -> Dict:
    """conventions.driver_requirements for a task's student from its campaign summaries (path -> summary)."""
    entries = [campaign_entry(p, s, min_success) for p, s in sorted(summaries.items()) if s["task"] == task]
    plain = [e for e in entries if not e["gap_set"]]
    if not plain:
        raise ValueError(f"no campaign of the {task} student without --gap-set among the summaries")
    gap_files = sorted({e["gaps"] for e in plain})
    if len(gap_files) != 1:
        raise ValueError(f"the {task} campaigns use several gap files {gap_files}: give the campaigns of one")
    rates = sorted({e["pd_rate_hz"] for e in plain})
    passing = [r for r in rates if all(e["meets"] for e in plain if e["pd_rate_hz"] >= r)]
    if not passing:
        raise ValueError(f"no PD rate at which every {task} campaign at that rate or faster reached {min_success:g}")
    return {
        "min_pd_rate_hz": passing[0],
        "min_success": min_success,
        "gaps": gap_files[0],
        "campaigns": [e for e in plain],
        "actuator_campaigns": [e for e in entries if e["gap_set"]],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="driver_requirements", description=__doc__.splitlines()[0])
    parser.add_argument("--policy", nargs="+", required=True, help="the student's files (.pt and its .onnx twin)")
    parser.add_argument("--campaigns", required=True, help="glob of campaign summary.json files")
    parser.add_argument("--min-success", type=float, default=0.9)
    parser.add_argument("--dry-run", action="store_true", help="print the requirements, write nothing")
    args = parser.parse_args(argv)
    try:
        if not 0.0 < args.min_success <= 1.0:
            raise ValueError(f"--min-success {args.min_success}: a success rate in (0, 1]")
        tasks = {load_artifact(p).interface.task for p in args.policy}
        if len(tasks) != 1:
            raise ValueError(f"--policy: files of several tasks {sorted(tasks)}")
        paths = sorted(glob.glob(args.campaigns))
        if not paths:
            raise ValueError(f"--campaigns {args.campaigns!r}: no file matches")
        summaries = {p: json.loads(Path(p).read_text()) for p in paths}
        stated = requirements(tasks.pop(), summaries, args.min_success)
    except (ValueError, OSError, KeyError, ArtifactError) as exc:
        print(f"driver_requirements: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({k: v for k, v in stated.items() if "campaigns" not in k}))
    for e in stated["campaigns"] + stated["actuator_campaigns"]:
        print(
            f"  {e['driver']:6s} {e['pd_rate_hz']:6g} Hz {' '.join(e['gap_set']) or '-':36s} "
            f"{e['successes']}/{e['trials']} {'meets' if e['meets'] else 'below'}"
        )
    if args.dry_run:
        return 0

    def edit(metadata: Dict) -> Dict:
        metadata["conventions"]["driver_requirements"] = stated
        return metadata

    for path in args.policy:
        p = Path(path)
        tmp = p.with_name(f".{p.stem}.requirements{p.suffix}")  # the same suffix: the same format
        edit_metadata(p, tmp, edit)
        load_artifact(str(tmp))  # the rewritten file loads and validates before it replaces the old one
        os.replace(tmp, p)
        print(f"wrote conventions.driver_requirements into {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
