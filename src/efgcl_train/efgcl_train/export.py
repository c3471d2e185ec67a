"""Export a student as the self-describing TorchScript artifact the policy node runs."""
from __future__ import annotations

import copy
import platform
from typing import Dict, Optional

import torch

from efgcl_policy_node.artifact import save_artifact
from efgcl_policy_node.interface import PolicyInterface

from .runner import code_revision


def export_student(student: torch.nn.Module, interface: PolicyInterface, history: int, path: str,
                   training: Optional[Dict] = None) -> PolicyInterface:
    iface = copy.deepcopy(interface)
    iface.history_length = int(history)
    info = {"code_revision": code_revision(), "torch": torch.__version__, "python": platform.python_version()}
    info.update(training or {})
    save_artifact(copy.deepcopy(student).eval(), iface, path, info)
    return iface
