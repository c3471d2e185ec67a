"""ROS 2 node: the robot's state estimate from its encoders and IMU (efgcl_estimator.estimator), at their rate.

    ros2 run efgcl_estimator state_estimator
    ros2 run efgcl_estimator state_estimator --ros-args -p publish_tf:=false   # beside a driver that places the base

Subscribes joint_states and imu/data; publishes odom (nav_msgs/Odometry, frame odom, child the base, REP 105,
covariances filled), estimate/com, estimate/rotation, estimate/contacts (topics.ESTIMATED), each stamped
like the sensor pair it comes from, and TF odom -> base link with the first estimate of each tf_rate period; /diagnostics once a second (the
calibration, the samples refused). No MuJoCo: the kinematics come from the URDF (urdf_file, refused at start
when its joints are not the robot's). A bad sample (NaN, a non-unit quaternion, joint names that are not the
robot's, a stamp before zero) is refused, counted and named, and makes no estimate; sensors that stop (no
pair for stale_after wall s) are said once; the estimate starts again from the legs when the stamps show a gap
(over max_pair_age_s of driver time) or go back (a driver reset), never on the wall clock alone. With
wait_for_recorder, the estimates are held, in order, until the node recorder_node reads them all and this
node's writers have matched it (efgcl_estimator.recorder_hold), so that a recording starts with the first.
"""

from __future__ import annotations

import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.command import RECORDER_NODE_PARAMETER, RECORDER_WAIT_S, WAIT_FOR_RECORDER_PARAMETER
from efgcl_interface.intake import drain_in_turn
from efgcl_interface.node_main import checked_executor, run_node
from efgcl_interface.node_params import ESTIMATOR_NODE
from efgcl_interface.throttle import KindThrottle, kind_of
from efgcl_interface.timebase import period_ns, stamp_ns
from kleiyn_description import kinematics, robot

from .estimator import SensorPairs, StateEstimator
from .messages import EstimateMessages
from .recorder_hold import RecorderHold

TYPES = {
    topics.ODOM: Odometry,
    topics.ESTIMATE_COM: PointStamped,
    topics.ESTIMATE_ROTATION: Vector3Stamped,
    topics.ESTIMATE_CONTACTS: JointState,
}


def check_urdf(path: str) -> None:
    """A URDF the estimator can use: readable, KLEIYN's joints and feet, its mass (one line otherwise)."""
    import xml.etree.ElementTree as ET

    try:
        text = Path(path).read_text()
        body = kinematics.BodyKinematics(robot.JOINT_NAMES, robot.FOOT_NAMES, robot.BASE_LINK, urdf=text)
    except (OSError, ValueError, ET.ParseError, AttributeError) as exc:
        raise ValueError(f"URDF {path}: {type(exc).__name__}: {exc}") from None
    moving = sorted(j.name for j in kinematics.urdf_joints(text) if j.type != "fixed")
    if moving != sorted(robot.JOINT_NAMES):
        raise ValueError(f"URDF {path}: its moving joints {moving} are not the robot's {sorted(robot.JOINT_NAMES)}")
    if abs(body.mass - robot.TOTAL_MASS) > 0.05 * robot.TOTAL_MASS:
        raise ValueError(f"URDF {path}: {body.mass:.2f} kg, not the robot's {robot.TOTAL_MASS} kg")


