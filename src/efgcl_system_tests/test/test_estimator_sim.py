"""The onboard estimator against the simulator's ground truth, without ROS: a 60 s stand, and each student's motion
on both engines, with the default campaign gap's sensor side (IMU mounted 0.02 rad off, gyro bias, noise)."""

import numpy as np
import pytest
from efgcl_estimator.estimator import StateEstimator
from efgcl_estimator.verdict import EstimatedRun, estimated_metrics
from efgcl_tools.analysis import Run, motion_metrics
from efgcl_tools.engine_rollout import SENSOR_GAP, engine_class, sensor_rollout

from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import MotorCommand
from kleiyn_description import robot

pytestmark = pytest.mark.slow


def _hold(sim, seconds, est, out):
    """Hold the default pose with the driver's PD; every 2nd physics step a sensor pair through the estimator."""
    zero = np.zeros(robot.NUM_JOINTS)
    sim.command(MotorCommand(robot.DEFAULT_POSE.copy(), zero, zero))
    end = sim.time + seconds
    while sim.time < end:
        sim.step(2)
        q, dq, _ = sim.joint_state()
        e = est.step(sim.time_ns, q, dq, *sim.imu())
        pos, *_ = sim.ground_truth()
        out.append((e, pos.copy()))


def test_a_minute_of_standing_drifts_less_than_2_cm_and_holds_the_height_within_1_cm():
    sim = engine_class("mujoco")(0.001, SENSOR_GAP, robot.KP, robot.KD, 1.0, 0, 1000.0)
    est, out = StateEstimator(), []
    _hold(sim, 2.0, est, out)  # the stand settles; the estimator calibrates on it
    start = len(out)
    _hold(sim, 60.0, est, out)
    e0, p0 = out[start]
    drift = [np.linalg.norm((e.position[:2] - e0.position[:2]) - (p[:2] - p0[:2])) for e, p in out[start:]]
    height = [abs(e.position[2] - p[2]) for e, p in out[start:]]
    assert out[-1][0].calibrated
    assert max(drift) <= 0.02, max(drift)
    assert max(height) <= 0.01, max(height)


def _motion(task, driver):
    policy = f"policies/{task}_student.pt"
    iface = load_artifact(policy).interface
    command = sum(iface.command_range) / 2
    samples, truth, start = sensor_rollout(policy, driver, SENSOR_GAP)
    est = StateEstimator()
    rows = [est.step(*s) for s in samples]
    t = np.array([r[0] for r in truth])
    estimate = EstimatedRun(
        t,
        np.array([e.com for e in rows]),
        np.array([e.orientation for e in rows]),
        np.array([e.rotation for e in rows]),
        np.array([e.flight for e in rows]),
    )
    run = Run(path=f"{task} on {driver}")
    run.t_com = run.t_gt = t
    run.com, run.gt_quat, run.gt_ang_vel = (np.array([r[k] for r in truth]) for k in (4, 2, 3))
    run.run_start = start
    test = iface.success_test()
    return (
        estimated_metrics(estimate, test, command, start, iface.episode_length_s),
        motion_metrics(run, test, command, iface.episode_length_s),
    )


@pytest.mark.parametrize("driver", ["mujoco", "bullet"])
@pytest.mark.parametrize("task", ["jump", "backflip", "lateral_flip"])
def test_the_estimate_judges_each_students_motion_as_ground_truth_does(task, driver):
    est, gt = _motion(task, driver)
    assert est["success"] == gt["success"], (est, gt)
    key = "apex_m" if task == "jump" else "rotation_rad"
    assert abs(est[key] - gt[key]) <= (0.02 if task == "jump" else 0.05), (est[key], gt[key])
    assert abs(est["landing_height_error_m"] - gt["landing_height_error_m"]) <= 0.02
    assert abs(est["tilt_at_end_rad"] - gt["tilt_at_end_rad"]) <= 0.03
