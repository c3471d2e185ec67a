"""A robot a viewer can show: /tf, /tf_static and robot_description, from the simulator and from joint states.

Foxglove's 3D panel and RViz resolve every URDF link through the TF tree; these tests resolve it the same
way from what a recording holds (read with rosbags, an independent reader) and compare with MuJoCo.
"""

import math
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from efgcl_driver_shell.driver_node import static_transforms
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain
from rclpy.serialization import serialize_message
from rosbag2_rules import check_recording
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.tf import stamp_all, tf_message
from efgcl_interface.timebase import NS_PER_S, fill_stamp
from efgcl_recording.bag_writer import BagWriter
from efgcl_recording.mcap_io import qos_dict, ros2msg_schema
from efgcl_sim_bridge.simulator import MotorCommand, Simulator
from kleiyn_description import kinematics, robot


def tf_chains(path: Path):
    """From a recording alone: per /tf stamp, child -> (parent, xyz, quat wxyz) with /tf_static merged in,
    and the robot_description text."""
    static, by_stamp, description = {}, {}, None
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in ("/tf", "/tf_static", "/robot_description"):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/robot_description":
                description = msg.data
                continue
            for t in msg.transforms:
                r, tr = t.transform.rotation, t.transform.translation
                edge = (t.header.frame_id, np.array([tr.x, tr.y, tr.z]), np.array([r.w, r.x, r.y, r.z]))
                if conn.topic == "/tf_static":
                    static[t.child_frame_id] = edge
                else:
                    stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
                    by_stamp.setdefault(stamp, {})[t.child_frame_id] = edge
    return {stamp: {**static, **edges} for stamp, edges in by_stamp.items()}, description


def test_feet_from_a_recorded_tf_tree_match_the_simulator(tmp_path):
    """The bridge's TF of a moving robot (legs swinging, base falling and tipping), written to MCAP and read
    back with rosbags: every URDF link resolves to the world, each foot within 1 mm of MuJoCo's foot sphere."""
    sim = Simulator()
    rng = np.random.default_rng(0)
    bag = BagWriter(tmp_path / "tf.mcap")
    latched = [qos_dict(depth=1, durability="transient_local")]
    bag.add_channel("/tf", "tf2_msgs/msg/TFMessage", ros2msg_schema("tf2_msgs/msg/TFMessage"), [qos_dict(depth=100)])
    bag.add_channel("/tf_static", "tf2_msgs/msg/TFMessage", ros2msg_schema("tf2_msgs/msg/TFMessage"), latched)
    bag.add_channel("/robot_description", "std_msgs/msg/String", ros2msg_schema("std_msgs/msg/String"), latched)
    bag.put("/robot_description", 1, serialize_message(String(data=robot.urdf_path().read_text())))
    bag.put("/tf_static", 1, serialize_message(stamp_all(static_transforms(), 0)))
    feet = {}
    for k in range(60):
        target = robot.DEFAULT_POSE + rng.uniform(-0.6, 0.6, robot.NUM_JOINTS)
        sim.command(MotorCommand(target, np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS)))
        sim.step(10)
        msg = stamp_all(tf_message(sim.link_transforms()), sim.time_ns)
        bag.put("/tf", 2 + k, serialize_message(msg))
        feet[sim.time_ns] = sim.foot_positions()
    bag.close()
    check_recording(tmp_path / "tf.mcap")
    chains, description = tf_chains(tmp_path / "tf.mcap")
    assert description == robot.urdf_path().read_text()
    assert sorted(chains) == sorted(feet)
    links = kinematics.urdf_links()
    worst = 0.0
    for stamp, chain in chains.items():
        for link in links:
            kinematics.compose(chain, link, "world")  # every URDF link has a path to the world
        got = np.array([kinematics.compose(chain, f, "world")[0] for f in robot.FOOT_NAMES])
        worst = max(worst, np.abs(got - feet[stamp]).max())
    assert worst < 1e-3, worst
    moved = np.ptp(np.array([f[:, 2] for f in feet.values()]), axis=0)
    assert np.all(moved > 0.01), moved  # the feet really moved: the check is not of a standing robot


