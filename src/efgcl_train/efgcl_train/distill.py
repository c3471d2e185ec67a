"""Teacher -> student distillation (DAgger), with the assist off.

Each iteration rolls the env with the *student's* actions (for the first
iterations mixed with the teacher's, beta decaying to 0), labels every visited
state with the teacher's action and the true privileged observations, and
fits the student on action matching + reconstruction:
    loss = |a_student - a_teacher|^2 + recon_weight * |o_priv_hat - o_priv|^2
rsl_rl's Distillation has no reconstruction term, hence this small algorithm.
The env randomises what differs between the training sim and the robot.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Dict, Optional

import numpy as np
import torch

from efgcl_interface.policy import ObservationHistory

from .env import Randomization
from .evaluate import load_teacher, summarize
from .runner import code_revision
from .student import StudentPolicy


def transfer_randomization() -> Randomization:
    """Reality-gap ranges the student trains under [assumed, typical of QDD robots]."""
    return Randomization(
        friction=(0.6, 1.4),
        mass=(0.9, 1.1),
        kp=(0.9, 1.1),
        kd=(0.9, 1.1),
        motor_strength=(0.9, 1.1),
        latency_steps=(0, 1),
        joint_pos_noise=0.01,
        joint_vel_noise=0.2,
        gyro_noise=0.05,
        gyro_bias=0.02,
    )


def distill_config_from(values: Dict) -> "DistillConfig":
    """A DistillConfig from a YAML mapping: its fields only (a misspelt key lists the valid ones)."""
    known = [f.name for f in dataclasses.fields(DistillConfig)]
    bad = sorted(set(values) - set(known))
    if bad:
        raise ValueError(f"unknown distill key{'s' if len(bad) > 1 else ''} {bad}; valid: {known}")
    values = dict(values)
    if "randomization" in values:
        from .factory import randomization_from

        values["randomization"] = randomization_from(values["randomization"])
    if "hidden_dims" in values:
        values["hidden_dims"] = tuple(values["hidden_dims"])
    return DistillConfig(**values)


@dataclass
class DistillConfig:
    history: int = 5
    num_envs: int = 512
    iterations: int = 150
    steps_per_iteration: int = 24
    epochs: int = 4
    minibatches: int = 4
    learning_rate: float = 1e-3
    recon_weight: float = 1.0
    beta_iterations: int = 10  # teacher actions mixed in, beta = 1 - it / beta_iterations
    hidden_dims: tuple = (256, 128, 64)
    seed: int = 0
    eval_every: int = 25
    eval_episodes: int = 128  # the periodic check during distillation
    final_episodes: int = 200  # the final evaluation of teacher and student (the artifact's summary)
    randomization: Randomization = field(default_factory=transfer_randomization)

    def __post_init__(self):
        # counts of at least one (0 iterations exported an untrained student), a positive finite rate
        for name in (
            "history",
            "num_envs",
            "iterations",
            "steps_per_iteration",
            "epochs",
            "minibatches",
            "beta_iterations",
            "eval_every",
            "eval_episodes",
            "final_episodes",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"distill {name} must be an integer >= 1, not {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ValueError(f"distill seed must be an integer, not {self.seed!r}")
        for name in ("learning_rate", "recon_weight"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or value < 0
                or (name == "learning_rate" and value == 0)
            ):
                raise ValueError(f"distill {name} must be a finite number > 0 (recon_weight >= 0), not {value!r}")


class StudentAgent:
    """A student with its observation history, driving an env (training or evaluation).

    The history holds the last ``history`` observations, the current one last.
    An episode's first observation fills the whole buffer, as on the robot.
    """

    def __init__(self, student: StudentPolicy, num_envs: int, obs_dim: int, history: int):
        self.student = student
        self.history = ObservationHistory(num_envs, obs_dim, history)
        self.pending = np.arange(num_envs)  # envs whose next observation starts an episode

    def start_episodes(self) -> None:
        self.pending = np.arange(self.history.buffer.shape[0])

    def observe_dones(self, dones: torch.Tensor) -> None:
        self.pending = np.union1d(self.pending, np.nonzero(dones.numpy())[0])

    def stacked(self, obs_policy: torch.Tensor) -> torch.Tensor:
        o = obs_policy.numpy()
        self.history.push(o)
        if len(self.pending):
            self.history.reset(o[self.pending], self.pending)
            self.pending = np.zeros(0, dtype=np.int64)
        return torch.from_numpy(self.history.stacked().copy())

    def __call__(self, obs) -> torch.Tensor:
        return self.student(self.stacked(obs["policy"]))


def rollout_student(env, agent: StudentAgent, steps: int, teacher=None, beta: float = 0.0, rng=None):
    """Step the env with the agent; returns stacked histories, teacher labels, privileged obs."""
    hist, labels, priv = [], [], []
    obs = env.get_observations()
    for _ in range(steps):
        h = agent.stacked(obs["policy"])
        with torch.inference_mode():
            a_student = agent.student(h)
            a_teacher = teacher(obs) if teacher is not None else None
        hist.append(h)
        priv.append(obs["privileged"].clone())
        if a_teacher is not None:
            labels.append(a_teacher.clone())
        action = a_student
        if a_teacher is not None and beta > 0:
            use_teacher = torch.from_numpy(rng.random(env.num_envs) < beta)
            action = torch.where(use_teacher[:, None], a_teacher, a_student)
        obs, _, dones, _ = env.step(action)
        agent.observe_dones(dones)
    return (torch.cat(hist), torch.cat(labels) if labels else None, torch.cat(priv))


def evaluate_student(
    teacher_ckpt: str,
    student: StudentPolicy,
    history: int,
    episodes: int,
    seed: int,
    randomization: Optional[Randomization] = None,
) -> Dict:
    env, _, _ = load_teacher(teacher_ckpt, episodes, seed, randomization=randomization or Randomization())
    agent = StudentAgent(student, episodes, env.interface.obs_dim, history)
    from .evaluate import run_episodes

    return summarize(run_episodes(env, agent), env.task.name)


def distill(teacher_ckpt: str, out_dir: str, cfg: DistillConfig = DistillConfig(), verbose: bool = True) -> Dict:
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env, teacher, _ = load_teacher(
        teacher_ckpt, cfg.num_envs, cfg.seed + 1000, randomization=cfg.randomization, truncate_first_episode=True
    )
    obs_dim = env.interface.obs_dim
    n_priv = len(env.task.privileged)
    student = StudentPolicy(obs_dim, cfg.history, env.num_actions, n_priv, cfg.hidden_dims)
    agent = StudentAgent(student, cfg.num_envs, obs_dim, cfg.history)
    opt = torch.optim.Adam(student.parameters(), lr=cfg.learning_rate)
    log = []
    t0 = time.time()
    # the input normaliser is fitted on whole episodes driven by the teacher (a first batch of 24 steps
    # covers t < 0.48 s only: tau(t) and the motion's joint velocities then sat 30+ std outside it)
    fit_hist, _, _ = rollout_student(env, agent, env.max_episode_length + cfg.steps_per_iteration, teacher, 1.0, rng)
    student.set_normalizer(fit_hist.mean(0), fit_hist.std(0))
    del fit_hist
    env.pop_completed()  # those episodes were the teacher's, not the student's
    for it in range(1, cfg.iterations + 1):
        beta = max(0.0, 1.0 - (it - 1) / cfg.beta_iterations)
        student.eval()
        hist, labels, priv = rollout_student(env, agent, cfg.steps_per_iteration, teacher, beta, rng)
        student.train()
        n = len(hist)
        losses = []
        for _ in range(cfg.epochs):
            perm = torch.randperm(n)
            for idx in perm.chunk(cfg.minibatches):
                a, p = student.act_and_reconstruct(hist[idx])
                action_loss = torch.mean((a - labels[idx]) ** 2)
                recon_loss = torch.mean((p - priv[idx]) ** 2)
                loss = action_loss + cfg.recon_weight * recon_loss
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(student.parameters(), 1.0)
                opt.step()
                losses.append((action_loss.item(), recon_loss.item()))
        stats = env.pop_completed()
        row = {
            "iteration": it,
            "wall_s": round(time.time() - t0, 1),
            "beta": round(beta, 3),
            "action_loss": float(np.mean([x[0] for x in losses])),
            "recon_loss": float(np.mean([x[1] for x in losses])),
            "train_success": float(np.mean(stats["success"])) if len(stats.get("success", [])) else None,
        }
        if it % cfg.eval_every == 0 or it == cfg.iterations:
            student.eval()
            row["eval"] = evaluate_student(
                teacher_ckpt, student, cfg.history, cfg.eval_episodes, seed=777, randomization=cfg.randomization
            )["success_rate"]
            torch.save(
                {"student": student.state_dict(), "config": asdict(cfg), "iteration": it}, out / "student_latest.pt"
            )
        log.append(row)
        if verbose:
            sr = "-" if row["train_success"] is None else f"{row['train_success']:.2f}"
            ev = f" | eval {row['eval']:.2f}" if "eval" in row else ""
            print(
                f"[distill] it {it:4d} | beta {beta:.2f} | action {row['action_loss']:.4f} | recon {row['recon_loss']:.5f}"
                f" | success {sr}{ev} | {row['wall_s']:.0f} s",
                flush=True,
            )
    (out / "distill_log.json").write_text(json.dumps(log, indent=1))
    student.eval()
    return {
        "student": student,
        "log": log,
        "interface": env.interface,
        "config": cfg,
        "teacher": teacher_ckpt,
        "code_revision": code_revision(),
        "wall_s": time.time() - t0,
    }


def record_pairs(
    teacher_ckpt: str,
    student: StudentPolicy,
    history: int,
    path: str,
    steps: int = 100,
    num_envs: int = 16,
    keep: int = 256,
    seed: int = 99,
) -> None:
    """Save (observation history, action) pairs of the training-time student on its own rollouts,
    so a test can check that the exported file computes the same actions elsewhere."""
    env, _, _ = load_teacher(teacher_ckpt, num_envs, seed)
    agent = StudentAgent(student, num_envs, env.interface.obs_dim, history)
    hist, _, _ = rollout_student(env, agent, steps)
    with torch.inference_mode():
        actions = student(hist)
    pick = np.random.default_rng(seed).choice(len(hist), size=min(keep, len(hist)), replace=False)
    np.savez_compressed(path, obs_history=hist[pick].numpy(), actions=actions[pick].numpy())


def distill_and_export(
    teacher_ckpt: str,
    artifact_path: str,
    cfg: DistillConfig,
    work_dir: Optional[str] = None,
    threads: int = 2,
) -> Dict:
    """Distil, evaluate teacher and student the same way (assist off), export, and write a summary."""
    from .evaluate import evaluate_checkpoint
    from .export import export_student
    from .factory import set_threads

    set_threads(threads)
    result = distill(teacher_ckpt, work_dir or str(Path(artifact_path).with_suffix("")) + "_work", cfg)
    student, iface = result["student"], result["interface"]
    eval_episodes = cfg.final_episodes
    nominal = evaluate_student(teacher_ckpt, student, cfg.history, eval_episodes, seed=4242)
    gap = evaluate_student(
        teacher_ckpt, student, cfg.history, eval_episodes, seed=4243, randomization=cfg.randomization
    )
    teacher_eval = evaluate_checkpoint(teacher_ckpt, episodes=eval_episodes, seed=4242)
    summary = {
        "teacher": teacher_ckpt,
        "teacher_success_rate": teacher_eval["success_rate"],
        "student_success_rate": nominal["success_rate"],
        "student_success_rate_randomized": gap["success_rate"],
        "episodes": eval_episodes,
        "distill_iterations": cfg.iterations,
        "distill_wall_s": round(result["wall_s"], 1),
        "student": nominal,
        "student_randomized": gap,
        "teacher_eval": teacher_eval,
        "config": asdict(cfg),
        "code_revision": result["code_revision"],
    }
    export_student(
        student,
        iface,
        cfg.history,
        artifact_path,
        {k: v for k, v in summary.items() if k not in ("student", "student_randomized", "teacher_eval")},
    )
    Path(artifact_path).with_suffix(".json").write_text(json.dumps(summary, indent=2, default=str))
    record_pairs(teacher_ckpt, student, cfg.history, str(Path(artifact_path).with_suffix(".pairs.npz")))
    print(
        f"teacher {summary['teacher_success_rate']:.3f} | student {summary['student_success_rate']:.3f} "
        f"(randomized {summary['student_success_rate_randomized']:.3f}) over {eval_episodes} episodes; "
        f"exported {artifact_path}"
    )
    return summary
