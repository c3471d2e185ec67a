"""The fault catalogue (docs/faults.md): each defect found through real topics, kept fixed.

Every test drives the real executables as separate processes over DDS on loopback;
the test side plays the driver, the sensor publisher or the operator.
"""

import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
from artifact_edit import edit_metadata
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosbag2_rules import check_recording
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Imu, JointState
from test_ros_nodes import FakeDriver, _until_state, ready_policy, start_policy

from efgcl_interface import topics
from efgcl_interface.command import DEFAULT_DRIVER_NODE
from efgcl_interface.timebase import NS_PER_S, fill_stamp, stamp_ns
from kleiyn_description import robot

pytestmark = pytest.mark.ros  # separate processes over DDS


class StampedDriver(FakeDriver):
    """A fake driver whose sensors carry a driver clock (500 Hz), for sensor-synchronous nodes."""

    def __init__(self, tn, kp=None):
        self.t_ns = 0
        self.stamp_sec = None  # set: every message stamped (stamp_sec, 0) instead, a participant's bad clock
        super().__init__(tn, kp)

    def publish(self):
        self.t_ns += 2_000_000
        js = JointState(name=list(robot.JOINT_NAMES), position=self.q.tolist(), velocity=[0.0] * 13, effort=[0.0] * 13)
        fill_stamp(js.header.stamp, self.t_ns)
        imu = Imu()
        fill_stamp(imu.header.stamp, self.t_ns)
        imu.orientation.w, imu.orientation.x, imu.orientation.y, imu.orientation.z = self.quat
        imu.linear_acceleration.z = 9.81
        if self.stamp_sec is not None:
            for m in (js, imu):
                m.header.stamp.sec, m.header.stamp.nanosec = self.stamp_sec, 0
        if self.send_js:
            self.pub_js.publish(js)
        if self.send_imu:
            self.pub_imu.publish(imu)


@pytest.mark.parametrize(
    "jump,expected", [(1000 * NS_PER_S, "driver clock jumped forward"), (-NS_PER_S, "no control tick")]
)
def test_fault_sensor_synchronous_node_faults_on_a_clock_jump(procs, tmp_path, untrained_artifact, jump, expected):
    """Case 1: a far-future stamp, or a clock that steps back and stays behind, ends in FAULT with
    the reason, never a silent READY without commands."""
    domain = next_domain()
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        # a 1 s watchdog: the test side (the driver) may itself stall for tens of ms on a loaded machine
        driver, node = ready_policy(
            tn, procs, domain, tmp_path, untrained_artifact, StampedDriver(tn), tick_on_sensors=True,
            sensor_watchdog_timeout=1.0,
        )  # fmt: skip
        if jump > 0:  # one pair from the far future (sent once t_ns moved on from it), then the normal clock again
            driver.t_ns += jump
            future = driver.t_ns
            tn.spin_until(lambda: driver.t_ns > future, 10.0, "a sensor pair stamped in the far future")
            driver.t_ns -= jump
        else:  # the clock goes back a second and carries on from there
            driver.t_ns += jump
        _until_state(tn, driver, "FAULT", 10.0)
        tn.spin_until(lambda: expected in node.output(), 10.0, f"log line '{expected}'")
        n = len(driver.commands)
        if jump > 0:  # the node keeps ticking and commands damping
            tn.spin_until(lambda: len(driver.commands) > n + 3, 10.0, "damping commands after the fault")
            assert len(driver.commands[-1].position) == 0
    finally:
        tn.close()


@pytest.mark.parametrize(
    "tick_on_sensors, stamp_sec, expected",
    [
        (True, -5, "before the driver clock's zero"),
        (False, -5, "before the driver clock's zero"),
        (False, 2**31 - 1, "s ahead)"),
        (False, 0, "the clock did not advance"),
    ],
)
def test_fault_sensor_stamps_before_zero_far_ahead_or_stuck_are_bad_samples(
    procs, tmp_path, untrained_artifact, tick_on_sensors, stamp_sec, expected
):
    """Round three: a pair stamped -5 s killed a sensor-synchronous node (negative time); in timer mode stamps of
    2^31 s, or going back, were used in silence. Now both modes count and name such samples and use none; one
    pair is survived, a stream of them ends in FAULT (stale sensors, or no control tick)."""
    domain = next_domain()
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        # timer mode: the stale-sensor limit at 0.5 s, not 40 ms, so that this test's own driver starved on a loaded
        # machine is not what faults the node (the bad samples are; a stream of them still goes stale)
        params = (
            {"tick_on_sensors": True, "sensor_watchdog_timeout": 1.0}
            if tick_on_sensors
            else {"sensor_timeout_periods": 25.0}
        )
        driver, node = ready_policy(tn, procs, domain, tmp_path, untrained_artifact, StampedDriver(tn), **params)
        driver.stamp_sec = stamp_sec  # one bad pair, then the driver's clock again
        tn.spin_until(lambda: expected in node.output(), 10.0, f"log line '{expected}'")
        driver.stamp_sec = None
        driver.wait_ticks(15, "15 ticks after the bad pair")  # still READY, having used no bad sample
        assert node.popen.poll() is None and driver.states[-1] == "READY", driver.states
        driver.stamp_sec = stamp_sec  # and for good: a FAULT
        _until_state(tn, driver, "FAULT", 10.0)
        assert node.popen.poll() is None and "Traceback" not in node.output()
    finally:
        tn.close()


