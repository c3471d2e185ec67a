"""The estimator node over real DDS: beside the MuJoCo bridge it follows the simulated robot's height from the
sensors alone (ground truth only checks it), publishes REP 105 odometry, and refuses bad samples in one line."""

import math
import time

import numpy as np
import pytest
import rclpy
from efgcl_testing.ros_harness import Proc, RosTestNode, next_domain
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from efgcl_interface import topics
from efgcl_interface.timebase import fill_stamp, stamp_ns
from kleiyn_description import robot

pytestmark = pytest.mark.ros


def test_the_node_follows_the_simulated_robot_from_its_sensors(tmp_path):
    domain = next_domain()
    # at half real time: the 500 Hz stream it reads best-effort (as on the robot) leaves it room beside a loaded
    # machine's other work (at real time beside two CPU-bound loops, the wait for 2 s of estimates timed out)
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"real_time_factor": 0.5}, tmp_path)
    node = Proc("efgcl_estimator", "state_estimator", domain, {"publish_tf": False}, tmp_path)
    tn = RosTestNode(domain)
    try:
        odom, truth = {}, {}
        tn.node.create_subscription(Odometry, "/odom", lambda m: odom.__setitem__(stamp_ns(m.header.stamp), m), 1000)
        tn.node.create_subscription(
            Odometry, "/sim/ground_truth", lambda m: truth.__setitem__(stamp_ns(m.header.stamp), m), 1000
        )
        # the bridge starts at the standing keyframe, damping, and the robot sinks onto its belly in half a
        # second: under load that can be over before every reader has matched. So once estimates and ground
        # truth both arrive (and 3 s of simulated time have gone), the bridge is reset to the keyframe: its
        # clock starts again at 0 and the robot sinks again, now watched from its first sample.
        tn.spin_until(
            lambda: len(set(odom) & set(truth)) >= 1 and max(truth) > 3_000_000_000, 120, "estimates beside the truth"
        )
        reset = tn.node.create_client(Trigger, topics.SIM_RESET)
        tn.spin_until(reset.service_is_ready, 60, "the bridge's reset service")
        odom.clear()
        truth.clear()
        future = reset.call_async(Trigger.Request())
        tn.spin_until(future.done, 60, "the reset")
        assert future.result().success
        window = 2_500_000_000  # stamps after the reset; what was in flight before it is later than 3 s
        # until the simulated robot is past the window (its ground truth, reliable, says so); the node reads its
        # 500 Hz sensors best-effort, as on the robot, so on a loaded machine some samples never reach it and the
        # count of estimates is not a condition to wait for (1000 of 1250 timed out beside three busy processes)
        # (what was in flight from before the reset is stamped after 3 s)
        tn.spin_until(lambda: any(window <= s < 3_000_000_000 for s in truth), 120, "the ground truth past the window")
    finally:
        node.stop()
        bridge.stop()
        tn.close()
    odom = {s: m for s, m in odom.items() if s < window}
    common = sorted(set(odom) & set(truth))
    assert len(common) >= 250, f"{len(common)} estimates beside the ground truth in the window (of 1250 samples)"
    err = np.array([odom[s].pose.pose.position.z - truth[s].pose.pose.position.z for s in common])
    heights = np.array([truth[s].pose.pose.position.z for s in common])
    assert heights.max() - heights.min() > 0.1  # the robot really sank: not a check of a still body
    assert np.abs(err).max() < 0.01, np.abs(err).max()
    last = odom[common[-1]]
    assert (last.header.frame_id, last.child_frame_id) == ("odom", robot.BASE_LINK)
    cov = np.array(last.pose.covariance).reshape(6, 6)
    assert np.all(np.diag(cov) > 0) and np.all(np.array(last.twist.covariance).reshape(6, 6).diagonal() > 0)
    assert "Traceback" not in node.output()


