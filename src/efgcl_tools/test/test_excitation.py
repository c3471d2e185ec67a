"""The excitation motion (efgcl_tools.excitation): an artifact the policy node plays like a student, moving every
joint slowly back and forth with the feet where they stand, and how identify tells such a recording from a
stand and a motion (identify_replay.recording_kind)."""

import math
from pathlib import Path

import numpy as np
import pytest
from efgcl_tools.excitation import build_interface, joint_roles, main, motion_defaults, write

from efgcl_interface.artifact import load_artifact
from efgcl_policy_node.controller import Controller, ControllerConfig
from efgcl_tools import identify_replay as ir
from kleiyn_description import kinematics, robot

ROOT = Path(__file__).resolve().parents[3]
COMMITTED = ROOT / "policies" / "excitation.pt"


def targets_at(artifact, t):
    """The joint targets the artifact commands at time t since RUNNING began (the node's observation of it)."""
    iface = artifact.interface
    obs = iface.observation(robot.DEFAULT_POSE, np.zeros(robot.NUM_JOINTS), [1.0, 0.0, 0.0, 0.0], np.zeros(3), 0.0, t)
    return iface.action_to_target(artifact.act(np.tile(obs, (1, iface.history_length))))[0]


def closed_form(t, s):
    """The motion as its docstring states it (rad offsets from the default pose)."""
    ramp = lambda x: 0.5 - 0.5 * math.cos(math.pi * min(max(x, 0.0), 1.0))  # noqa: E731
    env = ramp(t / s["ramp"]) * ramp((s["duration"] - t) / s["ramp"])
    out = np.zeros(robot.NUM_JOINTS)
    roles = joint_roles()
    for i in roles["thigh"]:
        out[i] = s["squat_amplitude"] * math.sin(2 * math.pi * s["squat_hz"] * t) * env
    for i in roles["calf"]:
        out[i] = -2 * s["squat_amplitude"] * math.sin(2 * math.pi * s["squat_hz"] * t) * env
    for i in roles["scapula"]:
        out[i] = s["sway_amplitude"] * math.sin(2 * math.pi * s["sway_hz"] * t) * env
    for i in roles["waist"]:
        out[i] = s["waist_amplitude"] * math.sin(2 * math.pi * s["waist_hz"] * t) * env
    return out


@pytest.fixture(scope="module")
def committed():
    return load_artifact(str(COMMITTED), robot.description())


def test_the_committed_excitation_is_what_the_tool_writes_with_its_defaults(committed, tmp_path):
    fresh = tmp_path / "excitation.pt"
    write(fresh, motion_defaults())
    again = load_artifact(str(fresh), robot.description())
    assert again.interface == committed.interface
    for t in np.linspace(0.0, 9.0, 37):
        assert np.array_equal(targets_at(again, t), targets_at(committed, t)), t


def test_the_motion_follows_its_stated_form_from_the_observations_time_and_rests_before_and_after(committed):
    s = motion_defaults()
    assert committed.interface.episode_length_s == s["duration"]
    for t in np.linspace(0.0, s["duration"], 161):
        # the time comes back from tau in float32: at 8 s within ~1e-4 s, so within 1e-4 rad of the stated motion
        np.testing.assert_allclose(targets_at(committed, t) - robot.DEFAULT_POSE, closed_form(t, s), atol=1e-4)
    for t in (0.0, s["duration"], s["duration"] + 1.0, 20.0):
        np.testing.assert_allclose(targets_at(committed, t), robot.DEFAULT_POSE, atol=1e-6)
    peak = max(np.max(np.abs(targets_at(committed, t) - robot.DEFAULT_POSE)) for t in np.linspace(0, 8, 81))
    assert 0.2 < peak <= 2 * s["squat_amplitude"] + 1e-6  # the calves move most, and no more than stated