def test_fault_a_driver_with_12_gains_faults_the_node_which_stays_alive(procs, tmp_path, untrained_artifact):
    """Case 2: a kp list of 12 values is a FAULT naming the problem, not an IndexError."""
    domain = next_domain()
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver = FakeDriver(tn, kp=robot.KP[:12])
        node = start_policy(domain, tmp_path, untrained_artifact)
        procs.append(node)
        _until_state(tn, driver, "FAULT")
        tn.spin_until(lambda: "13 joint_names but 12 kp" in node.output(), 10.0, "the reason")
        driver.wait_ticks(25, "25 damping ticks in FAULT")
        assert node.popen.poll() is None, "the policy node died"
        assert "Traceback" not in node.output()
    finally:
        tn.close()


def _bridge_and_operator(domain, tmp_path, procs):
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"commander_node": "efgcl_test"}, tmp_path)
    procs.append(bridge)
    tn = RosTestNode(domain)  # the test commands the bridge: its commander
    states = []
    tn.node.create_subscription(JointState, "/joint_states", states.append, qos_profile_sensor_data)
    pub = tn.node.create_publisher(
        JointState, "/joint_commands", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
    )
    tn.spin_until(lambda: states and tn.node.count_subscribers("/joint_commands") > 0, 30, "the bridge")
    return bridge, tn, states, pub


def _q(msg):
    return np.array([msg.position[list(msg.name).index(n)] for n in robot.JOINT_NAMES])


def lockstep_commander(procs, tmp_path):
    """A lockstep MuJoCo bridge that obeys this test's node (once it publishes joint_commands): (the bridge, the
    test node, the joint states of control ticks as they arrive, the sensors' reader)."""
    domain = next_domain()
    bridge = Proc(
        "efgcl_sim_bridge", "sim_bridge", domain, {"lockstep": True, "commander_node": "efgcl_test"}, tmp_path
    )
    procs.append(bridge)
    tn = RosTestNode(domain)
    period = int(robot.CONTROL_DT * NS_PER_S)
    ticks = []  # the joint states of control ticks (stamps on multiples of the control period)
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    sensors = tn.node.create_subscription(
        JointState,
        "/joint_states",
        lambda m: ticks.append(m) if stamp_ns(m.header.stamp) % period == 0 else None,
        reliable,
    )
    tn.node.create_subscription(Imu, "/imu/data", lambda m: None, reliable)  # the bridge waits for a controller
    return bridge, tn, ticks, sensors


def test_fault_velocity_targets_beyond_the_limit_and_active_damping_are_rejected(procs, tmp_path):
    """Case 3: velocity 1e6 rad/s is rejected like a position outside the range; a damping command
    (no positions) with a velocity target cannot drive the joints. In lockstep, with this test commanding each
    tick of the bridge's clock: the outcome does not depend on how fast this process runs (as a paced operator
    it paused past command_timeout on a loaded machine, and the damped robot sagged 1.2 rad)."""
    bridge, tn, ticks, _ = lockstep_commander(procs, tmp_path)
    pub = tn.node.create_publisher(
        JointState, "/joint_commands", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    )
    hold = JointState(name=list(robot.JOINT_NAMES), position=robot.DEFAULT_POSE.tolist())
    fast = JointState(name=list(robot.JOINT_NAMES), position=robot.DEFAULT_POSE.tolist(), velocity=[1e6] * 13)
    push = JointState(name=list(robot.JOINT_NAMES), position=[], velocity=[20.0] * 13)
    answered = set()

    def next_tick(bad=None, words=None):
        """At the bridge's next tick: the bad command first (until the bridge has logged its rejection), then
        the valid hold for that tick."""
        tn.spin_until(lambda: ticks and stamp_ns(ticks[-1].header.stamp) not in answered, 30, "the next tick")
        stamp = stamp_ns(ticks[-1].header.stamp)
        if bad is not None:
            pub.publish(bad)
            tn.spin_until(lambda: words in bridge.output(), 30, f"the rejection ({words})")
        fill_stamp(hold.header.stamp, stamp)
        pub.publish(hold)
        answered.add(stamp)

    try:
        for _ in range(100):  # 2 s of driver time holding the default pose
            next_tick()
        q0 = _q(ticks[-1])
        next_tick(fast, "beyond its limit")
        next_tick(push, "must not carry velocity")
        for _ in range(25):  # and half a second after them
            next_tick()
        swing = np.max(np.abs(_q(ticks[-1]) - q0))
        assert swing < 0.2, f"joints moved {swing:.3f} rad under rejected commands"
    finally:
        tn.close()