def test_bad_samples_are_refused_in_one_line_and_make_no_estimate(tmp_path):
    domain = next_domain()
    node = Proc("efgcl_estimator", "state_estimator", domain, {}, tmp_path)
    tn = RosTestNode(domain)
    odom = []
    try:
        tn.node.create_subscription(Odometry, "/odom", odom.append, 100)
        pub_js = tn.node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
        pub_imu = tn.node.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
        tn.spin_until(lambda: tn.node.count_subscribers("/imu/data") > 0, 60, "the estimator")
        tn.spin_until(lambda: tn.node.count_publishers("/odom") > 0, 60, "the estimator's odom")
        t = [1_000_000_000]

        def send(quat=(1.0, 0.0, 0.0, 0.0), names=robot.JOINT_NAMES, imu=True):
            t[0] += 2_000_000
            js = JointState(name=list(names), position=robot.DEFAULT_POSE[: len(names)].tolist())
            js.velocity = [0.0] * len(names)
            fill_stamp(js.header.stamp, t[0])
            pub_js.publish(js)
            if imu:
                m = Imu()
                fill_stamp(m.header.stamp, t[0])
                m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z = quat
                m.linear_acceleration.z = 9.81
                pub_imu.publish(m)
            tn.spin_for(0.003)

        deadline = time.monotonic() + 60  # best effort: sent until the node's reader has matched and estimates
        while len(odom) < 40 and time.monotonic() < deadline:
            send()
        assert len(odom) >= 40, "no estimates of good samples"
        last_good = t[0]  # every sample after this stamp is bad: no estimate may carry a later stamp
        for _ in range(20):
            send(quat=(math.nan, 0.0, 0.0, 0.0))
        for _ in range(20):
            send(quat=(0.5, 0.0, 0.0, 0.0))
        for _ in range(20):
            send(names=robot.JOINT_NAMES[:-1])
        # each kind of refusal is said (once a second: the NaN and the 0.5 norm are one kind)
        tn.spin_until(
            lambda: all(w in node.output() for w in ("not a unit quaternion (norm nan)", "12 joint names")),
            30,
            "the refusals",
        )
        assert max(stamp_ns(m.header.stamp) for m in odom) <= last_good, "an estimate from a bad sample"
        for _ in range(10):
            send(imu=False)  # no IMU for a while
        deadline = time.monotonic() + 30
        while "no joint_states + imu/data pair" not in node.output() and time.monotonic() < deadline:
            send(imu=False)
        assert "no joint_states + imu/data pair" in node.output()
        assert max(stamp_ns(m.header.stamp) for m in odom) <= last_good, "an estimate without an IMU sample"
        assert node.popen.poll() is None
    finally:
        code = node.stop()
        tn.close()
    assert code == 0 and "Traceback" not in node.output(), node.output()


