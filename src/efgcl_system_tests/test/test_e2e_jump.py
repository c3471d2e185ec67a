"""End to end: the committed students perform through the ROS 2 bridge.

The demo executable starts sim_bridge, policy_node and mcap_recorder as
separate processes (real DDS on loopback); the recording is then read back
with rosbags, an independent reader, to check the motion from the ground truth.
Lockstep (the default) for all three students; the paced (wall-clock) bridge
keeps its own Jump run.
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from efgcl_testing.ros_harness import executable, next_domain, next_domains
from rosbag2_rules import check_recording
from rosbags.highlevel import AnyReader
from test_tf import tf_chains

from efgcl_interface import topics
from efgcl_interface.command import DEFAULT_DRIVER_NODE
from efgcl_recording.mcap_io import copy_recording, without_sim
from kleiyn_description import kinematics, robot

pytestmark = pytest.mark.ros  # separate processes over DDS

ROOT = Path(__file__).resolve().parents[3]
STUDENT = ROOT / "policies" / "jump_student.pt"
TARGET = 0.25


@pytest.fixture(scope="module")
def jump_run(tmp_path_factory):
    bag = tmp_path_factory.mktemp("e2e") / "jump.mcap"
    proc = subprocess.run(
        [
            executable("efgcl_tools", "demo"),
            "--task",
            "jump",
            "--policy",
            str(STUDENT),
            "--command",
            str(TARGET),
            "--bag",
            str(bag),
            "--domain",
            str(next_domain()),
            # the wall clock: the demo runs the policy node at SCHED_FIFO and the bridge under chrt, as on a
            # robot, so a busy machine does not stall the loop into a stale-sensor fault
            "--paced",
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    return proc, bag


def test_paced_jump_student_jumps_to_target_and_lands_upright(jump_run):
    proc, bag = jump_run
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    metrics = json.loads(bag.with_suffix(".json").read_text())
    assert abs(metrics["apex_m"] - TARGET) < 0.1, metrics
    assert metrics["landed_upright"] and abs(metrics["landing_height_error_m"]) < 0.1, metrics
    assert "RUNNING -> HOLD" in proc.stdout


def test_recording_reads_back_with_rosbags(jump_run):
    _, bag = jump_run
    com_z, states, counts = [], [], {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/sim/com":
                com_z.append(msg.point.z)
            elif conn.topic == "/policy/state":
                states.append(msg.data)
    for topic in ("/joint_states", "/imu/data", "/joint_commands", "/sim/ground_truth", "/sim/com", "/policy/state"):
        assert counts.get(topic, 0) > 0, f"{topic} missing from the recording: {counts}"
    assert states[-1] == "HOLD" and "RUNNING" in states
    rise = np.max(com_z) - np.median(com_z[:100])
    assert rise > 0.1, "the recorded CoM never rose: no jump in the recording"
    check_recording(bag)  # ros2 bag info / play read it (rosbag2 jazzy's rules)


@pytest.mark.parametrize("task", ["jump", "backflip", "lateral_flip"])
def test_students_succeed_through_the_lockstep_bridge(tmp_path, task):
    """Each student by its own success test, with strictly increasing stamps on every sensor topic and /clock."""
    bag = tmp_path / f"{task}.mcap"
    proc = subprocess.run(
        [executable("efgcl_tools", "demo"), "--task", task, "--bag", str(bag), "--domain", str(next_domain())],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads(bag.with_suffix(".json").read_text())
    assert m["success"], m
    if task == "jump":
        assert abs(m["apex_m"] - TARGET) < 0.1, m
    else:
        assert abs(m["rotation_rad"] - 2 * np.pi) < 0.3 and m["landed_upright"], m
    stamps = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic in ("/joint_states", "/imu/data", "/sim/ground_truth", "/sim/com", "/clock"):
                msg = reader.deserialize(raw, conn.msgtype)
                st = msg.clock if conn.topic == "/clock" else msg.header.stamp
                stamps.setdefault(conn.topic, []).append(st.sec * 10**9 + st.nanosec)
    assert len(stamps) == 5
    for topic, values in stamps.items():
        assert np.all(np.diff(values) > 0), f"{topic} stamps go back"
    check_recording(bag)
    # a viewer shows the robot: TF for every URDF link at the first ground-truth stamp of each TF period
    # (tf_rate, 50 Hz: the ground truth's 100 Hz halved), the base where the ground truth has it, and the
    # shipped URDF as robot_description
    chains, description = tf_chains(bag)
    assert description == robot.urdf_path().read_text()
    period = int(1e9 / topics.TF_RATE_HZ)
    firsts = {}
    for t in stamps["/sim/ground_truth"]:
        firsts.setdefault(t // period, t)
    assert sorted(chains) == sorted(firsts.values())
    truth = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages(
            connections=[c for c in reader.connections if c.topic == "/sim/ground_truth"]
        ):
            m = reader.deserialize(raw, conn.msgtype)
            truth[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = m.pose.pose.position
    for stamp, chain in chains.items():
        for link in kinematics.urdf_links():
            pos, _ = kinematics.compose(chain, link, "world")
        base, _ = kinematics.compose(chain, robot.BASE_LINK, "world")
        p = truth[stamp]
        assert np.allclose(base, [p.x, p.y, p.z], atol=1e-9)


CAMPAIGN_OF_TWO = ["--task", "jump", "--trials", "2", "--gaps", str(ROOT / "config" / "campaign" / "default.yaml")]
CAMPAIGN_OF_TWO += ["--seed", "3", "--record"]


def test_campaign_runs_trials_through_the_nodes(tmp_path):
    """Two short lockstep trials under gaps drawn from the default file: summary, report, plots; then the same
    campaign with --jobs 2 (two graphs at once, each on its own domain) gives the same trials, trial by trial."""
    out = tmp_path / "campaign"
    proc = subprocess.run(
        [executable("efgcl_tools", "campaign"), *CAMPAIGN_OF_TWO, "--out", str(out), "--domain", str(next_domain())],
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trials"] == 2 and len(summary["records"]) == 2
    assert summary["success_rate"] == summary["successes"] / 2
    lo, hi = summary["ci95"]
    assert 0.0 <= lo <= summary["success_rate"] <= hi <= 1.0
    gaps = [r["gap"] for r in summary["records"]]
    assert gaps[0]["mass_scale"] != gaps[1]["mass_scale"] and 0.92 <= gaps[0]["mass_scale"] <= 1.08
    for r in summary["records"]:
        assert Path(r["bag"]).stat().st_size > 10000 and "apex_m" in r["metrics"], r
        check_recording(Path(r["bag"]))  # every trial recording reads under rosbag2 jazzy's rules
    assert (out / "report.md").read_text().count("| yes |") + (out / "report.md").read_text().count("| no |") == 2
    assert (out / "success_vs_gap.png").stat().st_size > 1000 and (out / "apex_m_distribution.png").exists()
    assert proc.stdout.count("[campaign] trial") == 2
    domain = next_domains(2)[0]  # and the second job's, domain + 1
    parallel = tmp_path / "parallel"
    proc = subprocess.run(
        [executable("efgcl_tools", "campaign"), *CAMPAIGN_OF_TWO, "--out", str(parallel), "--domain", str(domain)]
        + ["--jobs", "2"],
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert f"on ROS domain {domain + 1}" in proc.stdout
    both = json.loads((parallel / "summary.json").read_text())
    assert both["complete"] and both["jobs"] == 2 and [r["trial"] for r in both["records"]] == [0, 1]
    for a, b in zip(summary["records"], both["records"]):
        assert a["gap"] == b["gap"] and a["success"] == b["success"]  # the same gap and seed: the same trial
        assert a["metrics"]["apex_m"] == pytest.approx(b["metrics"]["apex_m"], abs=1e-9)
        assert Path(b["bag"]).parent == parallel / "bags" and Path(b["bag"]).exists()
    # and as Ray tasks (a local instance): the same trials again, and no process of theirs left afterwards
    domain = next_domain()
    next_domain()
    on_ray = tmp_path / "ray"
    proc = subprocess.run(
        [executable("efgcl_tools", "campaign"), *CAMPAIGN_OF_TWO, "--out", str(on_ray), "--domain", str(domain)]
        + ["--jobs", "2", "--runner", "ray"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "(ray)" in proc.stdout
    tasks = json.loads((on_ray / "summary.json").read_text())
    assert tasks["complete"] and tasks["runner"] == "ray" and [r["trial"] for r in tasks["records"]] == [0, 1]
    for a, b in zip(summary["records"], tasks["records"]):
        assert a["gap"] == b["gap"] and a["success"] == b["success"]
        assert a["metrics"]["apex_m"] == pytest.approx(b["metrics"]["apex_m"], abs=1e-9)
    from test_badinput_values import _processes_on_domain

    left = _processes_on_domain(domain) + _processes_on_domain(domain + 1)
    assert not left, f"processes of the Ray jobs still running: {left}"


def test_a_campaign_with_the_estimator_node_judges_every_trial_from_its_recorded_estimate(tmp_path):
    """--estimator: the state estimator node in the graph, in the lock (the driver steps a tick once the node
    has estimated its sensors). Outside the lock it fell seconds of driver time behind a graph running ahead of
    real time, and the second trial's recording held no estimate of its motion."""
    out = tmp_path / "estimated"
    proc = subprocess.run(
        [executable("efgcl_tools", "campaign"), *CAMPAIGN_OF_TWO, "--estimator", "--out", str(out)]
        + ["--domain", str(next_domain())],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trials"] == 2 and summary["verdicts_compared"] == 2 and summary["verdicts_disagree"] == 0
    from efgcl_tools.analysis import estimate_from_sensors, load_run

    for r in summary["records"]:
        estimate = r["metrics"]["estimate"]
        assert estimate["estimate_recorded"] and "estimate_note" not in estimate, r["metrics"]
        assert abs(estimate["apex_m"] - r["metrics"]["apex_m"]) <= 0.03  # p95 over 50 trials: results/estimator.md
        # the node's estimate is the estimator over this trial's sensors alone, to the last bit: nothing of the
        # trial before it (its calibration, how long its aftermath stood) reaches it
        run = load_run(r["bag"], after_restart=True)
        node, offline = run.estimate, estimate_from_sensors(run)
        # the recording ends where the campaign switched the recorder to the next file, between the messages of
        # one burst: the estimate of a sample may be in it while one of that sample's sensor messages came after
        # the switch (seen once in 14 runs, an IMU sample; topics have no order among themselves). Compared up to
        # the last sample both of whose sensor messages the recording holds; past it at most a tick's samples
        edge = min(run.t_js[-1], run.t_imu[-1])
        past_edge = int(np.sum(node.t > edge))
        sensor_period = float(np.median(np.diff(run.t_js)))
        assert past_edge <= round(robot.CONTROL_DT / sensor_period), (past_edge, edge, node.t[-1])
        node_t = node.t[node.t <= edge]
        common, at_node, at_offline = np.intersect1d(node_t, offline.t, return_indices=True)
        # every recorded estimate is there offline too, and the recording holds the first: the node held its
        # estimates until its writers had matched the trials' recorder (wait_for_recorder), which under load had
        # cost the first trial its first second of estimates
        assert len(common) == len(node_t) and len(common) > 0.5 * len(offline.t), (len(common), len(offline.t))
        assert node.t[0] == offline.t[0], (node.t[0], offline.t[0])
        for field in ("com", "orientation", "rotation", "flight"):
            assert np.array_equal(getattr(node, field)[at_node], getattr(offline, field)[at_offline]), field


def one_trial_campaign(out: Path, task: str, *args) -> dict:
    """`campaign --task TASK --trials 1 --seed 0 --out OUT ARGS...` on a fresh domain; its summary (exit 0 asserted)."""
    proc = subprocess.run(
        [executable("efgcl_tools", "campaign"), "--task", task, "--trials", "1", "--seed", "0", "--out", str(out)]
        + [str(a) for a in args]
        + ["--domain", str(next_domain())],
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


def test_a_campaign_through_the_pybullet_driver_names_the_terms_it_does_not_model(tmp_path):
    """campaign --driver bullet --pd-rate 500: the same nodes, the second engine; a rotor-inertia term of the gap
    file is not drawn for it (PyBullet has none) and the summary and report say so (set by name with --gap-set, the
    same term is refused before anything starts: test_badinput_values.py)."""
    import yaml

    out = tmp_path / "campaign"
    spec = yaml.safe_load((ROOT / "config" / "campaign" / "default.yaml").read_text())
    spec[DEFAULT_DRIVER_NODE]["rotor_inertia_scale"] = 0.5
    gap_file = tmp_path / "with_rotor_inertia.yaml"
    gap_file.write_text(yaml.safe_dump(spec))
    summary = one_trial_campaign(out, "backflip", "--gaps", gap_file, "--driver", "bullet", "--pd-rate", 500)
    assert (summary["driver"], summary["pd_rate_hz"]) == ("bullet", 500.0)
    assert summary["terms_not_modelled"] == ["rotor_inertia_scale"]
    assert "rotor_inertia_scale" not in summary["records"][0]["gap"] and "mass_scale" in summary["records"][0]["gap"]
    # trial 0 succeeded in the 500 Hz campaign (46 of 50: results/campaign/actuator/bullet_500hz_backflip_default_v3)
    assert summary["successes"] == 1, summary["records"][0]["metrics"]
    report = (out / "report.md").read_text()
    assert "Driver: bullet, PD loop 500 Hz" in report and "does not model (not drawn): `rotor_inertia_scale`" in report
    graph = json.loads((out / "logs" / "graph.json").read_text())
    assert graph["nodes"][0]["package"] == "efgcl_bullet_driver"


def test_campaign_measure_pd_rate_runs_a_1khz_student_at_500hz(tmp_path):
    """The committed (actuator-aware) Lateral-flip student requires 1 kHz PD (its driver_requirements: 44/50 on
    PyBullet at 500 Hz), and the policy node refuses a slower driver; --measure-pd-rate runs it there all the same
    (warned), the campaign driver_requirements needs to state a rate. Whether it succeeds there is the measurement,
    not asserted."""
    student = ROOT / "policies" / "lateral_flip_student.pt"
    out = tmp_path / "measured"
    gaps = ROOT / "config" / "campaign" / "default.yaml"
    summary = one_trial_campaign(
        out, "lateral_flip", "--policy", student, "--gaps", gaps, "--pd-rate", 500, "--measure-pd-rate"
    )
    assert (summary["pd_rate_hz"], summary["measure_pd_rate"]) == (500.0, True)
    assert "RUNNING" in summary["records"][0]["states"], summary["records"][0]
    assert "PD loop 500 Hz (measured: slower than the student states)" in (out / "report.md").read_text()
    log = (out / "logs" / "policy_node.log").read_text()
    assert (
        "allow_slower_pd_loop: the driver's PD loop runs at 500 Hz, slower than the 1000 Hz the policy requires" in log
    )


@pytest.mark.parametrize("driver", ["mujoco", "bullet"])
def test_the_onboard_estimate_judges_a_fresh_run_as_ground_truth_does(tmp_path, driver):
    """Through the real graph (demo --sensors-between-ticks: the lockstep driver's sensors at 500 Hz, as campaigns
    judge): the estimate gives the same verdict as the simulator's ground truth, the apex within 2 cm; the same
    recording without /sim/* is judged from the estimate alone, and `estimate` run on it offline gives the same
    numbers. (The node in the lockstep graph: the next test; its own DDS test is
    src/efgcl_estimator/test/test_estimator_node.py.)"""
    from efgcl_testing.ros_harness import run_demo
    from efgcl_tools.analysis import judge_run, load_run

    from efgcl_interface.artifact import load_artifact

    bag = tmp_path / "est.mcap"
    proc = run_demo(bag, "jump", "--sensors-between-ticks", "--driver", driver, timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "[demo] onboard estimate:" in proc.stdout and "(the same verdict)" in proc.stdout, proc.stdout[-1500:]
    iface = load_artifact(str(ROOT / "policies" / "jump_student.pt")).interface
    run = load_run(str(bag))
    assert len(run.t_js) > 2000  # the sensors at 500 Hz, not at the 50 Hz ticks alone
    m = judge_run(run, iface.success_test(), 0.25, iface.episode_length_s)
    assert m["verdicts_agree"] and abs(m["estimate"]["apex_m"] - m["apex_m"]) <= 0.02, m
    # the recording as a real robot's: /sim/* and the estimate stripped; then estimated offline
    stripped, estimated = tmp_path / "robot.mcap", tmp_path / "robot_estimated.mcap"
    copy_recording(str(bag), str(stripped), without_sim)
    real = judge_run(load_run(str(stripped)), iface.success_test(), 0.25, iface.episode_length_s)
    assert real["source"] == "onboard estimate" and real["success"] == m["success"]
    done = subprocess.run(
        [executable("efgcl_estimator", "estimate"), str(stripped), "--out", str(estimated)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    check_recording(estimated)  # rosbag2 jazzy's rules take the copy
    again = judge_run(load_run(str(estimated)), iface.success_test(), 0.25, iface.episode_length_s)
    assert again["estimate"]["estimate_recorded"] and again["success"] == m["success"]
    assert abs(again["apex_m"] - real["apex_m"]) < 1e-9  # offline: the node's code, the same numbers


def test_the_estimator_node_in_the_lockstep_graph_judges_as_ground_truth_does_and_places_the_base(tmp_path):
    """sim.launch.xml with estimator:=true (demo --estimator): the node's own recorded estimate gives ground truth's
    verdict with the apex within 2 cm, however the wall clock ran (a reset on wall-clock staleness once lost a
    Backflip's rotation), and it owns the base's TF: odom -> trunk_front, the driver's world -> trunk_front off,
    world -> odom static, every frame with one parent; each node's TF at 50 Hz (tf_rate), odom at 500 Hz."""
    from efgcl_testing.ros_harness import run_demo
    from efgcl_tools.analysis import judge_run, load_run
    from rosbags.highlevel import AnyReader

    from efgcl_interface.artifact import load_artifact
    from kleiyn_description import robot

    bag = tmp_path / "node.mcap"
    proc = run_demo(bag, "jump", "--estimator", timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "(the same verdict)" in proc.stdout, proc.stdout[-1500:]
    iface = load_artifact(str(ROOT / "policies" / "jump_student.pt")).interface
    run = load_run(str(bag))
    m = judge_run(run, iface.success_test(), 0.25, iface.episode_length_s)
    assert m["estimate"]["estimate_recorded"], m  # the node's estimate, not one made afterwards
    assert m["verdicts_agree"] and abs(m["estimate"]["apex_m"] - m["apex_m"]) <= 0.02, m
    # a recorded estimate that starts after the motion's start (a recorder that matched the estimator late) is not
    # judged from its remains: the estimator runs over the recorded sensors instead, and says so
    from dataclasses import replace

    from efgcl_tools.analysis import policy_start

    est = run.estimate
    late = est.t > policy_start(run) + 0.2
    cut = replace(est, t=est.t[late], com=est.com[late], orientation=est.orientation[late],
                  rotation=est.rotation[late], flight=est.flight[late])  # fmt: skip
    again = judge_run(replace(run, estimate=cut), iface.success_test(), 0.25, iface.episode_length_s)["estimate"]
    assert not again["estimate_recorded"] and "after the motion's start" in again["estimate_note"], again
    assert again["success"] == m["estimate"]["success"] and abs(again["apex_m"] - m["estimate"]["apex_m"]) < 1e-6
    parents, tf_stamps, odom_count = {}, {}, 0
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic in (topics.TF, topics.TF_STATIC, "/" + topics.ODOM)]
        for conn, _, raw in reader.messages(connections=wanted):
            if conn.topic == "/" + topics.ODOM:
                odom_count += 1
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            for t in msg.transforms:
                parents.setdefault(t.child_frame_id, set()).add(t.header.frame_id)
            if conn.topic == topics.TF:
                first = msg.transforms[0]
                stamp = first.header.stamp.sec * 1_000_000_000 + first.header.stamp.nanosec
                tf_stamps.setdefault(first.child_frame_id, []).append(stamp)
    # TF at a viewer's rate (tf_rate, 50 Hz on the driver's clock), the estimate itself at the sensors' 500 Hz:
    # one TF of each publisher per 20 ms period, the first sample of it
    period = int(1e9 / topics.TF_RATE_HZ)
    for frame, stamps in tf_stamps.items():
        periods = [s // period for s in stamps]
        assert len(set(periods)) == len(periods), frame  # at most one a period
        assert len(stamps) >= 0.9 * (stamps[-1] - stamps[0]) / period, frame
    assert odom_count > 9 * len(tf_stamps[robot.BASE_LINK]), (odom_count, len(tf_stamps[robot.BASE_LINK]))
    assert parents[robot.BASE_LINK] == {topics.ODOM_FRAME}, parents
    assert parents[topics.ODOM_FRAME] == {topics.WORLD_FRAME}
    assert all(len(p) == 1 for p in parents.values()), parents
