"""One training run over two ranks (torchrun, gloo on the CPU): what a multi-GPU run does, tried on 2 cores.

The collectives are checked in two spawned processes (sums over ranks, the lost-sync check); the whole path
(torchrun, rank 0's networks, summed episodes, checkpoints with every rank's streams, resume) in one small run.
"""

import os
import socket
import subprocess
import sys

import numpy as np
import pytest
import torch
import torch.multiprocessing as mp

from efgcl_train import distributed
from efgcl_train.distributed import Ranks
from efgcl_train.runner import episode_sums

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _collectives(rank: int, port: int, out) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    torch.set_num_threads(1)
    ranks = Ranks(rank, rank, 2)
    distributed.start(ranks, "cpu")
    try:
        # rank 0 finished 3 episodes (2 successes), rank 1 finished 1 (a success)
        stats = [
            {"success": np.array([True, False, True]), "return": np.array([1.0, 2.0, 3.0]),
             "flight_time": np.array([0.1, 0.2, 0.3]), "x": np.array([0.2, 0.2, 0.2])},
            {"success": np.array([True]), "return": np.array([10.0]), "flight_time": np.array([1.0]),
             "x": np.array([0.4])},
        ][rank]  # fmt: skip
        sums = episode_sums(stats, ranks)
        torch.manual_seed(0)
        net = torch.nn.Linear(3, 2)  # the same on both ranks
        distributed.check_in_sync([net])  # same parameters: passes
        if rank == 1:
            with torch.no_grad():
                net.weight[0, 0] += 1e-4  # one parameter of one rank off
        try:
            distributed.check_in_sync([net])
            lost = None
        except RuntimeError as exc:
            lost = str(exc)
        out.put((rank, sums, lost, distributed.any_rank(rank == 1), distributed.from_main(f"from {rank}")))
    except Exception as exc:  # the test fails at once, not at the queue's timeout
        out.put((rank, None, repr(exc), None, None))
        raise
    finally:
        distributed.stop()


def test_ranks_sum_their_episodes_and_notice_a_lost_sync():
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    port = _free_port()
    procs = [ctx.Process(target=_collectives, args=(r, port, out)) for r in range(2)]
    for p in procs:
        p.start()
    results = dict((r, rest) for r, *rest in (out.get(timeout=120) for _ in procs))
    for p in procs:
        p.join(60)
    for rank in (0, 1):
        sums, lost, anyone, main = results[rank]
        assert sums is not None, lost
        assert sums == pytest.approx({"episodes": 4, "success": 3, "return": 16.0, "flight_time": 1.6, "x": 1.0})
        assert lost and "lost sync" in lost, lost  # both ranks see it
        assert anyone is True and main == "from 0"
    assert [p.exitcode for p in procs] == [0, 0]


def _torchrun(tmp_path, iterations, nproc=2, extra=()):
    cmd = [
        sys.executable, "-m", "torch.distributed.run", f"--nproc_per_node={nproc}", f"--master_port={_free_port()}",
        "-m", "efgcl_train.cli", "--task", "jump", "--iterations", str(iterations), "--log-dir", str(tmp_path / "run"),
        "--set", "env.num_envs=16", "--set", "runner.num_steps_per_env=60", "--set", "runner.save_interval=1", *extra,
    ]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env={**os.environ, "OMP_NUM_THREADS": "1"})


def test_two_rank_training_run_checkpoints_every_rank_and_resumes(tmp_path):
    first = _torchrun(tmp_path, 2)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    assert first.stdout.count("checkpoints and logs in") == 1  # rank 0 alone reports (and writes)
    ckpt = torch.load(tmp_path / "run" / "model_latest.pt", weights_only=False, map_location="cpu")
    streams = ckpt["rank_streams"]
    assert len(streams) == 2
    # the ranks step other episodes: their env streams (seed + rank) and torch streams differ
    assert streams[0]["env_rng"] != streams[1]["env_rng"]
    assert not torch.equal(streams[0]["torch_rng"], streams[1]["torch_rng"])
    assert ckpt["config"]["seed"] == 0  # the run's seed, not a rank's

    again = _torchrun(tmp_path, 3)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert "resumed from" in again.stdout and "at iteration 2" in again.stdout
    rows = (tmp_path / "run" / "metrics.csv").read_text().strip().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [1, 2, 3]
    # env steps count both ranks' envs: 2 ranks x 16 envs x 60 steps per iteration
    assert [int(r.split(",")[2]) for r in rows] == [1920, 3840, 5760]

    # a checkpoint of 2 ranks does not resume on 1 (the episodes' streams would not continue)
    single = subprocess.run(
        [sys.executable, "-m", "efgcl_train.cli", "--task", "jump", "--iterations", "4", "--log-dir",
         str(tmp_path / "run"), "--set", "env.num_envs=16", "--set", "runner.num_steps_per_env=60"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert single.returncode != 0 and "same number of ranks" in single.stderr, single.stderr[-2000:]
