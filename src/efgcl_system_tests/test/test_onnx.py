"""ONNX and torch.export beside TorchScript: the same student, the same metadata, the same actions."""

import json
from pathlib import Path

import numpy as np
import pytest
from efgcl_testing.ros_harness import run_demo

from efgcl_interface.artifact import ArtifactError, load_artifact
from efgcl_train.export import export_onnx, export_twin, parity
from kleiyn_description import robot

ROOT = Path(__file__).resolve().parents[3]

TASKS = ["jump", "backflip", "lateral_flip"]


@pytest.mark.parametrize("twin, kind", [(".onnx", "onnx"), (".pt2", "torch.export")])
@pytest.mark.parametrize("task", TASKS)
def test_committed_twin_students_match_torchscript_on_recorded_observations(task, twin, kind):
    """Parity <= 1e-5 over the observations recorded in training rollouts (policies/TASK_student.pairs.npz),
    and both reproduce the actions recorded there: the ONNX and the torch.export (.pt2) twin."""
    pt, ox = (load_artifact(str(ROOT / "policies" / f"{task}_student{s}"), robot.description()) for s in (".pt", twin))
    assert ox.format == kind and pt.format == "torchscript"
    assert ox.interface.to_json() == pt.interface.to_json()
    assert ox.training == pt.training
    pairs = np.load(ROOT / "policies" / f"{task}_student.pairs.npz")
    assert len(pairs["obs_history"]) >= 100
    assert parity(pt, ox, pairs["obs_history"]) <= 1e-5
    assert np.abs(ox.act(pairs["obs_history"]) - pairs["actions"]).max() <= 1e-5


def test_export_onnx_rebuilds_the_student_from_torchscript(untrained_artifact, tmp_path):
    out = export_onnx(str(untrained_artifact), str(tmp_path / "again.onnx"))
    a, b = load_artifact(str(untrained_artifact)), load_artifact(out)
    obs = np.random.default_rng(3).normal(size=(64, a.interface.obs_dim)).astype(np.float32)
    assert parity(a, b, obs) <= 1e-5
    assert b.act(obs[:1]).shape == (1, 13)  # the batch dimension is dynamic


def test_export_student_writes_every_format(untrained_artifact, tmp_path):
    for suffix in (".onnx", ".pt2"):
        twin = untrained_artifact.with_suffix(suffix)
        assert twin.is_file()
        assert json.loads(load_artifact(str(twin)).interface.to_json())["task"] == "jump"
    out = export_twin(str(untrained_artifact), str(tmp_path / "again.pt2"), ".pt2")
    a, b = load_artifact(str(untrained_artifact)), load_artifact(out)
    obs = np.random.default_rng(3).normal(size=(64, a.interface.obs_dim)).astype(np.float32)
    assert parity(a, b, obs) <= 1e-5 and b.act(obs[:1]).shape == (1, 13)


@pytest.mark.parametrize(
    "suffix, says", [(".pt2", "not a readable torch.export program"), (".onnx", "not a readable ONNX model")]
)
@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_a_corrupt_twin_student_gives_a_clear_error(untrained_artifact, tmp_path, suffix, says, damage):
    data = untrained_artifact.with_suffix(suffix).read_bytes()
    bad = tmp_path / f"corrupt{suffix}"
    bad.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"\x00not a model" * 100)
    with pytest.raises(ArtifactError, match=says):
        load_artifact(str(bad))


@pytest.mark.ros
@pytest.mark.parametrize("twin", [".onnx", ".pt2"])
def test_twin_student_jumps_through_the_lockstep_bridge(tmp_path, twin):
    """The policy node runs the ONNX or torch.export file (`policy:=...onnx`, `.pt2`) with the same outcome test
    as TorchScript."""
    bag = tmp_path / "twin.mcap"
    proc = run_demo(bag, "jump", "--policy", str(ROOT / "policies" / f"jump_student{twin}"))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads(bag.with_suffix(".json").read_text())
    assert m["success"] and abs(m["apex_m"] - 0.25) < 0.1, m
    assert f"jump_student{twin}" in proc.stdout
