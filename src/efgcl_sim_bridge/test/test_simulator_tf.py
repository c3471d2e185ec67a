"""The simulator's TF tree (Simulator.link_transforms) against the URDF's kinematics."""

import mujoco
import numpy as np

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
