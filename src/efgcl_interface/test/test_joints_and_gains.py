"""The one joint-reordering helper and the one gain check (issue 25), without ROS."""

import numpy as np
import pytest

from efgcl_interface.gains import gain_problem, gains_from_reply
from efgcl_interface.joints import JointOrder
from kleiyn_description import robot


def test_joint_order_converts_both_ways_and_explains_a_mismatch():
    order = JointOrder(robot.JOINT_NAMES)
    rng = np.random.default_rng(0)
    names = list(rng.permutation(robot.JOINT_NAMES))
    values = np.arange(13.0)  # values[i] belongs to names[i]
    ours = order.from_named(names, values)
    for i, n in enumerate(robot.JOINT_NAMES):
        assert ours[i] == values[names.index(n)]
    scattered = np.empty(13)
    scattered[order.positions_of(names)] = values
    assert np.array_equal(scattered, ours)
    assert order.mismatch(names) is None
    assert order.mismatch(names[:12]) == "12 joint names for the robot's 13 joints"
    bad = order.mismatch(["x"] + names[1:], "the policy")
    assert bad.startswith("joint names do not match the policy: unknown ['x'], missing [") and len(bad) < 200
    assert "duplicates" in order.mismatch(names[1:] + names[1:2])
    huge = order.mismatch([f"j{i}" for i in range(100000)])
    assert len(huge) < 100
    with pytest.raises(ValueError, match="repeat"):
        JointOrder(["a", "a"])


class _Value:
    def __init__(self, strings=(), doubles=()):
        self.string_array_value, self.double_array_value = list(strings), list(doubles)


def test_gain_check_by_name_with_bounded_reasons():
    order = JointOrder(robot.JOINT_NAMES)
    names = list(reversed(robot.JOINT_NAMES))
    kp, kd = robot.KP[::-1].tolist(), robot.KD[::-1].tolist()
    reply = [_Value(strings=names), _Value(doubles=kp), _Value(doubles=kd)]
    assert gain_problem(order, *gains_from_reply(reply), robot.KP, robot.KD) is None
    assert "13 joint_names but 12 kp" in gain_problem(order, names, kp[:12], kd, robot.KP, robot.KD)
    off = [k * 2 for k in kp]
    reason = gain_problem(order, names, off, kd, robot.KP, robot.KD)
    assert reason.startswith("PD gain mismatch between the driver and the policy: ") and "... 10 more" in reason
    assert f"{robot.JOINT_NAMES[0]}: driver kp {2 * robot.KP[0]:g}" in reason
    assert "do not match" in gain_problem(order, ["x"] + names[1:], kp, kd, robot.KP, robot.KD)
    with pytest.raises(ValueError, match="expected joint_names, kp, kd"):
        gains_from_reply(reply[:2])
