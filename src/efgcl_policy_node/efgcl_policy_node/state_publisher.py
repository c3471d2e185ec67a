"""ROS 2 node: the robot's TF tree from /joint_states and its URDF, like ROS's robot_state_publisher.

    ros2 run efgcl_policy_node state_publisher
    ros2 run efgcl_policy_node state_publisher --ros-args -p urdf_file:=/path/robot.urdf

For a real robot's graph (robot.launch.xml), where no simulator knows the link poses: publishes the URDF
on robot_description and the fixed joints on /tf_static (both latched), and for every joint_states
message the moving joints' parent -> child transforms on /tf, stamped like the joint state, so
Foxglove and RViz show the robot live and in recordings. On a Jazzy install robot.launch.xml starts ROS's
own robot_state_publisher instead (use_ros_state_publisher:=true); this node is its pip-only
equivalent. The floating base (world -> trunk_front) needs an estimator, which neither provides.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.node_main import run_node
from efgcl_interface.node_params import STATE_PUBLISHER_NODE
from efgcl_interface.tf import stamp_all, tf_message
from efgcl_interface.throttle import KindThrottle, kind_of
from efgcl_interface.timebase import stamp_ns
from kleiyn_description import kinematics


class StatePublisher(Node):
    def __init__(self):
        super().__init__("state_publisher")
        path = Path(STATE_PUBLISHER_NODE.declare_all(self)["urdf_file"])  # efgcl_interface.node_params
        try:
            urdf = path.read_text()
            self.joints = kinematics.urdf_joints(urdf)
        except (OSError, ValueError, AttributeError, ET.ParseError) as exc:  # ParseError is a SyntaxError
            raise ValueError(f"cannot read the URDF {path}: {type(exc).__name__}: {exc}") from None
        latched = topics.qos_profile(topics.LATCHED_QOS)
        self.create_publisher(String, topics.ROBOT_DESCRIPTION, latched).publish(String(data=urdf))
        static = self.create_publisher(TFMessage, topics.TF_STATIC, latched)
        static.publish(
            stamp_all(tf_message(kinematics.fixed_transforms(self.joints)), self.get_clock().now().nanoseconds)
        )
        self.pub_tf = self.create_publisher(TFMessage, topics.TF, topics.qos_profile(topics.TF_QOS))
        self.create_subscription(
            JointState, topics.JOINT_STATES, self.on_joint_states, topics.qos_profile(topics.SENSOR_QOS)
        )
        self.published = 0
        self.refused = 0
        self._throttle = KindThrottle()  # per kind of reason: each is said, none floods the log
        moving = sum(j.type != "fixed" for j in self.joints)
        self.get_logger().info(f"{path.name}: {moving} moving and {len(self.joints) - moving} fixed joints")

    def on_joint_states(self, msg: JointState) -> None:
        """A joint state's transforms on /tf; one stamped before zero, with a position for each name missing
        or not finite is refused (counted, a warning a second): a viewer must never be shown a NaN link."""
        stamp = stamp_ns(msg.header.stamp)
        positions = dict(zip(msg.name, msg.position))
        if stamp < 0:
            return self._refuse(f"stamped {stamp * 1e-9:.3f} s, before zero")
        if len(msg.position) != len(msg.name):
            return self._refuse(f"{len(msg.position)} positions for {len(msg.name)} names")
        bad = [n for n, v in positions.items() if not math.isfinite(v)]
        if bad:
            return self._refuse(f"position of {', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''} not finite")
        transforms = kinematics.moving_transforms(positions, self.joints)
        if transforms:
            self.pub_tf.publish(stamp_all(tf_message(transforms), stamp))
            self.published += 1

    def _refuse(self, why: str) -> None:
        self.refused += 1
        if self._throttle.due(kind_of(why, 16)):
            self.get_logger().warn(f"ignored {topics.JOINT_STATES} ({self.refused} so far): {why}")


def main(argv=None) -> int:
    return run_node(
        "state_publisher", "usage: ros2 run efgcl_policy_node state_publisher\n\n" + __doc__, StatePublisher, argv
    )


if __name__ == "__main__":
    raise SystemExit(main())
