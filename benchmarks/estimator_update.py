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
from efgcl_tools.engine_rollout import SENSOR_GAP, sensor_rollout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump")
    parser.add_argument("--driver", default="mujoco")
    args = parser.parse_args()
    samples, truth, start = sensor_rollout(f"policies/{args.task}_student.pt", args.driver, SENSOR_GAP)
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
