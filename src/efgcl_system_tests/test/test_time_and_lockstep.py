"""One time representation (integer nanoseconds) and the deterministic lockstep bridge."""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain, run_demo
from rosbags.highlevel import AnyReader

from efgcl_interface.command import DEFAULT_DRIVER_NODE
from efgcl_interface.timebase import (
    NS_PER_S,
    StampOrderError,
    check_increasing,
    fill_stamp,
    period_ns,
    seconds_to_ns,
    split_ns,
    stamp_ns,
)
from efgcl_sim_bridge.simulator import Simulator

ROOT = Path(__file__).resolve().parents[3]
SENSOR_TOPICS = ("/joint_states", "/imu/data", "/sim/ground_truth", "/sim/com")


def test_the_old_whole_second_carry_is_gone():
    # the float conversion gave (2 s, 0 ns) here: one second back
    assert split_ns(seconds_to_ns(2.9999999999998)) == (3, 0)
    assert stamp_ns(fill_stamp(Time(), 5 * NS_PER_S - 1)) == 5 * NS_PER_S - 1
    assert period_ns(1000.0) == 1_000_000 and period_ns(500.0) == 2_000_000
    with pytest.raises(ValueError):
        split_ns(-1)
    with pytest.raises(StampOrderError, match="message 2"):
        check_increasing([1, 2, 2, 3])


def test_simulator_stamps_strictly_increase_over_a_million_physics_steps():
    """Every step count from 0 to 10^6 (1000 s at 1 kHz, 1000 whole seconds), and the same span after a
    long run (about 12 days), through the simulator's clock and the stamp conversion."""
    sim = Simulator(physics_dt=0.001)
    for offset in (0, 10**9):
        stamps = np.empty(10**6 + 1, dtype=np.int64)
        for i in range(10**6 + 1):
            sim.step_count = offset + i
            t = fill_stamp(Time(), sim.time_ns)
            assert t.nanosec < NS_PER_S
            stamps[i] = stamp_ns(t)
        check_increasing(stamps, "simulator stamps")
        assert np.all(np.diff(stamps) == 1_000_000)  # exactly one physics period apart, never a carry error
    sim.reset()
    seen = []
    for _ in range(2100):  # real steps across two whole seconds
        sim.step(1)
        seen.append(stamp_ns(fill_stamp(Time(), sim.time_ns)))
    check_increasing(seen)
    assert seen[999] == NS_PER_S and seen[1999] == 2 * NS_PER_S


@pytest.mark.ros
def test_fault_long_bridge_run_has_strictly_increasing_stamps(tmp_path):
    """Fault catalogue 8: a bridge run over many whole seconds, recorded and read back with rosbags."""
    domain = next_domain()
    bag = tmp_path / "long.mcap"
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag)}, tmp_path)
    tn = RosTestNode(domain)
    try:
        tn.spin_until(lambda: "mcap_recorder" in tn.node.get_node_names(), 30, "the recorder")
        bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"real_time_factor": 0.0}, tmp_path)
        clock = []
        from rosgraph_msgs.msg import Clock

        tn.node.create_subscription(Clock, "/clock", lambda m: clock.append(stamp_ns(m.clock)), 10)
        tn.spin_until(
            lambda: all(tn.node.count_subscribers(t) > 0 for t in SENSOR_TOPICS) and clock,
            60,
            "the recorder's subscriptions",
        )
        start = clock[-1]
        tn.spin_until(lambda: clock[-1] > start + 13 * NS_PER_S, 120, "13 s of simulated time")
        bridge.stop()
    finally:
        tn.close()
        rec.stop()
    stamps = {t: [] for t in SENSOR_TOPICS + ("/clock",)}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic in stamps:
                msg = reader.deserialize(raw, conn.msgtype)
                s = msg.clock if conn.topic == "/clock" else msg.header.stamp
                stamps[conn.topic].append(s.sec * NS_PER_S + s.nanosec)
    for topic, values in stamps.items():
        assert len(values) > 1000, f"{topic}: only {len(values)} messages recorded"
        assert values[-1] - values[0] > 5 * NS_PER_S, f"{topic} spans less than 5 whole seconds"
        check_increasing(values, topic)


