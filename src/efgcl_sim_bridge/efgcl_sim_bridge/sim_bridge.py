"""ROS 2 node: the MuJoCo KLEIYN behind the driver topic contract (docs/driver_contract.md).

    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p real_time_factor:=1.0

Publishes /joint_states and /imu/data (sensor-data QoS, publish_rate Hz),
/clock and /sim/ground_truth; subscribes /joint_commands; serves /sim/reset.
A real-robot driver that honours the same contract replaces it unchanged.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from kleiyn_description import robot

from .command_gate import CommandGate
from .simulator import RealityGap, Simulator

COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def to_time(t: float) -> Time:
    sec = int(t)
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def fill_joint_state(js: JointState, sim: Simulator, order, stamp) -> JointState:
    """The simulator's joint state in the driver's joint_names order (rad, rad/s, Nm)."""
    q, dq, tau = sim.joint_state()
    js.header.stamp = stamp
    js.position = q[order].tolist()
    js.velocity = dq[order].tolist()
    js.effort = tau[order].tolist()
    return js


def imu_message(sim: Simulator, stamp, frame: str) -> Imu:
    """REP 145: orientation of the IMU frame in the world (ENU), rates and specific force in the IMU frame."""
    quat, gyro, acc = sim.imu()
    imu = Imu()
    imu.header.stamp = stamp
    imu.header.frame_id = frame
    imu.orientation.w, imu.orientation.x, imu.orientation.y, imu.orientation.z = (float(v) for v in quat)
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (float(v) for v in gyro)
    imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = (float(v) for v in acc)
    return imu


class SimBridge(Node):
    def __init__(self):
        super().__init__("sim_bridge")
        p = self.declare_parameter
        self.physics_rate = p("physics_rate", 1000.0).value
        self.publish_rate = p("publish_rate", 500.0).value
        self.real_time_factor = p("real_time_factor", 1.0).value  # <= 0: as fast as possible
        timeout = p("command_timeout", 0.1).value
        self.joint_names = list(p("joint_names", list(robot.JOINT_NAMES)).value)
        kp = list(p("kp", robot.KP.tolist()).value)
        kd = list(p("kd", robot.KD.tolist()).value)
        damping_kd = p("damping_kd", 1.0).value
        gap = RealityGap(
            mass_scale=p("mass_scale", 1.0).value, friction_scale=p("friction_scale", 1.0).value,
            motor_strength=p("motor_strength", 1.0).value, command_latency_s=p("command_latency", 0.0).value,
            joint_pos_noise=p("joint_pos_noise", 0.0).value, joint_vel_noise=p("joint_vel_noise", 0.0).value,
            gyro_noise=p("gyro_noise", 0.0).value, gyro_bias=tuple(p("gyro_bias", [0.0, 0.0, 0.0]).value),
            accel_noise=p("accel_noise", 0.0).value,
        )
        self.publish_clock = p("publish_clock", True).value
        self.frame_imu = p("imu_frame", "imu_link").value
        seed = p("seed", 0).value
        if sorted(self.joint_names) != sorted(robot.JOINT_NAMES) or len(kp) != 13 or len(kd) != 13:
            raise ValueError("joint_names must be the robot's 13 joints and kp/kd 13 values each")
        order = [self.joint_names.index(n) for n in robot.JOINT_NAMES]  # parameters in joint_names order
        self.sim = Simulator(1.0 / self.physics_rate, gap, np.asarray(kp)[order], np.asarray(kd)[order], damping_kd, seed)
        self.gate = CommandGate(timeout)
        self.steps_per_publish = max(1, int(round(self.physics_rate / self.publish_rate)))
        self.pub_js = self.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
        self.pub_imu = self.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_gt = self.create_publisher(Odometry, "/sim/ground_truth", 10)
        self.pub_com = self.create_publisher(PointStamped, "/sim/com", 10)  # whole-robot centre of mass
        self.create_subscription(JointState, "/joint_commands", self.on_command, COMMAND_QOS)
        self.create_service(Trigger, "/sim/reset", self.on_reset)
        self.publish_order = np.array([robot.JOINT_NAMES.index(n) for n in self.joint_names])
        self.js = JointState(name=self.joint_names)
        self.wall_start = time.monotonic()
        self.sim_start = self.sim.time
        period = 0.0 if self.real_time_factor <= 0 else 1.0 / self.publish_rate
        self.timer = self.create_timer(period, self.tick)
        self._last_warn = {}
        self.get_logger().info(
            f"KLEIYN sim bridge: physics {self.physics_rate:.0f} Hz, publish {self.publish_rate:.0f} Hz, "
            f"real-time factor {self.real_time_factor}, command timeout {timeout} s, gap {gap}")

    # ---------------------------------------------------------------- loop
    def tick(self) -> None:
        if self.real_time_factor > 0:
            target = self.sim_start + (time.monotonic() - self.wall_start) * self.real_time_factor
            chunks = int((target - self.sim.time) / (self.sim.physics_dt * self.steps_per_publish))
            chunks = min(chunks, 50)  # after a stall, catch up gradually
        else:
            chunks = 1
        # one state message per publish period of simulated time, also while catching up:
        # consumers on /clock see the same 500 Hz stream whatever the wall clock did
        for _ in range(chunks):
            self.sim.step(self.steps_per_publish)
            if self.gate.check_timeout(self.sim.time):
                self.sim.set_damping()
                self.get_logger().warn(f"no valid /joint_commands for {self.gate.timeout_s} s: damping")
            self.publish_state()

    def publish_state(self) -> None:
        stamp = to_time(self.sim.time)
        self.pub_js.publish(fill_joint_state(self.js, self.sim, self.publish_order, stamp))
        self.pub_imu.publish(imu_message(self.sim, stamp, self.frame_imu))
        if self.publish_clock:
            self.pub_clock.publish(Clock(clock=stamp))
        pos, rot, lin, ang, com = self.sim.ground_truth()
        gt = Odometry()
        gt.header.stamp = stamp
        gt.header.frame_id = "world"
        gt.child_frame_id = robot.BASE_LINK
        gt.pose.pose.position.x, gt.pose.pose.position.y, gt.pose.pose.position.z = (float(v) for v in pos)
        o = gt.pose.pose.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in rot)
        gt.twist.twist.linear.x, gt.twist.twist.linear.y, gt.twist.twist.linear.z = (float(v) for v in lin)
        gt.twist.twist.angular.x, gt.twist.twist.angular.y, gt.twist.twist.angular.z = (float(v) for v in ang)
        self.pub_gt.publish(gt)
        c = PointStamped()
        c.header.stamp = stamp
        c.header.frame_id = "world"
        c.point.x, c.point.y, c.point.z = (float(v) for v in com)
        self.pub_com.publish(c)

    # ------------------------------------------------------------ callbacks
    def on_command(self, msg: JointState) -> None:
        cmd, reason = self.gate.offer(self.sim.time, msg.name, msg.position, msg.velocity, msg.effort)
        if cmd is None:
            now = time.monotonic()
            kind = " ".join(reason.split()[:2])  # throttled per kind: a bad stream must not flood the log
            if now - self._last_warn.get(kind, -1e9) > 1.0:
                self.get_logger().error(f"rejected /joint_commands ({self.gate.rejected} so far): {reason}; "
                                        "holding the last valid command")
                self._last_warn[kind] = now
            return
        self.sim.command(cmd)

    def on_reset(self, request, response):
        self.sim.reset()
        self.gate.last_valid_time = None
        self.wall_start = time.monotonic()
        self.sim_start = self.sim.time
        response.success = True
        response.message = "reset to the standing keyframe, motors damping"
        return response


def main(argv=None) -> int:
    args = sys.argv if argv is None else argv
    if "--help" in args or "-h" in args:
        print("usage: ros2 run efgcl_sim_bridge sim_bridge [--ros-args -p NAME:=VALUE ...]\n\n" + __doc__)
        return 0
    rclpy.init(args=args)
    node = SimBridge()
    try:
        rclpy.spin(node)  # single-threaded executor (rclpy 7.1.6's multi-threaded one stalls under load)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():  # a real failure, not a callback racing the SIGINT/SIGTERM shutdown
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
