"""The simulated drivers' accelerometer reads the mean specific force of its sample period, as a real IMU's filtered
output does, on both engines: its readings add up to the base's change of velocity exactly, where an instantaneous
sample of one physics step does not (a landing's impact then read 50-100 m/s^2 for a whole sensor period)."""

import numpy as np
import pytest
from efgcl_driver_shell.engine import GRAVITY, RealityGap
from efgcl_tools.engine_rollout import engine_class

from efgcl_interface.command import MotorCommand
from kleiyn_description import robot


@pytest.mark.parametrize("driver", ["mujoco", "bullet"])
def test_the_accelerometer_reads_the_mean_specific_force_of_its_sample_period(driver):
    sim = engine_class(driver)(0.001, RealityGap(), robot.KP, robot.KD, 1.0, 0, 1000.0)
    zero = np.zeros(robot.NUM_JOINTS)
    # a hard crouch-and-extend: the feet leave and strike the ground (impacts), then the motors go limp
    crouch = robot.DEFAULT_POSE.copy()
    sim.command(MotorCommand(crouch, zero, zero))
    period = 0.002
    rows = []
    for k in range(900):
        if k == 100:
            sim.command(MotorCommand(robot.DEFAULT_POSE + 0.6 * np.sign(robot.DEFAULT_POSE), zero, zero))
        if k == 300:
            sim.set_damping()
        sim.step(2)
        quat, _, acc = sim.imu()
        true_quat, _, instantaneous = sim.true_imu()
        v = np.array(sim.ground_truth()[2])
        R = sim.rotation(true_quat)
        rows.append((R @ acc - [0.0, 0.0, GRAVITY], R @ instantaneous - [0.0, 0.0, GRAVITY], v))
    mean_err, inst_err = [], []
    for (a, a_inst, v), (_, _, v_prev) in zip(rows[1:], rows[:-1]):
        dv = (v - v_prev) / period
        mean_err.append(np.abs(a - dv).max())
        inst_err.append(np.abs(a_inst - dv).max())
    assert max(mean_err) < 1e-6, max(mean_err)  # each reading is its period's change of velocity
    assert max(inst_err) > 1.0, max(inst_err)  # and this motion is one where a sample of one step is not
    # a second reading at the same instant is the first one
    assert np.array_equal(sim.imu()[2], sim.imu()[2])
