"""The committed Jump student: self-describing, and the same actions outside training."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from efgcl_interface.artifact import load_artifact
from kleiyn_description import robot

ROOT = Path(__file__).resolve().parents[3]
STUDENT = ROOT / "policies" / "jump_student.pt"

# Runs in a fresh interpreter where rsl_rl, MuJoCo, tensordict and rclpy cannot be imported:
# only torch, numpy and the artifact loader (efgcl_policy_node.artifact/interface).
FRESH = r"""
import sys
for blocked in ("mujoco", "rsl_rl", "tensordict", "rclpy", "efgcl_train"):
    sys.modules[blocked] = None  # any import of these now raises ImportError
sys.path.insert(0, sys.argv[3])
import numpy as np, torch
from efgcl_interface.artifact import load_artifact
art = load_artifact(sys.argv[1])
pairs = np.load(sys.argv[2])
with torch.inference_mode():
    out = art.module(torch.from_numpy(pairs["obs_history"])).numpy()
print(float(np.abs(out - pairs["actions"]).max()))
print(sorted(m for m in sys.modules if m.split(".")[0] in ("mujoco", "rsl_rl", "tensordict", "rclpy") and sys.modules[m]))
"""


def test_fresh_process_with_torch_and_numpy_reproduces_training_actions():
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            FRESH,
            str(STUDENT),
            str(STUDENT.with_suffix(".pairs.npz")),
            str(ROOT / "src" / "efgcl_policy_node"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    max_err, loaded = proc.stdout.strip().splitlines()[-2:]
    assert float(max_err) < 1e-5
    assert loaded == "[]"
    assert len(np.load(STUDENT.with_suffix(".pairs.npz"))["actions"]) >= 100


def test_committed_student_carries_its_interface_and_succeeds_in_the_env():
    """The interface is the env's, and the student, run in today's training env (assist off) through its
    own observation history, still succeeds: a change to the env, the observation or the action map fails here."""
    from efgcl_train.distill import evaluate_student
    from efgcl_train.env import EnvConfig, KleiynEnv
    from efgcl_train.export import student_from_torchscript

    art = load_artifact(str(STUDENT), robot.description())
    iface = art.interface
    env_iface = KleiynEnv(EnvConfig(task="jump", num_envs=1, truncate_first_episode=False)).interface
    for key in ("joint_names", "default_pose", "kp", "kd", "control_dt", "tau_lambda", "command_range", "obs_layout"):
        assert json.loads(json.dumps(getattr(iface, key))) == json.loads(json.dumps(getattr(env_iface, key))), key
    assert iface.history_length == 5 and iface.obs_dim == 170
    student = student_from_torchscript(art.module, iface)
    result = evaluate_student(str(ROOT / "policies" / "jump_teacher.pt"), student, 5, episodes=64, seed=4242)
    assert result["episodes"] >= 64 and result["success_rate"] >= 0.85, result
    summary = json.loads(STUDENT.with_suffix(".json").read_text())
    assert art.training["student_success_rate"] == summary["student_success_rate"]  # the file and its summary agree


@pytest.mark.parametrize("task,axis", [("backflip", "pitch"), ("lateral_flip", "roll")])
def test_committed_flip_students_match_their_teachers(task, axis):
    path = ROOT / "policies" / f"{task}_student.pt"
    art = load_artifact(str(path), robot.description())
    assert art.interface.task == task and art.interface.privileged_names == ["height", axis]
    summary = json.loads(path.with_suffix(".json").read_text())
    assert summary["episodes"] >= 100 and summary["student_success_rate"] >= 0.85
    assert abs(summary["student_success_rate"] - summary["teacher_success_rate"]) <= 0.05


@pytest.mark.parametrize("task", ["jump", "backflip", "lateral_flip"])
def test_committed_students_state_the_driver_they_need_from_committed_campaigns(task):
    """conventions.driver_requirements (efgcl_tools driver_requirements): the same in the TorchScript student
    and its ONNX twin, every campaign it cites is in results/ with the figures it quotes, and the minimum PD rate
    is the lowest rate at which every campaign at that rate or faster met the stated success rate."""
    stated = [
        load_artifact(str(ROOT / "policies" / f"{task}_student.{ext}")).interface.conventions["driver_requirements"]
        for ext in ("pt", "onnx", "pt2")
    ]
    assert stated[0] == stated[1] == stated[2]
    req = stated[0]
    engines = set()
    for entry in req["campaigns"] + req["actuator_campaigns"]:
        summary = json.loads((ROOT / entry["summary"]).read_text())
        assert summary["task"] == task
        assert (summary["successes"], summary["trials"]) == (entry["successes"], entry["trials"]), entry["summary"]
        assert summary.get("pd_rate_hz", 1000.0) == entry["pd_rate_hz"]
        engines.add(entry["driver"])
    assert engines == {"mujoco", "bullet"}  # measured on both engines
    plain = req["campaigns"]
    at_or_above = [e for e in plain if e["pd_rate_hz"] >= req["min_pd_rate_hz"]]
    assert at_or_above and all(e["success_rate"] >= req["min_success"] for e in at_or_above)
    assert any(e["pd_rate_hz"] == req["min_pd_rate_hz"] for e in plain)  # a rate a campaign measured
    below = [e for e in plain if e["pd_rate_hz"] < req["min_pd_rate_hz"]]
    assert all(any(not f["meets"] for f in plain if f["pd_rate_hz"] >= e["pd_rate_hz"]) for e in below)
