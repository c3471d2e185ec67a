"""ROS 2 node: runs an exported student at its control rate (50 Hz) on the driver topics.

    ros2 run efgcl_policy_node policy_node --ros-args -p policy:=policies/jump_student.pt -p command:=0.25

Subscribes /joint_states, /imu/data; publishes /joint_commands, /policy/state
and /diagnostics; serves /policy/start (std_srvs/Trigger). Before it leaves
PASSIVE it reads the driver's `kp`/`kd` parameters and refuses to run if they
differ from the gains the policy was trained with.

`tick_on_sensors:=true` runs each control step on the sensors instead of a
timer: at the first joint state + IMU pair stamped at or after each multiple
of the control period, with that stamp as the node's time. The node is then a
function of its input stream: replaying a recording's sensor topics into a
fresh node (with `start_at` set to the recorded policy start) reproduces the
recorded commands. A wall-clock watchdog still faults if the sensors stop.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from kleiyn_description import robot

from .node_main import run_node
from .artifact import ArtifactError, load_artifact
from .controller import Controller, ControllerConfig, State, imu_arrays, joint_state_arrays
from .stamps import stamp_seconds

COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class PolicyNode(Node):
    def __init__(self):
        super().__init__("policy_node")
        p = self.declare_parameter
        path = p("policy", "policies/jump_student.pt").value
        try:
            self.artifact = load_artifact(path, robot.description())
        except ArtifactError as exc:
            self.get_logger().fatal(str(exc))
            raise
        iface = self.artifact.interface
        lo, hi = iface.command_range
        cfg = ControllerConfig(
            command=float(p("command", 0.5 * (lo + hi)).value),
            stand_up_duration=p("stand_up_duration", 2.0).value, ready_duration=p("ready_duration", 1.0).value,
            auto_start=p("auto_start", False).value, sensor_timeout_periods=p("sensor_timeout_periods", 2.0).value,
            start_at=float(p("start_at", -1.0).value),
            max_tilt=p("max_tilt", 0.8).value, max_tilt_running=p("max_tilt_running", 1.2).value,
        )
        self.controller = Controller(self.artifact, cfg)
        self.driver_node = p("driver_node", "sim_bridge").value
        self.allow_unverified = p("allow_unverified_gains", False).value
        self.names = list(iface.joint_names)
        self.tick_on_sensors = p("tick_on_sensors", False).value
        # sensor-data QoS (best effort) with a deeper queue than its default 5: a starved process
        # must not lose the messages a sensor-synchronous tick is made of (1000 = 1 s per topic at 1 kHz)
        sensor_qos = QoSProfile(depth=1000 if self.tick_on_sensors else 50,
                                reliability=qos_profile_sensor_data.reliability,
                                durability=qos_profile_sensor_data.durability)
        self.create_subscription(JointState, "/joint_states", self.on_joint_state, sensor_qos)
        self.create_subscription(Imu, "/imu/data", self.on_imu, sensor_qos)
        self.pub_cmd = self.create_publisher(JointState, "/joint_commands", COMMAND_QOS)
        self.pub_state = self.create_publisher(String, "/policy/state", STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(Trigger, "/policy/start", self.on_start)
        self._sensor_now = None  # in tick_on_sensors mode: the stamp of the sensor pair being processed
        self._last_sensor_stamp = None
        self._pending = {"js": {}, "imu": {}}  # sensor messages by stamp (us) awaiting their pair
        self._next_tick_index = None
        self._last_sensor_wall = None
        if self.tick_on_sensors:
            self.timer = self.create_timer(iface.control_dt, self.sensor_watchdog)
        else:
            self.timer = self.create_timer(iface.control_dt, self.on_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        self._last_state = None
        self._last_warn = {}
        self.latency, self.compute, self.period = (deque(maxlen=1000) for _ in range(3))
        self._last_tick = None
        self.param_client = None
        self._gain_future = None
        if self.allow_unverified:
            self.get_logger().warn("allow_unverified_gains: the driver's PD gains are NOT checked against the policy's")
            self.controller.gains_verified = True
        else:
            self.param_client = AsyncParameterClient(self, self.driver_node)
            self.create_timer(0.5, self.verify_gains)
        self.get_logger().info(
            f"policy {path}: task {iface.task}, {iface.command_name} {cfg.command} (trained {lo}-{hi}), "
            f"{1 / iface.control_dt:.0f} Hz, history {iface.history_length}, auto_start {cfg.auto_start}")

    def now(self) -> float:
        if self.tick_on_sensors:  # the driver's time: the sensor stamp being (or last) processed
            if self._sensor_now is not None:
                return self._sensor_now
            if self._last_sensor_stamp is not None:
                return self._last_sensor_stamp
        return self.get_clock().now().nanoseconds * 1e-9

    def stamp(self) -> Time:
        t = self.now()
        ns = int(round(t * 1e9))
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    # ------------------------------------------------- sensor-synchronous ticks
    def _sensor_arrived(self, kind: str, msg, stamp: float) -> None:
        """Pair joint states and IMU messages by stamp (topics may arrive out of order) and tick on
        the first complete pair at or after each multiple of the control period."""
        self._last_sensor_wall = time.monotonic()
        key = int(round(stamp * 1e6))  # microseconds: exact for stamps on a 1 kHz grid
        self._pending[kind][key] = msg
        if key not in self._pending["js" if kind == "imu" else "imu"]:
            return
        js, imu = self._pending["js"].pop(key), self._pending["imu"].pop(key)
        for buf in self._pending.values():  # anything older can no longer complete a newer tick
            for old in [k for k in buf if k < key]:
                del buf[old]
        dt = self.artifact.interface.control_dt
        k = int(math.floor(stamp / dt + 1e-6))  # ticks sit on multiples of the control period
        if self._next_tick_index is not None and k < self._next_tick_index:
            return
        self._next_tick_index = k + 1
        c = self.controller
        for reason, topic in ((c.on_joint_state(*joint_state_arrays(js), stamp), "/joint_states"),
                              (c.on_imu(*imu_arrays(imu), stamp), "/imu/data")):
            if reason:
                self._warn(topic, f"ignored {topic}: {reason}")
        self._sensor_now = self._last_sensor_stamp = stamp
        try:
            self.on_tick()
        finally:
            self._sensor_now = None

    def sensor_watchdog(self) -> None:
        c = self.controller
        limit = c.cfg.sensor_timeout_periods * c.period
        if c.state not in (State.PASSIVE, State.FAULT) and self._last_sensor_wall is not None \
                and time.monotonic() - self._last_sensor_wall > limit:
            c.fault(c.t_state, f"sensors stopped ({limit:.3f} s without a joint state + IMU pair)")
            self.on_tick()

    def _warn(self, key: str, text: str) -> None:
        t = self.now()
        if t - self._last_warn.get(key, -1e9) > 1.0:
            self.get_logger().warn(text)
            self._last_warn[key] = t

    # ------------------------------------------------------------ gains
    def verify_gains(self) -> None:
        c = self.controller
        if c.gains_verified or c.state == State.FAULT:
            return
        if self._gain_future is None:
            if not self.param_client.services_are_ready():
                self._warn("gains", f"waiting for the driver node '{self.driver_node}' to verify its PD gains")
                return
            self._gain_future = self.param_client.get_parameters(["joint_names", "kp", "kd"])
            return
        if not self._gain_future.done():
            return
        result = self._gain_future.result()
        self._gain_future = None
        try:
            names, kp, kd = (list(v.string_array_value) or list(v.double_array_value) for v in result.values)
            order = [names.index(n) for n in self.names]
            kp, kd = np.asarray(kp)[order], np.asarray(kd)[order]
        except (ValueError, AttributeError) as exc:
            c.fault(self.now(), f"could not read the driver's gains: {exc}")
            self.get_logger().error(c.reason)
            return
        iface = self.artifact.interface
        bad = [f"{n}: driver kp {a:g} kd {b:g} vs policy kp {x:g} kd {y:g}"
               for n, a, b, x, y in zip(self.names, kp, kd, iface.kp, iface.kd)
               if abs(a - x) > 1e-6 or abs(b - y) > 1e-6]
        if bad:
            c.fault(self.now(), "PD gain mismatch between driver and policy: " + "; ".join(bad))
            self.get_logger().error(c.reason)
        else:
            c.gains_verified = True
            self.get_logger().info(f"driver '{self.driver_node}' PD gains match the policy's")

    # -------------------------------------------------------- callbacks
    def on_joint_state(self, msg: JointState) -> None:
        if self.tick_on_sensors:
            self._sensor_arrived("js", msg, stamp_seconds(msg.header.stamp))
            return
        reason = self.controller.on_joint_state(*joint_state_arrays(msg), self.now())
        if reason:
            self._warn("js", f"ignored /joint_states: {reason}")

    def on_imu(self, msg: Imu) -> None:
        if self.tick_on_sensors:
            self._sensor_arrived("imu", msg, stamp_seconds(msg.header.stamp))
            return
        reason = self.controller.on_imu(*imu_arrays(msg), self.now())
        if reason:
            self._warn("imu", f"ignored /imu/data: {reason}")

    def on_start(self, request, response):
        ok, message = self.controller.start(self.now())
        response.success, response.message = ok, message
        return response

    def on_tick(self) -> None:
        t_tick, wall0 = self.now(), time.perf_counter()
        cmd = self.controller.tick(t_tick)
        msg = JointState()
        msg.header.stamp = self.stamp()  # in tick_on_sensors mode: the sensor time it was computed from
        msg.name = self.names
        if cmd.position is None:  # damping: no position targets, zero velocity targets
            msg.velocity = [0.0] * len(self.names)
        else:
            msg.position = cmd.position.tolist()
        if cmd.state != State.PASSIVE or self.controller.gains_verified:
            self.pub_cmd.publish(msg)
        if cmd.state == State.RUNNING:  # timing of the policy loop, reported in /diagnostics
            self.compute.append(time.perf_counter() - wall0)
            if not self.tick_on_sensors:
                self.latency.append(self.now() - self.controller.t_js)  # newest joint state used -> command out
            if self._last_tick is not None:
                self.period.append(t_tick - self._last_tick)
            self._last_tick = t_tick
        if cmd.state != self._last_state:
            self._last_state = cmd.state
            self.pub_state.publish(String(data=cmd.state.value))
            text = f"state {cmd.state.value}: {self.controller.reason} (node time {t_tick:.3f} s)"
            if cmd.state == State.FAULT:  # rclpy wants one severity per call site
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        c = self.controller
        level = {State.FAULT: DiagnosticStatus.ERROR, State.PASSIVE: DiagnosticStatus.WARN}.get(c.state, DiagnosticStatus.OK)
        status = DiagnosticStatus(level=level, name="efgcl_policy_node", message=f"{c.state.value}: {c.reason}",
                                  hardware_id=robot.ROBOT_NAME)
        status.values = [KeyValue(key="state", value=c.state.value), KeyValue(key="reason", value=c.reason),
                         KeyValue(key="gains_verified", value=str(c.gains_verified)),
                         KeyValue(key="policy", value=self.artifact.path)]
        if c.run_start is not None:  # the policy start on this node's clock (the driver's with tick_on_sensors)
            status.values.append(KeyValue(key="run_start", value=f"{c.run_start:.6f}"))
        for name, values in (("obs_to_command_ms", self.latency), ("compute_ms", self.compute),
                             ("period_ms", self.period)):
            if values:
                v = np.asarray(values) * 1e3
                status.values += [KeyValue(key=f"{name}_p50", value=f"{np.percentile(v, 50):.3f}"),
                                  KeyValue(key=f"{name}_p99", value=f"{np.percentile(v, 99):.3f}"),
                                  KeyValue(key=f"{name}_n", value=str(len(v)))]
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.stamp()
        self.pub_diag.publish(arr)


def main(argv=None) -> int:
    usage = ("usage: ros2 run efgcl_policy_node policy_node [--ros-args -p policy:=FILE -p command:=VALUE ...]\n\n"
             + __doc__)
    return run_node("policy_node", usage, PolicyNode, argv, build_errors=(ArtifactError, ValueError))

if __name__ == "__main__":
    raise SystemExit(main())
