"""The committed students on a second physics engine, through the policy node's Controller without ROS
(efgcl_tools.engine_rollout): PyBullet from the URDF alone, the students' nominal command, no gap. The
campaign through the nodes (results/transfer.md) is the gate; this is the check a change to either engine or
the students must keep passing."""

import pytest
from conftest import ROOT
from efgcl_tools.engine_rollout import rollout

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("task", ["jump", "backflip", "lateral_flip"])
def test_each_student_succeeds_on_pybullet_at_1khz(task):
    m = rollout(str(ROOT / "policies" / f"{task}_student.pt"), "bullet", pd_rate=1000.0)
    assert m["success"], m
    assert m["states"][:4] == ["STAND_UP", "READY", "RUNNING", "HOLD"], m["states"]


def test_the_same_rollout_on_mujoco_succeeds_and_a_starved_motor_fails():
    """The check can fail: the same Backflip with the motors at a third of their torque does not turn over."""
    from efgcl_driver_shell.engine import RealityGap

    policy = str(ROOT / "policies" / "backflip_student.pt")
    assert rollout(policy, "mujoco")["success"]
    weak = rollout(policy, "mujoco", gap=RealityGap(motor_strength=0.33))
    assert not weak["success"], weak
