"""The drivers' command gate without ROS: what a driver accepts, what it refuses (one bounded reason), and
the watchdog that damps after the last valid command grows old."""

import numpy as np
import pytest

from efgcl_interface.command import CommandGate
from kleiyn_description import robot

N = robot.NUM_JOINTS


def test_a_command_in_any_joint_order_lands_in_the_robot_order():
    gate = CommandGate(timeout_s=0.1)
    perm = np.random.default_rng(1).permutation(N)
    names = [robot.JOINT_NAMES[i] for i in perm]
    target = np.clip(robot.DEFAULT_POSE + 0.01 * np.arange(N), robot.JOINT_LOWER, robot.JOINT_UPPER)
    cmd, reason = gate.offer(0.0, names, target[perm], [], [])
    assert reason is None
    assert np.allclose(cmd.position, target) and np.all(cmd.velocity == 0) and np.all(cmd.effort == 0)
    damp, reason = gate.validate(names, [], [], [])
    assert reason is None and damp.position is None  # no position targets: damping


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda n, p, v, e: (n[:12], p[:12], v, e), "12 joint names for the robot's 13 joints"),
        (lambda n, p, v, e: (n, p[:12], v, e), "position has 12 values for 13 joints"),
        (lambda n, p, v, e: (["nope"] + n[1:], p, v, e), "unknown ['nope']"),
        (lambda n, p, v, e: (n[:1] + n[:12], p, v, e), "duplicates"),
        (lambda n, p, v, e: (n, np.r_[np.nan, p[1:]], v, e), "position contains NaN or inf"),
        (lambda n, p, v, e: (n, np.r_[10.0, p[1:]], v, e), "is outside"),
        (lambda n, p, v, e: (n, p, np.full(N, 1e3), e), "beyond its limit"),
        (lambda n, p, v, e: (n, [], np.ones(N), e), "damping command"),
        (lambda n, p, v, e: ([f"j{i}" for i in range(100000)], p, v, e), "100000 joint names"),
    ],
)
def test_bad_commands_are_refused_with_one_bounded_reason_and_the_last_valid_one_stays(change, words):
    gate = CommandGate(timeout_s=0.1)
    names, pos = list(robot.JOINT_NAMES), np.asarray(robot.DEFAULT_POSE, dtype=float)
    good, _ = gate.offer(0.0, names, pos, [], [])
    cmd, reason = gate.offer(0.01, *change(names, pos, [], []))
    assert cmd is None and words in reason and len(reason) < 300, reason
    assert gate.rejected == 1 and gate.accepted == 1 and gate.last_valid_time == 0.0  # the valid one stays
    assert good.position is not None


def test_the_watchdog_fires_once_after_the_timeout_and_a_reset_clears_it():
    gate = CommandGate(timeout_s=0.1)
    assert not gate.check_timeout(5.0)  # nothing offered yet: nothing to time out
    gate.offer(1.0, list(robot.JOINT_NAMES), robot.DEFAULT_POSE, [], [])
    assert not gate.check_timeout(1.05)
    assert gate.check_timeout(1.11) and not gate.check_timeout(1.2)  # once
    gate.offer(1.3, list(robot.JOINT_NAMES), robot.DEFAULT_POSE, [], [])  # a valid command re-arms it
    assert gate.check_timeout(1.5)
    gate.reset()
    assert gate.last_valid_time is None and not gate.check_timeout(9.0)
