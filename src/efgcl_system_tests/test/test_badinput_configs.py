"""Bad input, round two (issue 23): training configs, study specs and the training CLIs. Each refused in one
line with exit 2 before any training starts (configs checked by name, type and range, once, in config.py)."""

from pathlib import Path

import pytest
from cli import run_cli
from test_badinput_outputs import one_line_refusal

from efgcl_train.config import load_config, read_yaml, set_override

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize(
    "override, words",
    [
        ("method=nonsense", "method='nonsense': one of"),
        ("method=EFGCL", "one of ['efgcl', 'baseline']"),
        ("env.num_envs=abc", "env.num_envs='abc': must be a int"),
        ("env.num_envs=2.5", "env.num_envs=2.5"),
        ("env.num_envs=0", "outside [1,"),
        ("env.num_envs=-1", "outside [1,"),
        ("seed=abc", "seed='abc'"),
        ("threads=0", "threads=0"),
        ("task=nosuch", "task='nosuch': one of"),
        ("curriculum.zeta=.nan", "curriculum.zeta=nan"),
        ("env.action_scale=-1.0", "env.action_scale=-1.0"),
        # randomisation by the contract's gap vocabulary: the ranges a campaign gap file is held to
        ("env.randomization.mass=[-1.0,1.0]", "gap mass_scale: -1 is outside its physical range"),
        ("env.randomization.friction=[1.3,0.7]", "gap friction_scale: range [1.3, 0.7] has low > high"),
        ("env.randomization.joint_pos_noise=-0.1", "gap joint_pos_noise: spread -0.1 rad"),
        ("env.randomization.gyro_bias=.nan", "gap gyro_bias: nan is not finite"),
        ("env.randomization.latency_steps=[0,80]", "<= 50"),
        ("env.randomization.kp=[0.0,1.0]", "a gain scale must be > 0"),
        # the actuators (efgcl_interface.actuator): what only the driver model has is refused on the servos
        ("env.actuator=dc_motor", "env.actuator must be one of ['position', 'driver']"),
        ("env.randomization.motor_no_load_speed=[30.0,50.0]", "motor_no_load_speed needs env.actuator: driver"),
        ("env.pd_rate_hz=100.0", "env.pd_rate_hz needs env.actuator: driver"),
        ("env.physics_rate_hz=333.0", "must be a whole number of physics steps"),
        ("env.randomization.motor_no_load_speed=[-5.0,50.0]", "gap motor_no_load_speed: -5 rad/s is outside"),
        ("env.randomization.rotor_inertia=[-1.0,2.0]", "gap rotor_inertia_scale: -1 is outside"),
        ("env.randomization.command_latency=[0.0,0.012]", "command_latency needs env.actuator: driver"),
        ("env.randomization.command_latency=[0.0,-0.01]", "gap command_latency: -0.01 s is outside"),
    ],
)
def test_badinput_train_overrides(tmp_path, override, words, cli_mode):
    proc = run_cli(cli_mode, "efgcl_train", "train", "--task", "jump", "--set", override, "--log-dir", tmp_path / "run")
    assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr, proc.stderr[-800:]
    assert not (tmp_path / "run").exists()


def test_train_gaps_maps_a_gap_file_through_the_vocabulary(tmp_path, cli_mode):
    """train --gaps: the randomisation of a gap file's ranges (identify's, a campaign's), refused in one line
    where the file is not one, or where it draws a motor term the config's servos cannot model."""
    from efgcl_interface.gaps import load_gap_file, training_randomization
    from kleiyn_description import robot

    fields, missing = training_randomization(load_gap_file(str(ROOT / "config/campaign/default.yaml"))[0], 0.02)
    assert fields["mass"] == [0.92, 1.08] and fields["latency_steps"] == [0, 1] and fields["gyro_bias"] == 0.02
    # what training cannot randomise is what the file names as beyond the students' training; the payload's
    # mass and the joints' friction it can (since the closed loop's third fine-tune), and the committed
    # (actuator-aware) students were trained with them
    beyond = set(load_gap_file(str(ROOT / "config/campaign/default.yaml"))[1])
    assert set(missing) == beyond, missing
    assert fields["payload_mass"] == [0.0, 0.5] and fields["joint_friction"] == [0.5, 2.0]
    line = tmp_path / "line.yaml"
    line.write_text("driver:\n  motor_no_load_speed: [30.0, 60.0]\n  motor_strength: [0.8, 1.0]\n")
    train = ["--task", "jump", "--log-dir", tmp_path / "run"]
    for extra, words in (
        (["--gaps", str(line)], "motor_no_load_speed needs env.actuator: driver"),
        (["--gaps", str(tmp_path / "none.yaml")], "none.yaml"),
        (["--gaps", str(ROOT / "config/train/jump.yaml")], "unknown key"),
    ):
        proc = run_cli(cli_mode, "efgcl_train", "train", *train, *extra)
        assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr, proc.stderr[-800:]
        assert not (tmp_path / "run").exists()
    # with the driver actuators the file's ranges are the config's
    cfg = load_config("jump")
    from efgcl_train.cli import gap_randomization
    from efgcl_train.config import check_config

    cfg["env"]["randomization"] = {**cfg["env"].get("randomization", {}), **gap_randomization(str(line))}
    for item in ("env.actuator=driver", f"env.physics_rate_hz={1.0 / robot.PHYSICS_DT * 5}"):
        set_override(cfg, item)
    checked = check_config(cfg)
    assert checked["env"]["randomization"]["motor_no_load_speed"] == [30.0, 60.0]


