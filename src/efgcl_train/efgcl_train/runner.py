"""PPO (rsl_rl's algorithm) with EFGCL's curriculum in the loop.

rsl_rl's OnPolicyRunner has no hook between iterations, where Algorithm 1
updates alpha, so this runner keeps its loop (collect, compute returns,
update) and adds: the curriculum step, checkpoints that carry the curriculum
state, a wall-time budget, tensorboard + CSV logs and a progress line (logger.py). Under
torchrun it is one rank of a data-parallel run (distributed.py): the episode
counts behind the curriculum are summed over the ranks, stops are decided
together, and rank 0 alone writes.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import time
from pathlib import Path
from typing import Dict, Optional

import numpy as np
import torch
from rsl_rl.algorithms import PPO

from . import distributed
from .curriculum import AdaptiveCurriculum
from .distributed import Ranks
from .env import KleiynEnv
from .logger import TrainingLogger


def code_revision() -> str:
    try:
        here = Path(__file__).resolve().parent
        rev = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5
        )
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain"], capture_output=True, text=True, timeout=5
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "") if rev.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class EfgclRunner:
    def __init__(
        self,
        env: KleiynEnv,
        cfg: Dict,
        log_dir: Optional[str],
        curriculum: AdaptiveCurriculum,
        min_episodes: int = 64,
        verbose: bool = True,
        ranks: Optional[Ranks] = None,
    ):
        self.env = env
        self.cfg = copy.deepcopy(cfg)
        self.runner_cfg = self.cfg["runner"]
        self.ranks = ranks
        self.world_size = ranks.world_size if ranks else 1
        self.runner_cfg["multi_gpu"] = ranks.multi_gpu_cfg() if ranks else None
        self.curriculum = curriculum
        self.min_episodes = min_episodes
        main = ranks is None or ranks.is_main
        self.verbose = verbose and main
        self.run_dir = Path(log_dir) if log_dir else None  # checkpoints: every rank takes part in saving
        self.log_dir = self.run_dir if main else None  # what writes files: rank 0 only
        obs = env.get_observations()
        self.alg: PPO = PPO.construct_algorithm(obs, env, self.runner_cfg, env.device)  # where the env's tensors are
        if ranks:
            self.alg.broadcast_parameters()  # every rank starts from rank 0's networks
        self.iteration = 0
        self.wall_offset = 0.0  # wall time of earlier (resumed) segments
        self.env_steps = 0
        self.env.set_alpha(self.curriculum.alpha)
        label = f"{env.task.name}/{'efgcl' if curriculum.enabled else 'baseline'}"
        self.logger = TrainingLogger(self.log_dir, label, self.verbose)
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            (self.log_dir / "config.json").write_text(
                json.dumps({**self.cfg, "code_revision": code_revision()}, indent=2)
            )

    # ------------------------------------------------------------ checkpoints
    def save(self, path: Path) -> None:
        """Write a checkpoint (with several ranks: call it on every rank; rank 0 writes every rank's streams)."""
        streams = {"torch_rng": torch.get_rng_state(), "env_rng": self.env.rng.state()}
        rank_streams = distributed.gather(streams) if self.ranks else None
        if self.ranks and not self.ranks.is_main:
            return
        state = self.alg.save()
        state.update(
            iter=self.iteration,
            curriculum=self.curriculum.state_dict(),
            wall_s=self.wall_offset,
            env_steps=self.env_steps,
            config=self.cfg,
            interface=self.env.interface.to_json(),
            **streams,
            rank_streams=rank_streams,
        )
        tmp = Path(str(path) + ".tmp")
        torch.save(state, tmp)
        os.replace(tmp, path)  # never a half-written checkpoint

    def load(self, path: Path, restore_rng: bool = True) -> None:
        """Restore a checkpoint; ``restore_rng=False`` keeps this env's own RNG (evaluation seeds)."""
        state = torch.load(path, weights_only=False, map_location="cpu")
        self.alg.load(state, None, strict=True)
        self.iteration = int(state["iter"])
        self.curriculum.load_state_dict(state["curriculum"])
        self.wall_offset = float(state.get("wall_s", 0.0))
        self.env_steps = int(state.get("env_steps", 0))
        if restore_rng:
            saved = state.get("rank_streams") or [state]  # one process: its streams are the state's own
            if len(saved) != self.world_size:
                raise ValueError(
                    f"{path} holds the random streams of {len(saved)} rank(s), not {self.world_size}: "
                    "resume with the same number of ranks"
                )
            streams = saved[self.ranks.rank if self.ranks else 0]
            torch.set_rng_state(streams["torch_rng"])
            self.env.rng.set_state(streams["env_rng"] if "env_rng" in streams else streams["np_rng"])  # before warp
        self.env.set_alpha(self.curriculum.alpha)

    # ------------------------------------------------------------------ loop
    def learn(self, max_iterations: int, wall_budget_s: float = float("inf"), stop_when=None) -> Dict:
        env, alg = self.env, self.alg
        self.logger.open(self.iteration)
        obs = env.get_observations()
        alg.train_mode()
        start_wall = time.time()
        row: Dict = {}
        try:
            while self.iteration < max_iterations:
                if self._together(self.wall_offset + (time.time() - start_wall) >= wall_budget_s):
                    break
                t0 = time.time()
                with torch.inference_mode():
                    for _ in range(self.runner_cfg["num_steps_per_env"]):
                        actions = alg.act(obs)
                        obs, rewards, dones, extras = env.step(actions)
                        alg.process_env_step(obs, rewards, dones, extras)
                    collect_s = time.time() - t0
                    t1 = time.time()
                    alg.compute_returns(obs)
                losses = alg.update()
                learn_s = time.time() - t1
                self.iteration += 1
                steps = self.runner_cfg["num_steps_per_env"] * env.num_envs * self.world_size
                self.env_steps += steps
                # summed over all ranks: every rank gets the same alpha
                episodes = episode_sums(env.pop_completed(), self.ranks)
                n_ep = int(episodes["episodes"])
                success = episodes["success"] / n_ep if n_ep >= self.min_episodes else None
                advanced = self.curriculum.update(success)
                env.set_alpha(self.curriculum.alpha)
                wall = self.wall_offset + (time.time() - start_wall)
                row = {
                    "iteration": self.iteration,
                    "wall_s": round(wall, 2),
                    "env_steps": self.env_steps,
                    "steps_per_s": round(steps / (collect_s + learn_s), 1),
                    "collect_s": round(collect_s, 3),
                    "learn_s": round(learn_s, 3),
                    "success_rate": "" if success is None else round(success, 4),
                    "episodes": n_ep,
                    "alpha": round(self.curriculum.alpha, 4),
                    "stage": self.curriculum.stage,
                    "mean_return": round(episodes["return"] / n_ep, 4) if n_ep else "",
                    "flight_time": round(episodes["flight_time"] / n_ep, 4) if n_ep else "",
                    "task_x": round(episodes["x"] / n_ep, 4) if n_ep else "",
                    "value_loss": round(float(losses.get("value", losses.get("value_function", np.nan))), 5),
                    "surrogate_loss": round(float(losses.get("surrogate", np.nan)), 5),
                    "action_std": round(float(alg.get_policy().output_std.detach().mean()), 4),
                }
                self.logger.log(row, extras.get("log", {}), success, self.curriculum.alpha, advanced)
                if self.run_dir and self.iteration % self.runner_cfg["save_interval"] == 0:
                    self._checkpoint(wall)
                if self._together(stop_when is not None and stop_when(row)):
                    break
            if self.ranks:
                distributed.check_in_sync([alg.actor, alg.critic])
        finally:
            wall = self.wall_offset + (time.time() - start_wall)
            if self.run_dir:
                self._checkpoint(wall)
            self.logger.close()
        self.wall_offset = wall
        return row

    def _together(self, flag: bool) -> bool:
        """A stop decision: with several ranks, true on all when true on one (none may wait alone in a collective)."""
        return distributed.any_rank(flag) if self.ranks else flag

    def _checkpoint(self, wall: float) -> None:
        saved_offset = self.wall_offset
        self.wall_offset = wall
        self.save(self.run_dir / f"model_{self.iteration}.pt")
        self.save(self.run_dir / "model_latest.pt")
        self.wall_offset = saved_offset


def episode_sums(stats: Dict[str, np.ndarray], ranks: Optional[Ranks] = None) -> Dict[str, float]:
    """Counted episodes, successes and the sums of return, flight time and task variable, over all ranks."""
    keys = ("return", "flight_time", "x")
    values = [float(len(stats.get("success", []))), float(np.sum(stats.get("success", [])))]
    values += [float(np.sum(stats.get(k, []))) for k in keys]
    if ranks:
        values = distributed.sum_over_ranks(values)
    return dict(zip(("episodes", "success", *keys), values))