def test_a_urdf_that_does_not_match_is_one_line(tmp_path):
    import subprocess

    from efgcl_testing.ros_harness import executable

    other = tmp_path / "other.urdf"
    other.write_text(robot.urdf_path().read_text().replace('name="waist_joint"', 'name="spine_joint"'))
    done = subprocess.run(
        [executable("efgcl_estimator", "state_estimator"), "--ros-args", "-p", f"urdf_file:={other}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "spine_joint" in lines[0] and topics.ODOM, done.stderr


def test_a_pause_of_the_wall_clock_is_no_gap_in_the_sensors(tmp_path):
    """A lockstep graph pauses for its slowest node; stamps that go on one sample period apart after 0.5 s of wall
    clock are one motion (a reset on the wall clock once lost a Backflip's 2 pi mid-run). The pause is said."""
    from geometry_msgs.msg import Vector3Stamped

    domain = next_domain()
    node = Proc("efgcl_estimator", "state_estimator", domain, {"publish_tf": False}, tmp_path)
    tn = RosTestNode(domain)
    rotation = {}
    try:
        tn.node.create_subscription(
            Vector3Stamped,
            "/" + topics.ESTIMATE_ROTATION,
            lambda m: rotation.__setitem__(stamp_ns(m.header.stamp), m.vector.z),
            1000,
        )
        pub_js = tn.node.create_publisher(JointState, "/joint_states", 1000)
        pub_imu = tn.node.create_publisher(Imu, "/imu/data", 1000)
        tn.spin_until(lambda: tn.node.count_subscribers("/imu/data") > 0, 60, "the estimator")
        tn.spin_until(lambda: tn.node.count_publishers("/" + topics.ESTIMATE_ROTATION) > 0, 60, "its rotation")
        t = [1_000_000_000]

        def send():  # turning at 1 rad/s about z (the gyro's rate is what the rotation integrates)
            t[0] += 2_000_000
            js = JointState(name=list(robot.JOINT_NAMES), position=robot.DEFAULT_POSE.tolist())
            js.velocity = [0.0] * robot.NUM_JOINTS
            fill_stamp(js.header.stamp, t[0])
            m = Imu()
            fill_stamp(m.header.stamp, t[0])
            m.orientation.w = 1.0
            m.angular_velocity.z = 1.0
            m.linear_acceleration.z = 9.81
            pub_js.publish(js)
            pub_imu.publish(m)
            tn.spin_for(0.003)

        deadline = time.monotonic() + 60  # until the node's readers have matched and it estimates
        while len(rotation) < 10 and time.monotonic() < deadline:
            send()
        first = min(rotation)
        for _ in range(50):
            send()
        tn.spin_until(lambda: max(rotation) == t[0], 30, "the estimates before the pause")
        tn.spin_until(lambda: "(wall clock)" in node.output(), 30, "the pause said")
        for _ in range(50):
            send()
        tn.spin_until(lambda: max(rotation) == t[0], 30, "the estimates after the pause")
    finally:
        node.stop()
        tn.close()
    # one motion: the rotation accumulated from the first estimate to the last, at 1 rad/s of stamp time
    assert rotation[t[0]] - rotation[first] == pytest.approx((t[0] - first) * 1e-9, abs=1e-3)


def test_estimates_wait_for_the_named_recorder_and_reach_it_from_the_first(tmp_path):
    """wait_for_recorder: a recorder that subscribes after the motion started still gets every estimate from the
    first one on (DDS gives a volatile reader nothing a writer sent before it matched it), and a reader that was
    there all along gets none of them before."""
    from diagnostic_msgs.msg import DiagnosticArray
    from efgcl_estimator.estimator_node import TYPES

    domain = next_domain()
    params = {"publish_tf": False, "sensor_reliable": True, "wait_for_recorder": True, "recorder_node": "late_recorder"}
    node = Proc("efgcl_estimator", "state_estimator", domain, params, tmp_path)
    tn = RosTestNode(domain)
    early, late, diagnostics = [], {name: [] for name in TYPES}, {}
    try:
        tn.node.create_subscription(Odometry, "/odom", lambda m: early.append(stamp_ns(m.header.stamp)), 1000)

        def on_diagnostics(msg):
            for status in msg.status:
                if status.name == "state_estimator":
                    diagnostics.update({kv.key: kv.value for kv in status.values})

        tn.node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
        pub_js = tn.node.create_publisher(JointState, "/joint_states", 1000)  # reliable, as a lockstep driver
        pub_imu = tn.node.create_publisher(Imu, "/imu/data", 1000)
        tn.wait_for_readers([pub_js, pub_imu], 60, "the estimator's sensor readers")
        tn.spin_until(lambda: tn.node.count_publishers("/odom") > 0, 60, "the estimator's odom")
        for k in range(50):  # standing still, one pair every 2 ms of sensor time
            stamp = 1_000_000_000 + 2_000_000 * k
            js = JointState(name=list(robot.JOINT_NAMES), position=robot.DEFAULT_POSE.tolist())
            js.velocity = [0.0] * robot.NUM_JOINTS
            fill_stamp(js.header.stamp, stamp)
            m = Imu()
            fill_stamp(m.header.stamp, stamp)
            m.orientation.w = 1.0
            m.linear_acceleration.z = 9.81
            pub_js.publish(js)
            pub_imu.publish(m)
        # every pair estimated and every estimate's four messages held (its diagnostics say so)
        tn.spin_until(
            lambda: int(diagnostics.get("estimates", 0)) >= 40
            and int(diagnostics["held_for_recorder"]) == len(TYPES) * int(diagnostics["estimates"]),
            60,
            "the estimates, held",
        )
        estimated = int(diagnostics["estimates"])
        assert early == [], "an estimate was sent before the named recorder read them"
        recorder = rclpy.create_node("late_recorder", context=tn.context)
        qos = topics.qos_profile(topics.DEFAULT_QOS, depth=1000)
        for name, kind in TYPES.items():
            recorder.create_subscription(
                kind, "/" + name, lambda m, name=name: late[name].append(stamp_ns(m.header.stamp)), qos
            )
        tn.executor.add_node(recorder)
        tn.spin_until(lambda: all(len(s) == estimated for s in late.values()), 60, "the held estimates at the recorder")
        tn.spin_until(lambda: len(early) == estimated, 60, "the held estimates at the other reader")
        assert "estimates held for the recorder: 'late_recorder' reads the estimates after" in node.output()
    finally:
        node.stop()
        tn.close()
    assert all(s == early for s in late.values())  # the same estimates, in the order made
    assert early == sorted(early) and early[-1] == 1_000_000_000 + 2_000_000 * 49
    assert "Traceback" not in node.output()
