"""MCAP recorder, replay and comparison: real processes, read back by independent readers."""

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_stream import readable_messages
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosbag2_rules import check_recording
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from efgcl_interface.timebase import stamp_ns
from efgcl_recording.replay import ReplayError, ReplaySchedule
from kleiyn_description import robot

pytestmark = pytest.mark.ros  # separate processes over DDS


def _js(i):
    m = JointState(
        name=list(robot.JOINT_NAMES),
        position=[0.01 * i + j for j in range(13)],
        velocity=[-0.5 * i] * 13,
        effort=[float(j) for j in range(13)],
    )
    m.header.stamp.sec, m.header.stamp.nanosec = i, 1000 * i
    return m


def _imu(i):
    m = Imu()
    m.header.frame_id = "imu_link"
    m.header.stamp.sec = i
    m.orientation.w = 1.0
    m.angular_velocity.x = 0.001 * i
    m.linear_acceleration.z = 9.81
    m.orientation_covariance = [0.1 * k for k in range(9)]
    return m


def _publish_until_recorded(tn, pubs, recorder, n):
    tn.wait_for_readers(pubs, 30, "the recorder's subscriptions")
    for i in range(n):
        pubs[0].publish(_js(i))
        pubs[1].publish(_imu(i))
        pubs[2].publish(String(data=f"state {i}"))
        tn.executor.spin_once(timeout_sec=0.002)


def test_recording_decodes_to_the_published_values(tmp_path):
    domain = next_domain()
    bag = tmp_path / "rec.mcap"
    tn = RosTestNode(domain)
    # reliable publishers: every message must arrive
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [
        tn.node.create_publisher(JointState, "/joint_states", reliable),
        tn.node.create_publisher(Imu, "/imu/data", reliable),
        tn.node.create_publisher(String, "/policy/state", reliable),
    ]
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag)}, tmp_path)
    try:
        _publish_until_recorded(tn, pubs, rec, 300)
        # every message acknowledged by the recorder's reliable readers before the stop
        assert all(p.wait_for_all_acked(Duration(seconds=30)) for p in pubs)
    finally:
        assert rec.stop(signal.SIGTERM) == 0
        tn.close()
    assert "wrote" in rec.output()
    # 1: rosbags
    got = {}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    assert "/rosout" in got, sorted(got)  # all topics by default, like `ros2 bag record -a`
    assert len(got["/joint_states"]) == len(got["/imu/data"]) == len(got["/policy/state"]) == 300
    for i, m in enumerate(got["/joint_states"]):
        assert list(m.name) == list(robot.JOINT_NAMES)
        np.testing.assert_array_equal(m.position, _js(i).position)
        np.testing.assert_array_equal(m.velocity, _js(i).velocity)
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (i, 1000 * i)
    for i, m in enumerate(got["/imu/data"]):
        assert m.angular_velocity.x == pytest.approx(0.001 * i) and m.header.frame_id == "imu_link"
        np.testing.assert_allclose(m.orientation_covariance, [0.1 * k for k in range(9)])
    assert [m.data for m in got["/policy/state"]] == [f"state {i}" for i in range(300)]
    # 2: mcap's own reader, with the ros2 profile, schemas and QoS metadata
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2"
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas["sensor_msgs/msg/Imu"].encoding == "ros2msg"
        text = schemas["sensor_msgs/msg/Imu"].data.decode()
        for dep in ("MSG: std_msgs/Header", "MSG: geometry_msgs/Quaternion", "MSG: builtin_interfaces/Time"):
            assert dep in text
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr" and "reliability: reliable" in ch.metadata["offered_qos_profiles"]
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        assert any(c.compression == "zstd" for c in summary.chunk_indexes)
        decoded = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/joint_states"])]
        np.testing.assert_array_equal(decoded[-1].position, _js(299).position)


def _readable_stamps(bag):
    """The stamps (s) of the messages mcap's own streaming reader gets from a file that was never finished."""
    return [msg.header.stamp.sec for _, msg in readable_messages(bag)]


def test_sigkill_loses_at_most_the_last_chunk(tmp_path):
    domain = next_domain()
    bag = tmp_path / "killed.mcap"
    tn = RosTestNode(domain)
    pub = tn.node.create_publisher(
        JointState, "/joint_states", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    )
    rec = Proc(
        "efgcl_recording",
        "mcap_recorder",
        domain,
        {"output": str(bag), "chunk_size": 16384, "include": "^/joint_states$"},
        tmp_path,
    )
    try:
        tn.wait_for_readers([pub], 30, "the recorder")
        for i in range(2000):
            pub.publish(_js(i))
            tn.executor.spin_once(timeout_sec=0.001)
        # the events, not a size: every message is in the recorder (reliable, acknowledged), and its writer has
        # put them on disk (the open chunk goes out every flush_period); on a loaded machine a size reached
        # early held 1586 of them
        assert pub.wait_for_all_acked(Duration(seconds=60)), "the recorder did not take every message"
        tn.spin_until(lambda: len(_readable_stamps(bag)) > 2000 - 200, 60, "the messages on disk")
    finally:
        rec.stop(signal.SIGKILL)
        tn.close()
    assert bag.read_bytes()[-8:] != b"\x89MCAP0\r\n"  # never finished: no footer, no closing magic
    stamps = _readable_stamps(bag)
    assert len(stamps) > 2000 - 200, f"only {len(stamps)} of 2000 messages readable after SIGKILL"
    assert stamps == list(range(len(stamps)))  # every message up to the cut, in order, intact


