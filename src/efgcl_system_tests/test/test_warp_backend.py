"""MuJoCo Warp behind the same env: trajectories match the CPU backend, the env's state stays on warp's
device (torch views of warp's memory, no host copies in a step), and PPO trains on it.

Warp runs on the CPU here (no GPU on the CI machine): slowly, but the same kernels, and the same torch code
as on a GPU. Its arithmetic is not bit-identical to the CPU backend (float32, other solver kernels and
summation order), hence the stated tolerances.
"""

import contextlib
import json

import numpy as np
import pytest
import torch

from efgcl_interface.arrays import to_host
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
    # the warp env draws on its device (another stream than numpy's): start it from the CPU env's states
    envs["warp"].restore(envs["cpu"].snapshot())
    torch.manual_seed(0)
    actions = [0.3 * torch.randn(4, 13) for _ in range(STEPS)]
    log = {b: {"qpos": [], "obs": [], "reward": []} for b in envs}
    for a in actions:
        for b, env in envs.items():
            obs, rew, done, _ = env.step(a)
            assert not done.any(), "an episode ended inside the compared window"
            log[b]["qpos"].append(to_host(env.qpos).copy())
            log[b]["obs"].append(to_host(obs["policy"]).copy())
            log[b]["reward"].append(to_host(rew).copy())
    return envs, {b: {k: np.asarray(v) for k, v in d.items()} for b, d in log.items()}


def test_warp_backend_trajectories_match_cpu_from_the_same_states(both):
    envs, log = both
    assert envs["warp"].physics.name == "warp" and envs["cpu"].physics.name == "cpu"
    # the same settled start, randomisation and commands
    np.testing.assert_allclose(to_host(envs["warp"].command), envs["cpu"].command)
    np.testing.assert_allclose(to_host(envs["warp"]._mass), envs["cpu"]._mass, rtol=1e-6)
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


@contextlib.contextmanager
def host_copies_refused():
    """Any tensor -> host conversion (what would copy from a GPU) raises inside this block."""

    def refuse(*args, **kwargs):
        raise AssertionError("a tensor was copied to the host inside env.step")

    names = ("numpy", "cpu", "tolist", "item", "__array__")
    saved = {name: getattr(torch.Tensor, name) for name in names}
    try:
        for name in names:
            setattr(torch.Tensor, name, refuse)
        yield
    finally:
        for name, method in saved.items():
            setattr(torch.Tensor, name, method)


def test_warp_env_state_stays_on_the_device_without_copies():
    env = KleiynEnv(EnvConfig(task="backflip", num_envs=3, seed=1, backend="warp", truncate_first_episode=False))
    physics = env.physics
    # the physics views are warp's own memory, not copies
    for field in ("qpos", "qvel", "ctrl", "xfrc_applied", "xpos", "xipos"):
        view = getattr(physics, field)
        assert isinstance(view, torch.Tensor) and view.data_ptr() == getattr(physics.d, field).ptr, field
    for field, view in physics.fields.items():
        assert view.data_ptr() == getattr(physics.m, field).ptr, field
    # every per-env state array is a tensor on the env's device
    for name in env.STATE:
        value = getattr(env, name)
        assert isinstance(value, torch.Tensor) and str(value.device) == env.device, name
    with torch.inference_mode(), host_copies_refused():
        for _ in range(env.max_episode_length + 5):  # past the episode end: assist window, resets, episode stats
            obs, rew, done, extras = env.step(torch.zeros(3, 13, device=env.device))
    for tensor in (obs["policy"], obs["privileged"], rew, done, extras["time_outs"]):
        assert str(tensor.device) == env.device
    stats = env.pop_completed()
    assert isinstance(stats["success"], np.ndarray) and set(stats["env_id"].tolist()) == {0, 1, 2}, stats
    # a write through the torch view reaches warp's arrays (a copy would not)
    physics.ctrl[0, 0] = 0.123
    assert abs(float(physics.d.ctrl.numpy()[0, 0]) - 0.123) < 1e-6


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


def test_driver_actuators_on_warp_match_cpu_from_the_same_states():
    """The driver actuators' torques (efgcl_interface.actuator on torch tensors on warp's device), a
    torque-speed line, a payload on the base and the joints' friction drawn per env (the payload's inertia by
    efgcl_interface.bodies on torch at the warp env's own draw): the same motion as on the CPU backend from the
    same states."""
    from efgcl_train.env import Randomization

    rand = Randomization(motor_no_load_speed=(10.0, 30.0), payload_mass=(1.0, 3.0), joint_friction=(0.5, 3.0))
    envs = {
        b: KleiynEnv(
            EnvConfig(task="jump", num_envs=3, seed=5, backend=b, actuator="driver", randomization=rand,
                      truncate_first_episode=False)
        )
        for b in ("cpu", "warp")
    }  # fmt: skip
    base = envs["cpu"].base_body
    for b, env in envs.items():  # each env's own draw: heavier bases, the mass moved to the payload's point
        assert np.all(to_host(env._mass)[:, base] >= 0.95 * env.model.body_mass[base] + 1.0 - 1e-4), (
            b
        )  # mass x0.95-1.05
    envs["warp"].restore(envs["cpu"].snapshot())
    assert np.ptp(envs["cpu"]._no_load_speed) > 1.0  # drawn per env
    assert np.ptp(envs["cpu"]._frictionloss[:, envs["cpu"].dof_idx[0]]) > 0.01
    torch.manual_seed(1)
    err = 0.0
    for _ in range(40):
        a = 0.5 * torch.randn(3, 13)
        for env in envs.values():
            env.step(a)
        err = max(err, float(np.abs(to_host(envs["warp"].qpos) - envs["cpu"].qpos).max()))
    torque = {b: to_host(env.motor_torques(env.q_stand)) for b, env in envs.items()}
    assert err < QPOS_TOL, err
    np.testing.assert_allclose(torque["warp"], torque["cpu"], atol=0.05)
