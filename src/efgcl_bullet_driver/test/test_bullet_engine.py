"""The PyBullet KLEIYN without ROS, held to the URDF (its only source): masses, link frames, sensors, the PD
driver, the gap terms it models and the one it refuses."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from efgcl_bullet_driver.bullet_engine import FRAME_LINK_MASS, BulletEngine, gap_urdf
from efgcl_driver_shell.engine import RealityGap

from efgcl_interface.command import MotorCommand
from kleiyn_description import kinematics, robot

N = robot.NUM_JOINTS
ZERO = np.zeros(N)


def urdf_mass() -> float:
    root = ET.fromstring(robot.urdf_path().read_text())
    return sum(float(link.find("inertial/mass").get("value")) for link in root.iter("link") if link.find("inertial"))


def test_the_masses_are_the_urdfs_and_the_frame_only_links_weigh_nothing():
    sim = BulletEngine()
    frame_links = 5  # four feet and imu_link have no <inertial> (Bullet would make each 1 kg)
    assert sim.masses.sum() == pytest.approx(urdf_mass() + frame_links * FRAME_LINK_MASS, abs=1e-9)
    heavy = BulletEngine(gap=RealityGap(mass_scale=1.1, payload_mass=0.5, payload_offset=(0.05, 0.0, 0.02)))
    assert heavy.masses.sum() == pytest.approx(1.1 * urdf_mass() + 0.5 + frame_links * FRAME_LINK_MASS, abs=1e-6)
    # the payload moves the base's centre of mass: Bullet's base frame is its inertial frame
    np.testing.assert_allclose(heavy.base_inertial, np.array([0.05, 0.0, 0.02]) * 0.5 / (1.1 * 4.56 + 0.5))


def test_the_link_mass_spread_is_seeded_per_link():
    a = gap_urdf(RealityGap(link_mass_spread=0.05), np.random.default_rng(3))
    b = gap_urdf(RealityGap(link_mass_spread=0.05), np.random.default_rng(3))
    c = gap_urdf(RealityGap(link_mass_spread=0.05), np.random.default_rng(4))
    assert a == b and a != c


def test_link_frames_and_feet_at_the_keyframe_are_the_urdfs_forward_kinematics():
    sim = BulletEngine()
    expected = {
        child: (xyz, quat)
        for _, child, xyz, quat in kinematics.moving_transforms(dict(zip(robot.JOINT_NAMES, robot.DEFAULT_POSE)))
    }
    tf = sim.link_transforms()
    world = tf[0]
    assert world[:2] == ("world", robot.BASE_LINK)
    np.testing.assert_allclose(world[2], [0.0, 0.0, robot.STANDING_BASE_HEIGHT], atol=1e-9)
    assert len(tf) == 1 + len(expected)
    for parent, child, xyz, quat in tf[1:]:
        np.testing.assert_allclose(xyz, expected[child][0], atol=1e-6)
        np.testing.assert_allclose(quat, expected[child][1], atol=1e-6)
    chain = {c: (p, x, q) for p, c, x, q in tf[1:] + kinematics.fixed_transforms()}
    for foot, position in zip(robot.FOOT_NAMES, sim.foot_positions()):
        in_base, _ = kinematics.compose(chain, foot, robot.BASE_LINK)
        np.testing.assert_allclose(position, world[2] + in_base, atol=1e-6)


def test_the_pd_driver_stands_the_robot_and_the_imu_reads_gravity_at_rest():
    sim = BulletEngine()
    sim.command(MotorCommand(robot.DEFAULT_POSE.copy(), ZERO, ZERO))
    sim.step(3000)
    q, dq, tau = sim.joint_state()
    assert np.abs(dq).max() < 0.05
    np.testing.assert_allclose(tau, robot.KP * (robot.DEFAULT_POSE - q) - robot.KD * dq, atol=0.05)
    pos, quat, _, _, com = sim.ground_truth()
    assert com[2] > 0.15 and abs(quat[0]) > 0.99  # standing upright
    _, gyro, acc = sim.imu()
    assert np.abs(gyro).max() < 0.02
    # at rest the specific force is +g, up, seen in the (slightly pitched) base frame; the contacts still
    # vibrate by a few cm/s^2 in a 1 ms finite difference
    np.testing.assert_allclose(acc, kinematics.quat_rotate(kinematics.quat_conjugate(quat), [0, 0, 9.81]), atol=0.1)
    assert sim.time_ns == 3_000_000_000


def test_damping_lets_the_robot_sink_and_a_latency_delays_the_command():
    sim = BulletEngine(gap=RealityGap(command_latency=0.02))
    sim.step(500)
    assert np.abs(sim.joint_state()[0] - robot.DEFAULT_POSE).max() > 0.05  # nothing holds the pose
    sim.command(MotorCommand(robot.DEFAULT_POSE.copy(), ZERO, ZERO))
    sim.step(19)
    assert sim.active.position is None
    sim.step(2)
    assert sim.active.position is not None


def test_rotor_inertia_is_a_term_bullet_does_not_model():
    assert "rotor_inertia_scale" not in BulletEngine.SUPPORTED_GAPS
    with pytest.raises(ValueError, match="PyBullet does not model"):
        BulletEngine(gap=RealityGap(rotor_inertia_scale=2.0))


def test_the_ground_truth_rotation_is_the_turn_of_a_spinning_body():
    """sim/rotation on PyBullet: the robot thrown spinning about its base y axis turns as far as the integral at
    the physics rate says, in the pose itself (past pi)."""
    import pybullet as pb

    sim = BulletEngine()
    pb.resetBasePositionAndOrientation(sim.body, [0.0, 0.0, 30.0], [0.0, 0.0, 0.0, 1.0], physicsClientId=sim.client)
    pb.resetBaseVelocity(sim.body, [0.0, 0.0, 0.0], [0.0, 2.0, 0.0], physicsClientId=sim.client)
    sim.base_rotation[:] = 0.0
    sim._last_rate = sim.true_base_rate()
    sim.step(2000)
    _, quat, *_ = sim.ground_truth()
    w, x, y, z = quat
    assert abs(x) < 1e-3 and abs(z) < 1e-3
    assert sim.base_rotation[1] > np.pi
    assert sim.base_rotation[1] == pytest.approx(2.0 * np.arctan2(y, w), abs=1e-3)
