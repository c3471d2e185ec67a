"""Training building blocks: reward terms, assist, curriculum, tau(t), a tiny run."""

import math

import numpy as np
import pytest
import torch

from efgcl_interface.policy import gravity_in_base, time_encoding
from efgcl_train import rewards
from efgcl_train.assist import f_jump
from efgcl_train.curriculum import AdaptiveCurriculum
from efgcl_train.env import EnvConfig, KleiynEnv
from kleiyn_description import robot


# ----------------------------------------------------------------- rewards
def test_reward_terms_match_hand_computed_values():
    w = rewards.RewardWeights()
    q_stand = np.zeros(13)
    q = np.zeros((2, 13))
    q[1, 0] = 0.5  # |q - q_stand|^2 = 0.25
    link_force = np.zeros((2, 14))
    link_force[1, [0, 3, 5]] = [5.0, 0.2, 0.05]  # two links above the 0.1 N threshold
    dq = np.zeros((2, 13))
    dq[1, :2] = [2.0, 1.0]  # |dq|^2 = 5
    ddq = np.zeros((2, 13))
    ddq[1, 0] = 100.0  # |ddq|^2 = 1e4
    ang = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    mask = np.array([1.0, 0.0, 1.0])  # pitch is the task axis (backflip)
    out = rewards.compute(
        w,
        dt=0.02,
        x=np.array([0.3, 0.2]),
        x_target=np.array([0.3, 0.3]),
        s_x=0.01,
        h=np.array([0.0, 0.1]),
        q=q,
        q_stand=q_stand,
        ang_vel=ang,
        non_target_axes=mask,
        link_contact_force=link_force,
        terminated=np.array([False, True]),
        dq=dq,
        ddq=ddq,
    )
    dt = 0.02
    # env 0: perfect: rho_task = 1, rho_stand = 1 + 1
    assert out["task"][0] == pytest.approx(dt * 1.0)
    assert out["task_stand"][0] == pytest.approx(dt * 2.0)
    assert out["total"][0] == pytest.approx(dt * 3.0)
    # env 1 by hand
    rho_task = math.exp(-(0.1**2) / 0.01)
    rho_stand = math.exp(-(0.1**2) / 0.01) + math.exp(-0.25 / 0.25)
    assert out["task"][1] == pytest.approx(dt * rho_task)
    assert out["task_stand"][1] == pytest.approx(dt * rho_task * rho_stand)
    assert out["ang"][1] == pytest.approx(dt * 0.05 * -(1.0 + 9.0))
    assert out["collision"][1] == pytest.approx(dt * -2.0)
    assert out["termination"][1] == pytest.approx(dt * -100.0)
    assert out["joint_vel"][1] == pytest.approx(dt * -5e-4 * 5.0)
    assert out["joint_acc"][1] == pytest.approx(dt * -1e-7 * 1e4)
    parts = sum(out[k][1] for k in out if k != "total")
    assert out["total"][1] == pytest.approx(parts)


# ------------------------------------------------------------------- tau(t)
def test_time_encoding_values():
    lam = 1.0
    assert time_encoding(0.0, lam) == 0.0
    assert time_encoding(1.0, lam) == pytest.approx(0.5)
    assert time_encoding(2.0, lam) == pytest.approx(8.0 / 9.0)
    assert time_encoding(0.5, 0.5) == pytest.approx(0.5)
    t = np.linspace(0, 5, 50)
    assert np.all(np.diff(time_encoding(t, lam)) > 0) and time_encoding(1e3, lam) < 1.0


def test_gravity_in_base_frame():
    np.testing.assert_allclose(gravity_in_base(np.array([[1.0, 0, 0, 0]])), [[0, 0, -1]], atol=1e-12)
    # pitched nose-down by 90 deg about +y: gravity points along the base's +x
    q = np.array([[math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0]])
    np.testing.assert_allclose(gravity_in_base(q), [[1, 0, 0]], atol=1e-12)


# --------------------------------------------------------------- curriculum
def test_curriculum_steps_exactly_as_algorithm_1():
    c = AdaptiveCurriculum(zeta=0.6, eps=0.01)
    script = [0.1, 0.59, 0.6, None, 0.7, 0.3, 0.61, 0.6]
    expected_stage = [0, 0, 1, 1, 2, 2, 3, 4]
    for rate, stage in zip(script, expected_stage):
        c.update(rate)
        assert c.stage == stage
        assert c.alpha == pytest.approx(max(0.0, 1 - 0.01 * stage))
    for _ in range(200):
        c.update(1.0)
    assert c.stage == 100 and c.alpha == 0.0 and c.finished  # floor: exactly 100 steps to alpha = 0
    restored = AdaptiveCurriculum()
    restored.load_state_dict(c.state_dict())
    assert restored.stage == 100 and restored.alpha == 0.0
    baseline = AdaptiveCurriculum(enabled=False)
    assert baseline.alpha == 0.0 and not baseline.update(1.0)
    # restarted (train --respot): where the assist is alpha, on either schedule, and fading again from there
    c.restart_at(0.3)
    assert c.stage == 70 and c.alpha == pytest.approx(0.3) and not c.finished
    c.update(0.7)
    assert c.alpha == pytest.approx(0.29)
    margin = AdaptiveCurriculum(schedule="margin")
    margin.restart_at(0.5)
    assert margin.alpha == pytest.approx(0.5)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match=r"in \(0, 1\]"):
            c.restart_at(bad)
    with pytest.raises(ValueError, match="baseline"):
        baseline.restart_at(0.3)


