"""The shared driver model without a physics engine: a toy engine (13 free unit-inertia joints) under the
Engine base class, to hold the PD loop rate, the torque-speed line, the gap checks and the geometry helpers."""

import numpy as np
import pytest
from efgcl_driver_shell.engine import Engine, RealityGap, quat_to_matrix

from efgcl_interface.actuator import pd_decimation
from efgcl_interface.command import MotorCommand
from kleiyn_description import robot
from kleiyn_description.kinematics import quat_from_axis_angle, quat_rotate

N = robot.NUM_JOINTS
ZERO = np.zeros(N)


class Joints(Engine):
    """13 decoupled joints of unit inertia, no gravity: ddq = tau."""

    NAME = "toy"
    SUPPORTED_GAPS = frozenset({"motor_strength", "command_latency", "motor_no_load_speed"})

    def build(self):
        self.torques = []

    def reset_physics(self, joint_offset):
        self.q, self.dq = robot.DEFAULT_POSE + joint_offset, np.zeros(N)

    def true_joints(self):
        return self.q, self.dq

    def apply_torque(self, tau):
        self.tau = tau
        self.torques.append(tau.copy())

    def physics_step(self):
        self.dq = self.dq + self.tau * self.physics_dt
        self.q = self.q + self.dq * self.physics_dt

    def true_base_rate(self):
        return np.zeros(3)  # no floating base: nothing turns


def test_the_pd_loop_runs_at_its_rate_and_holds_its_torque_between_ticks():
    sim = Joints(physics_dt=0.001, pd_rate=200.0)
    assert sim.pd_decimation == 5 and sim.pd_rate == pytest.approx(200.0)
    sim.command(MotorCommand(robot.DEFAULT_POSE + 0.1, ZERO, ZERO))
    sim.step(20)
    torques = np.array(sim.torques)
    for tick in range(4):  # one PD evaluation per 5 physics steps, the same torque in all five
        block = torques[5 * tick : 5 * tick + 5]
        assert np.all(block == block[0])
    assert not np.all(torques[5] == torques[4])  # the joints moved: the next tick computes anew
    every_step = Joints(physics_dt=0.001)
    every_step.command(MotorCommand(robot.DEFAULT_POSE + 0.1, ZERO, ZERO))
    every_step.step(2)
    assert not np.all(every_step.torques[0] == every_step.torques[1])


@pytest.mark.parametrize("rate", [300.0, 0.0, -200.0, 3000.0])
def test_a_pd_rate_that_is_not_a_whole_fraction_of_the_physics_is_refused(rate):
    with pytest.raises(ValueError, match="whole number of physics steps"):
        pd_decimation(0.001, rate)


def test_the_torque_speed_line_limits_driving_torque_and_not_braking():
    sim = Joints(gap=RealityGap(motor_no_load_speed=40.0))
    sim.active = MotorCommand(robot.DEFAULT_POSE + 2.0, ZERO, ZERO)  # a target far away: the PD saturates
    limit = robot.TORQUE_LIMITS
    for speed, share in ((0.0, 1.0), (10.0, 0.75), (20.0, 0.5), (40.0, 0.0), (60.0, 0.0)):
        tau = sim.pd_torque(robot.DEFAULT_POSE, np.full(N, speed))  # moving towards the target: driving
        np.testing.assert_allclose(tau, limit * share)
    braking = sim.pd_torque(robot.DEFAULT_POSE, np.full(N, -30.0))  # moving away from it: full torque to brake
    np.testing.assert_allclose(braking, limit)
    no_line = Joints()  # without the term: the full limit at any speed
    no_line.active = sim.active
    np.testing.assert_allclose(no_line.pd_torque(robot.DEFAULT_POSE, np.full(N, 30.0)), limit)


def test_a_gap_term_the_engine_does_not_model_is_refused_not_ignored():
    Joints(gap=RealityGap(motor_strength=0.9, rotor_inertia_scale=1.0))  # nominal values of other terms: fine
    with pytest.raises(ValueError, match=r"toy does not model the gap term\(s\) \['mass_scale'\]"):
        Joints(gap=RealityGap(mass_scale=1.1))
    assert RealityGap(gyro_bias=(0.0, 0.01, 0.0), mass_scale=1.0).differs_in() == ["gyro_bias"]


def test_quat_to_matrix_rotates_as_the_quaternion_does_one_or_many():
    rng = np.random.default_rng(0)
    quats = np.array([quat_from_axis_angle(rng.normal(size=3), rng.uniform(-3, 3)) for _ in range(5)])
    mats = quat_to_matrix(quats)
    assert mats.shape == (5, 3, 3)
    v = np.array([0.3, -0.2, 0.9])
    for q, R in zip(quats, mats):
        np.testing.assert_allclose(R @ v, quat_rotate(q, v), atol=1e-12)
        np.testing.assert_allclose(quat_to_matrix(q), R)
    assert np.array_equal(quat_to_matrix(np.array([1.0, 0.0, 0.0, 0.0])), np.eye(3))
