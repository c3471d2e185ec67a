"""State in a student's artifact what a driver must give it, from transfer campaigns on the simulated drivers.

    ros2 run efgcl_tools driver_requirements --policy policies/backflip_student.pt [policies/backflip_student.onnx] \
        --campaigns 'results/campaign/engines/*/summary.json' [--min-success 0.9] [--dry-run]

The minimum PD loop rate is the lowest rate at which every campaign of this student with the plain gap file
(no --gap-set), on any engine, at that rate or faster, reached --min-success; a rate no campaign measured is
never stated. The artifact's ``conventions.driver_requirements`` gets that rate, the campaigns behind it,
and the actuator campaigns (those with --gap-set) with their outcome. The policy node and driver_conformance
then refuse a slower driver by it (efgcl_interface.gains.required_pd_rate) instead of by the training step.
Only the metadata entry is rewritten (efgcl_interface.artifact.edit_metadata, into a new file that then
replaces the old one); the weights are kept byte for byte. Every file given is rewritten, or none: each new
file is written and loaded first, then a journal names the pairs and they replace the old ones; a run killed
half way is finished by the next run. A file's mode stays, a symbolic link stays a link (its target is
rewritten), and a file with hard links is rewritten in place so that every link sees the new one.
Summaries are checked first: each a campaign's complete summary of this student (its file name, .pt or .onnx,
as the campaign ran it), with its fields of the right kinds.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import stat
import sys
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

from efgcl_interface.artifact import ArtifactError, edit_metadata, load_artifact
from efgcl_interface.command import PHYSICS_RATE_HZ

# a campaign summary's fields this tool reads: their kinds (optional ones have a default in campaign_entry)
SUMMARY_FIELDS = {
    "task": (str,),
    "policy": (str,),
    "gaps": (str,),
    "trials": (int,),
    "successes": (int,),
    "success_rate": (int, float),
    "ci95": (list,),
}
OPTIONAL_FIELDS = {"driver": (str,), "pd_rate_hz": (int, float), "gap_set": (list,), "terms_not_modelled": (list,)}
JOURNAL = ".driver_requirements.journal"


def check_summary(path: str, summary, task: str, students: Sequence[Path]) -> None:
    """One line for what makes a file no campaign summary, or one of another student of this task
    (ValueError); summaries of other tasks are only checked for their fields (a glob over all campaigns)."""
    if not isinstance(summary, dict):
        raise ValueError(f"{path}: a campaign summary is a JSON object, not a {type(summary).__name__}")
    for fields, needed in ((SUMMARY_FIELDS, True), (OPTIONAL_FIELDS, False)):
        for name, kinds in fields.items():
            if name not in summary:
                if needed:
                    raise ValueError(f"{path}: no '{name}' (not a campaign summary)")
                continue
            value = summary[name]
            if isinstance(value, bool) or not isinstance(value, kinds):
                raise ValueError(f"{path}: '{name}' is {json.dumps(value)[:40]}, not a {kinds[0].__name__}")
    if len(summary["ci95"]) != 2:
        raise ValueError(f"{path}: 'ci95' needs 2 numbers")
    if summary["task"] != task:
        return
    if summary.get("complete", True) is not True:
        raise ValueError(f"{path}: an incomplete campaign ({summary['trials']} trials of those planned)")
    stems = {p.stem for p in students}
    if Path(summary["policy"]).stem not in stems:
        raise ValueError(
            f"{path}: a campaign of {Path(summary['policy']).name}, not of {' / '.join(sorted(p.name for p in students))}"
        )
    unmodelled = {t.partition("=")[0] for t in summary.get("gap_set", [])} & set(summary.get("terms_not_modelled", []))
    if unmodelled:
        raise ValueError(f"{path}: --gap-set {sorted(unmodelled)} on a driver that does not model it")


def _commit(new: Path, old: Path) -> None:
    """``new`` replaces ``old``: renamed over it, or, where ``old`` has other hard links, copied into it."""
    if old.exists() and os.stat(old).st_nlink > 1:
        shutil.copyfile(new, old)  # the same inode: every link sees the new file
        new.unlink()
    else:
        os.replace(new, old)


def finish_interrupted(targets: Sequence[Path]) -> List[str]:
    """A journal left by a run killed between its replacements: carry them out (the new files were complete
    and loaded before it was written)."""
    done = []
    for journal in {t.parent / JOURNAL for t in targets}:
        if not journal.exists():
            continue
        for new, old in json.loads(journal.read_text()):
            if Path(new).exists():
                _commit(Path(new), Path(old))
                done.append(old)
        journal.unlink()
    return done


def write_all(targets: Sequence[Path], edit) -> List[Tuple[Path, Path]]:
    """Every target rewritten by ``edit``, or none (see the module doc)."""
    pairs = []
    try:
        for old in targets:
            new = old.with_name(f".{old.stem}.requirements{old.suffix}")  # the same suffix: the same format
            edit_metadata(old, new, edit)
            load_artifact(str(new))  # the rewritten file loads and validates before anything is replaced
            os.chmod(new, stat.S_IMODE(os.stat(old).st_mode))
            pairs.append((new, old))
    except BaseException:
        for new, _ in pairs:
            new.unlink(missing_ok=True)
        raise
    journal = targets[0].parent / JOURNAL
    tmp = journal.with_suffix(".tmp")
    tmp.write_text(json.dumps([[str(n), str(o)] for n, o in pairs]))
    os.replace(tmp, journal)
    for new, old in pairs:
        _commit(new, old)
    journal.unlink()
    return pairs


def campaign_entry(path: str, summary: Dict, min_success: float) -> Dict:
    return {
        "driver": summary.get("driver", "mujoco"),
        "pd_rate_hz": float(summary.get("pd_rate_hz", PHYSICS_RATE_HZ)),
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
    # a symbolic link's target is what gets rewritten: the link stays a link
    targets = [Path(os.path.realpath(p)) for p in args.policy]
    try:
        for old in finish_interrupted(targets):
            print(f"finished the write an earlier run was stopped in: {old}")
        if not 0.0 < args.min_success <= 1.0:
            raise ValueError(f"--min-success {args.min_success}: a success rate in (0, 1]")
        tasks = {load_artifact(p).interface.task for p in args.policy}
        if len(tasks) != 1:
            raise ValueError(f"--policy: files of several tasks {sorted(tasks)}")
        task = tasks.pop()
        paths = sorted(glob.glob(args.campaigns))
        if not paths:
            raise ValueError(f"--campaigns {args.campaigns!r}: no file matches")
        summaries = {}
        for p in paths:
            try:
                summaries[p] = json.loads(Path(p).read_text())
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                raise ValueError(f"{p}: not JSON ({exc})") from None
            check_summary(p, summaries[p], task, [Path(x) for x in args.policy])
        stated = requirements(task, summaries, args.min_success)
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

    for _, old in write_all(targets, edit):
        print(f"wrote conventions.driver_requirements into {old}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