# ------------------------------------------------------------------- assist
def test_assist_force_only_inside_its_window_and_scaled_by_alpha():
    env = KleiynEnv(EnvConfig(num_envs=3, seed=1, truncate_first_episode=False))
    env.set_alpha(0.5)
    scap = env.assist_bodies
    others = np.setdiff1d(np.arange(env.model.nbody), scap)
    seen_steps = []
    for k in range(70):
        t_start = env.t.copy()
        # the env moves the force to the frame origin with the kinematics it
        # has when it writes xfrc_applied (those of the last substep)
        arm = env.xpos[:, scap] - env.xipos[:, scap]
        env.step(torch.zeros(3, 13))
        f = env.xfrc[:, scap, :3].copy()  # what acted during this control step
        inside = (t_start[0] >= 1.0 - 1e-9) and (t_start[0] < 1.1 - 1e-9)
        if inside:
            seen_steps.append(k)
            expected = 0.5 * f_jump(env.command, robot.TOTAL_MASS, 0.1) / 4
            np.testing.assert_allclose(f[:, :, 2], np.repeat(expected[:, None], 4, axis=1), rtol=1e-9)
            np.testing.assert_allclose(f[:, :, :2], 0.0)
            assert np.abs(env.xfrc[:, scap, 3:]).max() > 0
            np.testing.assert_allclose(env.xfrc[:, scap, 3:], np.cross(arm, env.xfrc[:, scap, :3]), atol=1e-9)
        else:
            assert np.all(f == 0.0), f"force outside the window at t={t_start[0]:.2f}"
        assert np.all(env.xfrc[:, others] == 0.0)
    assert seen_steps == [50, 51, 52, 53, 54]  # 1.0-1.1 s at 50 Hz
    env.set_alpha(0.0)
    env.reset()
    for _ in range(53):
        env.step(torch.zeros(3, 13))
    assert np.all(env.xfrc == 0.0)


def test_baseline_env_never_applies_assist():
    """Through the whole assist window, even when asked for alpha 1: no applied force, no alpha recorded;
    the EFGCL env, stepped alike, pushes."""
    forces = {}
    for assisted in (False, True):
        env = KleiynEnv(EnvConfig(num_envs=2, seed=1, assist_enabled=assisted, truncate_first_episode=False))
        env.set_alpha(1.0)
        peak = 0.0
        for _ in range(int(env.task.episode_length_s / env.control_dt) - 1):
            env.step(torch.zeros(2, 13))
            peak = max(peak, float(np.abs(env.xfrc).max()))
        forces[assisted] = (peak, float(env.episode_alpha.max()))
    assert forces[False] == (0.0, 0.0)
    assert forces[True][0] > 10.0 and forces[True][1] == 1.0, forces


def test_episode_clocks_stay_aligned_with_the_assist_window():
    env = KleiynEnv(EnvConfig(num_envs=64, seed=3))  # first episodes truncated at random lengths
    for _ in range(150):
        env.step(torch.zeros(64, 13))
        np.testing.assert_allclose(env.t, env.episode_length_buf.numpy() * env.control_dt, atol=1e-9)
    assert len(np.unique(env.t)) > 5, "episode ends were not spread out"


