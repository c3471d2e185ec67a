"""What a training run writes as it goes, apart from the loop that trains (as rsl_rl's runner hands it to its
logger): ``metrics.csv`` (one row an iteration; a resumed run first drops the rows a killed run logged past its
last checkpoint), tensorboard scalars under ``tb/`` and the progress line on stdout."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Dict, Optional

from torch.utils.tensorboard import SummaryWriter

CSV_FIELDS = [
    "iteration",
    "wall_s",
    "env_steps",
    "steps_per_s",
    "collect_s",
    "learn_s",
    "success_rate",
    "episodes",
    "alpha",
    "stage",
    "mean_return",
    "flight_time",
    "task_x",
    "value_loss",
    "surrogate_loss",
    "action_std",
]


class TrainingLogger:
    """``log_dir`` None: no files (a rank other than 0, or a run without a folder); ``verbose``: the progress line;
    ``label``: the line's prefix (task/method)."""

    def __init__(self, log_dir: Optional[Path], label: str, verbose: bool):
        self.log_dir = log_dir
        self.label = label
        self.verbose = verbose
        self._csv_file = None
        self._csv = None
        self._tb = None

    def open(self, iteration: int) -> None:
        """Start (or resume at ``iteration``) the files."""
        if not self.log_dir:
            return
        csv_path = self.log_dir / "metrics.csv"
        new = not csv_path.exists()
        if not new:
            drop_rows_after(csv_path, iteration)  # a killed run logged past its last checkpoint
        self._csv_file = open(csv_path, "a", newline="")
        self._csv = csv.DictWriter(self._csv_file, fieldnames=CSV_FIELDS)
        if new:
            self._csv.writeheader()
        self._tb = SummaryWriter(log_dir=str(self.log_dir / "tb"), purge_step=iteration + 1)

    def log(self, row: Dict, reward_log: Dict, success: Optional[float], alpha: float, advanced: bool) -> None:
        """One iteration: ``row`` (CSV_FIELDS), the env's per-term reward log, and for the progress line the
        unrounded success rate and alpha, and whether the curriculum advanced."""
        iteration = row["iteration"]
        if self._csv is not None:
            self._csv.writerow(row)
            self._csv_file.flush()
            for key, value in row.items():
                if key != "iteration" and value != "":
                    self._tb.add_scalar(f"train/{key}", float(value), iteration)
            for key, value in reward_log.items():
                self._tb.add_scalar(
                    f"reward{key[len('/reward') :]}" if key.startswith("/reward") else key, float(value), iteration
                )
        if self.verbose:
            n_ep = row["episodes"]
            sr = "  -  " if success is None else f"{success:5.2f}"
            print(
                f"[{self.label}] it {iteration:4d} | {row['steps_per_s']:7.0f} steps/s | success {sr} ({n_ep:4d} ep)"
                f" | alpha {alpha:.2f}{'*' if advanced else ' '} | return {row['mean_return'] if n_ep else '-'}"
                f" | {row['wall_s']:6.0f} s",
                flush=True,
            )

    def close(self) -> None:
        if self._csv_file:
            self._csv_file.close()
            self._csv_file = self._csv = None
        if self._tb:
            self._tb.close()
            self._tb = None


def drop_rows_after(csv_path: Path, iteration: int) -> None:
    """Keep the metrics rows up to `iteration` (the checkpoint a resumed run starts from)."""
    lines = csv_path.read_text().splitlines()
    kept = lines[:1] + [line for line in lines[1:] if int(line.split(",", 1)[0]) <= iteration]
    if len(kept) != len(lines):
        csv_path.write_text("\n".join(kept) + "\n")
