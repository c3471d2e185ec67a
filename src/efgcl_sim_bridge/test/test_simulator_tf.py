"""The simulator's TF tree (Simulator.link_transforms) against the URDF's kinematics."""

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
