"""Load and validate an exported student (TorchScript + embedded metadata).

Needs only torch and numpy. The artifact carries its interface (joint order,
default pose, gains, scales, control period, observation layout, history
length) as the TorchScript extra file ``metadata.json``; ``load_artifact``
refuses a file that is corrupt, lacks that metadata, or disagrees with the
robot description it is meant to drive.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional

import torch

from .policy import PolicyInterface

METADATA_FILE = "metadata.json"
TRAINING_FILE = "training.json"


class ArtifactError(ValueError):
    """The policy file cannot be used; the message says why."""


@dataclass
class PolicyArtifact:
    module: torch.jit.ScriptModule
    interface: PolicyInterface
    training: Dict
    path: str

    def act(self, obs_history) -> "torch.Tensor":
        with torch.inference_mode():
            return self.module(torch.as_tensor(obs_history, dtype=torch.float32))


def save_artifact(
    module: torch.nn.Module, interface: PolicyInterface, path: str, training: Optional[Dict] = None
) -> None:
    scripted = torch.jit.script(module.eval())
    files = {METADATA_FILE: interface.to_json(), TRAINING_FILE: json.dumps(training or {}, indent=2, default=str)}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.jit.save(scripted, str(path), _extra_files=files)


def load_artifact(path: str, robot_description: Optional[Dict] = None) -> PolicyArtifact:
    p = Path(path)
    if not p.is_file():
        raise ArtifactError(f"policy file {p} does not exist")
    files = {METADATA_FILE: "", TRAINING_FILE: ""}
    try:
        module = torch.jit.load(str(p), map_location="cpu", _extra_files=files)
    except Exception as exc:  # torch raises RuntimeError/ValueError on bad zips
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(
            f"policy file {p} is not a readable TorchScript archive (corrupt or truncated?): {first}"
        ) from None
    if not files[METADATA_FILE]:
        raise ArtifactError(f"policy file {p} has no embedded {METADATA_FILE}: export it with efgcl_train's exporter")
    try:
        interface = PolicyInterface.from_json(files[METADATA_FILE])
    except ValueError as exc:
        raise ArtifactError(f"policy file {p}: {exc}") from None
    if robot_description is not None:
        problems = interface.mismatches(robot_description)
        if problems:
            raise ArtifactError(f"policy file {p} does not match the robot description: " + "; ".join(problems))
    module.eval()
    try:
        with torch.inference_mode():
            # a few calls also warm TorchScript's profiling executor, so the
            # first control ticks are not the slow ones
            for _ in range(3):
                out = module(torch.zeros(1, interface.obs_dim))
    except Exception as exc:  # TorchScript errors are long tracebacks: keep the line that says what is wrong
        lines = [x.strip() for x in str(exc).splitlines() if x.strip()]
        why = next(
            (x for x in reversed(lines) if "Error" in x or "shape" in x), lines[-1] if lines else type(exc).__name__
        )
        raise ArtifactError(
            f"policy file {p} does not accept its declared input of {interface.obs_dim} values "
            f"(history {interface.history_length} x {interface.obs_dim // interface.history_length}): "
            f"{why[:300]}"
        ) from None
    if tuple(out.shape) != (1, interface.num_joints):
        raise ArtifactError(f"policy file {p} outputs shape {tuple(out.shape)}, expected (1, {interface.num_joints})")
    training = json.loads(files[TRAINING_FILE]) if files[TRAINING_FILE] else {}
    return PolicyArtifact(module=module, interface=interface, training=training, path=str(p))
