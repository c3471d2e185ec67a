"""The URDF's kinematic tree (kleiyn_description.kinematics): what a TF tree of KLEIYN holds."""

import numpy as np

from kleiyn_description import kinematics, robot


def test_the_urdf_tree_has_every_joint_and_the_fixed_frames():
    joints = kinematics.urdf_joints()
    moving = [j for j in joints if j.type != "fixed"]
    assert sorted(j.name for j in moving) == sorted(robot.JOINT_NAMES)
    assert {j.child for j in joints if j.type == "fixed"} == {*robot.FOOT_NAMES, "imu_link"}
    children = [j.child for j in joints]
    assert len(children) == len(set(children))  # a tree: one parent per link
    assert set(kinematics.urdf_links()) == {robot.BASE_LINK, *children}


def test_quaternions_and_composition():
    q = kinematics.quat_from_axis_angle((0, 1, 0), np.pi / 2)
    np.testing.assert_allclose(kinematics.quat_rotate(q, np.array([1.0, 0, 0])), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(kinematics.quat_from_rpy((0, np.pi / 2, 0)), q, atol=1e-12)
    # URDF rpy is fixed-axis roll, then pitch, then yaw
    rpy = kinematics.quat_from_rpy((0.3, -0.2, 0.5))
    composed = kinematics.quat_multiply(
        kinematics.quat_from_axis_angle((0, 0, 1), 0.5),
        kinematics.quat_multiply(
            kinematics.quat_from_axis_angle((0, 1, 0), -0.2), kinematics.quat_from_axis_angle((1, 0, 0), 0.3)
        ),
    )
    np.testing.assert_allclose(rpy, composed, atol=1e-12)
    # relative_transform inverts compose
    pa, qa = np.array([0.1, -0.2, 0.3]), kinematics.quat_from_rpy((0.1, 0.2, 0.3))
    pb, qb = np.array([-0.4, 0.5, 0.2]), kinematics.quat_from_rpy((-0.3, 0.1, 0.9))
    xyz, rot = kinematics.relative_transform(pa, qa, pb, qb)
    pos, quat = kinematics.compose({"b": ("a", xyz, rot), "a": ("world", pa, qa)}, "b", "world")
    np.testing.assert_allclose(pos, pb, atol=1e-12)
    np.testing.assert_allclose(quat, qb, atol=1e-12)


def test_a_foot_hangs_one_calf_below_its_knee_at_zero():
    positions = {name: 0.0 for name in robot.JOINT_NAMES}
    chain = {c: (p, x, q) for p, c, x, q in kinematics.moving_transforms(positions) + kinematics.fixed_transforms()}
    leg = robot.LEGS[0]
    knee, _ = kinematics.compose(chain, f"{leg}_calf", robot.BASE_LINK)
    foot, _ = kinematics.compose(chain, f"{leg}_foot", robot.BASE_LINK)
    np.testing.assert_allclose(knee - foot, [0, 0, 0.235], atol=1e-9)