def test_replay_publishes_with_recorded_timing_and_qos(tmp_path):
    bag = tmp_path / "src.mcap"
    domain = next_domain()
    tn = RosTestNode(domain)
    pubs = [
        tn.node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data),
        tn.node.create_publisher(Imu, "/imu/data", qos_profile_sensor_data),
        tn.node.create_publisher(String, "/policy/state", 10),
    ]
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag)}, tmp_path)
    try:
        tn.spin_until(lambda: all(tn.node.count_subscribers(p.topic_name) > 0 for p in pubs), 30, "recorder")
        t_end = time.monotonic() + 1.0
        i = 0
        while time.monotonic() < t_end:  # 1 s of data at ~100 Hz
            pubs[0].publish(_js(i))
            pubs[1].publish(_imu(i))
            i += 1
            tn.spin_for(0.01)
    finally:
        rec.stop()
        tn.close()
    domain2 = next_domain()
    tn2 = RosTestNode(domain2)
    arrivals, clocks = [], []
    tn2.node.create_subscription(
        JointState, "/joint_states", lambda m: arrivals.append((time.monotonic(), m)), qos_profile_sensor_data
    )
    tn2.node.create_subscription(Clock, "/clock", lambda m: clocks.append(stamp_ns(m.clock)), 100)
    rep = Proc(
        "efgcl_recording",
        "mcap_replay",
        domain2,
        {"bag": str(bag), "rate": 2.0, "topics": ["/joint_states"], "wait_for_subscribers": 1, "publish_clock": True},
        tmp_path,
    )
    try:
        tn2.spin_until(lambda: tn2.node.count_publishers("/joint_states") > 0, 30, "the replay's publisher")
        infos = tn2.node.get_publishers_info_by_topic("/joint_states")
        tn2.spin_until(lambda: rep.popen.poll() is not None, 60, "the replay to finish")
        with open(bag, "rb") as f:
            logged = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=["/joint_states"])]
        # the replay's /clock is reliable and goes out after each message: its last one says all are sent
        tn2.spin_until(lambda: clocks and clocks[-1] == logged[-1], 30, "the replay's last /clock")
    finally:
        rep.stop()
        tn2.close()
    assert rep.popen.returncode == 0, rep.output()
    assert [i.qos_profile.reliability for i in infos] == [ReliabilityPolicy.BEST_EFFORT]  # as recorded
    # best effort: the first messages can race the subscriber side of DDS discovery; from the
    # first arrival on, all of them must come
    first = arrivals[0][1].header.stamp.sec
    assert first < i / 3 and len(arrivals) >= 0.95 * (i - first), f"{len(arrivals)} of {i - first} arrived"
    stamps = [m.header.stamp.sec for _, m in arrivals]
    assert stamps == sorted(stamps)
    # the timing itself is judged by stamps, not by the wall clock: /clock carries each message's
    # recorded log time, in order, over the recorded span
    assert clocks == sorted(clocks) and set(clocks) <= set(logged) and clocks[-1] == logged[-1]


def test_replay_schedule_follows_the_rate():
    """At rate 2, the messages logged within 2 x elapsed of the first are due; none twice, none early."""
    log_times = [1_000_000_000 + 10_000_000 * k for k in range(101)]  # 1 s at 100 Hz
    schedule = ReplaySchedule(log_times, rate=2.0)
    assert list(schedule.due(0.0)) == [0]
    assert list(schedule.due(0.1)) == list(range(1, 21))  # 0.1 s of replay = 0.2 s of recording
    assert list(schedule.due(0.1)) == []
    assert list(schedule.due(0.4999)) == list(range(21, 100))
    assert not schedule.finished and list(schedule.due(0.5)) == [100] and schedule.finished
    schedule.restart()
    assert list(schedule.due(10.0)) == list(range(101))
    with pytest.raises(ReplayError, match="rate must be > 0"):
        ReplaySchedule(log_times, rate=0.0)