def test_fault_a_command_with_100000_names_gives_a_bounded_log_line(procs, tmp_path):
    """Case 4: the reason is bounded (sizes are checked first), whatever the message holds."""
    bridge, tn, states, pub = _bridge_and_operator(next_domain(), tmp_path, procs)
    try:
        huge = JointState(name=[f"j{i}" for i in range(100_000)], position=[0.0] * 100_000)
        for _ in range(3):
            pub.publish(huge)
            tn.spin_for(0.1)
        tn.spin_until(lambda: "100000 joint names" in bridge.output(), 20, "the rejection")
        longest = max(len(line) for line in bridge.output().splitlines())
        assert longest < 1000, f"a log line of {longest} characters"
    finally:
        tn.close()


def _js(i):
    m = JointState(name=list(robot.JOINT_NAMES), position=[0.001 * i] * 13, velocity=[0.0] * 13, effort=[0.0] * 13)
    fill_stamp(m.header.stamp, i * 2_000_000)
    return m


def _last_flushed(bag, tmp_path) -> int:
    """The sequence number of the last /joint_states message in a live recording's flushed part (-1: none)."""
    from efgcl_recording.mcap_repair import repair

    copy, probe = tmp_path / "probe.mcap", tmp_path / "probe_fixed.mcap"
    try:
        shutil.copyfile(bag, copy)
        repair(str(copy), str(probe))
        with AnyReader([probe]) as reader:
            seq = [
                reader.deserialize(raw, c.msgtype).position[0]
                for c, _, raw in reader.messages()
                if c.topic == "/joint_states"
            ]
    except Exception:  # nothing flushed yet: no readable chunk
        return -1
    return int(round(seq[-1] / 0.001)) if seq else -1


