"""MuJoCo Warp behind the same env: trajectories match the CPU backend, and PPO trains on it.

Warp runs on the CPU here (no GPU on the CI machine): slowly, but the same kernels. Its arithmetic is
not bit-identical to the CPU backend (other solver kernels and summation order), hence the stated tolerances.
"""

import json

import numpy as np
import pytest
import torch

from efgcl_train.env import EnvConfig, KleiynEnv
from efgcl_train.train import load_config, train

pytestmark = pytest.mark.slow

STEPS = 90  # control steps = 360 physics steps of 5 ms (the 2 s episode ends at 100)
QPOS_TOL = 1e-3  # rad / m over 360 contact-rich steps with the assist force on (4e-5 seen)


@pytest.fixture(scope="module")
def both():
    envs = {
        b: KleiynEnv(EnvConfig(task="jump", num_envs=4, seed=3, backend=b, truncate_first_episode=False))
        for b in ("cpu", "warp")
    }
    torch.manual_seed(0)
    actions = [0.3 * torch.randn(4, 13) for _ in range(STEPS)]
    log = {b: {"qpos": [], "obs": [], "reward": []} for b in envs}
    for a in actions:
        for b, env in envs.items():
            obs, rew, done, _ = env.step(a)
            assert not done.any(), "an episode ended inside the compared window"
            log[b]["qpos"].append(env.qpos.copy())
            log[b]["obs"].append(obs["policy"].numpy().copy())
            log[b]["reward"].append(rew.numpy().copy())
    return envs, {b: {k: np.asarray(v) for k, v in d.items()} for b, d in log.items()}


def test_warp_backend_trajectories_match_cpu_from_the_same_states(both):
    envs, log = both
    assert envs["warp"].physics.name == "warp" and envs["cpu"].physics.name == "cpu"
    # the same settled start, randomisation and commands
    np.testing.assert_allclose(envs["warp"].command, envs["cpu"].command)
    np.testing.assert_allclose(envs["warp"]._mass, envs["cpu"]._mass, rtol=1e-6)
    err = np.abs(log["warp"]["qpos"] - log["cpu"]["qpos"]).max(axis=(1, 2))
    assert err.max() < QPOS_TOL, f"qpos differs by up to {err.max():.2e} (step {err.argmax()})"
    # the robot moved: this compares motion, not two robots standing still
    travel = np.abs(log["cpu"]["qpos"][-1] - log["cpu"]["qpos"][0]).max()
    assert travel > 0.05, travel
    np.testing.assert_allclose(log["warp"]["obs"], log["cpu"]["obs"], atol=0.05)
    np.testing.assert_allclose(log["warp"]["reward"], log["cpu"]["reward"], atol=0.05, rtol=0.05)


def test_warp_backend_applies_the_assist_force(both):
    """The jump's assist acts in its window on both backends alike (the base rises the same)."""
    envs, log = both
    rise = {b: log[b]["qpos"][:, :, 2].max() - log[b]["qpos"][0, :, 2].min() for b in log}
    assert rise["cpu"] > 0.02 and abs(rise["warp"] - rise["cpu"]) < QPOS_TOL, rise


def test_one_ppo_iteration_on_the_warp_backend(tmp_path):
    cfg = load_config("jump")
    cfg["env"]["backend"] = "warp"
    cfg["env"]["num_envs"] = 16
    cfg["runner"]["num_steps_per_env"] = 8
    cfg["runner"]["save_interval"] = 1
    train(cfg, str(tmp_path), resume=False, max_iterations=1)
    saved = json.loads((tmp_path / "config.json").read_text())
    assert saved["env"]["backend"] == "warp"
    assert list(tmp_path.glob("model_*.pt")), sorted(p.name for p in tmp_path.iterdir())
    rows = (tmp_path / "metrics.csv").read_text().strip().splitlines()
    assert len(rows) == 2 and np.isfinite([float(x) for x in rows[1].split(",")[1:3]]).all()
