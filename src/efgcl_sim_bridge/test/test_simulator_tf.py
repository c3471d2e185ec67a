"""The simulator's TF tree (Simulator.link_transforms) against the URDF's kinematics."""

import mujoco
import numpy as np
import pytest

from efgcl_sim_bridge.simulator import MotorCommand, Simulator
from kleiyn_description import kinematics, robot


def test_urdf_kinematics_from_joint_positions_equal_mujocos_link_poses():
    """What the state publisher sends from /joint_states is what the simulator's link poses give."""
    sim = Simulator()
    target = robot.DEFAULT_POSE + np.linspace(-0.4, 0.4, robot.NUM_JOINTS)
    sim.command(MotorCommand(target, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS)))
    sim.step(200)
    q, _, _ = sim.joint_state()
    from_urdf = {c: (p, x, r) for p, c, x, r in kinematics.moving_transforms(dict(zip(robot.JOINT_NAMES, q)))}
    from_sim = {c: (p, x, r) for p, c, x, r in sim.link_transforms()[1:]}
    assert sorted(from_urdf) == sorted(from_sim) and len(from_sim) == robot.NUM_JOINTS
    for child, (parent, xyz, quat) in from_sim.items():
        assert from_urdf[child][0] == parent
        np.testing.assert_allclose(from_urdf[child][1], xyz, atol=1e-9)
        assert min(np.abs(from_urdf[child][2] - quat).max(), np.abs(from_urdf[child][2] + quat).max()) < 1e-9


def test_body_kinematics_from_the_urdf_put_the_feet_and_the_com_where_mujoco_has_them():
    """The robot side's foot positions and centre of mass (encoders + URDF, no simulator) equal MuJoCo's foot
    geoms and whole-body centre of mass."""
    sim = Simulator()
    legs = kinematics.BodyKinematics(robot.JOINT_NAMES, robot.FOOT_NAMES, robot.BASE_LINK)
    rng = np.random.default_rng(3)
    for _ in range(3):
        target = np.clip(
            robot.DEFAULT_POSE + rng.uniform(-0.5, 0.5, robot.NUM_JOINTS), robot.JOINT_LOWER, robot.JOINT_UPPER
        )
        sim.command(MotorCommand(target, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS)))
        sim.step(150)
        q, _, _ = sim.joint_state()
        pos, rot, *_ = sim.ground_truth()
        world = sim.foot_positions()
        mujoco.mj_comPos(sim.model, sim.data)  # of the current positions (a step's own is a step old)
        com = sim.data.subtree_com[sim.base]
        r = kinematics.quat_to_rotation(rot)
        in_base = (world - pos) @ r  # R^T (p - p_base), row by row
        np.testing.assert_allclose(legs.foot_positions(q), in_base, atol=1e-9)
        _, _, com_base, _ = legs.evaluate(q, np.zeros(robot.NUM_JOINTS))
        np.testing.assert_allclose(com_base, (np.asarray(com) - pos) @ r, atol=1e-6)


def test_the_ground_truth_rotation_is_the_turn_of_a_spinning_body():
    """sim/rotation (Engine.base_rotation, integrated at the physics rate): the robot thrown spinning about its
    base y axis (a principal axis: the robot is left-right symmetric) turns as far as the integral says, in the
    pose itself: 2 s at 2 rad/s, past pi (no wrap)."""
    sim = Simulator()
    sim.data.qpos[2] = 30.0  # high above the ground: no contact in 2 s of falling
    sim.data.qvel[:] = 0.0
    sim.data.qvel[4] = 2.0  # rad/s about the base's y axis (a free joint's angular velocity is in the body frame)
    mujoco.mj_forward(sim.model, sim.data)
    sim.base_rotation[:] = 0.0
    sim._last_rate = sim.true_base_rate()
    sim.step(2000)
    _, quat, *_ = sim.ground_truth()
    w, x, y, z = quat
    pitch = 2.0 * np.arctan2(y, w)  # the turn about y that the orientation holds, in (-2 pi, 2 pi]
    assert abs(x) < 1e-3 and abs(z) < 1e-3
    assert sim.base_rotation[1] > np.pi  # past pi: ~2 rad/s for 2 s (the damped legs fold, the rate changes a little)
    assert sim.base_rotation[1] == pytest.approx(pitch, abs=1e-3)
