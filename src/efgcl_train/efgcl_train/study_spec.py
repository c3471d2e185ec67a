"""A study's spec: the YAML file, its runs (variant x seed) and which of them ``--only`` picks.

See study.py for the format.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional

import yaml

# the keys a study spec, its eval section and a variant may hold (a misspelt one was dropped in silence:
# `seed:` trained seeds [0], `budget:` 3600 s, a variant's `sets:` nothing)
STUDY_KEYS = ("task", "out", "iterations", "budget_s", "seeds", "set", "eval", "variants", "name")
EVAL_KEYS = ("every", "episodes", "final_episodes", "seed", "threshold", "extra_thresholds")
VARIANT_KEYS = ("set", "seeds", "out", "run_name", "label")


def _known(where: str, keys, valid) -> None:
    bad = sorted(set(keys) - set(valid))
    if bad:
        raise ValueError(f"{where}: unknown key{'s' if len(bad) > 1 else ''} {bad}; valid: {list(valid)}")


def load_study(path: str) -> Dict:
    try:
        spec = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"study {path}: {getattr(exc, 'strerror', None) or type(exc).__name__}") from None
    if not isinstance(spec, dict):
        raise ValueError(f"study {path}: a mapping of study keys {list(STUDY_KEYS)}, not {type(spec).__name__}")
    _known(f"study {path}", spec, STUDY_KEYS)
    for key in ("task", "out", "iterations", "variants"):
        if key not in spec:
            raise ValueError(f"study {path}: missing {key!r}")
    if not isinstance(spec["variants"], dict) or not spec["variants"]:
        raise ValueError(f"study {path}: variants must map at least one name to its settings")
    for name, v in spec["variants"].items():
        if v is not None and not isinstance(v, dict):
            raise ValueError(f"study {path}: variant {name!r} must be a mapping of {list(VARIANT_KEYS)}")
        _known(f"study {path}: variant {name!r}", v or {}, VARIANT_KEYS)
    _known(f"study {path}: eval", spec.get("eval") or {}, EVAL_KEYS)
    if isinstance(spec["iterations"], bool) or not isinstance(spec["iterations"], int) or spec["iterations"] < 1:
        raise ValueError(f"study {path}: iterations must be an integer >= 1, not {spec['iterations']!r}")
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
