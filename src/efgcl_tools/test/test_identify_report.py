"""identify's outputs from its results (no replay): what the gap file and the training override draw."""

import pytest
from efgcl_tools.identify_report import drawn_terms, gap_file, train_override

from efgcl_interface.gaps import load_gap_file
from kleiyn_description import robot

# the closed loop's identification (results/closed_loop/identified/identified.json), its numbers rounded
RESULTS = {
    "terms": {
        "motor_strength": {"value": 0.921, "low": 0.915, "high": 0.926},
        "command_latency": {"value": 0.012, "low": 0.011, "high": 0.013},
    },
    "not_identified": [
        {"term": "payload_mass", "why": "wide", "low": 0.0, "high": 1.86},
        {"term": "joint_friction_scale", "why": "wide", "low": 0.0, "high": 2.52},
        {"term": "rotor_inertia_scale", "why": "the recordings do not constrain it (an infinite interval)"},
        {"term": "mass_scale / payload_mass", "why": "correlated +0.97 in the fit"},
    ],
    "total_mass_kg": {"value": 19.5, "low": 19.15, "high": 19.86},
}


def test_a_term_not_told_is_drawn_over_the_interval_the_recordings_leave_it():
    drawn = drawn_terms(RESULTS)
    assert drawn["payload_mass"] == {"low": 0.0, "high": 1.86}
    assert drawn["joint_friction_scale"] == {"low": 0.0, "high": 2.52}
    assert "rotor_inertia_scale" not in drawn  # no finite interval: nominal, and said so in the report
    # the total mass is told, not where it sits: the links' scale spans what the total leaves them
    assert drawn["mass_scale"]["low"] == pytest.approx((19.15 - 1.86) / robot.TOTAL_MASS)
    assert drawn["mass_scale"]["high"] == pytest.approx(19.86 / robot.TOTAL_MASS)
    ranges = gap_file(drawn)
    assert set(next(iter(ranges.values()))) == {
        "motor_strength", "command_latency", "payload_mass", "joint_friction_scale", "mass_scale",
    }  # fmt: skip
    # the training env randomises every one of them (none is left to a campaign alone)
    override = train_override(drawn, robot.CONTROL_DT)
    assert override["not_randomised_in_training"] == []
    r = override["env"]["randomization"]
    assert r["payload_mass"] == [0.0, 1.86] and r["joint_friction"] == [0.0, 2.52]
    assert r["latency_steps"] == [0, 1] and "command_latency" not in r  # the servos: whole control periods
    motors = {**drawn, "motor_no_load_speed": {"low": 37.0, "high": 40.3}}
    r = train_override(motors, robot.CONTROL_DT)["env"]["randomization"]
    # with a motor term, the drivers' actuators, and the latency in s as the drivers have it
    assert r["command_latency"] == [0.011, 0.013] and r["latency_steps"] == [0, 0]


def test_without_a_payload_interval_the_total_is_the_mass_scale(tmp_path):
    results = {**RESULTS, "not_identified": []}
    drawn = drawn_terms(results)
    assert "payload_mass" not in drawn
    assert drawn["mass_scale"]["low"] == pytest.approx(19.15 / robot.TOTAL_MASS)
    path = tmp_path / "gaps.yaml"
    import yaml

    path.write_text(yaml.safe_dump(gap_file(drawn)))
    assert load_gap_file(str(path))[0]["mass_scale"] == pytest.approx(
        [19.15 / robot.TOTAL_MASS, 19.86 / robot.TOTAL_MASS]
    )
