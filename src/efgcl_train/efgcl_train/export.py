"""Export a student as the self-describing artifact the policy node runs: TorchScript (the default), ONNX and
torch.export.

    export_onnx policies/jump_student.pt [--out policies/jump_student.onnx]
    export_pt2 policies/jump_student.pt [--out policies/jump_student.pt2]

writes the ONNX (or torch.export) twin of a TorchScript student (same weights, same metadata, in
``metadata_props`` or as extra files) and checks their parity on the observations of ``--observations``
(an .npz with obs_history) or, without it, on random histories.
"""

from __future__ import annotations

import copy
import platform
from typing import Dict, Optional

import torch

from efgcl_interface.artifact import load_artifact, save_artifact, save_export_artifact, save_onnx_artifact
from efgcl_interface.policy import PolicyInterface

from .runner import code_revision
from .student import StudentPolicy


def export_student(
    student: torch.nn.Module, interface: PolicyInterface, history: int, path: str, training: Optional[Dict] = None
) -> PolicyInterface:
    iface = copy.deepcopy(interface)
    iface.history_length = int(history)
    info = {"code_revision": code_revision(), "torch": torch.__version__, "python": platform.python_version()}
    info.update(training or {})
    save_artifact(copy.deepcopy(student).eval(), iface, path, info)
    if str(path).endswith(".pt"):  # the ONNX and torch.export twins beside it
        save_onnx_artifact(copy.deepcopy(student).eval(), iface, str(path)[:-3] + ".onnx", info)
        save_export_artifact(copy.deepcopy(student).eval(), iface, str(path)[:-3] + ".pt2", info)
    return iface


def student_from_torchscript(module: torch.jit.ScriptModule, interface: PolicyInterface) -> StudentPolicy:
    """The StudentPolicy of a TorchScript student, its sizes read from the weights."""
    state = {k: v for k, v in module.state_dict().items()}
    layers = sorted(
        (int(k.split(".")[1]), state[k].shape[0]) for k in state if k.startswith("backbone.") and k.endswith(".weight")
    )
    student = StudentPolicy(
        obs_dim=interface.obs_dim // interface.history_length,
        history=interface.history_length,
        num_actions=state["action_head.weight"].shape[0],
        num_privileged=state["recon_head.weight"].shape[0],
        hidden_dims=[h for _, h in layers],
    )
    student.load_state_dict(state)
    return student.eval()


def parity(a, b, observations) -> float:
    """Max abs difference of two artifacts' actions over the same stacked observations."""
    import numpy as np

    return float(np.max(np.abs(a.act(observations) - b.act(observations))))


TWINS = {".onnx": ("ONNX", save_onnx_artifact), ".pt2": ("torch.export", save_export_artifact)}


def export_twin(pt_path: str, out: Optional[str] = None, suffix: str = ".onnx") -> str:
    """Write the ONNX (``suffix`` .onnx) or torch.export (.pt2) twin of a TorchScript student; returns its path."""
    art = load_artifact(pt_path)
    out = out or (str(pt_path)[:-3] + suffix if str(pt_path).endswith(".pt") else str(pt_path) + suffix)
    TWINS[suffix][1](student_from_torchscript(art.module, art.interface), art.interface, out, art.training)
    return out


def export_onnx(pt_path: str, out: Optional[str] = None) -> str:
    return export_twin(pt_path, out, ".onnx")


def export_onnx_main(argv=None) -> int:
    return _export_main(argv, ".onnx")


def export_pt2_main(argv=None) -> int:
    return _export_main(argv, ".pt2")


def _export_main(argv, suffix: str) -> int:
    import argparse
    import sys
    from pathlib import Path

    import numpy as np

    kind = TWINS[suffix][0]
    prog = "export_onnx" if suffix == ".onnx" else "export_pt2"
    parser = argparse.ArgumentParser(prog=prog, description=f"Write the {kind} twin of a TorchScript student.")
    parser.add_argument("policy", help="a TorchScript student (.pt)")
    parser.add_argument("--out", help=f"the {suffix} file (default: beside the .pt)")
    parser.add_argument("--observations", help="an .npz with obs_history (N, obs_dim) for the parity check")
    parser.add_argument("--tolerance", type=float, default=1e-5, help="largest allowed action difference")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    from efgcl_interface.artifact import ArtifactError
    from efgcl_interface.outputs import OutputRefused, check_output

    try:
        if not str(args.policy).endswith(".pt"):
            raise ArtifactError(f"{args.policy}: not a TorchScript student (.pt)")
        out = args.out or str(args.policy)[:-3] + suffix
        if not out.endswith(suffix):
            raise OutputRefused(f"--out {out}: a {kind} student's file name ends in {suffix}")
        check_output(out, [args.policy], args.force)
        ts = load_artifact(args.policy)
        out = export_twin(args.policy, out, suffix)
    except (ArtifactError, OutputRefused, OSError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    ox = load_artifact(out)
    if args.observations:
        obs = np.load(args.observations)["obs_history"].astype(np.float32)
    else:
        obs = np.random.default_rng(0).normal(size=(1024, ts.interface.obs_dim)).astype(np.float32)
    diff = parity(ts, ox, obs)
    print(f"wrote {out} ({Path(out).stat().st_size} bytes); parity over {len(obs)} observations: max abs {diff:.3g}")
    return 0 if diff <= args.tolerance else 1


def upgrade_artifact(path: str, out: Optional[str] = None) -> PolicyInterface:
    """Rewrite a student's metadata in the current schema (same weights): the robot facts, the success test
    and the conventions come from the task's env, the history length from the file. Numbers that the
    file already holds must agree with the env's, or the file is refused."""
    import json

    from efgcl_interface.artifact import METADATA_FILE, TRAINING_FILE

    from .env import EnvConfig, KleiynEnv

    files = {METADATA_FILE: "", TRAINING_FILE: ""}
    module = torch.jit.load(str(path), map_location="cpu", _extra_files=files)
    old = json.loads(files[METADATA_FILE])
    env = KleiynEnv(
        EnvConfig(
            task=old["task"],
            num_envs=1,
            action_scale=old["action_scale"],
            action_clip=old["action_clip"],
            truncate_first_episode=False,
        )
    )
    iface = copy.deepcopy(env.interface)
    iface.history_length = int(old["history_length"])
    for key in (
        "joint_names",
        "default_pose",
        "kp",
        "kd",
        "control_dt",
        "tau_lambda",
        "command_range",
        "command_scale",
        "episode_length_s",
        "obs_layout",
    ):
        mine = getattr(iface, key)
        theirs = old[key]
        if json.loads(json.dumps(mine)) != json.loads(json.dumps(theirs)) and key != "obs_layout":
            raise ValueError(f"{path}: {key} {theirs} differs from the task's {mine}: retrain, do not relabel")
    torch.jit.save(
        module, str(out or path), _extra_files={METADATA_FILE: iface.to_json(), TRAINING_FILE: files[TRAINING_FILE]}
    )
    return iface
