"""CdrTemplate: the bytes a node publishes are the message rclpy would serialise for the same numbers."""

import numpy as np
import pytest
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from efgcl_interface.cdr import CdrTemplate, header_stamp_ns


def test_a_joint_state_template_holds_the_numbers_and_stamp_it_was_given():
    rng = np.random.default_rng(0)
    names = [f"joint_{i}" for i in range(13)]
    t = CdrTemplate(JointState(name=names, position=[0.0] * 13, velocity=[0.0] * 13, effort=[0.0] * 13),
                    ["position", "velocity", "effort"])  # fmt: skip
    assert t.size == 39
    for stamp in (0, 1_234_567_890_123, 2**31 * 1_000_000_000 - 1):
        values = rng.normal(size=39) * 10.0 ** rng.integers(-300, 300, 39)
        msg = deserialize_message(t.set(values, stamp), JointState)
        assert list(msg.name) == names
        assert msg.position.tolist() == values[:13].tolist() and msg.effort.tolist() == values[26:].tolist()
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(stamp, 1_000_000_000)
        # rclpy's own bytes of that message decode the same (they differ only in CDR's padding, which rclpy
        # leaves as it finds it: a byte between frame_id and the names differed)
        rclpy_bytes = serialize_message(msg)
        assert len(rclpy_bytes) == len(t.set(values, stamp)) and deserialize_message(rclpy_bytes, JointState) == msg


def test_nested_fields_arrays_and_per_transform_stamps():
    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = "odom", "trunk_front"
    t = CdrTemplate(odom, ["pose.pose.position.z", "pose.covariance", "twist.twist.angular.x"])
    values = np.arange(38, dtype=float) + 0.5
    msg = deserialize_message(t.set(values, 7), Odometry)
    assert msg.pose.pose.position.z == 0.5 and msg.pose.covariance.tolist() == values[1:37].tolist()
    assert msg.twist.twist.angular.x == 37.5 and msg.pose.pose.orientation.w == 1.0  # untouched: as built
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "trunk_front")
    assert header_stamp_ns(t.set(values, 3_000_000_007)) == 3_000_000_007

    tf = TFMessage(transforms=[TransformStamped(child_frame_id=f"link_{i}") for i in range(3)])
    t = CdrTemplate(tf, [f"transforms[{i}].transform.rotation.w" for i in range(3)],
                    stamps=[f"transforms[{i}].header.stamp" for i in range(3)])  # fmt: skip
    msg = deserialize_message(t.set([0.1, 0.2, 0.3], 5_000_000_001), TFMessage)
    assert [x.transform.rotation.w for x in msg.transforms] == [0.1, 0.2, 0.3]
    assert all((x.header.stamp.sec, x.header.stamp.nanosec) == (5, 1) for x in msg.transforms)
    clock = CdrTemplate(Clock(), [], stamps=("clock",))
    assert deserialize_message(clock.set(None, 42), Clock).clock.nanosec == 42


def test_a_path_that_names_no_field_or_a_wrong_count_is_refused():
    with pytest.raises(ValueError, match="not a field name"):
        CdrTemplate(Odometry(), ["pose.pose[x].position.x"])
    with pytest.raises(AttributeError):
        CdrTemplate(Odometry(), ["pose.pose.place.x"])
    t = CdrTemplate(JointState(position=[0.0] * 3), ["position"])
    with pytest.raises(ValueError):
        t.set([1.0, 2.0])  # three slots