@pytest.mark.ros
def test_analysis_refuses_a_recording_whose_stamps_go_back(tmp_path):
    from mcap_ros2.writer import Writer

    from efgcl_recording.mcap_io import ros2msg_schema

    bad = tmp_path / "backwards.mcap"

    with open(bad, "wb") as f:
        w = Writer(f)
        sid = w.register_msgdef("sensor_msgs/msg/JointState", ros2msg_schema("sensor_msgs/msg/JointState"))
        for i, t in enumerate([0.998, 1.000, 0.002, 0.004]):  # the old driver's step back at a whole second
            ns = seconds_to_ns(t)
            msg = {
                "header": {"stamp": {"sec": ns // NS_PER_S, "nanosec": ns % NS_PER_S}, "frame_id": ""},
                "name": ["a"],
                "position": [0.0],
                "velocity": [0.0],
                "effort": [0.0],
            }
            w.write_message("/joint_states", sid, msg, log_time=i * 2_000_000, publish_time=i * 2_000_000)
        w.finish()
    proc = subprocess.run(
        [executable("efgcl_tools", "compare"), str(bad), str(bad), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "do not strictly increase" in proc.stderr and "Traceback" not in proc.stderr


def _demo(tmp_path, name, task="jump", extra=()):
    bag = tmp_path / f"{name}.mcap"
    return run_demo(bag, task, *extra), bag


def _commands(bag):
    out = []
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == "/joint_commands":
                m = reader.deserialize(raw, conn.msgtype)
                out.append(
                    (m.header.stamp.sec * NS_PER_S + m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity))
                )
    return out


@pytest.mark.ros
@pytest.mark.slow
def test_two_lockstep_runs_with_the_same_gap_and_seed_command_the_same(tmp_path):
    """Same student, gap (noise, latency, masses) and seed: identical /joint_commands, stamps included."""
    runs = [_demo(tmp_path, f"run{i}", extra=["--gap"]) for i in range(2)]
    for proc, _ in runs:
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    a, b = (_commands(bag) for _, bag in runs)
    assert len(a) > 200 and any(len(c[1]) for c in a)
    # the recorder may start a tick later in one run: compare from the first command both runs hold
    first = max(a[0][0], b[0][0])
    a = [c for c in a if c[0] >= first]
    b = [c for c in b if c[0] >= first]
    n = min(len(a), len(b))
    assert n > 200 and a[:n] == b[:n]


@pytest.mark.ros
@pytest.mark.slow
def test_two_robots_in_two_namespaces_share_a_domain_without_crosstalk(tmp_path):
    """Two demos at once in one ROS domain, under /r1 and /r2: both complete their motion, each bridge
    accepted one command per tick from its own policy only, and each recording holds its own robot."""
    import re
    import time

    domain = next_domain()
    procs = {}
    for ns, task in (("r1", "jump"), ("r2", "lateral_flip")):
        procs[ns] = subprocess.Popen(
            [
                executable("efgcl_tools", "demo"),
                "--task",
                task,
                "--namespace",
                ns,
                "--domain",
                str(domain),
                "--bag",
                str(tmp_path / f"{ns}.mcap"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        time.sleep(0.5)
    outputs = {ns: p.communicate(timeout=300)[0] for ns, p in procs.items()}
    for ns, p in procs.items():
        assert p.returncode == 0 and "SUCCESS" in outputs[ns], outputs[ns][-2000:]
    for ns in procs:
        log = (ROOT / "out" / "demo_logs" / ns / f"{DEFAULT_DRIVER_NODE}.log").read_text()
        m = re.search(r"commands: (\d+) accepted, (\d+) rejected, (\d+) ignored", log)
        assert m and int(m.group(3)) == 0 and int(m.group(2)) == 0, log[-500:]
        ticks = float(re.search(r"lockstep ended at ([0-9.]+) s", log).group(1)) / 0.02
        assert abs(int(m.group(1)) - ticks) <= 2, (m.group(0), ticks)  # one command a tick, none from the other
        with AnyReader([tmp_path / f"{ns}.mcap"]) as reader:
            names = {c.topic for c in reader.connections}
        assert f"/{ns}/joint_states" in names and f"/{ns}/clock" in names
        assert not any(t.startswith("/r1" if ns == "r2" else "/r2") for t in names), names


@pytest.mark.ros
def test_a_lockstep_reset_sends_its_first_tick_once_and_takes_no_command_sent_before_it(procs, tmp_path):
    """A /sim/reset restarts the clock at 0 s. Its first tick's sensors go out once, from the loop: a reset while
    the driver still waited for its controller sent tick 0 twice (the reset's sample, then the start's), which
    drew the sensor noise once more and shifted every draw of the trial after it. And the tick's command must be
    sent after those sensors (the DDS source timestamp): the old clock's first tick was at 0 s too, so an answer
    to it carries the new tick's stamp. Here a far target sent while the reset's first tick waits for a
    recorder is ignored, and the first period after the reset, under the hold sent after its sensors, moves the
    joints exactly as the same hold moved them from the same keyframe before."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger
    from test_faults import lockstep_commander

    from kleiyn_description import robot

    bridge, tn, ticks, sensors = lockstep_commander(procs, tmp_path)
    period = int(robot.CONTROL_DT * NS_PER_S)
    hold = JointState(name=list(robot.JOINT_NAMES), position=robot.DEFAULT_POSE.tolist())
    far = JointState(name=list(robot.JOINT_NAMES), position=(robot.DEFAULT_POSE + 0.5).tolist())

    def answer_tick_zero(seen: int):
        """The hold for the tick at 0 s (the first after ``seen`` ticks), then the joints at the next tick."""
        tn.spin_until(lambda: len(ticks) > seen, 30, "the tick at 0 s")
        assert stamp_ns(ticks[seen].header.stamp) == 0
        fill_stamp(hold.header.stamp, 0)
        pub.publish(hold)
        tn.spin_until(lambda: stamp_ns(ticks[-1].header.stamp) == period, 30, "the tick after it")
        return np.array(ticks[-1].position)

    reset = tn.node.create_client(Trigger, "/sim/reset")
    try:
        # the driver waits for a controller (this node, once it publishes commands): reset it meanwhile, its
        # sensor writer already matched to this reader
        tn.spin_until(lambda: sensors.get_publisher_count() > 0, 30, "the driver's joint_states")
        # a second reset while it waits changes nothing (the point): sent again if the answer to one was lost
        assert tn.call(reset, Trigger.Request(), resend_after=10).success
        pub = tn.node.create_publisher(
            JointState, "/joint_commands", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        )
        before = answer_tick_zero(0)
        assert [stamp_ns(m.header.stamp) for m in ticks] == [0, period]  # tick 0 once

        setter = tn.node.create_client(SetParameters, f"/{DEFAULT_DRIVER_NODE}/set_parameters")
        wait = [Parameter("wait_for_recorder", value=True), Parameter("recorder_node", value="no_such_recorder")]
        request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in wait])
        assert all(r.successful for r in tn.call(setter, request).results)
        seen = len(ticks)
        assert tn.call(reset, Trigger.Request()).success
        fill_stamp(far.header.stamp, 0)  # the new first tick's stamp, sent while that tick waits for the recorder
        pub.publish(far)
        tn.spin_until(lambda: "(sent before its sensors)" in bridge.output(), 30, "the far target ignored")
        after = answer_tick_zero(seen)
        assert np.array_equal(after, before), np.max(np.abs(after - before))
        assert len(ticks) == seen + 2
    finally:
        tn.close()
