"""driver_requirements: the lowest PD rate every campaign at or above it met, written into a copy of a student,
which then loads with it and is what the policy node and driver_conformance hold a driver to."""

import json
import shutil
from pathlib import Path

import pytest
from efgcl_tools.driver_requirements import main, requirements

from efgcl_interface.artifact import load_artifact
from efgcl_interface.gains import pd_rate_problem, required_pd_rate

ROOT = Path(__file__).resolve().parents[3]


def summary(driver, rate, successes, trials=20, task="backflip", gap_set=()):
    return {
        "task": task,
        "policy": f"/somewhere/share/efgcl_bringup/policies/{task}_student.pt",
        "driver": driver,
        "pd_rate_hz": rate,
        "gaps": "config/campaign/default.yaml",
        "gap_set": list(gap_set),
        "trials": trials,
        "successes": successes,
        "success_rate": successes / trials,
        "ci95": [0.0, 1.0],
    }


CAMPAIGNS = {
    "a": summary("mujoco", 200.0, 20),
    "b": summary("bullet", 200.0, 3),  # one engine fails at 200 Hz: 200 is not enough
    "c": summary("bullet", 500.0, 49, 50),
    "d": summary("mujoco", 1000.0, 49, 50),
    "e": summary("bullet", 1000.0, 50, 50),
    "f": summary("mujoco", 250.0, 2, gap_set=["rotor_inertia_scale=0.0"]),
    "g": summary("bullet", 1000.0, 20, task="jump"),
}


def test_the_lowest_rate_that_every_campaign_at_or_above_it_met():
    stated = requirements("backflip", CAMPAIGNS, 0.9)
    assert stated["min_pd_rate_hz"] == 500.0
    assert [c["summary"] for c in stated["campaigns"]] == ["a", "b", "c", "d", "e"]
    assert [c["summary"] for c in stated["actuator_campaigns"]] == ["f"] and not stated["actuator_campaigns"][0][
        "meets"
    ]
    # a failure above a passing rate moves the requirement above it
    worse = dict(CAMPAIGNS, h=summary("mujoco", 500.0, 10))
    assert requirements("backflip", worse, 0.9)["min_pd_rate_hz"] == 1000.0
    with pytest.raises(ValueError, match="several gap files"):
        requirements("backflip", dict(CAMPAIGNS, i=dict(summary("mujoco", 1000.0, 20), gaps="none.yaml")), 0.9)
    with pytest.raises(ValueError, match="no PD rate"):
        requirements("jump", {"x": summary("bullet", 1000.0, 2, task="jump")}, 0.9)


def test_the_requirement_lands_in_the_artifact_and_rules_the_pd_rate_check(tmp_path):
    student = tmp_path / "backflip_student.pt"
    shutil.copy(ROOT / "policies" / "backflip_student.pt", student)
    for name, s in CAMPAIGNS.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(s))
    trained_at = load_artifact(str(student)).interface.conventions["pd_rate_hz"]
    assert trained_at == 1000.0  # the committed Backflip is actuator-aware: it trained with the PD at 1 kHz
    before = student.read_bytes()
    assert main(["--policy", str(student), "--campaigns", str(tmp_path / "*.json"), "--dry-run"]) == 0
    assert student.read_bytes() == before  # a dry run writes nothing
    assert main(["--policy", str(student), "--campaigns", str(tmp_path / "*.json")]) == 0
    conventions = load_artifact(str(student)).interface.conventions
    assert conventions["driver_requirements"]["min_pd_rate_hz"] == 500.0
    assert conventions["pd_rate_hz"] == trained_at  # the training step stays what it was
    rate, why = required_pd_rate(conventions)  # the campaigns' 500 Hz rules, below the training's 1 kHz
    assert rate == 500.0 and "requires" in why
    assert "slower than the 500 Hz the policy requires" in pd_rate_problem(250.0, rate, why=why)
    assert pd_rate_problem(500.0, rate, why=why) is None
    assert not list(tmp_path.glob(".*requirements*"))  # no temporary file left behind


def _campaigns(tmp_path, **extra):
    folder = tmp_path / "campaigns"
    folder.mkdir(exist_ok=True)
    for name, s in dict(CAMPAIGNS, **extra).items():
        (folder / f"{name}.json").write_text(json.dumps(s))
    return str(folder / "*.json")


@pytest.mark.parametrize(
    "bad, words",
    [
        ([1, 2], "a campaign summary is a JSON object, not a list"),
        (dict(summary("mujoco", 1000.0, 20), success_rate="0.9"), "'success_rate' is \"0.9\", not a int"),
        (dict(summary("mujoco", 1000.0, 20), gaps=None), "'gaps' is null, not a str"),
        (dict(summary("mujoco", 1000.0, 20), policy="/p/backflip_student_v2.pt"), "a campaign of backflip_student_v2"),
        (dict(summary("mujoco", 1000.0, 20), complete=False), "an incomplete campaign"),
        (
            dict(
                summary("bullet", 1000.0, 20, gap_set=["rotor_inertia_scale=0.0"]),
                terms_not_modelled=["rotor_inertia_scale"],
            ),
            "on a driver that does not model it",
        ),
    ],
)
def test_malformed_or_foreign_summaries_are_one_line_and_nothing_is_written(tmp_path, capsys, bad, words):
    student = tmp_path / "backflip_student.pt"
    shutil.copy(ROOT / "policies" / "backflip_student.pt", student)
    before = student.read_bytes()
    assert main(["--policy", str(student), "--campaigns", _campaigns(tmp_path, z=bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert student.read_bytes() == before


def test_mode_links_and_both_files_or_neither(tmp_path, monkeypatch):
    import os

    import efgcl_tools.driver_requirements as dr

    real = tmp_path / "store" / "backflip_student.pt"
    real.parent.mkdir()
    shutil.copy(ROOT / "policies" / "backflip_student.pt", real)
    onnx = tmp_path / "store" / "backflip_student.onnx"
    shutil.copy(ROOT / "policies" / "backflip_student.onnx", onnx)
    real.chmod(0o444)
    link = tmp_path / "backflip_student.pt"
    link.symlink_to(real)
    hard = tmp_path / "hardlink.onnx"
    os.link(onnx, hard)
    campaigns = _campaigns(tmp_path)
    # killed between the two replacements: the .pt is new, the .onnx old; the next run finishes the write first
    calls = []

    def dies_after_one(new, old, commit=dr._commit):
        if calls:
            raise KeyboardInterrupt
        calls.append(old)
        commit(new, old)

    monkeypatch.setattr(dr, "_commit", dies_after_one)
    with pytest.raises(KeyboardInterrupt):
        main(["--policy", str(link), str(onnx), "--campaigns", campaigns])
    assert (real.parent / dr.JOURNAL).exists()
    monkeypatch.undo()
    assert main(["--policy", str(link), str(onnx), "--campaigns", campaigns, "--dry-run"]) == 0  # finishes it
    assert not (real.parent / dr.JOURNAL).exists()
    for path in (real, onnx):
        assert load_artifact(str(path)).interface.conventions["driver_requirements"]["min_pd_rate_hz"] == 500.0
    assert main(["--policy", str(link), str(onnx), "--campaigns", campaigns]) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)  # the link stays, its target was rewritten
    assert real.stat().st_mode & 0o777 == 0o444  # the mode stays
    assert os.stat(hard).st_ino == os.stat(onnx).st_ino and hard.read_bytes() == onnx.read_bytes()
    assert load_artifact(str(hard)).interface.conventions["driver_requirements"]["min_pd_rate_hz"] == 500.0