@pytest.mark.ros
def test_state_publisher_sends_the_tree_from_joint_states(tmp_path):
    """The robot-side node (robot.launch.xml) over DDS: latched URDF and static frames for a late subscriber,
    and a /tf per joint state, stamped like it."""
    domain = next_domain()
    node = Proc("efgcl_policy_node", "state_publisher", domain, log_dir=tmp_path)
    tn = RosTestNode(domain)
    got = {"tf": [], "static": [], "description": []}
    try:
        pub = tn.node.create_publisher(JointState, "/joint_states", topics.qos_profile(topics.SENSOR_QOS))
        tn.spin_until(lambda: tn.node.count_subscribers("/joint_states") > 0, 30, "the state publisher")
        latched = topics.qos_profile(topics.LATCHED_QOS)
        tn.node.create_subscription(TFMessage, "/tf_static", got["static"].append, latched)
        tn.node.create_subscription(String, "/robot_description", got["description"].append, latched)
        tn.node.create_subscription(TFMessage, "/tf", got["tf"].append, topics.qos_profile(topics.TF_QOS))
        tn.spin_until(lambda: got["static"] and got["description"], 30, "the latched URDF and static frames")
        tn.spin_until(lambda: tn.node.count_publishers("/tf") > 0 and tn.node.count_subscribers("/tf") > 0, 30, "/tf")
        q = robot.DEFAULT_POSE + 0.1
        for i in range(20):
            msg = JointState(name=list(robot.JOINT_NAMES), position=q.tolist())
            fill_stamp(msg.header.stamp, (i + 1) * 2_000_000)
            pub.publish(msg)
            tn.spin_for(0.01)
        tn.spin_until(lambda: len(got["tf"]) >= 15, 30, "/tf for the joint states")
    finally:
        code = node.stop(signal.SIGINT)
        tn.close()
    assert code == 0, node.output()
    assert got["description"][0].data == robot.urdf_path().read_text()
    assert {t.child_frame_id for t in got["static"][0].transforms} == {*robot.FOOT_NAMES, "imu_link"}
    last = got["tf"][-1]
    assert {t.child_frame_id for t in last.transforms} == {
        j.child for j in kinematics.urdf_joints() if j.type != "fixed"
    }
    assert last.transforms[0].header.stamp.nanosec % 2_000_000 == 0 and last.transforms[0].header.stamp.nanosec > 0
    expected = {c: x for _, c, x, _ in kinematics.moving_transforms(dict(zip(robot.JOINT_NAMES, q)))}
    for t in last.transforms:
        tr = t.transform.translation
        np.testing.assert_allclose([tr.x, tr.y, tr.z], expected[t.child_frame_id], atol=1e-12)


def _field(msg, path: str):
    """A Foxglove message path's value ('.position[3]', '.point.z', '.data') in a deserialised message."""
    import re

    for name, index in re.findall(r"\.([A-Za-z_]\w*)(?:\[(\d+)\])?", path):
        msg = getattr(msg, name)
        if index:
            msg = msg[int(index)]
    return msg


