"""Env control steps/s, its ratio to raw physics, and PPO iteration time (printed)."""

import argparse

from efgcl_train.benchmark import run

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, default=512)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--backend", choices=["cpu", "warp"], default="cpu", help="warp: MuJoCo Warp (GPU if found)")
    a = p.parse_args()
    run(a.envs, a.threads, backend=a.backend)
