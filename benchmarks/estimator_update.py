"""The onboard estimator's update (efgcl_estimator.estimator.StateEstimator.step) on a recorded run's sensors
(printed, never asserted), and its errors against the simulator's ground truth on the same run.

    python benchmarks/estimator_update.py [--task jump] [--driver mujoco]

A student's motion on a simulated driver's engine in one process (no ROS), the sensors at 500 Hz with the
default campaign gap's sensor side (IMU tilt 0.02/-0.015 rad, gyro bias, noise), each pair through the
estimator as the node feeds it; the update's wall time per pair, back to back and after 2 ms idle (the sensor
period, as in the node). Ends with `RESULT` lines.
"""

import argparse
import time

import numpy as np
from efgcl_estimator.estimator import StateEstimator
from efgcl_sim_driver.engine import RealityGap
from efgcl_tools.engine_rollout import engine_class

from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import MotorCommand
from efgcl_policy_node.controller import Controller, ControllerConfig, State
from kleiyn_description import robot

GAP = RealityGap(
    imu_tilt=(0.02, -0.015),
    gyro_bias=(0.02, -0.02, 0.01),
    gyro_noise=0.02,
    joint_pos_noise=0.005,
    joint_vel_noise=0.1,
    accel_noise=0.05,
)


def record(task: str, driver: str):
    """(sensor samples [(stamp, q, dq, quat, gyro, acc)], ground truth [(t, pos, com)], policy start)."""
    art = load_artifact(f"policies/{task}_student.pt")
    iface = art.interface
    ctl = Controller(art, ControllerConfig(command=sum(iface.command_range) / 2, auto_start=True))
    ctl.gains_verified = True
    sim = engine_class(driver)(0.001, GAP, iface.kp, iface.kd, 1.0, 0, 1000.0)
    samples, truth, start, zero = [], [], None, np.zeros(13)
    while sim.time < 12.0:
        now = sim.time
        q, dq, _ = sim.joint_state()
        quat, gyro, _ = sim.imu()
        ctl.on_joint_state(list(robot.JOINT_NAMES), q, dq, now)
        ctl.on_imu(quat, gyro, now)
        cmd = ctl.tick(now)
        start = now if cmd.state == State.RUNNING and start is None else start
        sim.set_damping() if cmd.position is None else sim.command(MotorCommand(np.asarray(cmd.position), zero, zero))
        for _ in range(10):
            sim.step(1)
            if sim.step_count % 2 == 0:
                q, dq, _ = sim.joint_state()
                samples.append((sim.time_ns, q, dq, *sim.imu()))
                pos, _, _, _, com = sim.ground_truth()
                truth.append((sim.time, pos.copy(), com.copy()))
        if start is not None and now > start + iface.episode_length_s + 1.0:
            break
    return samples, truth, start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump")
    parser.add_argument("--driver", default="mujoco")
    args = parser.parse_args()
    samples, truth, start = record(args.task, args.driver)
    results = {}
    for idle in (0.0, 0.002):
        est = StateEstimator()
        wall, estimates = [], []
        for s in samples:
            if idle:
                time.sleep(idle)
            t0 = time.perf_counter()
            estimates.append(est.step(*s))
            wall.append(time.perf_counter() - t0)
        ms = np.asarray(wall[100:]) * 1e3
        key = "idle" if idle else "hot"
        results[key] = (np.percentile(ms, 50), np.percentile(ms, 99))
        print(
            f"update ({'after 2 ms idle' if idle else 'back to back'}): p50 {results[key][0]:.3f} ms, p99 {results[key][1]:.3f} ms"
        )
    t = np.array([r[0] for r in truth])
    z_err = np.abs(np.array([e.position[2] for e in estimates]) - np.array([r[1][2] for r in truth]))
    motion = (t >= start) & (t <= start + 2.0)
    print(
        f"{args.task} on {args.driver}: {len(samples)} pairs; base height error max {z_err[motion].max() * 100:.2f} cm "
        f"in the motion, {z_err[~motion].max() * 100:.2f} cm outside it"
    )
    print(f"RESULT estimator_update_p50_ms={results['hot'][0]:.3f}")
    print(f"RESULT estimator_update_p99_ms={results['hot'][1]:.3f}")
    print(f"RESULT estimator_update_idle_p99_ms={results['idle'][1]:.3f}")
    print(f"RESULT estimator_height_error_motion_max_m={z_err[motion].max():.4f}")


if __name__ == "__main__":
    main()
