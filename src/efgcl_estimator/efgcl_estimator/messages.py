"""The estimate as ROS messages (the node's and the offline tool's one definition of them)."""

from __future__ import annotations

from typing import Dict

import numpy as np
from geometry_msgs.msg import PointStamped, TransformStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.cdr import ODOMETRY_FIELDS, CdrTemplate, transform_fields, vector_fields
from kleiyn_description import robot

from .estimator import Estimate

ORIENTATION_VARIANCE = 0.01**2  # rad^2: the IMU's orientation (its AHRS), the mounting tilt calibrated away
RATE_VARIANCE = 0.02**2  # (rad/s)^2: the gyro's noise


class EstimateMessages:
    """The estimate's messages, built once and serialised once (efgcl_interface.cdr): each estimate writes its
    numbers into their bytes (the node publishes them, the offline tool records them)."""

    def __init__(self, odom_frame: str = "odom", base_frame: str = robot.BASE_LINK):
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = odom_frame, base_frame
        com = PointStamped()
        com.header.frame_id = odom_frame
        rotation = Vector3Stamped()
        rotation.header.frame_id = base_frame
        n = len(robot.FOOT_NAMES)
        contacts = JointState(name=list(robot.FOOT_NAMES), position=[0.0] * n, velocity=[0.0] * n, effort=[0.0] * n)
        transform = TransformStamped()
        transform.header.frame_id, transform.child_frame_id = odom_frame, base_frame
        self.templates = {
            topics.ODOM: CdrTemplate(odom, ODOMETRY_FIELDS + ["pose.covariance", "twist.covariance"]),
            topics.ESTIMATE_COM: CdrTemplate(com, vector_fields("point")),
            topics.ESTIMATE_ROTATION: CdrTemplate(rotation, vector_fields("vector")),
            topics.ESTIMATE_CONTACTS: CdrTemplate(contacts, ["position", "velocity", "effort"]),
            topics.TF: CdrTemplate(
                TFMessage(transforms=[transform]),
                transform_fields("transforms[0].transform"),
                stamps=("transforms[0].header.stamp",),
            ),
        }
        # the covariances' diagonals: position (the estimate's) and orientation; velocity and rate
        self._pose_cov = np.zeros(36)
        self._twist_cov = np.zeros(36)
        for i in range(3):
            self._pose_cov[7 * (i + 3)] = ORIENTATION_VARIANCE
            self._twist_cov[7 * (i + 3)] = RATE_VARIANCE

    def serialized(self, e: Estimate) -> Dict[str, bytes]:
        """{topic: serialised message} of one estimate (TF under topics.TF), every one stamped like the estimate."""
        pose_cov, twist_cov = self._pose_cov, self._twist_cov
        for i in range(3):
            pose_cov[7 * i] = e.position_variance[i]
            twist_cov[7 * i] = e.velocity_variance[i]
        v_base = e.orientation_matrix.T @ e.velocity  # nav_msgs/Odometry: the twist in the child frame (the base)
        pose = np.concatenate([np.asarray(e.position, float), np.asarray(e.orientation, float)])
        odom = np.concatenate([pose, v_base, np.asarray(e.angular_velocity, float), pose_cov, twist_cov])
        contacts = np.concatenate(
            [np.asarray(e.foot_heights, float), np.asarray(e.foot_speeds, float), np.asarray(e.contacts, float)]
        )
        values = {
            topics.ODOM: odom,
            topics.ESTIMATE_COM: e.com,
            topics.ESTIMATE_ROTATION: e.rotation,
            topics.ESTIMATE_CONTACTS: contacts,
            topics.TF: pose,
        }
        return {topic: self.templates[topic].set(values[topic], e.stamp_ns) for topic in self.templates}
