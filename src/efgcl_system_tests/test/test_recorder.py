"""The recorder's topic choice and bag writer (no DDS), and include/exclude/split through real topics."""

import signal
from pathlib import Path

import pytest
import yaml
from efgcl_testing.ros_harness import Proc, RosTestNode, next_domain
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbag2_rules import Rosbag2Error, check_recording, decode_bag_metadata, read_mcap_metadata
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from efgcl_interface.timebase import fill_stamp
from efgcl_recording.bag_writer import BagWriter, TopicFilter
from efgcl_recording.mcap_io import qos_dict, ros2msg_schema
from kleiyn_description import robot

QOS = [qos_dict(depth=10)]


def test_topic_filter_like_ros2_bag_record():
    everything = TopicFilter()
    assert everything("/clock") and everything("/r1/joint_states")
    r1 = TopicFilter(namespace="/r1")
    assert r1("/r1/joint_states") and r1("/r1/clock") and not r1("/r2/joint_states") and not r1("/rosout")
    listed = TopicFilter(["/a", "/b"])
    assert listed("/a") and not listed("/c")
    regex = TopicFilter(include=r"^/(joint|imu)", exclude=r"commands$")
    assert regex("/joint_states") and regex("/imu/data") and not regex("/joint_commands") and not regex("/clock")
    with pytest.raises(ValueError, match="bad topic regular expression"):
        TopicFilter(include="(")


def _joint_state(i: int) -> bytes:
    msg = JointState(name=list(robot.JOINT_NAMES), position=[0.01 * i] * 13, velocity=[0.0] * 13, effort=[0.0] * 13)
    fill_stamp(msg.header.stamp, i * 1_000_000)
    return serialize_message(msg)


def _rosbag2_record(path: Path) -> dict:
    with open(path, "rb") as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert records["rosbag2"]["ROS_DISTRO"] == "jazzy"
    return yaml.safe_load(records["rosbag2"]["serialized_metadata"])


