"""Building a run's parts from a checked config (config.py): the env, the task with its assist, the runner."""

from __future__ import annotations

import copy
import dataclasses
import random
from typing import Dict, Optional

import numpy as np
import torch

from .assist import apply_overrides
from .config import check_config
from .curriculum import AdaptiveCurriculum
from .distributed import Ranks
from .env import EnvConfig, KleiynEnv, Randomization
from .rewards import RewardWeights
from .runner import EfgclRunner
from .tasks import make_task
from .tasks.base import TaskConfig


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
    """``env.randomization`` of a config as a Randomization (check_config has refused unknown keys)."""
    return Randomization(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def make_env(
    cfg: Dict,
    num_envs: Optional[int] = None,
    seed: Optional[int] = None,
    assist: Optional[bool] = None,
    checked: bool = False,
    **overrides,
) -> KleiynEnv:
    """The env of a config. ``checked``: cfg is check_config's result, passed down by a caller that checked it
    (train, make_runner, load_teacher): it is neither checked nor copied again."""
    if not checked:
        cfg = check_config(copy.deepcopy(cfg))
    if "randomization" in cfg["env"] and "randomization" not in overrides:
        overrides["randomization"] = randomization_from(cfg["env"]["randomization"])
    if cfg["env"].get("reward") and "reward" not in overrides:  # the weights the config changes; the rest default
        overrides["reward"] = RewardWeights(**cfg["env"]["reward"])
    fields = dict(
        task=cfg["task"],
        num_envs=num_envs or cfg["env"]["num_envs"],
        seed=cfg["seed"] if seed is None else seed,
        nthread=cfg["threads"],
        action_scale=cfg["env"]["action_scale"],
        action_clip=cfg["env"]["action_clip"],
        assist_enabled=(cfg["method"] == "efgcl") if assist is None else assist,
        backend=cfg["env"]["backend"],
        backend_device=cfg["env"]["backend_device"],
        actuator=cfg["env"]["actuator"],
        physics_rate_hz=cfg["env"]["physics_rate_hz"],
        pd_rate_hz=cfg["env"]["pd_rate_hz"],
    )
    env_cfg = EnvConfig(**{**fields, **overrides})  # an override (an evaluation's actuators) wins
    return KleiynEnv(env_cfg, task=task_for(cfg))


def on_cpu_backend(cfg: Dict) -> Dict:
    """The config with the CPU physics backend. Evaluation, distillation, demos and analyses run there: a
    teacher trained on warp is judged on the same native MuJoCo (float64) as every other run, and the
    student's DAgger loop and the analyses are host numpy."""
    return {**cfg, "env": {**cfg["env"], "backend": "cpu", "backend_device": ""}}


def task_for(cfg: Dict) -> TaskConfig:
    """The config's task with its ``assist:`` overrides (ablations, calibrated magnitude) applied."""
    task = make_task(cfg["task"])
    return dataclasses.replace(task, assist=apply_overrides(task.assist, cfg.get("assist")))


def rank_config(cfg: Dict, ranks: Optional[Ranks]) -> Dict:
    """What one rank of a data-parallel run builds: its own episodes (seed + rank) on its own GPU (warp on a
    CUDA machine with no device named: cuda:LOCAL_RANK). The config saved with the run keeps the run's seed."""
    if ranks is None:
        return cfg
    env = dict(cfg["env"])
    if env["backend"] == "warp" and not env["backend_device"] and torch.cuda.is_available():
        env["backend_device"] = f"cuda:{ranks.local_rank}"
    return {**cfg, "env": env, "seed": cfg["seed"] + ranks.rank}


def make_runner(
    cfg: Dict,
    log_dir: Optional[str],
    env: Optional[KleiynEnv] = None,
    verbose: bool = True,
    ranks: Optional[Ranks] = None,
    checked: bool = False,
) -> EfgclRunner:
    """PPO runner (and, unless given, env) of a config; ``checked`` as for make_env."""
    if not checked:
        cfg = check_config(copy.deepcopy(cfg))
    rank_cfg = rank_config(cfg, ranks)
    seed_everything(rank_cfg["seed"])  # PPO's action noise per rank; its networks come from rank 0
    set_threads(cfg["threads"])
    env = env or make_env(rank_cfg, checked=True)
    cur = cfg["curriculum"]
    curriculum = AdaptiveCurriculum(
        zeta=cur["zeta"],
        eps=cur["eps"],
        enabled=cfg["method"] == "efgcl",
        schedule=cur["schedule"],
        margin_gain=cur["margin_gain"],
    )
    return EfgclRunner(env, cfg, log_dir, curriculum, min_episodes=cur["min_episodes"], verbose=verbose, ranks=ranks)
