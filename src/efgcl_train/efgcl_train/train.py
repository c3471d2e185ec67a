"""Train a teacher from a YAML config and a seed: EFGCL or the baseline."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import random
from pathlib import Path
from typing import Dict, Optional

import numpy as np
import torch
import yaml

from .assist import apply_overrides
from .curriculum import AdaptiveCurriculum
from .env import EnvConfig, KleiynEnv, Randomization
from .runner import EfgclRunner
from .tasks import make_task
from .tasks.base import TaskConfig


def repo_root() -> Path:
    """The workspace root: $EFGCL_ROOT (env.sh sets it), else the source tree."""
    if os.environ.get("EFGCL_ROOT"):
        return Path(os.environ["EFGCL_ROOT"])
    return Path(__file__).resolve().parents[3]


def load_config(path_or_task: str) -> Dict:
    path = Path(path_or_task)
    if not path.exists():
        path = repo_root() / "config" / "train" / f"{path_or_task}.yaml"
    if not path.exists():
        raise FileNotFoundError(f"no training config {path_or_task!r} (looked for {path})")
    return yaml.safe_load(path.read_text())


def set_threads(n: int) -> None:
    torch.set_num_threads(n)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:
        pass  # already set in this process


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def randomization_from(values: Dict) -> Randomization:
    """``env.randomization`` of a config: Randomization fields only (a misspelt key is an error)."""
    known = {f.name for f in dataclasses.fields(Randomization)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"env.randomization has unknown keys {unknown}; valid: {sorted(known)}")
    return Randomization(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def make_env(
    cfg: Dict, num_envs: Optional[int] = None, seed: Optional[int] = None, assist: Optional[bool] = None, **overrides
) -> KleiynEnv:
    if "randomization" in cfg["env"] and "randomization" not in overrides:
        overrides["randomization"] = randomization_from(cfg["env"]["randomization"])
    env_cfg = EnvConfig(
        task=cfg["task"],
        num_envs=num_envs or cfg["env"]["num_envs"],
        seed=cfg["seed"] if seed is None else seed,
        nthread=cfg.get("threads", 1),
        action_scale=cfg["env"]["action_scale"],
        action_clip=cfg["env"]["action_clip"],
        assist_enabled=(cfg["method"] == "efgcl") if assist is None else assist,
        backend=cfg["env"].get("backend", "cpu"),
        backend_device=cfg["env"].get("backend_device", ""),
        **overrides,
    )
    return KleiynEnv(env_cfg, task=task_for(cfg))


def task_for(cfg: Dict) -> TaskConfig:
    """The config's task with its ``assist:`` overrides (ablations, calibrated magnitude) applied."""
    task = make_task(cfg["task"])
    return dataclasses.replace(task, assist=apply_overrides(task.assist, cfg.get("assist")))


def make_runner(
    cfg: Dict, log_dir: Optional[str], env: Optional[KleiynEnv] = None, verbose: bool = True
) -> EfgclRunner:
    seed_everything(cfg["seed"])
    set_threads(cfg.get("threads", 1))
    env = env or make_env(cfg)
    cur = cfg["curriculum"]
    curriculum = AdaptiveCurriculum(
        zeta=cur["zeta"],
        eps=cur["eps"],
        enabled=cfg["method"] == "efgcl",
        schedule=cur.get("schedule", "paper"),
        margin_gain=cur.get("margin_gain", 4.0),
    )
    return EfgclRunner(env, cfg, log_dir, curriculum, min_episodes=cur.get("min_episodes", 64), verbose=verbose)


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
) -> EfgclRunner:
    from .calibration import resolve_auto_magnitude

    cfg = copy.deepcopy(cfg)
    latest = Path(log_dir) / "model_latest.pt"
    if resume and latest.exists():
        # the run's own config (with its calibrated assist), not a fresh calibration
        saved = torch.load(latest, weights_only=False, map_location="cpu")["config"]
        if saved.get("assist"):
            cfg["assist"] = saved["assist"]
    set_threads(cfg.get("threads", 1))
    resolve_auto_magnitude(cfg)
    runner = make_runner(cfg, log_dir)
    if resume and latest.exists():
        runner.load(latest)
        print(f"resumed from {latest} at iteration {runner.iteration}, alpha {runner.curriculum.alpha:.2f}")
    marker = Path(log_dir) / "early_stop.json"
    if resume and marker.exists():
        print(f"{log_dir} stopped early ({marker.read_text().strip()}): not trained further")
        return runner
    stop = early_stop_rule(cfg)
    row = runner.learn(
        max_iterations or cfg["max_iterations"], wall_budget_s or cfg.get("wall_budget_s", float("inf")), stop_when=stop
    )
    if stop is not None and stop(row, peek=True):
        marker.write_text(json.dumps({"iteration": runner.iteration, "rule": cfg["early_stop"]}))
    return runner
