"""identify (issue 33): the driver model's gap terms from a recording of the lockstep graph under a known gap,
stripped of /sim/* (what a real robot records), and its refusals of bad input, through the installed executable."""

import json
import subprocess
from pathlib import Path

import pytest
import yaml
from efgcl_testing.ros_harness import executable, run_demo

from efgcl_recording.mcap_io import copy_recording, without_sim
from kleiyn_description import robot

pytestmark = pytest.mark.ros  # the recording comes from the nodes over DDS

# the robot's gap: beyond the students' training (strength 0.9-1.1, no torque-speed line), with sensor noise
GAP = {
    "motor_strength": 0.86,
    "command_latency": 0.012,
    "motor_no_load_speed": 45.0,
    "mass_scale": 1.07,
    "joint_pos_noise": 0.005,
    "joint_vel_noise": 0.1,
    "gyro_noise": 0.02,
    "gyro_bias": [0.01, -0.015, 0.005],
    "seed": 5,
}
TERMS = "motor_strength,command_latency,motor_no_load_speed,mass_scale"


def recorded_on_robot(d: Path, task: str, gap: dict, node: str = "driver") -> Path:
    """``task`` played by the demo's graph on the robot ``gap`` (a driver parameter file keyed by ``node``), its
    recording stripped of /sim/*: what a real robot records. The demo's verdict must be a success."""
    gap_file = d / "robot_gap.yaml"
    gap_file.write_text(yaml.safe_dump({f"/**/{node}": {"ros__parameters": gap}}))
    bag = d / f"{task}.mcap"
    proc = run_demo(bag, task, "--sensors-between-ticks", "--gap-file", str(gap_file), timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    robot_bag = d / f"{task}_robot.mcap"
    copy_recording(str(bag), str(robot_bag), without_sim)
    return robot_bag


@pytest.fixture(scope="module")
def robot_recording(tmp_path_factory):
    # keyed by the driver's former node name, as a file written before 2026-12-25 is: the driver still applies it
    # (rcl alone would skip it, and identify would find the nominal robot)
    return recorded_on_robot(tmp_path_factory.mktemp("identify"), "jump", GAP, "sim_bridge")


def identify(*args, timeout=600):
    return subprocess.run(
        [executable("efgcl_tools", "identify"), *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture(scope="module")
def identified(robot_recording, tmp_path_factory):
    out = tmp_path_factory.mktemp("identified") / "result"
    return out, identify(robot_recording, "--out", out, "--terms", TERMS)


def test_identify_recovers_the_motor_and_the_mass_of_a_known_gap(identified):
    out, proc = identified
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    result = json.loads((out / "identified.json").read_text())
    terms = result["terms"]
    assert set(terms) == set(TERMS.split(",")), result["not_identified"]
    for name, t in terms.items():
        assert t["low"] <= t["value"] <= t["high"], (name, t)
    assert abs(terms["motor_strength"]["value"] / GAP["motor_strength"] - 1) <= 0.03, terms
    assert abs(terms["command_latency"]["value"] - GAP["command_latency"]) <= 0.002, terms
    assert abs(terms["motor_no_load_speed"]["value"] / GAP["motor_no_load_speed"] - 1) <= 0.10, terms
    assert abs(result["total_mass_kg"]["value"] / (robot.TOTAL_MASS * GAP["mass_scale"]) - 1) <= 0.03, result
    # nothing simulated was read, and what the recording cannot tell is said, never given a number
    assert "joint_states effort" in result["signals"] and not any("sim" in s for s in result["signals"])
    assert all(u["why"] for u in result["not_identified"])
    # the identified model replays the recording closer than the nominal one
    rec = result["recordings"][0]
    assert sum(rec["joint_rmse_identified_rad"]) < sum(rec["joint_rmse_nominal_rad"]) / 3, rec
    # the gap file is a campaign's, and the override is the training config's
    from efgcl_tools.campaign import load_gaps

    ranges = load_gaps(str(out / "gaps.yaml"))
    assert set(ranges) == set(terms)
    assert ranges["motor_strength"][0] <= GAP["motor_strength"] * 1.03
    from efgcl_train.config import load_config, set_override

    override = yaml.safe_load((out / "train_override.yaml").read_text())
    cfg = load_config("jump")
    for setting in override["set"]:
        cfg = set_override(cfg, setting)
    assert cfg["env"]["randomization"]["motor_strength"] == override["env"]["randomization"]["motor_strength"]
    report = (out / "report.md").read_text()
    for image in ("residuals_per_joint.png", "convergence.png"):
        assert f"]({image})" in report and (out / image).stat().st_size > 1000
    assert "RESULT identify_wall_s=" in proc.stdout


# a robot whose joints are stiffer than nominal; nothing else differs but the sensors' noise
FRICTION_GAP = {
    "joint_friction_scale": 2.2,
    "joint_pos_noise": 0.005,
    "joint_vel_noise": 0.1,
    "gyro_noise": 0.02,
    "seed": 6,
}


@pytest.fixture(scope="module")
def excitation_recording(tmp_path_factory):
    """The excitation (policies/excitation.pt) played by the policy node on a robot with 2.2x the joint friction;
    the demo's verdict, a success, says it still stands at the end."""
    return recorded_on_robot(tmp_path_factory.mktemp("excitation"), "excitation", FRICTION_GAP)


def test_identify_finds_the_joints_dry_friction_from_the_excitation(excitation_recording, tmp_path):
    """A jump's recording does not tell the joints' friction (its torques are 10-25 Nm, the friction 0.05 Nm); the
    excitation's slow strokes do, and identify says which kind of recording each one was."""
    out = tmp_path / "friction"
    proc = identify(excitation_recording, "--out", out, "--terms", "joint_friction_scale")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    result = json.loads((out / "identified.json").read_text())
    assert [r["kind"] for r in result["recordings"]] == ["excitation"]
    friction = result["terms"].get("joint_friction_scale")
    assert friction is not None, result["not_identified"]
    truth = FRICTION_GAP["joint_friction_scale"]
    assert abs(friction["value"] / truth - 1) <= 0.25, friction
    assert friction["low"] <= truth <= friction["high"], friction


def test_a_jump_is_a_motion_for_identify(identified):
    out, proc = identified
    assert proc.returncode == 0
    assert [r["kind"] for r in json.loads((out / "identified.json").read_text())["recordings"]] == ["motion"]


def _one_line_refusal(proc, *words):
    assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("identify: "), proc.stderr
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0], lines[0]


@pytest.mark.parametrize(
    "terms, words",
    [
        ("motor_strength,stiffness", ["'stiffness' is not a gap term"]),
        ("gyro_noise", ["does not fit gyro_noise"]),
        ("imu_tilt", ["does not fit imu_tilt", "estimator"]),
    ],
)
def test_identify_refuses_a_term_outside_what_it_fits(robot_recording, tmp_path, terms, words):
    _one_line_refusal(identify(robot_recording, "--out", tmp_path / "o", "--terms", terms), *words)
    assert not (tmp_path / "o").exists()


def test_identify_refuses_a_recording_without_commands_or_too_short(robot_recording, tmp_path):
    no_commands = tmp_path / "no_commands.mcap"
    copy_recording(str(robot_recording), str(no_commands), lambda t: not t.endswith("joint_commands"))
    _one_line_refusal(identify(no_commands, "--out", tmp_path / "o"), "has no joint_commands")
    from mcap.reader import make_reader

    from efgcl_interface.cdr import header_stamp_ns

    with open(robot_recording, "rb") as f:  # the commands' log times and driver stamps (the recorder starts earlier)
        commands = [
            (m.log_time, header_stamp_ns(m.data))
            for _, c, m in make_reader(f).iter_messages()
            if c.topic == "/joint_commands"
        ]
    # 0.15 s of driver time from the first command, cut at the log time it ended: a window of 0.15 s of wall time
    # holds more driver time the faster the lockstep graph runs, and once it was enough to identify from (CI)
    start, first = commands[0]
    end = next(t for t, stamp in commands if stamp >= first + 150_000_000)
    short = tmp_path / "short.mcap"
    copy_recording(str(robot_recording), str(short), keep_time=lambda t: start - 50_000_000 <= t < end)
    _one_line_refusal(identify(short, "--out", tmp_path / "o"), "too short to identify anything")
    _one_line_refusal(identify(tmp_path / "missing.mcap", "--out", tmp_path / "o"), "does not exist")
    assert not (tmp_path / "o").exists()


def test_identify_never_replaces_earlier_results(robot_recording, tmp_path):
    out = tmp_path / "earlier"
    out.mkdir()
    (out / "identified.json").write_text("{}")
    _one_line_refusal(identify(robot_recording, "--out", out), "holds earlier results")
    assert (out / "identified.json").read_text() == "{}"


def test_copy_recording_without_sim_keeps_what_a_robot_records(robot_recording):
    from mcap.reader import make_reader

    with open(robot_recording, "rb") as f:
        channels = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert not [t for t in channels if "/sim/" in "/" + t.lstrip("/")], channels
    assert {"/joint_states", "/imu/data", "/joint_commands"} <= channels
    assert Path(robot_recording).stat().st_size > 100_000


def replay_gate(*args):
    return subprocess.run(
        [executable("efgcl_tools", "replay_gate"), *map(str, args)], capture_output=True, text=True, timeout=300
    )


def test_replay_gate_passes_the_identified_model_and_fails_the_nominal_one(robot_recording, identified, tmp_path):
    out, proc = identified
    assert proc.returncode == 0, proc.stderr[-2000:]
    gate_file = tmp_path / "gate.json"
    passed = replay_gate(
        robot_recording, "--identified", out / "identified.json", "--engines", "mujoco", "--out", gate_file
    )
    assert passed.returncode == 0, passed.stdout + passed.stderr
    gate = json.loads(gate_file.read_text())
    assert gate["pass"] and gate["results"][0]["mean_rmse_rad"] <= gate["max_rmse_rad"], gate
    assert gate["results"][0]["timing"]["ok"] and "[replay_gate] PASS" in passed.stdout
    # the same recording against the nominal model (what a team had before identify): the gate stops the trial
    nominal = json.loads((out / "identified.json").read_text())
    nominal["fitted_values"] = {
        name: (1.0 if name != "command_latency" and "speed" not in name else 0.0) for name in nominal["fitted_values"]
    }
    (tmp_path / "nominal.json").write_text(json.dumps(nominal))
    failed = replay_gate(robot_recording, "--identified", tmp_path / "nominal.json", "--engines", "mujoco")
    assert failed.returncode == 1, failed.stdout + failed.stderr
    assert "FAIL (mean_rmse" in failed.stdout and "[replay_gate] FAIL" in failed.stdout
    # bad input: one line, exit 2, nothing replayed
    for args, words in (
        (["--identified", tmp_path / "none.json"], "does not exist"),
        (["--identified", out / "report.md"], "not an identify result"),
        (["--identified", out / "identified.json", "--engines", "gazebo"], "choose from mujoco, bullet"),
        (["--identified", out / "identified.json", "--out", gate_file], "exists"),
    ):
        bad = replay_gate(robot_recording, *args)
        assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stdout + bad.stderr
        assert bad.stderr.startswith("replay_gate: ") and words in bad.stderr, bad.stderr


def test_a_recording_over_two_episodes_is_read_from_the_last_restart_commands_too(robot_recording, tmp_path):
    """A campaign trial's recording starts with the end of the previous episode: its joint states, and its
    commands, stamped on the old driver clock. Both are left out (the commands had been replayed 12 s late)."""
    from efgcl_tools.identify_replay import load_recording
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(robot_recording, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = list(reader.iter_messages(log_time_order=True))
    end = messages[-1][2].log_time
    two = tmp_path / "two_episodes.mcap"
    with open(two, "wb") as sink:
        w = Writer(sink)
        w.start()
        sids = {k: w.register_schema(v.name, v.encoding, v.data) for k, v in summary.schemas.items()}
        cids = {
            k: w.register_channel(v.topic, v.message_encoding, sids.get(v.schema_id, 0), v.metadata)
            for k, v in summary.channels.items()
        }
        # the last second of an earlier episode (its stamps run up to its end), then the episode itself
        tail = [(c, m) for _, c, m in messages if m.log_time > end - 1_000_000_000]
        for c, m in tail:
            w.add_message(
                cids[c.id],
                m.log_time - (end - messages[0][2].log_time) - 2_000_000_000,
                m.data,
                m.publish_time,
                m.sequence,
            )
        for _, c, m in messages:
            w.add_message(cids[c.id], m.log_time, m.data, m.publish_time, m.sequence)
        w.finish()
    one, both = load_recording(str(robot_recording)), load_recording(str(two))
    assert len(both.t_ns) == len(one.t_ns) and (both.t_ns == one.t_ns).all()
    assert len(both.t_cmd_ns) == len(one.t_cmd_ns) and (both.t_cmd_ns == one.t_cmd_ns).all()
