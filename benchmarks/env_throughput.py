"""Env control steps/s, its ratio to raw physics, and PPO iteration time (printed), for one or more env counts:

python benchmarks/env_throughput.py                                          # CPU backend, 512 envs
python benchmarks/env_throughput.py --backend warp --envs 1024 4096 16384    # on a GPU machine
"""

import argparse

from efgcl_train.benchmark import run

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--envs", type=int, nargs="+", default=[512])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--backend", choices=["cpu", "warp"], default="cpu", help="warp: MuJoCo Warp (GPU if found)")
    a = p.parse_args()
    for n in a.envs:
        run(n, a.threads, backend=a.backend)