@pytest.mark.parametrize("tool", ["compare", "mcap_replay"])
def test_corrupt_recordings_give_a_clear_error(tmp_path, tool):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x99" * 500)
    if tool == "compare":
        cmd = [executable("efgcl_tools", "compare"), str(bad), str(bad), "--out", str(tmp_path / "r")]
    else:
        cmd = [executable("efgcl_recording", "mcap_replay"), "--ros-args", "-p", f"bag:={bad}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "corrupt or truncated" in proc.stderr and "Traceback" not in proc.stderr + proc.stdout
    missing = subprocess.run(
        cmd[:1] + [a.replace(str(bad), str(tmp_path / "none.mcap")) for a in cmd[1:]],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert missing.returncode == 2 and "does not exist" in missing.stderr


def test_compare_report_on_the_shipped_recordings(tmp_path):
    from efgcl_tools.compare import compare

    root = Path(__file__).resolve().parents[3]
    student = str(root / "policies" / "jump_student.pt")
    report = compare(
        str(root / "bags" / "jump_nominal.mcap"),
        str(root / "bags" / "jump_gap.mcap"),
        str(tmp_path / "report"),
        target=0.25,
        policy=student,
    )
    assert report["verdict"].startswith("CONSISTENT")
    rmse = np.asarray(report["joint_rmse_rad"])
    assert rmse.shape == (13,) and np.all(np.isfinite(rmse)) and 0 < rmse.mean() < 0.1
    assert np.all(np.asarray(report["joint_max_error_rad"]) >= rmse)
    for run in ("sim_task", "real_task"):
        assert report[run]["success"] and abs(report[run]["apex_m"] - 0.25) < 0.1
    md = (tmp_path / "report" / "report.md").read_text()
    assert "FL_thigh_joint" in md and (tmp_path / "report" / "joints_imu_com.png").stat().st_size > 10000
    # a run compared with itself is identical
    same = compare(
        str(root / "bags" / "jump_nominal.mcap"),
        str(root / "bags" / "jump_nominal.mcap"),
        str(tmp_path / "self"),
        target=0.25,
    )
    assert max(same["joint_rmse_rad"]) == 0.0


@pytest.mark.parametrize("task", ["backflip", "lateral_flip"])
def test_compare_judges_flips_with_the_students_success_test(tmp_path, task):
    from efgcl_tools.compare import compare

    root = Path(__file__).resolve().parents[3]
    report = compare(
        str(root / "bags" / f"{task}_nominal.mcap"),
        str(root / "bags" / f"{task}_gap.mcap"),
        str(tmp_path / "report"),
        policy=str(root / "policies" / f"{task}_student.pt"),
    )
    for run in ("sim_task", "real_task"):
        m = report[run]
        assert "rotation_rad" in m and m["axis"] == {"backflip": "pitch", "lateral_flip": "roll"}[task], m
        assert m["success"] == (
            abs(m["rotation_rad"] - 2 * np.pi) < 0.3
            and abs(m["landing_height_error_m"]) < 0.1
            and m["tilt_at_end_rad"] < 0.35
        ), m


@pytest.mark.parametrize("name", sorted(p.name for p in (Path(__file__).resolve().parents[3] / "bags").glob("*.mcap")))
def test_shipped_bags_decode_under_rosbag2_jazzy_rules(name):
    """The committed recordings are what the current recorder writes: ros2 bag info / play open them."""
    meta = check_recording(Path(__file__).resolve().parents[3] / "bags" / name)
    topics = {t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]}
    assert {
        "/joint_states",
        "/imu/data",
        "/joint_commands",
        "/sim/ground_truth",
        "/tf",
        "/tf_static",
        "/robot_description",
    } <= topics


def test_compare_judges_a_recording_without_sim_topics_from_the_onboard_estimate(tmp_path):
    """The round-three scenario: a real robot's recording holds no /sim/*. compare judged only the simulated run
    and printed "task success sim/real: True"; now both runs are judged from the same source, the estimate
    (the estimator run over each recording's joint states and IMU), and the report names it."""
    from efgcl_tools.compare import compare

    from efgcl_recording.mcap_io import copy_recording, without_sim

    root = Path(__file__).resolve().parents[3]
    real = tmp_path / "backflip_robot.mcap"
    copy_recording(str(root / "bags" / "backflip_gap.mcap"), str(real), without_sim)
    report = compare(
        str(root / "bags" / "backflip_nominal.mcap"),
        str(real),
        str(tmp_path / "report"),
        policy=str(root / "policies" / "backflip_student.pt"),
    )
    assert "task success sim/real (onboard estimate): True/True" in report["verdict"], report["verdict"]
    assert "ground truth" not in report["verdict"]  # one run has none: both are judged from the estimate
    for run in ("sim_task", "real_task"):
        assert report[run]["source"] == "onboard estimate" and abs(report[run]["rotation_rad"] - 2 * np.pi) < 0.3
    md = (tmp_path / "report" / "report.md").read_text()
    assert "real, onboard estimate:" in md