class EstimatorNode(Node):
    def __init__(self):
        super().__init__("state_estimator")

        v = ESTIMATOR_NODE.declare_all(self)  # the node's schema (efgcl_interface.node_params)
        self.executor_kind = checked_executor(v["executor"])
        check_urdf(v["urdf_file"])
        self.publish_tf = v["publish_tf"]
        self.tf_period_ns = period_ns(v["tf_rate"])
        self._tf_index = None  # the TF period of the last TF sent (driver clock)
        odom_frame = v["odom_frame"]
        self.stale_after = v["stale_after"]
        reliable = v["sensor_reliable"]
        self.estimator = StateEstimator()
        self.pairs = SensorPairs(self.estimator)
        self.messages = EstimateMessages(odom_frame, robot.BASE_LINK)
        # deep: a node that falls behind (a loaded machine, a lockstep graph running ahead of real time) must take
        # every sample late rather than skip some (with 100, gaps of tens of ms made a Jump's apex 0.83 m)
        qos = topics.qos_profile(topics.DEFAULT_QOS if reliable else topics.SENSOR_QOS, depth=4000)
        # each wake-up takes what else is queued on both (efgcl_interface.intake): a lockstep driver sends a
        # control period's samples at once
        self.sub_js = self.create_subscription(JointState, topics.JOINT_STATES, self._wake(self.on_joint_state), qos)
        self.sub_imu = self.create_subscription(Imu, topics.IMU, self._wake(self.on_imu), qos)
        self._streams = ((self.sub_js, self.on_joint_state), (self.sub_imu, self.on_imu))
        out = topics.qos_profile(topics.DEFAULT_QOS, depth=100)
        self.pubs = {name: self.create_publisher(kind, name, out) for name, kind in TYPES.items()}
        self.pub_tf = self.create_publisher(TFMessage, topics.TF, topics.qos_profile(topics.TF_QOS))
        self.pub_diag = self.create_publisher(
            DiagnosticArray, topics.DIAGNOSTICS, topics.qos_profile(topics.DIAGNOSTICS_QOS)
        )
        # held until the run's recorder can receive them (wait_for_recorder; efgcl_estimator.recorder_hold)
        self.hold = RecorderHold(v[WAIT_FOR_RECORDER_PARAMETER], v[RECORDER_NODE_PARAMETER], RECORDER_WAIT_S)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.create_timer(1.0, self.publish_diagnostics)
        self.create_timer(0.05, self.check_stale)
        # a lockstep driver waits for the estimate before it sends more sensors: the hold ends on a timer too
        self.create_timer(0.01, self.poll_hold)
        self.estimates = 0
        self.update_s = []  # wall s of each step, for /diagnostics
        self._last_pair_wall = None
        self._stopped_said = False
        self._throttle = KindThrottle()
        self.get_logger().info(f"state estimator: {Path(v['urdf_file']).name}, TF {'on' if self.publish_tf else 'off'}")

    def _wake(self, handle):
        def callback(msg) -> None:
            handle(msg)
            drain_in_turn(self._streams)

        return callback

    def on_joint_state(self, msg: JointState) -> None:
        t0 = time.perf_counter()
        estimate, why = self.pairs.joint_state(msg.name, msg.position, msg.velocity, stamp_ns(msg.header.stamp))
        self._after(estimate, why, "js", t0)

    def on_imu(self, msg: Imu) -> None:
        t0 = time.perf_counter()
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        estimate, why = self.pairs.imu(
            (o.w, o.x, o.y, o.z), (w.x, w.y, w.z), (a.x, a.y, a.z), stamp_ns(msg.header.stamp)
        )
        self._after(estimate, why, "imu", t0)

    def _after(self, estimate, why, kind: str, t0: float) -> None:
        if why:  # throttled per kind of reason: every kind is said, a stream of one kind cannot flood the log
            if self._throttle.due(kind + kind_of(why)):
                self.get_logger().warn(f"ignored {why} ({self.pairs.rejected[kind]} so far)")
            return
        if estimate is None:
            return
        self.update_s.append(time.perf_counter() - t0)
        if len(self.update_s) > 5000:
            del self.update_s[:2500]
        self._last_pair_wall = time.monotonic()
        if self._stopped_said:
            self.get_logger().info("sensors back: estimating again")
            self._stopped_said = False
        self.poll_hold()
        for name, data in self.messages.serialized(estimate).items():
            if name == topics.TF:
                index = estimate.stamp_ns // self.tf_period_ns
                if self.publish_tf and index != self._tf_index:  # the first of each TF period (a reset: again)
                    self.hold.send(self.pub_tf, data)
                    self._tf_index = index
            else:
                self.hold.send(self.pubs[name], data)
        self.estimates += 1

    def estimate_publishers(self):
        return list(self.pubs.values()) + ([self.pub_tf] if self.publish_tf else [])

    def recorder_reads_estimates(self) -> bool:
        """The held-for recorder subscribes to every estimate topic, and every reader of them is matched."""
        pubs = self.estimate_publishers()
        return topics.reads_all(self, self.hold.recorder, [p.topic_name for p in pubs]) and topics.writers_matched(
            self, pubs
        )

    def poll_hold(self) -> None:
        said = self.hold.poll(self.recorder_reads_estimates)
        if said:
            self.get_logger().info(f"estimates held for the recorder: {said}")

    def on_set_parameters(self, params):
        """Only the recorder waited for changes while running (a campaign names its recorder once it reads every
        topic); setting either parameter arms the hold again."""
        # the values after this call: the ones set here, the others as they are (set once the callback accepts)
        values = {
            name: self.get_parameter(name).value for name in (WAIT_FOR_RECORDER_PARAMETER, RECORDER_NODE_PARAMETER)
        }
        for prm in params:
            if prm.name not in values:
                return SetParametersResult(
                    successful=False,
                    reason=f"{prm.name} is read-only while running; only {', '.join(values)} can change",
                )
            values[prm.name] = prm.value
        self.hold.arm(bool(values[WAIT_FOR_RECORDER_PARAMETER]), str(values[RECORDER_NODE_PARAMETER]))
        return SetParametersResult(successful=True)

    def check_stale(self) -> None:
        if self._last_pair_wall is None or self._stopped_said:
            return
        if time.monotonic() - self._last_pair_wall > self.stale_after:
            self._stopped_said = True
            # said, not acted on: the wall clock is no measure of the sensors' time (a lockstep graph pauses for
            # its slowest node; a reset here on a loaded machine lost a Backflip's rotation mid-run). The
            # estimator starts again from the legs when the stamps themselves show a gap or go back.
            self.get_logger().warn(
                f"no joint_states + imu/data pair for {self.stale_after} s (wall clock): no estimate until they resume"
            )

    def publish_diagnostics(self) -> None:
        import numpy as np

        e = self.estimator
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK if e.calibrated and not self._stopped_said else DiagnosticStatus.WARN,
            name="state_estimator",
            message=("calibrated" if e.calibrated else "not calibrated (stand still on four feet)")
            + (", sensors stopped" if self._stopped_said else ""),
            hardware_id=robot.ROBOT_NAME,
        )
        status.values = [
            KeyValue(key="estimates", value=str(self.estimates)),
            KeyValue(key="calibrated", value=str(e.calibrated)),
            KeyValue(key="gyro_bias", value=" ".join(f"{v:.4f}" for v in e.bias)),
            KeyValue(key="rejected_joint_states", value=str(self.pairs.rejected["js"])),
            KeyValue(key="rejected_imu", value=str(self.pairs.rejected["imu"])),
            KeyValue(key="held_for_recorder", value=str(len(self.hold.held))),
        ]
        if self.update_s:
            ms = np.asarray(self.update_s) * 1e3
            status.values += [
                KeyValue(key="update_ms_p50", value=f"{np.percentile(ms, 50):.3f}"),
                KeyValue(key="update_ms_p99", value=f"{np.percentile(ms, 99):.3f}"),
            ]
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(arr)


def main(argv=None) -> int:
    usage = "usage: ros2 run efgcl_estimator state_estimator [--ros-args -p NAME:=VALUE ...]\n\n" + __doc__
    return run_node("state_estimator", usage, EstimatorNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