def test_the_shipped_foxglove_layout_is_current_and_reads_the_shipped_bags(tmp_path):
    """bags/foxglove_layout.json is what scripts/foxglove_layout.py makes now, and every topic and message path
    it plots exists in a shipped recording (a panel with a wrong path shows nothing, silently)."""
    import json
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[3]
    fresh = tmp_path / "layout.json"
    subprocess.run([sys.executable, str(root / "scripts" / "foxglove_layout.py"), str(fresh)], check=True, timeout=60)
    committed = root / "bags" / "foxglove_layout.json"
    assert fresh.read_text() == committed.read_text()
    text = committed.read_text()
    layout = json.loads(text)
    assert layout["content"]["items"][0]["content"]["panelType"] == "ThreeDee"
    paths = []

    def walk(node):
        if isinstance(node, dict):
            if "value" in node and isinstance(node["value"], str) and node["value"].startswith("/"):
                paths.append(node["value"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(layout)
    assert len(paths) == 11, paths
    three_d = layout["content"]["items"][0]["content"]["config"]
    assert (three_d["fixedFrame"], three_d["followTf"]) == (topics.ODOM_FRAME, robot.BASE_LINK)
    first = {}
    for bag in sorted((root / "bags").glob("*.mcap")):
        with AnyReader([bag]) as reader:
            topics_in_bag = {c.topic for c in reader.connections}
            assert {"/robot_description", "/tf", "/tf_static"} <= topics_in_bag
            parents = {}
            for conn, _, raw in reader.messages():
                tf = conn.topic in ("/tf", "/tf_static")
                if conn.topic in first and not tf:
                    continue
                msg = reader.deserialize(raw, conn.msgtype)
                first.setdefault(conn.topic, msg)
                if tf:
                    for t in msg.transforms:
                        parents.setdefault(t.child_frame_id, set()).add(t.header.frame_id)
        # one tree that holds the fixed frame and the followed base, each frame with one parent
        assert all(len(p) == 1 for p in parents.values()), (bag.name, parents)

        def root_of(frame):
            while frame in parents:
                frame = next(iter(parents[frame]))
            return frame

        assert root_of(topics.ODOM_FRAME) == root_of(robot.BASE_LINK), bag.name
        estimated = "/" + topics.ODOM in topics_in_bag
        # where the estimator ran, it places the base; else the simulator's ground truth does
        assert next(iter(parents[robot.BASE_LINK])) == (topics.ODOM_FRAME if estimated else topics.WORLD_FRAME)
    for path in paths:
        topic, _, rest = path.partition(".")
        assert topic in first, f"{path}: {topic} is in no shipped recording"
        value = _field(first[topic], "." + rest)
        assert isinstance(value, (float, int, str)), (path, value)


@pytest.mark.ros
def test_state_publisher_survives_bad_joint_states_and_refuses_a_urdf_that_is_not_xml(tmp_path):
    """Round three: a joint state stamped -1 s killed it, NaN positions went out on /tf, and a URDF that is not
    XML gave a ParseError traceback. Now the first two are refused (counted, named), the last is one line."""
    bad_urdf = tmp_path / "bad.urdf"
    bad_urdf.write_text("this is not <xml")
    done = subprocess.run(
        [executable("efgcl_policy_node", "state_publisher"), "--ros-args", "-p", f"urdf_file:={bad_urdf}"],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, ROS_DOMAIN_ID=str(next_domain())),
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert f"cannot read the URDF {bad_urdf}: ParseError" in done.stderr.strip().splitlines()[-1]

    domain = next_domain()
    node = Proc("efgcl_policy_node", "state_publisher", domain, log_dir=tmp_path)
    tn = RosTestNode(domain)
    tf = []
    try:
        pub = tn.node.create_publisher(JointState, "/joint_states", topics.qos_profile(topics.SENSOR_QOS))
        tn.node.create_subscription(TFMessage, "/tf", tf.append, topics.qos_profile(topics.TF_QOS))
        tn.spin_until(lambda: tn.node.count_subscribers("/joint_states") > 0, 30, "the state publisher")
        tn.spin_until(lambda: tn.node.count_publishers("/tf") > 0, 30, "/tf")
        names = list(robot.JOINT_NAMES)
        negative = JointState(name=names, position=robot.DEFAULT_POSE.tolist())
        negative.header.stamp.sec = -1
        nan = JointState(name=names, position=[math.nan] + robot.DEFAULT_POSE.tolist()[1:])
        good = JointState(name=names, position=robot.DEFAULT_POSE.tolist())
        fill_stamp(good.header.stamp, 5 * NS_PER_S)
        deadline = time.monotonic() + 60  # best effort: sent until the node has seen (and refused) each
        while not ("not finite" in node.output() and "before zero" in node.output()) and time.monotonic() < deadline:
            for msg in (negative, nan):
                pub.publish(msg)
            tn.spin_for(0.05)
        assert "not finite" in node.output() and "before zero" in node.output(), node.output()
        while not tf and time.monotonic() < deadline:
            pub.publish(good)
            tn.spin_for(0.05)
        assert node.popen.poll() is None, node.output()
    finally:
        code = node.stop(signal.SIGINT)
        tn.close()
    assert code == 0 and "Traceback" not in node.output(), node.output()
    assert tf and all(m.transforms[0].header.stamp.sec == 5 for m in tf)  # none of the bad ones went out
    assert all(math.isfinite(t.transform.rotation.w) for m in tf for t in m.transforms)