def test_observation_groups_and_sizes():
    env = KleiynEnv(EnvConfig(num_envs=4, truncate_first_episode=False))
    obs = env.get_observations()
    assert obs["policy"].shape == (4, 34) and obs["privileged"].shape == (4, 2)
    assert obs["policy"].dtype == torch.float32
    # standing still: gravity straight down, q near default, tau(0) = 0
    p = obs["policy"].numpy()
    np.testing.assert_allclose(p[:, 26:29], [[0, 0, -1]] * 4, atol=0.08)  # the settled PD sag tilts ~0.05 rad
    np.testing.assert_allclose(np.linalg.norm(p[:, 26:29], axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(p[:, 33], 0.0)
    settled_q = env.settled_data.qpos[env.qpos_idx]
    offsets = p[:, :13] - (settled_q - robot.DEFAULT_POSE)
    assert np.all(np.abs(offsets) <= env.task.init_joint_noise + 1e-6)
    assert np.abs(offsets).max() > 0.01 and not np.allclose(p[0], p[1]), "episodes must start differently"


def test_flight_phase_is_required_for_jump_success():
    env = KleiynEnv(EnvConfig(num_envs=2, truncate_first_episode=False))
    ids = np.arange(2)
    env.h_max_air[:] = env.command  # on target...
    env._com_z[:] = env.standing_com_height  # ...and landed
    env.flight_time[:] = [0.0, 0.2]  # but env 0 never left the ground
    assert env.success(ids).tolist() == [False, True]


def test_the_rise_is_the_drawn_masses_centre_of_mass_not_the_compiled_models():
    """The env's CoM (the Jump's rise h, its reward and success) is the mean of the links' positions weighted by
    each env's drawn masses: MuJoCo's com sensor divides by the compiled subtree mass, and uncorrected a heavier
    env read a CoM x its mass scale (at 1.08, h = +2.5 cm standing still)."""
    from efgcl_train.env import Randomization

    rand = Randomization(mass=(0.9, 1.1), payload_mass=(0.0, 1.5))
    env = KleiynEnv(EnvConfig(num_envs=6, seed=5, randomization=rand, truncate_first_episode=False))
    for _ in range(3):
        env.step(torch.zeros(env.num_envs, env.num_actions))
    m = env.model
    links = np.flatnonzero(m.body_rootid == m.body_rootid[m.body(robot.BASE_LINK).id])
    mass = np.asarray(env._mass)[:, links]
    assert np.ptp(mass.sum(axis=1)) > 0.5  # the draws differ
    expected = (mass * np.asarray(env.xipos)[:, links, 2]).sum(axis=1) / mass.sum(axis=1)
    assert np.allclose(env._com_z, expected, atol=1e-9), (env._com_z, expected)
    assert np.all(np.abs(env.height()) < 0.02), env.height()  # standing: no rise, whatever the mass


# -------------------------------------------------------------- tiny run
def test_tiny_training_run_writes_checkpoint_that_resumes(tmp_path):
    from efgcl_train.train import load_config, make_runner, train

    cfg = load_config("jump")
    cfg["env"]["num_envs"] = 16
    cfg["runner"]["num_steps_per_env"] = 8
    cfg["runner"]["save_interval"] = 1
    cfg["curriculum"]["min_episodes"] = 1
    runner = train(cfg, str(tmp_path), max_iterations=2)
    assert runner.iteration == 2
    assert (tmp_path / "model_latest.pt").exists() and (tmp_path / "model_2.pt").exists()
    lines = (tmp_path / "metrics.csv").read_text().strip().splitlines()
    assert len(lines) == 3 and lines[0].startswith("iteration")
    assert any(p.name.startswith("events.out.tfevents") for p in (tmp_path / "tb").iterdir())
    state = torch.load(tmp_path / "model_latest.pt", weights_only=False)
    state["curriculum"]["stage"] = 7  # pretend the curriculum moved on
    torch.save(state, tmp_path / "model_latest.pt")
    resumed = train(cfg, str(tmp_path), max_iterations=3)
    assert resumed.iteration == 3
    assert resumed.curriculum.stage >= 7 and resumed.env.alpha == pytest.approx(resumed.curriculum.alpha)
    fresh = make_runner(cfg, None, verbose=False)
    fresh.load(tmp_path / "model_3.pt")
    for a, b in zip(fresh.alg.get_policy().parameters(), resumed.alg.get_policy().parameters()):
        torch.testing.assert_close(a, b)
    assert len((tmp_path / "metrics.csv").read_text().strip().splitlines()) == 4
    # the spotter brought back on resuming (train --respot): the curriculum restarts at the alpha asked
    state = torch.load(tmp_path / "model_latest.pt", weights_only=False)
    state["curriculum"]["stage"] = 100  # the assist gone, as a finished teacher's
    torch.save(state, tmp_path / "model_latest.pt")
    respotted = train(cfg, str(tmp_path), max_iterations=4, respot=0.3)
    assert respotted.iteration == 4 and respotted.curriculum.stage in (70, 71)  # 71: it advanced once
    assert respotted.env.alpha == pytest.approx(respotted.curriculum.alpha) and respotted.env.alpha >= 0.29
    with pytest.raises(ValueError, match="does not exist"):
        train(cfg, str(tmp_path / "elsewhere"), max_iterations=1, respot=0.3)


def test_a_training_run_checks_its_config_once(tmp_path, monkeypatch):
    """train() checks the config and passes it down: make_runner and make_env do not check it again."""
    from efgcl_train import config, evaluate, factory
    from efgcl_train import train as train_module
    from efgcl_train.train import load_config, train

    calls, original = [], config.check_config

    def counting(cfg):
        calls.append(1)
        return original(cfg)

    # every module that calls it (grep check_config src/efgcl_train)
    for module in (config, evaluate, factory, train_module):
        monkeypatch.setattr(module, "check_config", counting)
    cfg = load_config("jump")
    cfg["env"]["num_envs"] = 16
    cfg["runner"]["num_steps_per_env"] = 8
    calls.clear()
    train(cfg, str(tmp_path), max_iterations=1)
    assert len(calls) == 1


@pytest.mark.parametrize(
    "task,links,axis",
    [("backflip", ("FL_scapula", "FR_scapula"), "pitch"), ("lateral_flip", ("FR_scapula", "BR_scapula"), "roll")],
)
def test_flip_assist_turns_the_robot_about_its_task_axis(task, links, axis):
    """The paper's flip pushes, alone (zero action), turn KLEIYN the right way about the right axis."""
    from efgcl_train.evaluate import run_episodes

    env = KleiynEnv(EnvConfig(task=task, num_envs=8, seed=2, truncate_first_episode=False))
    assert tuple(env.model.body(int(b)).name for b in env.assist_bodies) == links
    assert env.max_episode_length == 125 and env.task.command_range == (2 * math.pi, 2 * math.pi)
    env.set_alpha(1.0)
    rot = {"pitch": [], "roll": []}
    obs = env.get_observations()
    for _ in range(75):  # to t = 1.5 s
        obs, *_ = env.step(torch.zeros(8, 13))
    rot["pitch"], rot["roll"] = env.rot_pitch.copy(), env.rot_roll.copy()
    other = "roll" if axis == "pitch" else "pitch"
    assert np.all(rot[axis] > 1.0), rot
    assert np.all(np.abs(rot[other]) < 0.5), rot
    stats = run_episodes(env, lambda o: torch.zeros(8, 13))
    assert stats["success"].mean() == 0.0  # the push alone does not complete a landed flip


def test_config_keys_are_strict_and_defaults_come_from_the_sections():
    """A misspelt key, in the YAML or in --set, fails with the valid keys; each default is written once."""
    from efgcl_train.config import CurriculumSection, check_config, load_config, set_override
    from efgcl_train.env import EnvConfig

    cfg = load_config("jump")
    assert cfg["curriculum"]["min_episodes"] == CurriculumSection().min_episodes
    assert cfg["env"]["backend"] == EnvConfig().backend == "cpu"
    set_override(cfg, "env.num_envs=64")
    set_override(cfg, "runner.algorithm.learning_rate=0.0005")
    assert cfg["env"]["num_envs"] == 64 and cfg["runner"]["algorithm"]["learning_rate"] == 0.0005
    set_override(cfg, "env.reward.termination=-50.0")
    from efgcl_train.factory import make_env

    assert make_env(cfg, num_envs=1).cfg.reward.termination == -50.0  # the YAML reaches the env's dataclass
    for bad, valid in (
        ("env.num_env=64", "num_envs"),
        ("curriculum.zetta=0.5", "zeta"),
        ("runner.algorithm.learnig_rate=0.1", "learning_rate"),
        ("env.randomization.frictoin=[0.5,1.5]", "friction"),
        ("assist.force=300", "force_z"),
        ("max_iteration=5", "max_iterations"),
        ("env.reward.termnation=-10", "termination"),
    ):
        with pytest.raises(ValueError, match=valid):
            set_override(load_config("jump"), bad)
    with pytest.raises(ValueError, match="not KEY=VALUE"):
        set_override(cfg, "env.num_envs")
    with pytest.raises(ValueError, match="early_stop.iteration"):
        check_config({**load_config("jump"), "early_stop": {"success_rate": 0.9, "iteration": 3}})


def test_train_cli_refuses_a_misspelt_override(capsys):
    from efgcl_train.cli import train_main

    with pytest.raises(SystemExit) as exc:
        train_main(["--task", "jump", "--set", "env.num_env=8", "--iterations", "1"])
    assert exc.value.code == 2 and "num_envs" in capsys.readouterr().err


def test_distill_config_from_yaml_is_strict():
    from efgcl_train.distill import DistillConfig, distill_config_from

    cfg = distill_config_from({"iterations": 7, "hidden_dims": [32, 16], "randomization": {"friction": [0.5, 1.5]}})
    assert cfg.iterations == 7 and cfg.hidden_dims == (32, 16) and cfg.randomization.friction == (0.5, 1.5)
    assert cfg.final_episodes == DistillConfig().final_episodes and cfg.eval_episodes == DistillConfig().eval_episodes
    with pytest.raises(ValueError, match="iterations"):
        distill_config_from({"iteration": 7})
