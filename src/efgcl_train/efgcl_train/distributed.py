"""One training run over several processes (data-parallel PPO), started by ``torchrun``:

    torchrun --nproc_per_node 2 -m efgcl_train.cli --task backflip          # 2 ranks on this machine
    torchrun --nproc_per_node 4 -m efgcl_train.cli --task backflip --set env.backend=warp   # 4 GPUs

Each rank steps its own envs (seed + rank: other episodes) on its own device (``cuda:LOCAL_RANK`` with the
warp backend on a GPU machine, else the CPU); rsl_rl's PPO (``multi_gpu_cfg``) starts every rank from rank
0's parameters and averages the gradients, so the ranks hold one policy. What EFGCL adds: the curriculum's
success rate is counted over the episodes of all ranks, so every rank applies the same alpha; stopping
(iterations, wall budget, early stop) is decided together; only rank 0 writes logs and checkpoints, which
carry every rank's random streams for a resume with the same number of ranks. The collectives run on gloo
(CPU tensors) or NCCL (CUDA tensors).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence

import torch
import torch.distributed as dist


@dataclass(frozen=True)
class Ranks:
    rank: int
    local_rank: int
    world_size: int

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def multi_gpu_cfg(self) -> dict:
        """rsl_rl PPO's ``multi_gpu_cfg`` (its name; the ranks may be CPU processes)."""
        return {"global_rank": self.rank, "local_rank": self.local_rank, "world_size": self.world_size}


def from_environment() -> Optional[Ranks]:
    """The ranks torchrun describes in RANK / LOCAL_RANK / WORLD_SIZE; None for a single process."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return None
    rank, local = int(os.environ["RANK"]), int(os.environ.get("LOCAL_RANK", os.environ["RANK"]))
    if not 0 <= rank < world:
        raise ValueError(f"RANK {rank} is outside WORLD_SIZE {world}")
    return Ranks(rank, local, world)


def start(ranks: Ranks, device: str) -> None:
    """Join the process group: NCCL for CUDA devices, gloo for the CPU (the address comes from torchrun)."""
    if dist.is_initialized():
        return
    backend = "nccl" if device.startswith("cuda") else "gloo"
    if backend == "nccl":
        torch.cuda.set_device(torch.device(device))
    dist.init_process_group(backend=backend, rank=ranks.rank, world_size=ranks.world_size)


def stop() -> None:
    if dist.is_initialized():
        dist.destroy_process_group()


def _device() -> torch.device:
    return torch.device("cuda", torch.cuda.current_device()) if dist.get_backend() == "nccl" else torch.device("cpu")


def sum_over_ranks(values: Sequence[float]) -> List[float]:
    """Element-wise sums of ``values`` over the ranks (float64)."""
    t = torch.tensor(list(values), dtype=torch.float64, device=_device())
    dist.all_reduce(t, op=dist.ReduceOp.SUM)
    return t.tolist()


def any_rank(flag: bool) -> bool:
    """True on every rank when it is true on one (a stop decided together, so no rank waits alone)."""
    return sum_over_ranks([1.0 if flag else 0.0])[0] > 0.0


def gather(obj: Any) -> List[Any]:
    """Every rank's ``obj`` (picklable), in rank order, on every rank."""
    out: List[Any] = [None] * dist.get_world_size()
    dist.all_gather_object(out, obj)
    return out


def from_main(obj: Any) -> Any:
    """Rank 0's ``obj`` on every rank."""
    box = [obj]
    dist.broadcast_object_list(box, src=0)
    return box[0]


def check_in_sync(modules: Sequence[torch.nn.Module]) -> None:
    """Raise if the ranks' parameters or normaliser statistics differ (a rank that missed an update would train
    another policy)."""
    with torch.no_grad():
        params = [
            t.detach().double().reshape(-1) for m in modules for t in m.state_dict().values() if t.is_floating_point()
        ]
        flat = torch.cat(params)
        # the sum and the position-weighted sum: ranks that differ in any parameter differ in one of them
        weights = torch.arange(1, flat.numel() + 1, dtype=torch.float64, device=flat.device) / flat.numel()
        mine = torch.stack([flat.sum(), (flat * weights).sum()]).to(_device())
    lo, hi = mine.clone(), mine.clone()
    dist.all_reduce(lo, op=dist.ReduceOp.MIN)
    dist.all_reduce(hi, op=dist.ReduceOp.MAX)
    spread = (hi - lo).abs().max().item()
    scale = max(1.0, mine.abs().max().item())
    if spread > 1e-9 * scale:
        raise RuntimeError(f"the ranks' policies differ (checksum spread {spread:.3e}): data-parallel PPO lost sync")
