"""Policy interface: parity with training, artifact validation, controller safety (no DDS)."""

import math

import numpy as np
import pytest
import torch
from artifact_edit import edit_metadata
from efgcl_driver_shell.driver_node import DriverMessages
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState

from efgcl_interface.artifact import ArtifactError, load_artifact
from efgcl_policy_node.controller import Controller, ControllerConfig, State, imu_arrays, joint_state_arrays
from efgcl_sim_bridge.simulator import Simulator
from efgcl_train.env import EnvConfig, KleiynEnv
from efgcl_train.export import export_student
from efgcl_train.student import StudentPolicy
from kleiyn_description import robot


@pytest.fixture(scope="module")
def env():
    e = KleiynEnv(EnvConfig(num_envs=4, seed=5, truncate_first_episode=False))
    torch.manual_seed(0)
    for _ in range(57):  # into the jump window, with moving joints and a tilted base
        e.step(0.8 * torch.randn(4, 13))
    return e


@pytest.fixture(scope="module")
def artifact_path(tmp_path_factory, env):
    torch.manual_seed(1)
    student = StudentPolicy(34, 5, 13, 2)
    path = tmp_path_factory.mktemp("art") / "student.pt"
    export_student(student, env.interface, 5, str(path), {"note": "untrained, for tests"})
    return path


def test_node_builds_the_training_observation(env, artifact_path):
    """Same state -> same observation: training env vs. bridge messages -> policy node."""
    art = load_artifact(str(artifact_path), robot.description())
    sim = Simulator(physics_dt=0.005)
    shuffled = list(reversed(robot.JOINT_NAMES))  # a driver may publish joints in any order
    order = np.array([robot.JOINT_NAMES.index(n) for n in shuffled])
    expected = env.get_observations()["policy"].numpy()
    for i in range(env.num_envs):
        sim.data.qpos[:] = env.qpos[i]
        sim.data.qvel[:] = env.qvel[i]
        ctl = Controller(art, ControllerConfig(command=float(env.command[i])))
        # the bytes the driver publishes, as a node receives them
        js_data, imu_data, _ = DriverMessages(shuffled, "imu_link", sim.link_transforms()).sensors(sim, order)
        js, imu = deserialize_message(js_data, JointState), deserialize_message(imu_data, Imu)
        assert list(js.name) == shuffled and imu.header.frame_id == "imu_link"
        assert ctl.on_joint_state(*joint_state_arrays(js), now=1.0) is None
        assert ctl.on_imu(*imu_arrays(imu), now=1.0) is None
        ctl.run_start = 1.0 - env.t[i]  # the node's episode clock reads the env's t
        np.testing.assert_allclose(ctl.observation(1.0)[0], expected[i], atol=2e-6)


def test_artifact_round_trip_and_metadata(artifact_path, env):
    art = load_artifact(str(artifact_path), robot.description())
    assert art.interface.joint_names == list(robot.JOINT_NAMES)
    assert art.interface.history_length == 5 and art.interface.obs_dim == 170
    assert art.interface.kp == robot.KP.tolist() and art.interface.control_dt == pytest.approx(0.02)
    assert art.interface.command_range == env.task.command_range
    assert art.training["note"] == "untrained, for tests" and "code_revision" in art.training
    x = torch.randn(3, 170)
    np.testing.assert_array_equal(art.module(x).detach().numpy(), art.act(x.numpy()))


@pytest.mark.parametrize(
    "edit,message",
    [
        (lambda m: {**m, "joint_names": list(reversed(m["joint_names"]))}, "joint order differs"),
        (lambda m: {**m, "joint_names": m["joint_names"][:-1] + ["tail_joint"]}, "joint names differ"),
        (lambda m: {**m, "kp": [1.0] * 13}, "kp differs"),
        (lambda m: {**m, "default_pose": m["default_pose"][:12]}, "default_pose has 12 values"),
        (lambda m: {**m, "history_length": 3}, "does not accept its declared input"),
        (lambda m: {**m, "robot": "go2"}, "robot 'go2'"),
    ],
)
@pytest.mark.parametrize("suffix", [".pt", ".onnx"])
def test_metadata_mismatch_is_refused(artifact_path, tmp_path, edit, message, suffix):
    """Either format: the same checks against the robot description."""
    bad = edit_metadata(artifact_path.with_suffix(suffix), tmp_path / f"bad{suffix}", edit)
    with pytest.raises(ArtifactError, match=message):
        load_artifact(str(bad), robot.description())


