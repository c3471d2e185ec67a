"""Train a teacher from a YAML config and a seed: EFGCL or the baseline."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Dict, Optional

from . import distributed
from .calibration import resolve_auto_magnitude
from .config import check_config, load_config, repo_root  # noqa: F401  (where callers used to find them)
from .factory import make_env, make_runner, randomization_from, rank_config, set_threads, task_for  # noqa: F401
from .runner import EfgclRunner


def early_stop_rule(cfg: Dict):
    """``early_stop: {success_rate: S, iterations: K}``: stop once the assist is gone (alpha 0) and
    the training success rate (stochastic policy, assist off) has been >= S for K iterations in a row.
    Studies use it to save compute; the assist-off evaluation of checkpoints stays the judge."""
    rule = cfg.get("early_stop")
    if not rule:
        return None
    streak = {"n": 0}

    def stop(row: Dict, peek: bool = False) -> bool:
        """Feed one iteration's row; `peek` only asks whether the rule has fired."""
        if not peek:
            ok = (
                row.get("alpha", 1.0) == 0.0
                and row.get("success_rate", "") != ""
                and row["success_rate"] >= rule["success_rate"]
            )
            streak["n"] = streak["n"] + 1 if ok else 0
        return streak["n"] >= rule["iterations"]

    return stop


def train(
    cfg: Dict,
    log_dir: str,
    resume: bool = True,
    max_iterations: Optional[int] = None,
    wall_budget_s: Optional[float] = None,
    respot: Optional[float] = None,
) -> EfgclRunner:
    """Train (or resume) the run in ``log_dir``; ``respot``: on resuming, restart the curriculum where the
    assist is that alpha (AdaptiveCurriculum.restart_at)."""
    cfg = check_config(copy.deepcopy(cfg))
    ranks = distributed.from_environment()  # several ranks under torchrun (data-parallel PPO)
    if ranks:
        distributed.start(ranks, rank_config(cfg, ranks)["env"]["backend_device"] or "cpu")
    try:
        return _train(cfg, log_dir, resume, max_iterations, wall_budget_s, ranks, respot)
    finally:
        if ranks:
            distributed.stop()


def _train(
    cfg: Dict,
    log_dir: str,
    resume: bool,
    max_iterations: Optional[int],
    wall_budget_s: Optional[float],
    ranks: Optional[distributed.Ranks],
    respot: Optional[float] = None,
) -> EfgclRunner:
    main = ranks is None or ranks.is_main
    latest = Path(log_dir) / "model_latest.pt"
    if respot is not None and not (resume and latest.exists()):
        raise ValueError(f"--respot restarts a resumed run's curriculum: {latest} does not exist")
    if ranks:  # every rank resumes from the same file, or none does
        seen = distributed.gather(latest.exists())
        if any(seen) and not all(seen):
            blind = [rank for rank, ok in enumerate(seen) if not ok]
            raise RuntimeError(f"ranks {blind} do not see {latest}: the run folder must be shared by every rank")
    if resume and latest.exists():
        # the run's own config (with its calibrated assist), not a fresh calibration
        from .evaluate import read_checkpoint

        # a truncated or empty file (a kill while saving before saves went through a rename) is one line
        saved = read_checkpoint(str(latest))["config"]
        if saved.get("assist"):
            cfg["assist"] = saved["assist"]
    set_threads(cfg["threads"])
    if main:
        resolve_auto_magnitude(cfg)
    if ranks:
        cfg = distributed.from_main(cfg)  # rank 0's calibrated assist on every rank
    runner = make_runner(cfg, log_dir, ranks=ranks, checked=True)  # train() checked it; nothing checks it again
    if resume and latest.exists():
        runner.load(latest)
        if main:
            print(f"resumed from {latest} at iteration {runner.iteration}, alpha {runner.curriculum.alpha:.2f}")
        if respot is not None:
            runner.curriculum.restart_at(respot)
            runner.env.set_alpha(runner.curriculum.alpha)
            if main:
                print(f"respot: the curriculum restarts at alpha {runner.curriculum.alpha:.2f}", flush=True)
    marker = Path(log_dir) / "early_stop.json"
    if resume and marker.exists():
        if main:
            print(f"{log_dir} stopped early ({marker.read_text().strip()}): not trained further")
        return runner
    stop = early_stop_rule(cfg)
    row = runner.learn(max_iterations or cfg["max_iterations"], wall_budget_s or cfg["wall_budget_s"], stop_when=stop)
    if main and stop is not None and stop(row, peek=True):
        marker.write_text(json.dumps({"iteration": runner.iteration, "rule": cfg["early_stop"]}))
    return runner
