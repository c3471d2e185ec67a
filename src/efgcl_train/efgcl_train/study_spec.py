"""A study's spec: the YAML file, its runs (variant x seed) and which of them ``--only`` picks.

See study.py for the format.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional

import yaml


def load_study(path: str) -> Dict:
    spec = yaml.safe_load(Path(path).read_text())
    for key in ("task", "out", "iterations", "variants"):
        if key not in spec:
            raise ValueError(f"study {path}: missing {key!r}")
    spec.setdefault("seeds", [0])
    spec.setdefault("budget_s", 3600)
    spec.setdefault("set", {})
    ev = {"every": 20, "episodes": 100, "final_episodes": 200, "seed": 999, "threshold": 0.8}
    ev.update(spec.get("eval") or {})
    spec["eval"] = ev
    spec["name"] = spec.get("name", Path(path).stem)
    spec["path"] = str(path)
    return spec


def runs_of(spec: Dict) -> List[Dict]:
    """One dict per (variant, seed): its folder and the train command's overrides."""
    out = []
    for variant, v in spec["variants"].items():
        v = v or {}
        # a variant may name a run of another study (same config) instead of training its own copy
        out_dir, run_name = Path(v.get("out", spec["out"])), v.get("run_name", variant)
        for seed in v.get("seeds", spec["seeds"]):
            overrides = {**spec["set"], **(v.get("set") or {})}
            out.append(
                {
                    "variant": variant,
                    "seed": int(seed),
                    "dir": out_dir / f"{run_name}_s{seed}",
                    "set": overrides,
                    "label": v.get("label", variant),
                }
            )
    return out


def _rank(spec: Dict, run: Dict, only: Optional[List[str]]) -> Optional[int]:
    """Position of the run in --only (entries VARIANT, VARIANT_sSEED, or STUDY:either), None if left out."""
    if not only:
        return 0
    name = f"{run['variant']}_s{run['seed']}"
    for i, entry in enumerate(only):
        study, _, target = entry.rpartition(":")
        if study and study != spec["name"]:
            continue
        if target in (name, run["variant"]):
            return i
    return None
