"""Env control steps/s, its ratio to raw physics, and PPO iteration time (printed), for one or more env counts:

python benchmarks/env_throughput.py                                          # CPU backend, 512 envs
python benchmarks/env_throughput.py --backend warp --envs 1024 4096 16384    # on a GPU machine
python benchmarks/env_throughput.py --actuator position driver               # the driver actuators' cost, side by side

--actuator driver: the motor drivers' model (efgcl_interface.actuator) at --physics-rate (default the drivers'
own, PHYSICS_RATE_HZ) with its PD every --pd-rate (default every physics step). With both, the driver's figures
are also printed as ratios to the servos' of the same run.
"""

import argparse

from efgcl_interface.command import PHYSICS_RATE_HZ
from efgcl_train.benchmark import run

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, nargs="+", default=[512])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--backend", choices=["cpu", "warp"], default="cpu", help="warp: MuJoCo Warp (GPU if found)")
    p.add_argument("--actuator", choices=["position", "driver"], nargs="+", default=["position"])
    p.add_argument("--physics-rate", type=float, default=PHYSICS_RATE_HZ, help="Hz, for --actuator driver")
    p.add_argument("--pd-rate", type=float, default=0.0, help="Hz, for --actuator driver (0: every physics step)")
    a = p.parse_args()
    for n in a.envs:
        figures = {}
        for actuator in a.actuator:
            rates = (a.physics_rate, a.pd_rate) if actuator == "driver" else (0.0, 0.0)
            figures[actuator] = run(
                n, a.threads, backend=a.backend, actuator=actuator, physics_rate_hz=rates[0], pd_rate_hz=rates[1]
            )
        if len(figures) == 2:
            pos, drv = figures["position"], figures["driver"]
            print(
                f"RESULT driver_over_position_env_steps_{a.backend}_{n}={drv['env_steps_per_s'] / pos['env_steps_per_s']:.3f}"
            )
            print(
                f"RESULT driver_over_position_iteration_{a.backend}_{n}={drv['iteration_s'] / pos['iteration_s']:.3f}"
            )
