"""A run folder's records: its metrics.csv and its periodic checkpoints (studies and analyses read them).

The EFGCL-vs-baseline comparison (`compare_methods`) is a study (config/studies/jump.yaml), run and judged
by study.py like every other.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np


def read_metrics(folder: Path) -> Dict[str, np.ndarray]:
    import csv

    rows = list(csv.DictReader(open(folder / "metrics.csv")))
    out: Dict[str, np.ndarray] = {}
    for key in rows[0]:
        out[key] = np.array([float(r[key]) if r[key] != "" else np.nan for r in rows])
    return out


def saved_iterations(folder: Path) -> List[int]:
    """Iterations of the periodic checkpoints model_<N>.pt in a run folder, ascending."""
    return sorted(int(m.group(1)) for p in folder.glob("model_*.pt") if (m := re.match(r"model_(\d+)\.pt$", p.name)))


def checkpoint_iterations(folder: Path, every: int, cap: Optional[int] = None) -> List[int]:
    """Every `every`-th saved iteration up to `cap`, and the run's last one (early stop, budget)."""
    its = [i for i in saved_iterations(folder) if cap is None or i <= cap]
    chosen = [i for i in its if i % every == 0]
    if its and its[-1] not in chosen:
        chosen.append(its[-1])
    return chosen
