"""The estimate as ROS messages (the node's and the offline tool's one definition of them)."""

from __future__ import annotations

from typing import Dict

from geometry_msgs.msg import PointStamped, TransformStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.timebase import fill_stamp
from kleiyn_description import robot

from .estimator import Estimate

ORIENTATION_VARIANCE = 0.01**2  # rad^2: the IMU's orientation (its AHRS), the mounting tilt calibrated away
RATE_VARIANCE = 0.02**2  # (rad/s)^2: the gyro's noise


class EstimateMessages:
    """Messages built once and refilled per estimate (publish() serialises at once)."""

    def __init__(self, odom_frame: str = "odom", base_frame: str = robot.BASE_LINK):
        self.odom = Odometry()
        self.odom.header.frame_id, self.odom.child_frame_id = odom_frame, base_frame
        self.com = PointStamped()
        self.com.header.frame_id = odom_frame
        self.rotation = Vector3Stamped()
        self.rotation.header.frame_id = base_frame
        self.contacts = JointState(name=list(robot.FOOT_NAMES))
        self.transform = TransformStamped()
        self.transform.header.frame_id, self.transform.child_frame_id = odom_frame, base_frame
        self.tf = TFMessage(transforms=[self.transform])

    def fill(self, e: Estimate) -> Dict[str, object]:
        """{topic: message} of one estimate (TF under topics.TF)."""
        for header in (self.odom.header, self.com.header, self.rotation.header, self.contacts.header):
            fill_stamp(header.stamp, e.stamp_ns)
        fill_stamp(self.transform.header.stamp, e.stamp_ns)
        pose, twist = self.odom.pose, self.odom.twist
        p, o = pose.pose.position, pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in e.position)
        o.w, o.x, o.y, o.z = (float(v) for v in e.orientation)
        lin, ang = twist.twist.linear, twist.twist.angular
        # nav_msgs/Odometry: the twist in the child frame (the base)
        v_base = e.orientation_matrix.T @ e.velocity
        lin.x, lin.y, lin.z = (float(v) for v in v_base)
        ang.x, ang.y, ang.z = (float(v) for v in e.angular_velocity)
        pc = [0.0] * 36
        for i in range(3):
            pc[7 * i] = float(e.position_variance[i])
            pc[7 * (i + 3)] = ORIENTATION_VARIANCE
        tc = [0.0] * 36
        for i in range(3):
            tc[7 * i] = float(e.velocity_variance[i])
            tc[7 * (i + 3)] = RATE_VARIANCE
        pose.covariance, twist.covariance = pc, tc
        t = self.transform.transform
        t.translation.x, t.translation.y, t.translation.z = p.x, p.y, p.z
        t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z = o.w, o.x, o.y, o.z
        c = self.com.point
        c.x, c.y, c.z = (float(v) for v in e.com)
        r = self.rotation.vector
        r.x, r.y, r.z = (float(v) for v in e.rotation)
        self.contacts.position = [float(v) for v in e.foot_heights]
        self.contacts.velocity = [float(v) for v in e.foot_speeds]
        self.contacts.effort = [1.0 if c else 0.0 for c in e.contacts]
        return {
            topics.ODOM: self.odom,
            topics.ESTIMATE_COM: self.com,
            topics.ESTIMATE_ROTATION: self.rotation,
            topics.ESTIMATE_CONTACTS: self.contacts,
            topics.TF: self.tf,
        }
