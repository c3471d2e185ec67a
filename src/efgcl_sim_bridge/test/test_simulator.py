"""The bridge's simulator without ROS: its PD driver, damping, torque limits, latency and reality gaps."""

import numpy as np

from efgcl_sim_bridge.simulator import MotorCommand, RealityGap, Simulator
from kleiyn_description import robot

N = robot.NUM_JOINTS
ZERO = np.zeros(N)


def hold(sim, seconds, target=None):
    sim.command(MotorCommand(robot.DEFAULT_POSE.copy() if target is None else target, ZERO, ZERO))
    sim.step(int(round(seconds / sim.physics_dt)))


def test_the_pd_driver_holds_the_standing_pose_and_time_is_integer_nanoseconds():
    sim = Simulator()
    hold(sim, 3.0)
    q, dq, tau = sim.joint_state()
    assert np.abs(dq).max() < 0.05  # settled (it sways for about 2 s after the keyframe)
    # the driver's PD law: tau = kp (q* - q) + kd (0 - dq); the legs sag under the 18 kg by tau / kp
    np.testing.assert_allclose(tau, robot.KP * (robot.DEFAULT_POSE - q) - robot.KD * dq, atol=0.05)
    assert np.abs(q - robot.DEFAULT_POSE).max() < 0.3
    assert np.all(np.abs(tau) <= robot.TORQUE_LIMITS + 1e-12)
    pos, quat, _, _, com = sim.ground_truth()
    assert com[2] > 0.15 and abs(quat[0]) > 0.99  # standing upright
    assert sim.time_ns == 3_000_000_000 and sim.step_count == 3000


def test_damping_is_passive_and_the_robot_sinks_without_a_command():
    sim = Simulator()
    sim.step(1000)  # no command after reset: damping
    q, _, tau = sim.joint_state()
    assert np.abs(q - robot.DEFAULT_POSE).max() > 0.05  # nothing holds the pose
    # damping torque opposes the joint velocity only: -damping_kd * dq
    _, dq, _ = sim.joint_state()
    sim.step(1)
    assert np.all(np.sign(sim.last_torque) * np.sign(dq) <= 0)


def test_torques_are_clipped_at_the_motor_strength_scaled_limit():
    sim = Simulator(gap=RealityGap(motor_strength=0.5))
    far = np.clip(robot.DEFAULT_POSE + 1.5, robot.JOINT_LOWER, robot.JOINT_UPPER)
    hold(sim, 0.01, far)
    assert np.allclose(np.abs(sim.last_torque).max(), (0.5 * robot.TORQUE_LIMITS).max())
    assert np.all(np.abs(sim.last_torque) <= 0.5 * robot.TORQUE_LIMITS + 1e-12)


def test_command_latency_delays_a_command_in_simulated_time():
    sim = Simulator(gap=RealityGap(command_latency=0.02))
    hold(sim, 0.019)
    assert sim.active.position is None  # still damping 19 ms after the command
    sim.step(2)
    assert sim.active.position is not None


def test_mass_payload_and_seeded_start_offsets():
    nominal = Simulator().model.body_mass.sum()
    heavy = Simulator(gap=RealityGap(mass_scale=1.1, payload_mass=0.5)).model.body_mass.sum()
    assert np.isclose(heavy, 1.1 * nominal + 0.5)
    a = Simulator(gap=RealityGap(initial_joint_offset=0.05), seed=3).joint_state()[0]
    b = Simulator(gap=RealityGap(initial_joint_offset=0.05), seed=3).joint_state()[0]
    c = Simulator(gap=RealityGap(initial_joint_offset=0.05), seed=4).joint_state()[0]
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 0 < np.abs(a - robot.DEFAULT_POSE).max() <= 0.05


def test_the_reported_centre_of_mass_is_the_drawn_masses_mean_whatever_the_gap_scaled():
    """MuJoCo's subtree_com divides by the compiled model's subtree mass, which a gap's masses do not update:
    uncorrected it read the true CoM x mass_scale. The driver's CoM is the mean of the links' positions weighted by
    the masses the gap drew, and a heavier robot on the same gains stands lower, not higher."""
    heights = []
    for gap in (
        RealityGap(),
        RealityGap(mass_scale=1.08),
        RealityGap(mass_scale=0.92, link_mass_spread=0.05, payload_mass=1.2, payload_offset=(0.05, -0.02, 0.04)),
    ):
        sim = Simulator(gap=gap, seed=2)
        hold(sim, 1.0)
        m, d = sim.model, sim.data
        links = m.body_rootid == m.body_rootid[sim.base]
        expected = (m.body_mass[links, None] * d.xipos[links]).sum(axis=0) / m.body_mass[links].sum()
        com = sim.ground_truth()[4]
        assert np.allclose(com, expected, atol=1e-12), (gap, com, expected)
        heights.append(com[2])
    # 8 % heavier on the same PD gains sags (here by 9 mm); uncorrected, it read 1.5 cm higher than nominal
    assert heights[0] - 0.015 < heights[1] < heights[0], heights