def test_fault_sigkilled_recording_is_repaired_and_reads_everywhere(tmp_path):
    """Case 5: the header is on disk at once, chunks are flushed every second, and mcap_repair recovers
    >= 90 % of what was published before a SIGKILL into a file mcap's reader and rosbags open."""
    from mcap.reader import make_reader

    domain = next_domain()
    early = tmp_path / "early.mcap"
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(early)}, tmp_path)
    tn = RosTestNode(domain)
    try:
        tn.spin_until(lambda: early.exists() and early.stat().st_size >= 8, 30, "the header on disk")
        rec.stop(signal.SIGKILL)
        assert early.read_bytes()[:8] == b"\x89MCAP0\r\n"
        bag = tmp_path / "killed.mcap"
        rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag)}, tmp_path)
        pub = tn.node.create_publisher(
            JointState, "/joint_states", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        )
        tn.wait_for_readers([pub], 30, "the recorder")
        published = 0
        t_end = time.monotonic() + 3.0
        while time.monotonic() < t_end:  # 3 s at about 500 Hz
            pub.publish(_js(published))
            published += 1
            tn.executor.spin_once(timeout_sec=0.002)
        # the recorder flushes its open chunk every flush_period (1 s) of its own: wait until the file on disk
        # holds the last message published (a wall-clock wait of one period failed under load: the starved
        # recorder had flushed none of the 3 s)
        tn.spin_until(lambda: _last_flushed(bag, tmp_path) == published - 1, 60, "the last message on disk")
        rec.stop(signal.SIGKILL)
    finally:
        tn.close()
    fixed = tmp_path / "fixed.mcap"
    proc = subprocess.run(
        [executable("efgcl_recording", "mcap_repair"), str(bag), str(fixed)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(fixed, "rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None and reader.get_summary().chunk_indexes
        n_mcap = sum(1 for _ in reader.iter_messages(topics=["/joint_states"]))
    with AnyReader([fixed]) as reader:
        seq = [
            reader.deserialize(raw, c.msgtype).position[0]
            for c, _, raw in reader.messages()
            if c.topic == "/joint_states"
        ]
    # DDS discovery may match the recorder's reader a moment after the publisher saw it: count from the
    # first message the recorder received (what a SIGKILL loses is at the end)
    first = int(round(seq[0] / 0.001))
    assert first < published / 2, f"the recorder only received from message {first} of {published}"
    assert n_mcap == len(seq) >= 0.9 * (published - first), f"recovered {len(seq)} of {published - first}"
    assert np.allclose(seq, 0.001 * (first + np.arange(len(seq))))  # in order and intact
    # and ros2 bag info reads it as a jazzy bag, counting what the repaired file holds
    meta = check_recording(fixed)
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/joint_states"] == len(seq) and meta["message_count"] == sum(counts.values())


def test_fault_a_full_disk_is_one_line_and_exit_2(tmp_path):
    """Case 6: writing to a full device ends with one clear line and exit code 2."""
    proc = subprocess.run(
        [
            executable("efgcl_recording", "mcap_recorder"),
            "--ros-args",
            "-p",
            "output:=/dev/full",
            "-p",
            "overwrite:=true",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(__import__("os").environ, ROS_DOMAIN_ID=str(next_domain())),
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = [x for x in proc.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "No space left on device" in lines[0], proc.stderr


@pytest.mark.parametrize(
    "edit,message",
    [
        (lambda m: {**m, "control_dt": 0}, "control_dt must be > 0"),
        (lambda m: {**m, "command_range": 0.25}, "command_range must be [low, high]"),
        (lambda m: {**m, "history_length": 3}, "does not accept its declared input"),
        (lambda m: {**m, "action_scale": "big"}, "action_scale must be a finite number"),
        (lambda m: {**m, "success": {"kind": "teleport"}}, "success test"),
    ],
)
@pytest.mark.parametrize("suffix", [".pt", ".onnx"])
def test_fault_bad_artifact_values_exit_2_in_one_line(tmp_path, untrained_artifact, edit, message, suffix):
    """Case 7: metadata validated by type and range on load, TorchScript or ONNX."""
    bad = edit_metadata(untrained_artifact.with_suffix(suffix), tmp_path / f"bad{suffix}", edit)
    proc = subprocess.run(
        [executable("efgcl_policy_node", "policy_node"), "--ros-args", "-p", f"policy:={bad}"],
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(__import__("os").environ, ROS_DOMAIN_ID=str(next_domain())),
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    out = [x for x in (proc.stdout + proc.stderr).splitlines() if x.strip() and "Warning" not in x and "warn" not in x]
    assert any(message in x for x in out) and "Traceback" not in proc.stdout + proc.stderr, out
    assert len([x for x in out if "policy_node:" in x]) == 1


def test_fault_a_stall_of_the_node_is_not_taken_for_a_silent_driver(procs, tmp_path, untrained_artifact):
    """Case 9: the node itself stops for 0.3 s and 1.5 s (SIGSTOP) while the driver keeps publishing; after it
    resumes it reads the queued sensors before judging staleness, and takes their stamps, as far on as its own
    stall, for the driver's clock going on: it does not fault."""
    domain = next_domain()
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver, node = ready_policy(tn, procs, domain, tmp_path, untrained_artifact)
        # 1.5 s: longer than the sensors' stamp check allows between two samples (1 s) without the node's own
        # stall to explain it (a loaded machine stretched a 0.3 s stall to 1.0 s and the node faulted)
        for stall in (0.3, 1.5, 0.3):
            node.popen.send_signal(signal.SIGSTOP)
            tn.spin_for(stall)
            node.popen.send_signal(signal.SIGCONT)
            driver.wait_ticks(25, "25 ticks after the stall")
        assert "FAULT" not in driver.states, node.output()[-2000:]
        n = len(driver.commands)
        tn.spin_until(lambda: len(driver.commands) > n + 5, 10, "commands after the stalls")
        assert len(driver.commands[-1].position) == 13
    finally:
        tn.close()


def test_fault_a_split_bag_cut_short_is_reindexed_by_mcap_repair(tmp_path):
    """Round three: after a SIGKILL a split bag's folder has no metadata.yaml, so replay and compare refused it and
    mcap_repair said "does not exist". Now `mcap_repair FOLDER` repairs its torn file beside it and writes the
    folder's metadata.yaml, as `ros2 bag reindex` does; rosbag2's rules and our readers take the folder."""
    from efgcl_recording.mcap_io import bag_files

    domain = next_domain()
    bag = tmp_path / "split.mcap"
    folder = tmp_path / "split"
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag), "max_bag_size": 64 * 1024}, tmp_path)
    tn = RosTestNode(domain)
    try:
        pub = tn.node.create_publisher(
            JointState, "/joint_states", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        )
        tn.wait_for_readers([pub], 30, "the recorder")
        published = 0
        # until the recorder has rotated to a third file: two whole ones and the one a kill tears
        while len(list(folder.glob("*.mcap"))) < 3:
            pub.publish(_js(published))
            published += 1
            tn.executor.spin_once(timeout_sec=0.002)
            assert published < 200_000, "the recorder never split"
        rec.stop(signal.SIGKILL)
    finally:
        tn.close()
    assert not (folder / "metadata.yaml").exists()
    repair = [executable("efgcl_recording", "mcap_repair"), str(folder)]
    proc = subprocess.run(repair, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "wrote" in proc.stdout and "metadata.yaml" in proc.stdout
    files = bag_files(str(folder))
    assert [f.name for f in files[:2]] == ["split_0.mcap", "split_1.mcap"] and len(files) >= 2
    meta = check_recording(folder)  # rosbag2 jazzy's metadata rules, through the folder's metadata.yaml
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    with AnyReader(files) as reader:
        n = sum(1 for c, _, _ in reader.messages() if c.topic == "/joint_states")
    assert counts["/joint_states"] == n > 0 and meta["message_count"] == sum(counts.values())
    # a second run does not replace what the first wrote, unless told
    again = subprocess.run(repair, capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "exists (--force replaces it)" in again.stderr


def test_fault_a_lockstep_sim_reset_without_a_policy_reset_does_not_freeze_the_clock(
    procs, tmp_path, untrained_artifact
):
    """Round three: in lockstep, /sim/reset alone froze /clock (the driver waited for the restarted tick's command,
    which the policy node never sent: it took the pair for a stale one), and a /policy/reset after it did not help.
    Now the node takes a driver clock restarted at 0 as a fresh episode, says so, and the clock runs on."""
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    from test_ros_nodes import STATE_QOS

    domain = next_domain()
    procs.append(Proc("efgcl_sim_bridge", "sim_bridge", domain, {"lockstep": True}, tmp_path))
    node = start_policy(
        domain, tmp_path, untrained_artifact, tick_on_sensors=True, sensor_reliable=True, sensor_watchdog_timeout=5.0
    )
    procs.append(node)
    tn = RosTestNode(domain)
    try:
        states, clock = [], []
        tn.node.create_subscription(String, "/policy/state", lambda m: states.append(m.data), STATE_QOS)
        tn.node.create_subscription(Clock, "/clock", lambda m: clock.append(stamp_ns(m.clock)), 100)
        tn.spin_until(lambda: states and states[-1] == "READY", 240, f"READY (seen {states})")
        reset = tn.node.create_client(Trigger, "/sim/reset")
        tn.spin_until(reset.service_is_ready, 30, "/sim/reset")
        future = reset.call_async(Trigger.Request())
        tn.spin_until(future.done, 30, "the reset's answer")
        tn.spin_until(lambda: clock and clock[-1] < NS_PER_S, 30, "the restarted clock")
        tn.spin_until(lambda: clock[-1] > 2 * NS_PER_S, 60, f"/clock 2 s past the reset (at {clock[-1] * 1e-9} s)")
        tn.spin_until(lambda: states[-1] == "READY", 60, f"READY again (seen {states})")
        assert "restarted at 0 without /policy/reset" in node.output()
    finally:
        tn.close()


def test_fault_fifty_concurrent_service_calls_are_all_answered(procs, tmp_path, untrained_artifact):
    """Round three: services dropped requests past about 10 queued and their callers waited forever (40 of 50
    concurrent /sim/reset, 190 of 200 /policy/start). Now each service queues 1000 requests (a caller keeping 50
    answers needs a reader that deep too: rclpy's default client keeps 10)."""
    from std_srvs.srv import Trigger

    domain = next_domain()
    procs.append(Proc("efgcl_sim_bridge", "sim_bridge", domain, {}, tmp_path))
    procs.append(start_policy(domain, tmp_path, untrained_artifact))
    tn = RosTestNode(domain)
    try:
        for name, n in (("/sim/reset", 50), ("/policy/start", 200)):
            client = tn.node.create_client(Trigger, name, qos_profile=topics.qos_profile(topics.SERVICE_QOS))
            tn.spin_until(client.service_is_ready, 240, name)
            futures = [client.call_async(Trigger.Request()) for _ in range(n)]
            tn.spin_until(lambda: all(f.done() for f in futures), 120, f"{n} answers from {name}")
            assert all(f.result() is not None for f in futures)
    finally:
        tn.close()