def test_the_squat_keeps_each_foot_under_its_hip(committed):
    """thigh +a, calf -2a moves a foot straight up and down under its hip: along the body within 5 mm over the
    motion, where a thigh alone moved 0.12 rad swings it about 4 cm."""
    legs = kinematics.BodyKinematics(robot.JOINT_NAMES, robot.FOOT_NAMES, robot.BASE_LINK)
    rest = legs.foot_positions(robot.DEFAULT_POSE)
    squat = joint_roles()["thigh"] + joint_roles()["calf"]  # (the sway and the waist move the feet sideways)
    moved = []
    for t in np.linspace(0, 8, 81):
        q = robot.DEFAULT_POSE.copy()
        q[squat] = targets_at(committed, t)[squat]
        moved.append(legs.foot_positions(q) - rest)
    along = max(float(np.max(np.abs(m[:, 0]))) for m in moved)
    height = max(float(np.max(np.abs(m[:, 2]))) for m in moved)
    assert along < 0.005 and height > 0.03, (along, height)
    thigh_only = robot.DEFAULT_POSE.copy()
    thigh_only[joint_roles()["thigh"]] += 0.12
    assert np.max(np.abs(legs.foot_positions(thigh_only)[:, 0] - rest[:, 0])) > 0.03


def test_the_policy_node_takes_it_as_a_student_and_judges_a_stand_a_success(committed):
    iface = committed.interface
    assert iface.task == "excitation" and iface.command_range == (0.0, 0.0)
    assert iface.conventions["pd_rate_hz"] == 200.0  # a slow motion: a 200 Hz PD loop plays it
    controller = Controller(committed, ControllerConfig(command=0.0))
    assert controller.cfg.max_tilt_running == 1.2  # the Jump's limits: it never turns over
    test = iface.success_test()
    assert test.judge(0.0, 0.0, 0.01, 0.05, flight_time=0.0)  # still standing where it began
    assert not test.judge(0.0, 0.0, -0.2, 0.05, flight_time=0.0)  # sunk 0.2 m: fallen to its belly
    assert not test.judge(0.0, 0.0, 0.0, 0.6, flight_time=0.0)  # tipped over


@pytest.mark.parametrize(
    "args, words",
    [
        (["--squat-amplitude", "0.4"], ["--squat-amplitude", "(0, 0.25]"]),
        (["--squat-hz", "3"], ["--squat-hz", "slow"]),
        (["--duration", "1"], ["--duration"]),
        (["--waist-amplitude", "nan"], ["finite"]),
    ],
)
def test_bad_settings_are_refused_in_one_line(tmp_path, capsys, args, words):
    out = tmp_path / "e.pt"
    assert main(["--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err
    assert not out.exists()


def test_an_existing_file_is_kept_without_force(tmp_path, capsys):
    out = tmp_path / "e.pt"
    out.write_bytes(b"a user's file")
    assert main(["--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert out.read_bytes() == b"a user's file"
    assert main(["--out", str(out), "--force", "--duration", "4"]) == 0
    assert load_artifact(str(out)).interface.episode_length_s == 4.0


def _recording(targets):
    n = len(targets)
    t = np.arange(n, dtype=np.int64) * 20_000_000
    q = np.array(targets)
    empty = np.zeros((0, 3))
    return ir.Recording("r", t, q, np.zeros_like(q), None, t[:0], empty, empty, np.zeros((0, 4)), t, list(q))


def test_a_recording_is_told_an_excitation_by_its_commands_turning_back_without_a_flight(committed):
    times = np.arange(0.0, 8.0, 0.02)
    squat = [targets_at(committed, x) for x in times]
    # a stand-up: from a crouch to the default pose, then held
    crouch = robot.DEFAULT_POSE + np.where(np.arange(robot.NUM_JOINTS) % 3 == 2, 0.6, 0.0)
    stand = [crouch + (robot.DEFAULT_POSE - crouch) * min(x / 2.0, 1.0) for x in times]
    assert ir.reversals(_recording(squat)) >= ir.EXCITATION_REVERSALS
    assert ir.reversals(_recording(stand)) == 0
    assert ir.recording_kind(_recording(squat), len(times)) == "excitation"
    assert ir.recording_kind(_recording(stand), len(times)) == "stand"
    assert ir.recording_kind(_recording(squat), len(times) - 10) == "motion"  # a window cut at a touchdown


def test_the_interface_is_built_from_the_robot_description():
    iface = build_interface(motion_defaults())
    assert iface.mismatches(robot.description()) == []
    assert iface.conventions["excitation"] == motion_defaults()
