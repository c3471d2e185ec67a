"""Export a student as the self-describing TorchScript artifact the policy node runs."""

from __future__ import annotations

import copy
import platform
from typing import Dict, Optional

import torch

from efgcl_interface.artifact import save_artifact
from efgcl_interface.policy import PolicyInterface

from .runner import code_revision


def export_student(
    student: torch.nn.Module, interface: PolicyInterface, history: int, path: str, training: Optional[Dict] = None
) -> PolicyInterface:
    iface = copy.deepcopy(interface)
    iface.history_length = int(history)
    info = {"code_revision": code_revision(), "torch": torch.__version__, "python": platform.python_version()}
    info.update(training or {})
    save_artifact(copy.deepcopy(student).eval(), iface, path, info)
    return iface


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
