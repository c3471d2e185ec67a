"""Throughput figures (printed, never asserted): env vs raw physics, PPO iteration split.

The env's ratio to raw physics is measured in the same run on the same model
and states: the time spent inside MuJoCo's batched rollout is timed within
env.step, so the ratio is (physics time) / (env step time), i.e. what the
Python side (actions, assist, rewards, observations, resets) costs on top.
"""

from __future__ import annotations

import time

import torch

from .config import load_config
from .factory import make_runner, set_threads


def run(
    num_envs: int = 512,
    threads: int = 2,
    steps: int = 200,
    iterations: int = 5,
    backend: str = "cpu",
    actuator: str = "position",
    physics_rate_hz: float = 0.0,
    pd_rate_hz: float = 0.0,
) -> dict:
    """Prints the figures and returns them ({"env_steps_per_s", "iteration_s", ...}) for a side-by-side ratio."""
    set_threads(threads)
    cfg = load_config("jump")
    cfg["threads"] = threads
    cfg["env"]["num_envs"] = num_envs
    cfg["env"]["backend"] = backend
    cfg["env"]["actuator"] = actuator
    cfg["env"]["physics_rate_hz"] = physics_rate_hz
    cfg["env"]["pd_rate_hz"] = pd_rate_hz
    runner = make_runner(cfg, None, verbose=False)
    env = runner.env
    # on a GPU the steps run asynchronously: finish each rollout (for the physics share) and the last step
    env.physics.synchronize = True
    sync = torch.cuda.synchronize if env.device.startswith("cuda") else (lambda: None)
    policy = runner.alg.get_policy()
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(20):  # warm-up
            obs, *_ = env.step(policy(obs, stochastic_output=True))
        env.physics_seconds = 0.0
        t = time.perf_counter()
        for _ in range(steps):
            obs, *_ = env.step(0.3 * torch.randn(num_envs, env.num_actions, device=env.device))
        sync()
        env_s = time.perf_counter() - t
    physics_s = env.physics_seconds
    n = steps * num_envs
    print(
        f"env ({backend} physics, {actuator} actuators, physics {1.0 / env.physics_dt:g} Hz, PD "
        f"{env.interface.conventions['pd_rate_hz']:g} Hz): {num_envs} envs, {threads} threads, "
        f"{env.substeps} substeps/control step"
    )
    print(f"  env control steps/s          {n / env_s:10.0f}")
    print(f"  raw physics control steps/s  {n / physics_s:10.0f}  ({n * env.substeps / physics_s:.0f} physics steps/s)")
    print(f"  env / raw physics ratio      {physics_s / env_s:10.3f}")
    rows = [runner.learn(runner.iteration + 1) for _ in range(iterations)]
    collect = sorted(r["collect_s"] for r in rows)[len(rows) // 2]
    learn = sorted(r["learn_s"] for r in rows)[len(rows) // 2]
    print(
        f"PPO iteration ({num_envs} envs x {cfg['runner']['num_steps_per_env']} steps, "
        f"{cfg['runner']['actor']['hidden_dims']}), median of {iterations}:"
    )
    print(f"  collect {collect:.3f} s + learn {learn:.3f} s = {collect + learn:.3f} s")
    tag = f"{backend}_{num_envs}" + ("" if actuator == "position" else f"_{actuator}_{1.0 / env.physics_dt:g}hz")
    print(f"RESULT env_control_steps_per_s_{tag}={n / env_s:.0f}")
    print(f"RESULT env_over_raw_physics_{tag}={physics_s / env_s:.3f}")
    print(f"RESULT ppo_iteration_s_{tag}={collect + learn:.3f}")
    print(f"RESULT ppo_collect_s_{tag}={collect:.3f}")
    print(f"RESULT ppo_learn_s_{tag}={learn:.3f}")
    return {"env_steps_per_s": n / env_s, "iteration_s": collect + learn, "collect_s": collect, "learn_s": learn}
