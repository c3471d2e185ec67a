"""Batch-1 forward pass of each committed student, TorchScript against ONNX (printed, never asserted).

    python benchmarks/policy_inference.py [--calls 2000]

One intra-op and one inter-op thread each (as in the policy node). 'back to back' calls the policy in a
tight loop; 'after 20 ms idle' sleeps one control period before each call, as the node's timer does:
on this 2-core VM the caches are cold again by then, and that, not the arithmetic, is most of a tick.
Also the parity of the two formats over the observations recorded in training
(policies/TASK_student.pairs.npz). Ends with `RESULT` lines.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
torch.set_num_threads(1)
torch.set_num_interop_threads(1)

from efgcl_interface.artifact import load_artifact  # noqa: E402
from efgcl_train.export import parity as onnx_parity  # noqa: E402


def timing(artifact, x, calls: int, idle: float) -> np.ndarray:
    out = []
    for _ in range(calls):
        if idle:
            time.sleep(idle)
        t = time.perf_counter()
        artifact.act(x)
        out.append(time.perf_counter() - t)
    return np.asarray(out[10:]) * 1e3


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args()
    worst_parity = 0.0
    for task in ("jump", "backflip", "lateral_flip"):
        pairs = np.load(ROOT / "policies" / f"{task}_student.pairs.npz")
        arts = {fmt: load_artifact(str(ROOT / "policies" / f"{task}_student.{fmt}")) for fmt in ("pt", "onnx")}
        parity = onnx_parity(arts["pt"], arts["onnx"], pairs["obs_history"])
        worst_parity = max(worst_parity, parity)
        print(f"{task}: parity over {len(pairs['obs_history'])} recorded observations, max abs {parity:.2e}")
        x = pairs["obs_history"][:1].astype(np.float32)
        for fmt, art in arts.items():
            for label, idle in (("back to back", 0.0), ("after 20 ms idle", 0.02)):
                calls = args.calls if not idle else max(200, args.calls // 10)
                v = timing(art, x, calls, idle)
                p50, p99 = np.percentile(v, 50), np.percentile(v, 99)
                print(f"  {fmt:5s} {label:17s} p50 {p50:.4f} ms  p99 {p99:.4f} ms  ({len(v)} calls)")
                if task == "jump":
                    key = f"{'torchscript' if fmt == 'pt' else 'onnx'}_{'hot' if not idle else 'idle20ms'}"
                    print(f"RESULT inference_{key}_p50_ms={p50:.4f}")
                    print(f"RESULT inference_{key}_p99_ms={p99:.4f}")
    print(f"RESULT onnx_parity_max_abs={worst_parity:.3g}")


if __name__ == "__main__":
    sys.exit(main())