@pytest.mark.parametrize("suffix", [".pt", ".onnx"])
def test_missing_metadata_is_refused(artifact_path, tmp_path, suffix):
    bad = edit_metadata(artifact_path.with_suffix(suffix), tmp_path / f"nometa{suffix}", lambda m: None)
    with pytest.raises(ArtifactError, match="no embedded metadata.json"):
        load_artifact(str(bad))


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty"])
def test_corrupt_file_gives_a_clear_error(artifact_path, tmp_path, damage):
    bad = tmp_path / "corrupt.pt"
    data = artifact_path.read_bytes()
    bad.write_bytes({"truncate": data[: len(data) // 2], "garbage": b"\x00not a zip" * 100, "empty": b""}[damage])
    with pytest.raises(ArtifactError, match="not a readable TorchScript archive"):
        load_artifact(str(bad))
    with pytest.raises(ArtifactError, match="does not exist"):
        load_artifact(str(tmp_path / "missing.pt"))


# ------------------------------------------------------------- controller
def _fresh(ctl, now, q=None, quat=(1.0, 0, 0, 0)):
    q = robot.DEFAULT_POSE if q is None else q
    assert ctl.on_joint_state(list(robot.JOINT_NAMES), q, np.zeros(13), now) is None
    assert ctl.on_imu(list(quat), [0.0, 0.0, 0.0], now) is None


def _ready_controller(artifact_path, **kw):
    art = load_artifact(str(artifact_path), robot.description())
    ctl = Controller(art, ControllerConfig(command=0.25, stand_up_duration=0.5, **kw))
    now = 0.0
    _fresh(ctl, now)
    assert ctl.tick(now).state == State.PASSIVE  # gains not verified yet
    ctl.gains_verified = True
    while ctl.state != State.READY:
        now += 0.02
        _fresh(ctl, now)
        ctl.tick(now)
    return ctl, now


def test_state_machine_stand_up_ready_run_hold(artifact_path):
    ctl, now = _ready_controller(artifact_path)
    assert ctl.transitions[:2] == [
        "PASSIVE -> STAND_UP: sensors fresh, gains verified, upright",
        "STAND_UP -> READY: standing at the default pose",
    ]
    ok, _ = ctl.start(now)
    assert ok and ctl.state == State.RUNNING
    ts = []
    while ctl.state == State.RUNNING:
        _fresh(ctl, now)
        cmd = ctl.tick(now)
        if cmd.state == State.RUNNING:
            ts.append(cmd.t)
            assert cmd.position is not None and np.all(cmd.position >= robot.JOINT_LOWER)
        now += 0.02
    assert ts[0] == 0.0 and ts[-1] == pytest.approx(1.98) and ctl.state == State.HOLD
    assert not ctl.start(now)[0]


def test_stand_up_interpolates_from_the_measured_pose(artifact_path):
    art = load_artifact(str(artifact_path), robot.description())
    ctl = Controller(art, ControllerConfig(command=0.25, stand_up_duration=1.0))
    ctl.gains_verified = True
    crouch = robot.DEFAULT_POSE + 0.3
    _fresh(ctl, 0.0, q=crouch)
    first = ctl.tick(0.0)
    np.testing.assert_allclose(first.position, crouch)
    _fresh(ctl, 0.5, q=crouch)
    np.testing.assert_allclose(ctl.tick(0.5).position, crouch - 0.15)


@pytest.mark.parametrize("which", ["joint_states", "imu"])
def test_stale_sensor_faults_with_damping(artifact_path, which):
    ctl, now = _ready_controller(artifact_path)  # both sensors fresh at `now`

    def refresh_the_other(t):
        if which == "imu":
            ctl.on_joint_state(list(robot.JOINT_NAMES), robot.DEFAULT_POSE, np.zeros(13), t)
        else:
            ctl.on_imu([1.0, 0, 0, 0], [0, 0, 0], t)

    refresh_the_other(now + 0.039)
    assert ctl.tick(now + 0.039).state != State.FAULT  # within 2 control periods
    refresh_the_other(now + 0.041)
    cmd = ctl.tick(now + 0.041)
    assert cmd.state == State.FAULT and cmd.position is None and f"{which} stale" in ctl.reason
    _fresh(ctl, now + 0.06)
    assert ctl.tick(now + 0.06).state == State.FAULT  # a fault latches


def test_tilt_beyond_limit_faults(artifact_path):
    ctl, now = _ready_controller(artifact_path)
    now += 0.02
    _fresh(ctl, now, quat=(np.cos(0.5), np.sin(0.5), 0, 0))  # 1 rad roll
    assert ctl.tick(now).state == State.FAULT and "orientation beyond limits" in ctl.reason


def test_nan_in_observation_or_action_faults(artifact_path):
    ctl, now = _ready_controller(artifact_path)
    ctl.start(now)
    q = robot.DEFAULT_POSE.copy()
    q[3] = np.nan
    # a NaN reading is rejected (the last good one stays) and, if nothing good follows, goes stale
    assert "NaN" in ctl.on_joint_state(list(robot.JOINT_NAMES), q, np.zeros(13), now + 0.02)
    assert "NaN" in ctl.on_imu([1.0, 0, 0, 0], [np.nan, 0, 0], now + 0.02)
    assert ctl.tick(now + 0.02).state == State.RUNNING and np.all(np.isfinite(ctl.last_obs))
    assert ctl.tick(now + 0.05).state == State.FAULT and "stale" in ctl.reason
    ctl2, now = _ready_controller(artifact_path)
    ctl2.start(now)
    ctl2.artifact.module = torch.jit.script(_NanPolicy())
    _fresh(ctl2, now)
    assert ctl2.tick(now).state == State.FAULT and "NaN/inf in the policy action" in ctl2.reason


class _NanPolicy(torch.nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.full((x.shape[0], 13), float("nan"))


def test_bad_sensor_messages_are_rejected_and_keep_the_last_state(artifact_path):
    art = load_artifact(str(artifact_path), robot.description())
    ctl = Controller(art, ControllerConfig(command=0.25))
    assert "unknown ['x']" in ctl.on_joint_state(["x"] * 13, np.zeros(13), np.zeros(13), 0.0)
    assert "positions" in ctl.on_joint_state(list(robot.JOINT_NAMES), np.zeros(12), np.zeros(13), 0.0)
    assert "unit quaternion" in ctl.on_imu([0, 0, 0, 0], [0, 0, 0], 0.0)
    assert ctl.q is None and ctl.quat is None
    with pytest.raises(ValueError, match="outside the policy's trained range"):
        Controller(art, ControllerConfig(command=2.0))


def test_metadata_carries_the_success_test_and_the_conventions(artifact_path, env):
    """A stranger with the .pt file alone learns how the motion is judged and how to build the input."""
    iface = load_artifact(str(artifact_path), robot.description()).interface
    test = iface.success_test()
    assert (test.kind, test.target_tol, test.landing_tol, test.min_flight_time) == ("jump_height", 0.1, 0.1, 0.05)
    conv = iface.conventions
    for key in ("joint_pos", "gravity", "tau", "history", "action", "pd_law", "start", "command"):
        assert isinstance(conv[key], str) and conv[key], key
    assert conv["control_rate_hz"] == pytest.approx(50.0) and conv["pd_rate_hz"] == pytest.approx(200.0)
    assert "oldest first" in conv["history"] and "first observation" in conv["history"]
    assert conv["nominal_evaluation"]["friction"] == list(env.cfg.randomization.friction)
    # the env judges episodes with the very same test (one definition)
    assert env.success_test == test


@pytest.mark.parametrize("task,axis", [("backflip", "pitch"), ("lateral_flip", "roll")])
def test_flip_tasks_judge_rotation_about_their_axis_with_the_env_sign(task, axis):
    from efgcl_interface.success import AXES, ROTATION_SIGN
    from efgcl_train.tasks import make_task

    test = make_task(task).success_test()
    assert test.kind == "rotation" and test.rotation_axis == axis and test.axis_index == AXES[axis]
    assert test.rotation_sign == ROTATION_SIGN
    assert test.judge(2 * np.pi, 2 * np.pi - 0.29, 0.05, 0.1) and not test.judge(2 * np.pi, 2 * np.pi - 0.31, 0.05, 0.1)
    assert not test.judge(2 * np.pi, 2 * np.pi, 0.05, 0.5)  # not upright at the end


def test_a_landing_stumble_in_hold_is_held_not_damped(artifact_path):
    """Past max_tilt (0.8) but under max_tilt_hold (1.2) after the motion: hold the pose; beyond: FAULT."""
    ctl, now = _ready_controller(artifact_path, auto_start=True, ready_duration=0.0)
    while ctl.state != State.HOLD:
        now += 0.02
        _fresh(ctl, now)
        ctl.tick(now)
    roll = 0.9
    _fresh(ctl, now + 0.02, quat=(math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0))
    assert ctl.tick(now + 0.02).state == State.HOLD
    roll = 1.3
    _fresh(ctl, now + 0.04, quat=(math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0))
    assert ctl.tick(now + 0.04).state == State.FAULT