def test_badinput_config_files(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\nseed: 1\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(ValueError, match="comes back to itself"):
        read_yaml(tmp_path / "a.yaml")
    (tmp_path / "c.yaml").write_text("base: missing.yaml\n")
    with pytest.raises(ValueError, match="missing.yaml"):
        read_yaml(tmp_path / "c.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="a mapping of sections, not a list"):
        read_yaml(tmp_path / "list.yaml")
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(ValueError, match="is empty"):
        read_yaml(tmp_path / "empty.yaml")
    cfg = load_config("jump")
    assert set_override(cfg, "env.num_envs=64")["env"]["num_envs"] == 64  # a good value still goes through


def test_badinput_study_specs(tmp_path, cli_mode):
    cases = {
        "seed.yaml": ("task: jump\nout: o\niterations: 2\nseed: [1]\nvariants: {a: {}}\n", "unknown key ['seed']"),
        "budget.yaml": ("task: jump\nout: o\niterations: 2\nbudget: 10\nvariants: {a: {}}\n", "unknown key ['budget']"),
        "sets.yaml": (
            "task: jump\nout: o\niterations: 2\nvariants: {a: {sets: {seed: 1}}}\n",
            "variant 'a': unknown key ['sets']",
        ),
        "empty.yaml": ("", "a mapping of study keys"),
        "zero.yaml": ("task: jump\nout: o\niterations: 0\nvariants: {a: {}}\n", "iterations must be an integer >= 1"),
    }
    for name, (text, words) in cases.items():
        (tmp_path / name).write_text(text)
        one_line_refusal(run_cli(cli_mode, "efgcl_train", "study", tmp_path / name), words)
    for path in sorted((ROOT / "config" / "studies").glob("*.yaml")):  # the shipped ones still load
        from efgcl_train.study_spec import load_study

        load_study(str(path))


@pytest.mark.parametrize(
    "override, words",
    [
        ("runner.num_steps_per_env=[1,2]", "runner.num_steps_per_env=[1, 2]: must be a int (like 24)"),
        ("runner.algorithm.learning_rate=abc", "runner.algorithm.learning_rate='abc': must be a float"),
        ("runner.algorithm.learning_rate=0.0", "runner.algorithm.learning_rate=0.0: outside (0.0, 1.0]"),
        ("runner.actor.hidden_dims=abc", "runner.actor.hidden_dims='abc': must be a list (like [256, 128, 64])"),
        ("runner.actor.hidden_dims=[256,abc]", "must be a list"),
        ("runner.actor=3", "runner.actor=3: must be a section"),
        ("env.reward.joint_vel=[1,2]", "env.reward.joint_vel=[1, 2]: must be a finite number"),
        ("runner.save_interval=0", "runner.save_interval=0: outside [1,"),
    ],
)
def test_badinput_runner_and_reward_keys_are_checked_by_kind_not_only_name(override, words):
    """Round three: these passed the name check and failed deep inside rsl_rl (or divided by zero after the first
    iteration, for save_interval=0). Checked where the config is, in-process; the CLI prints the same line."""
    with pytest.raises(ValueError) as exc:
        set_override(load_config("jump"), override)
    assert words in str(exc.value), str(exc.value)


def test_badinput_train_respot_without_a_run_to_resume_or_outside_0_1(tmp_path, cli_mode):
    run = tmp_path / "run"
    for extra, words in (
        (["--respot", "0.3"], "--respot restarts a resumed run's curriculum"),
        (["--respot", "0.3", "--no-resume"], "--respot restarts a resumed run's curriculum"),
        (["--respot", "1.5"], "--respot 1.5: an assist in (0, 1]"),
        (["--respot", "0.3", "--method", "baseline"], "the baseline has no curriculum"),
    ):
        proc = run_cli(cli_mode, "efgcl_train", "train", "--task", "jump", "--log-dir", run, *extra)
        assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr, proc.stderr[-800:]
        assert not run.exists()


def test_badinput_train_resume_from_a_truncated_or_empty_checkpoint(tmp_path, cli_mode):
    run = tmp_path / "run"
    run.mkdir()
    for content in (b"", b"PK\x03\x04 truncated"):
        (run / "model_latest.pt").write_bytes(content)
        proc = run_cli(cli_mode, "efgcl_train", "train", "--task", "jump", "--log-dir", run, "--iterations", 1)
        one_line_refusal(proc, "train: cannot resume:", "is not a readable checkpoint", "--no-resume")


@pytest.mark.cli
def test_train_stopped_by_ctrl_c_says_one_line_and_keeps_its_checkpoint(tmp_path):
    """SIGINT (a user's Ctrl-C) mid-run: one line on stderr, exit 130, and the checkpoint the next run resumes."""
    import signal
    import subprocess
    import time

    from efgcl_testing.ros_harness import executable, stop_signal_for_children

    run = tmp_path / "run"
    cmd = [executable("efgcl_train", "train"), "--task", "jump", "--log-dir", str(run), "--iterations", "100000"]
    cmd += ["--set", "env.num_envs=16", "--set", "runner.num_steps_per_env=8", "--set", "runner.save_interval=1000"]
    stop_signal_for_children()  # a suite run as a background job ignores SIGINT, and train would inherit that
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        for line in proc.stdout:  # an iteration's progress line: the run is in the loop
            if "] it " in line or time.monotonic() > deadline:
                break
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("train: interrupted"), err[-2000:]
    assert (run / "model_latest.pt").exists()