@pytest.mark.parametrize("split", ["size", "duration"])
def test_split_bag_is_a_rosbag2_folder_that_reads_back(tmp_path, split):
    kw = {"max_bag_size": 64 * 1024} if split == "size" else {"max_bag_duration": 1.0}
    bag = BagWriter(tmp_path / "run.mcap", chunk_size=16 * 1024, **kw)
    bag.add_channel("/joint_states", "sensor_msgs/msg/JointState", ros2msg_schema("sensor_msgs/msg/JointState"), QOS)
    bag.add_channel("/policy/state", "std_msgs/msg/String", ros2msg_schema("std_msgs/msg/String"), QOS)
    n = 3000
    for i in range(n):  # 3 s of receive times at 1 kHz
        bag.put("/joint_states", 10**12 + i * 1_000_000, _joint_state(i))
        if i % 100 == 0:
            bag.put("/policy/state", 10**12 + i * 1_000_000, serialize_message(String(data=f"s{i}")))
    bag.close()
    assert bag.error is None
    files = sorted((tmp_path / "run").glob("run_*.mcap"))
    assert len(files) >= 3 and len(files) == len(bag.files)
    if split == "duration":
        assert len(files) == 3
    # each file ends with rosbag2's metadata record, counting its own messages
    counts = [_rosbag2_record(f)["message_count"] for f in files]
    assert sum(counts) == n + n // 100 and all(c > 0 for c in counts)
    # the folder's metadata.yaml lets an independent rosbag2 reader open the whole bag
    info = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == [f.name for f in files] and info["message_count"] == n + n // 100
    stamps = []
    with AnyReader([tmp_path / "run"]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == "/joint_states":
                st = reader.deserialize(raw, conn.msgtype).header.stamp
                stamps.append(st.sec * 10**9 + st.nanosec)
    assert stamps == [i * 1_000_000 for i in range(n)]


def test_one_file_bag_carries_the_rosbag2_record(tmp_path):
    bag = BagWriter(tmp_path / "one.mcap")
    bag.add_channel("/joint_states", "sensor_msgs/msg/JointState", ros2msg_schema("sensor_msgs/msg/JointState"), QOS)
    for i in range(10):
        bag.put("/joint_states", 10**12 + i, _joint_state(i))
    bag.close()
    meta = _rosbag2_record(tmp_path / "one.mcap")
    assert meta["message_count"] == 10 and meta["storage_identifier"] == "mcap"
    topic = meta["topics_with_message_count"][0]
    assert topic["topic_metadata"]["name"] == "/joint_states" and topic["message_count"] == 10
    assert not (tmp_path / "metadata.yaml").exists()


def _bag_of(tmp_path, name, **kw):
    bag = BagWriter(tmp_path / name, chunk_size=16 * 1024, **kw)
    bag.add_channel(
        "/joint_states",
        "sensor_msgs/msg/JointState",
        ros2msg_schema("sensor_msgs/msg/JointState"),
        [qos_dict(depth=5, reliability="best_effort")],
        "RIHS01_" + "a1" * 32,
    )
    bag.add_channel(
        "/policy/state",
        "std_msgs/msg/String",
        ros2msg_schema("std_msgs/msg/String"),
        [qos_dict(depth=10, durability="transient_local"), qos_dict(depth=1)],
    )
    for i in range(2000):
        bag.put("/joint_states", 10**12 + i * 1_000_000, _joint_state(i))
        if i % 100 == 0:
            bag.put("/policy/state", 10**12 + i * 1_000_000, serialize_message(String(data=f"s{i}")))
    bag.close()
    assert bag.error is None
    return tmp_path / name


def test_writer_output_decodes_under_rosbag2_jazzy_rules(tmp_path):
    """One file and a split folder, read by rosbag2's own decoding rules (src/efgcl_system_tests/test/rosbag2_rules.py), not rosbags."""
    one = check_recording(_bag_of(tmp_path, "one.mcap"))
    assert one["version"] == 9 and one["message_count"] == 2020
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in one["topics_with_message_count"]}
    js = topics["/joint_states"]["offered_qos_profiles"]
    assert (
        js[0]["reliability"] == "best_effort"
        and js[0]["depth"] == 5
        and js[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    )
    assert topics["/joint_states"]["type_description_hash"] == "RIHS01_" + "a1" * 32
    assert [p["durability"] for p in topics["/policy/state"]["offered_qos_profiles"]] == ["transient_local", "volatile"]
    folder = check_recording(_bag_of(tmp_path, "split.mcap", max_bag_duration=0.5).with_suffix(""))
    assert len(folder["relative_file_paths"]) == 4 and folder["message_count"] == 2020


def test_rosbag2_rules_refuse_what_rosbag2_jazzy_refuses(tmp_path):
    """The judge can fail: the form the recorder wrote before (version 9 with the QoS as a string of integer
    enums) is what ros2 bag info threw on; so are a missing key and a null where a string is read."""
    good = _rosbag2_record(_bag_of(tmp_path, "x.mcap"))
    old_form = dict(good)
    old_form["topics_with_message_count"] = [
        {**t, "topic_metadata": {**t["topic_metadata"], "offered_qos_profiles": "- history: 1\n  depth: 10\n"}}
        for t in good["topics_with_message_count"]
    ]
    for bad, match in (
        (old_form, "must be a YAML sequence"),
        ({k: v for k, v in good.items() if k != "ros_distro"}, "ros_distro: missing"),
        ({**good, "compression_mode": None}, "compression_mode: expected a scalar"),
        ({**good, "message_count": -1}, "not an unsigned integer"),
    ):
        with pytest.raises(Rosbag2Error, match=match):
            decode_bag_metadata(yaml.compose(yaml.safe_dump(bad), Loader=yaml.SafeLoader))
    # version 8 takes the string form, and integer policies inside it
    v8 = {**old_form, "version": 8}
    v8["topics_with_message_count"] = [
        {
            **t,
            "topic_metadata": {
                **t["topic_metadata"],
                "offered_qos_profiles": yaml.safe_dump(
                    [
                        {
                            "history": 1,
                            "depth": 10,
                            "reliability": 1,
                            "durability": 2,
                            "deadline": {"sec": 0, "nsec": 0},
                            "lifespan": {"sec": 0, "nsec": 0},
                            "liveliness": 1,
                            "liveliness_lease_duration": {"sec": 0, "nsec": 0},
                            "avoid_ros_namespace_conventions": False,
                        }
                    ]
                ),
            },
        }
        for t in good["topics_with_message_count"]
    ]
    decoded = decode_bag_metadata(yaml.compose(yaml.safe_dump(v8), Loader=yaml.SafeLoader))
    assert decoded["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]["form"] == 8
    # an unknown policy name would play back as UNKNOWN, which no publisher accepts
    broken = yaml.safe_dump(good).replace("reliability: best_effort", "reliability: sometimes")
    with pytest.raises(Rosbag2Error, match="not an rmw reliability policy name"):
        decode_bag_metadata(yaml.compose(broken, Loader=yaml.SafeLoader))
    assert read_mcap_metadata(tmp_path / "x.mcap")["version"] == 9


@pytest.mark.ros
def test_recorder_include_exclude_and_split_through_dds(tmp_path):
    domain = next_domain()
    out = tmp_path / "sel.mcap"
    tn = RosTestNode(domain)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: tn.node.create_publisher(JointState, t, qos) for t in ("/a/x", "/a/y", "/b/x")}
    rec = Proc(
        "efgcl_recording",
        "mcap_recorder",
        domain,
        {"output": str(out), "include": "^/a/", "exclude": "y$", "max_bag_duration": 0.5},
        tmp_path,
    )
    try:
        tn.wait_for_readers([pubs["/a/x"]], 30, "the recorder's /a/x subscription")
        for i in range(150):  # ~1.5 s: three files or more
            for pub in pubs.values():
                pub.publish(JointState(name=["j"], position=[float(i)]))
            tn.spin_for(0.01)
        assert pubs["/a/x"].wait_for_all_acked(Duration(seconds=30))  # the recorder has every /a/x message
        assert tn.node.count_subscribers("/a/y") == 0 and tn.node.count_subscribers("/b/x") == 0
    finally:
        assert rec.stop(signal.SIGINT) == 0, rec.output()
        tn.close()
    folder = tmp_path / "sel"
    assert len(list(folder.glob("sel_*.mcap"))) >= 2
    positions = []
    with AnyReader([folder]) as reader:
        assert {c.topic for c in reader.connections} == {"/a/x"}
        for conn, _, raw in reader.messages():
            positions.append(reader.deserialize(raw, conn.msgtype).position[0])
    assert positions == [float(i) for i in range(150)]  # reliable: none lost across the splits


@pytest.mark.ros
def test_recorder_output_set_while_recording_finishes_the_file_and_goes_on_in_the_new_one(tmp_path):
    """A campaign's one recorder for all trials: `output` set while recording finishes the file so far (every
    message up to the switch, none twice), the new file starts with the transient-local topic's newest message,
    and an output that would replace a file is refused with its reason while the recording goes on."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy

    domain = next_domain()
    first, second = tmp_path / "first.mcap", tmp_path / "second.mcap"
    tn = RosTestNode(domain)
    data = tn.node.create_publisher(JointState, "/a/x", QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    latched_qos = QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    latched = tn.node.create_publisher(String, "/latched", latched_qos)
    latched.publish(String(data="the description"))
    rec = Proc(
        "efgcl_recording", "mcap_recorder", domain, {"output": str(first), "topics": ["/a/x", "/latched"]}, tmp_path
    )
    client = tn.node.create_client(SetParameters, "/mcap_recorder/set_parameters")

    def set_output(path):
        request = SetParameters.Request(parameters=[Parameter("output", value=str(path)).to_parameter_msg()])
        return tn.call(client, request).results[0]

    def publish(values):
        for i in values:
            data.publish(JointState(name=["j"], position=[float(i)]))
        assert data.wait_for_all_acked(Duration(seconds=30))  # the recorder holds every one of them

    try:
        tn.wait_for_readers([data, latched], 30, "the recorder's subscriptions")
        publish(range(50))
        assert latched.wait_for_all_acked(Duration(seconds=30))  # its history reached the recorder too
        assert set_output(second).successful
        refused = set_output(first)  # exists, and overwrite is off
        assert not refused.successful and "first.mcap" in refused.reason and "overwrite" in refused.reason
        publish(range(50, 100))
    finally:
        assert rec.stop(signal.SIGINT) == 0, rec.output()
        tn.close()

    def read(path):
        check_recording(path)  # each file on its own, by rosbag2 jazzy's rules
        got = {"/a/x": [], "/latched": []}
        with AnyReader([path]) as reader:
            for conn, _, raw in reader.messages():
                msg = reader.deserialize(raw, conn.msgtype)
                got[conn.topic].append(msg.position[0] if conn.topic == "/a/x" else msg.data)
        return got

    assert read(first) == {"/a/x": [float(i) for i in range(50)], "/latched": ["the description"]}
    assert read(second) == {"/a/x": [float(i) for i in range(50, 100)], "/latched": ["the description"]}
    assert f"wrote {first}" in rec.output() and f"wrote {second}" in rec.output()
