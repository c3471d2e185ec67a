"""Replaying a recorded run's sensor topics into a fresh policy node reproduces its commands.

Run A: lockstep sim bridge + policy node (tick_on_sensors, reliable sensors) + recorder (the bridge starts
once the recorder reads every topic). Run B, on another domain: mcap_replay of A's /joint_states and
/imu/data + a fresh policy node (same artifact, start_at = A's recorded policy start) + recorder.

Nothing here depends on the machine's timing: lockstep gives A a command for every tick, everything is
reliable, so A records exactly the 100 RUNNING commands of the 2 s motion and B must compute each of them,
equal to A's. (With the paced bridge A's best-effort sensors could be dropped on a loaded machine: one CI run
recorded 80 of 100.)
"""

import signal
from pathlib import Path

import numpy as np
import pytest
from efgcl_testing.ros_harness import Proc, RosTestNode, next_domain
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_stream import readable_messages
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

pytestmark = pytest.mark.ros  # separate processes over DDS

ROOT = Path(__file__).resolve().parents[3]
STUDENT = ROOT / "policies" / "jump_student.pt"
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _commands(bag):
    """{stamp_ns: position array} of the position commands, and the RUNNING start stamp (ns)."""
    cmds, start = {}, None
    with open(bag, "rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if channel.topic == "/joint_commands" and len(msg.position):
                cmds[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = np.asarray(msg.position)
            elif channel.topic == "/diagnostics" and start is None:
                values = {kv.key: kv.value for kv in msg.status[0].values}
                if "run_start" in values:  # in every diagnostics message from the policy start on
                    start = int(round(float(values["run_start"]) * 1e6)) * 1000
    return cmds, start


def _readable_command_stamps(bag):
    """The stamps (ns) of the position commands a recorder still writing has put on disk."""
    if not Path(bag).exists():
        return set()
    return {
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        for topic, m in readable_messages(bag)
        if topic == "/joint_commands" and len(m.position)
    }


def test_replayed_sensors_reproduce_the_recorded_commands(tmp_path):
    # this test is about reproducibility, not the watchdog (tested elsewhere): a loaded CI machine may stall a
    # process for more than two control periods, and the replay repeats A's wall-time waits (A's bridge waited
    # at its first tick for the policy node to start)
    policy = {
        "policy": str(STUDENT),
        "command": 0.25,
        "tick_on_sensors": True,
        "sensor_reliable": True,
        "sensor_timeout_periods": 25.0,
        "sensor_watchdog_timeout": 10.0,
    }
    # --- run A: the real loop
    dom_a = next_domain()
    bag_a = tmp_path / "a.mcap"
    tn = RosTestNode(dom_a)
    states = []
    tn.node.create_subscription(String, "/policy/state", lambda m: states.append(m.data), STATE_QOS)
    rec_a = Proc(
        "efgcl_recording",
        "mcap_recorder",
        dom_a,
        {"output": str(bag_a)},
        tmp_path,
    )
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", dom_a, {"lockstep": True, "wait_for_recorder": True}, tmp_path)
    node_a = Proc(
        "efgcl_policy_node",
        "policy_node",
        dom_a,
        dict(policy, auto_start=True, stand_up_duration=1.0, ready_duration=0.5),
        tmp_path,
    )
    try:
        tn.spin_until(lambda: states and states[-1] in ("HOLD", "FAULT"), 120, f"run A to finish (seen {states})")
        assert states[-1] == "HOLD", node_a.output()[-2000:]
    finally:
        node_a.stop()
        bridge.stop()
        rec_a.stop(signal.SIGINT)
        tn.close()
    cmds_a, start = _commands(bag_a)
    assert start is not None, "run A never reported its run_start on /diagnostics"
    running_a = {t: q for t, q in cmds_a.items() if start <= t < start + 2_000_000_000}
    assert len(running_a) == 100, f"{len(running_a)} RUNNING commands recorded in A (2 s at 50 Hz)"

    # --- run B: replay A's sensors into a fresh node
    dom_b = next_domain()
    bag_b = tmp_path / "b.mcap"
    rec_b = Proc(
        "efgcl_recording", "mcap_recorder", dom_b, {"output": str(bag_b), "topics": ["/joint_commands"]}, tmp_path
    )
    node_b = Proc(
        "efgcl_policy_node",
        "policy_node",
        dom_b,
        dict(policy, allow_unverified_gains=True, stand_up_duration=0.5, start_at=start * 1e-9),
        tmp_path,
    )
    tn_b = RosTestNode(dom_b)
    try:
        tn_b.spin_until(
            lambda: tn_b.node.count_subscribers("/joint_states") >= 2
            or (tn_b.node.count_subscribers("/joint_states") >= 1 and "policy" in node_b.output()),
            60,
            "the fresh policy node",
        )
        # and B's recorder must read the commands before the replay starts: it subscribes once it has
        # discovered the node's publisher, which on a loaded machine took longer than the 1.5 s to the start
        tn_b.spin_until(
            lambda: tn_b.node.count_subscribers("/joint_commands") >= 1, 60, "B's recorder on /joint_commands"
        )
        replay = Proc(
            "efgcl_recording",
            "mcap_replay",
            dom_b,
            {"bag": str(bag_a), "topics": ["/joint_states", "/imu/data"], "wait_for_subscribers": 1},
            tmp_path,
        )
        tn_b.spin_until(lambda: replay.popen.poll() is not None, 120, "the replay to finish")
        assert replay.popen.returncode == 0, replay.output()
        # B's recorder puts what it has on disk every second: wait until it holds B's command for A's last tick
        last = max(running_a)
        tn_b.spin_until(lambda: last in _readable_command_stamps(bag_b), 60, "B's command for A's last tick on disk")
    finally:
        node_b.stop()
        rec_b.stop(signal.SIGINT)
        tn_b.close()
    cmds_b, _ = _commands(bag_b)
    both = [t for t in running_a if t in cmds_b]
    assert len(both) == len(running_a), f"B computed {len(both)} of A's {len(running_a)} RUNNING commands"
    equal = [t for t in both if np.allclose(cmds_a[t], cmds_b[t], rtol=0, atol=1e-5)]
    print(f"replay reproduced {len(equal)} of {len(running_a)} RUNNING commands exactly ({len(both)} computed)")
    assert len(equal) == len(running_a), (
        f"{len(equal)} of {len(running_a)} commands equal; first difference at "
        f"{next((t for t in both if t not in equal), None)}"
    )
