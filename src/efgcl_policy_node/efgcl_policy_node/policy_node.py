"""ROS 2 node: runs an exported student at its control rate (50 Hz) on the driver topics.

    ros2 run efgcl_policy_node policy_node --ros-args -p policy:=policies/jump_student.pt -p command:=0.25

Subscribes /joint_states, /imu/data; publishes /joint_commands, /policy/state
and /diagnostics; serves /policy/start (std_srvs/Trigger).

Operator safety: /policy/estop (std_srvs/Trigger), /estop (std_msgs/Bool, true)
or the gamepad's damp button latch ESTOP (damping) from any state, at the next
control tick; only /policy/reset (or the reset button) leaves it. With
`require_operator:=true` the node does not stand up or run without an operator
heartbeat younger than `operator_timeout` wall seconds (/operator/heartbeat,
std_msgs/Empty, or /joy with the deadman button held), and a heartbeat that
stops latches ESTOP. `config/nodes/joy_mapping.yaml` maps a gamepad (start,
reset, damp, deadman, command axis). Before it leaves
PASSIVE it reads the driver's `kp`/`kd` parameters and refuses to run if they
differ from the gains the policy was trained with. The policy may be a
TorchScript (.pt) or an ONNX (.onnx) student.

By default a 50 Hz timer ticks; each tick takes the sensor messages queued
since the last one (their subscriptions are on a helper node,
`policy_node_sensor_intake`, that the executor does not spin, so 1000 sensor
messages a second cost no callbacks) and judges them at their arrival time.

`tick_on_sensors:=true` runs each control step on the sensors instead of a
timer: at the first joint state + IMU pair stamped at or after each multiple
of the control period, with that stamp as the node's time. The node is then a
function of its input stream: replaying a recording's sensor topics into a
fresh node (with `start_at` set to the recorded policy start) reproduces the
recorded commands. A wall-clock watchdog still faults if the sensors stop.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Optional

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState, Joy
from std_msgs.msg import Bool, Empty, String
from std_srvs.srv import Trigger

from efgcl_interface import topics
from efgcl_interface.artifact import ArtifactError, load_artifact
from efgcl_interface.cdr import header_stamp_ns
from efgcl_interface.gains import (
    DRIVER_PARAMETERS,
    gain_layout_problem,
    gain_value_problem,
    gains_from_reply,
    pd_rate_problem,
    required_pd_rate,
)
from efgcl_interface.intake import drain_in_turn, intake_node
from efgcl_interface.node_main import checked_executor, run_node
from efgcl_interface.node_params import JOY_FUNCTIONS, POLICY_NODE
from efgcl_interface.throttle import KindThrottle
from efgcl_interface.timebase import NS_PER_S, fill_stamp, ns_to_seconds, seconds_to_ns, stamp_ns
from kleiyn_description import robot

from . import sensor_ticks
from .controller import CONTROLLER_PARAMETERS, Controller, ControllerConfig, State, imu_arrays, joint_state_arrays
from .realtime import GcPolicy, RealtimeSettings
from .realtime import apply as apply_realtime


def _unused(_msg) -> None:
    """The timer mode's sensor subscriptions are never spun: the tick takes their messages."""


class PolicyNode(Node):
    def __init__(self):
        super().__init__("policy_node")
        # the parameters, declared from the node's schema (efgcl_interface.node_params.POLICY_NODE); the student
        # first: the command's default and range are its
        path = POLICY_NODE.declare_all(self, names=["policy"])["policy"]
        try:
            self.artifact = load_artifact(path, robot.description())
        except ArtifactError as exc:
            self.get_logger().fatal(str(exc))
            raise
        iface = self.artifact.interface
        lo, hi = iface.command_range
        v = POLICY_NODE.declare_all(
            self,
            exclude=["policy"],
            defaults={"command": 0.5 * (lo + hi)},
            constraints={"command": f"{iface.command_name}, within the trained range [{lo}, {hi}]"},
        )
        command = float(v["command"])
        cfg = ControllerConfig(
            command=0.5 * (lo + hi) if command < 0 else command,
            **{name: v[name] for name in CONTROLLER_PARAMETERS if name != "command"},
        )
        self.controller = Controller(self.artifact, cfg)
        self.joy_map = {name: int(v[f"joy_{name}"]) for name, _ in JOY_FUNCTIONS}
        self._joy_last = None
        self._apply_realtime(v)
        self.driver_node = v["driver_node"]
        self.allow_unverified = v["allow_unverified_gains"]
        self.allow_slower_pd_loop = v["allow_slower_pd_loop"]
        self.executor_kind = checked_executor(v["executor"])
        self.tick_on_sensors = v["tick_on_sensors"]
        watchdog = float(v["sensor_watchdog_timeout"])
        self.watchdog_s = watchdog if watchdog > 0 else self.controller.stale_limit
        self.names = list(iface.joint_names)
        self._position_msg = JointState(name=self.names)
        self._damping_msg = JointState(name=self.names, velocity=[0.0] * len(self.names))
        self._subscribe_sensors(v["sensor_reliable"])
        self._create_interfaces()
        self._init_tick_scheduling(iface)
        self.commands_published = 0  # in /diagnostics: a soak run compares it with what was recorded
        self._latest_js_stamp_ns = self._run_start_driver_ns = None
        if self.tick_on_sensors:
            self.timer = self.create_timer(iface.control_dt, self.sensor_watchdog)
        else:
            self.timer = self.create_timer(iface.control_dt, self.timer_tick)
        self.create_timer(1.0, self.publish_diagnostics)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self._last_state = None
        self._posture_said = False
        self._throttle = KindThrottle()
        self.latency, self.compute, self.period = (deque(maxlen=1000) for _ in range(3))
        self._last_tick = None
        self._start_gain_check()
        self.get_logger().info(
            f"policy {path}: task {iface.task}, {iface.command_name} {cfg.command} (trained {lo}-{hi}), "
            f"{1 / iface.control_dt:.0f} Hz, history {iface.history_length}, auto_start {cfg.auto_start}"
        )

    def _subscribe_sensors(self, reliable: bool) -> None:
        # sensor-data QoS (best effort) with a deeper queue than its default 5: a starved process
        # must not lose the messages a sensor-synchronous tick is made of (1000 = 1 s per topic at 1 kHz)
        # sensor_reliable: a lockstep driver publishes reliably, and then no tick may be lost on the way
        spec = topics.DEFAULT_QOS if reliable else topics.SENSOR_QOS
        sensor_qos = topics.qos_profile(spec, depth=1000 if self.tick_on_sensors else 50)
        if self.tick_on_sensors:
            # the sensors drive the ticks: each wake-up takes every sensor message queued on both, in turn
            # (efgcl_interface.intake; a lockstep driver sends a control period's samples at once), as bytes: a
            # message's stamp is read from them, and only a tick's pair is decoded (nine in ten of a 500 Hz
            # driver's samples fall between two ticks)
            on_js, on_imu = self._sensor_bytes("js"), self._sensor_bytes("imu")
            self.sub_js = self.create_subscription(
                JointState, topics.JOINT_STATES, self._wake(on_js), sensor_qos, raw=True
            )
            self.sub_imu = self.create_subscription(Imu, topics.IMU, self._wake(on_imu), sensor_qos, raw=True)
            self._sensor_streams = ((self.sub_js, on_js), (self.sub_imu, on_imu))
        else:
            # timer mode: the tick takes the queued sensor messages itself, as a real-time loop polls the newest
            # state. Their subscriptions sit on a node the executor does not spin: a callback per message (1000/s
            # at 500 Hz) kept the executor busy and delayed the 50 Hz timer (period p99 24.5 ms in the soak).
            self._intake = intake_node(self, "_sensor_intake")
            self.sub_js = self._intake.create_subscription(JointState, topics.JOINT_STATES, _unused, sensor_qos)
            self.sub_imu = self._intake.create_subscription(Imu, topics.IMU, _unused, sensor_qos)

    def _create_interfaces(self) -> None:
        """Commands, state, diagnostics out; the operator's services, e-stop, heartbeat and gamepad in."""
        # the driver reads keep-last-1; the writer keeps 100 (2 s) so that a recorder that stalls loses none (with 10,
        # one command in 29,884 was lost in a 10-minute soak)
        self.pub_cmd = self.create_publisher(
            JointState, topics.JOINT_COMMANDS, topics.qos_profile(topics.COMMAND_QOS, depth=100)
        )
        self.pub_state = self.create_publisher(String, topics.POLICY_STATE, topics.qos_profile(topics.STATE_QOS))
        self.pub_diag = self.create_publisher(
            DiagnosticArray, topics.DIAGNOSTICS, topics.qos_profile(topics.DIAGNOSTICS_QOS)
        )
        service_qos = topics.qos_profile(topics.SERVICE_QOS)
        self.create_service(Trigger, topics.POLICY_START, self.on_start, qos_profile=service_qos)
        self.create_service(Trigger, topics.POLICY_RESET, self.on_reset, qos_profile=service_qos)
        self.create_service(Trigger, topics.POLICY_ESTOP, self.on_estop_service, qos_profile=service_qos)
        self.create_subscription(Bool, topics.ESTOP, self.on_estop_topic, topics.qos_profile(topics.DEFAULT_QOS))
        self.create_subscription(
            Empty,
            topics.OPERATOR_HEARTBEAT,
            lambda _m: self.controller.operator_heartbeat(time.monotonic()),
            topics.qos_profile(topics.SENSOR_QOS),
        )
        self.create_subscription(Joy, topics.JOY, self.on_joy, topics.qos_profile(topics.SENSOR_QOS))

    def _init_tick_scheduling(self, iface) -> None:
        # tick_on_sensors: ticks on the driver's sensor pairs; a driver-clock step beyond stale_limit + one
        # period between two ticks is a driver fault
        self.ticks = sensor_ticks.SensorTicks(
            seconds_to_ns(iface.control_dt), seconds_to_ns(self.controller.stale_limit + iface.control_dt)
        )
        # timer mode: each sensor topic's stamps as a driver's clock must behave (a bad sample is not used)
        self.stamp_checks = {t: sensor_ticks.StampCheck(NS_PER_S) for t in (topics.JOINT_STATES, topics.IMU)}
        self.negative_stamps = 0  # tick_on_sensors: sensor messages stamped before zero
        self._sensor_now = None  # in tick_on_sensors mode: the stamp (ns) of the sensor pair being processed
        self._pair_wall = 0.0
        self._timer_fired = 0.0  # timer mode: node time at which the tick's timer fired
        # DDS arrival stamps are wall time: the node's time only without use_sim_time (read-only here)
        self._arrival_is_node_time = not self.get_parameter("use_sim_time").value

    def _start_gain_check(self) -> None:
        """Ask the driver for its PD gains every 0.5 s until they are the student's (verify_gains)."""
        self.param_client = None
        self._gain_future = None
        if self.allow_unverified:
            self.get_logger().warn("allow_unverified_gains: the driver's PD gains are NOT checked against the policy's")
            self.controller.gains_verified = True
        else:
            self.param_client = AsyncParameterClient(self, self.driver_node)
            self.create_timer(0.5, self.verify_gains)

    def _apply_realtime(self, v) -> None:
        """The process's real-time settings (ros2_control's controller_manager has the same three), each
        reported in one line: granted, or refused by the OS."""
        rt = RealtimeSettings(
            thread_priority=int(v["thread_priority"]),
            cpu_affinity=[c for c in v["cpu_affinity"] if c >= 0],
            lock_memory=v["lock_memory"],
            gc_policy=v["gc_policy"],
        )
        for level, line in apply_realtime(rt):
            (self.get_logger().info if level == "info" else self.get_logger().warn)(line)
        self.gc = GcPolicy(rt.gc_policy)

    def destroy_node(self):
        if getattr(self, "_intake", None) is not None:
            self._intake.destroy_node()
        return super().destroy_node()

    def now_ns(self) -> int:
        if self.tick_on_sensors:  # the driver's time: the sensor stamp being (or last) processed
            if self._sensor_now is not None:
                return self._sensor_now
            if self.ticks.last_tick_stamp is not None:
                return self.ticks.last_tick_stamp
        return self.get_clock().now().nanoseconds

    def now(self) -> float:
        return ns_to_seconds(self.now_ns())

    def stamp(self) -> Time:
        return fill_stamp(Time(), self.now_ns())

    # ------------------------------------------------- sensor-synchronous ticks
    def _sensor_arrived(self, kind: str, msg, stamp: int) -> None:
        """Carry out what the tick scheduling (sensor_ticks.SensorTicks) decides for this message."""
        c = self.controller
        d = self.ticks.arrived(kind, msg, stamp, running=c.state != State.PASSIVE)
        if d is None:
            return
        self._pair_wall = time.perf_counter()  # the pair is complete: obs_to_command counts from here
        if d.action == sensor_ticks.RESTART:
            if not d.announced:
                self.get_logger().warn(
                    "the driver's clock restarted at 0 without /policy/reset (a driver reset alone): a fresh "
                    "episode from PASSIVE"
                )
            self._reset_state()  # whatever the node did on the old clock meanwhile is forgotten
            self._tick_on(d.js, d.imu, d.stamp)
        elif d.action == sensor_ticks.DAMP:
            self.pub_cmd.publish(self._command_message(None, d.stamp))
            self.commands_published += 1
        elif d.action == sensor_ticks.OLD_CLOCK:
            self._warn(
                "clock",
                f"ignored sensors stamped {d.stamp * 1e-9:.3f} s: the driver clock did not advance "
                f"past {d.last_stamp * 1e-9:.3f} s",
            )
        elif d.action == sensor_ticks.CLOCK_JUMP:
            if c.state != State.FAULT:
                c.fault(
                    c.t_state,
                    f"driver clock jumped forward by {d.jump_ns * 1e-9:.3f} s (sensors missing for "
                    f"longer than {self.ticks.max_clock_step_ns * 1e-9:.3f} s of driver time)",
                )
            self.on_tick()
        else:
            self._tick_on(d.js, d.imu, d.stamp)

    def _tick_on(self, js: bytes, imu: bytes, stamp: int) -> None:
        c = self.controller
        self.ticks.ticked(stamp)
        js, imu = deserialize_message(js, JointState), deserialize_message(imu, Imu)
        t = stamp * 1e-9
        for reason, topic in (
            (c.on_joint_state(*joint_state_arrays(js), t), topics.JOINT_STATES),
            (c.on_imu(*imu_arrays(imu), t), topics.IMU),
        ):
            if reason:
                self._warn(topic, f"ignored {topic}: {reason}")
        self._sensor_now = stamp
        try:
            self.on_tick()
        finally:
            self._sensor_now = None

    def sensor_watchdog(self) -> None:
        """tick_on_sensors: the watchdog watches control ticks, not arrivals; sensors that arrive but make
        no tick (stamps that went back, or never pair) are as bad as silence."""
        c = self.controller
        if c.state not in (State.PASSIVE, State.FAULT) and self.ticks.tick_overdue(self.watchdog_s):
            c.fault(
                c.t_state,
                f"no control tick for {self.watchdog_s:.3f} s of wall time (sensors stopped, "
                "or their stamps stopped advancing)",
            )
            self.on_tick()

    def _drain_sensors(self) -> None:
        """Timer mode: take every sensor message queued since the last tick and use the newest one that is
        valid, judged at its arrival time (so staleness and obs_to_command keep their meaning; the older
        ones are superseded). A stall of this node is then not mistaken for a silent driver either. Each
        message's stamp is checked in arrival order first: a bad one is never used."""
        for sub, callback, topic in (
            (self.sub_js, self.on_joint_state, topics.JOINT_STATES),
            (self.sub_imu, self.on_imu, topics.IMU),
        ):
            queued = []
            for _ in range(1000):
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                if self._stamp_ok(topic, taken[0]):
                    queued.append(taken)
            for msg, info in reversed(queued):  # newest first: stop at the first one taken
                arrived = info.get("received_timestamp") if self._arrival_is_node_time else None
                if callback(msg, arrived * 1e-9 if arrived else None) is None:
                    break

    def _stamp_ok(self, topic: str, msg) -> bool:
        """A sensor message's stamp as a driver clock must behave (sensor_ticks.StampCheck); a bad one is
        counted and named, and not used."""
        check = self.stamp_checks[topic]
        reason = check.check(stamp_ns(msg.header.stamp))
        if reason:
            self._warn("stamp" + topic, f"ignored {topic} ({check.rejected} so far): {reason}")
        return reason is None

    def _warn(self, key: str, text: str) -> None:
        if self._throttle.due(key):
            self.get_logger().warn(text)

    # ------------------------------------------------------------ gains
    def verify_gains(self) -> None:
        c = self.controller
        if c.gains_verified or c.state == State.FAULT:
            return
        if self._gain_future is None:
            if not self.param_client.services_are_ready():
                self._warn("gains", f"waiting for the driver node '{self.driver_node}' to verify its PD gains")
                return
            self._gain_future = self.param_client.get_parameters(list(DRIVER_PARAMETERS))
            return
        if not self._gain_future.done():
            return
        result = self._gain_future.result()
        self._gain_future = None
        iface = self.artifact.interface
        try:
            names, kp, kd, pd_rate = gains_from_reply(result.values)
            unreadable = gain_layout_problem(c.order, names, kp, kd)
        except Exception as exc:  # a driver answering with anything else must not kill the node
            unreadable = f"could not read them: {type(exc).__name__}: {exc}"
        if unreadable:
            problem = f"PD gains of driver '{self.driver_node}' not verified: {unreadable}"
        else:
            problem = gain_value_problem(c.order, names, kp, kd, iface.kp, iface.kd)
            needed, why = required_pd_rate(iface.conventions)
            rate_problem = pd_rate_problem(pd_rate, needed, why=why)
            if not problem and rate_problem:
                # measuring (a campaign on a simulated driver): a slower loop is run, but a rate that is no rate in
                # Hz (none stated, NaN, <= 0) is refused all the same
                if self.allow_slower_pd_loop and pd_rate_problem(pd_rate, 0.0) is None:
                    self.get_logger().warn(
                        f"allow_slower_pd_loop: {rate_problem}; run anyway, to measure it (a campaign on a simulated "
                        "driver)"
                    )
                    needed, why = pd_rate, "is measured at"
                else:
                    problem = f"PD loop of driver '{self.driver_node}' refused: {rate_problem}"
        if problem:
            c.fault(self.now(), problem)
            self.get_logger().error(c.reason)
            self.on_tick()
            return
        c.gains_verified = True
        self.get_logger().info(
            f"driver '{self.driver_node}' PD gains match the policy's; its PD loop runs at {pd_rate:g} Hz "
            f"(the policy {why} {needed:g} Hz)"
        )
        restarting = self.ticks.expect_clock_restart  # reset: the pair held is the old clock's, its answer stale
        if self.tick_on_sensors and self.ticks.latest_pair is not None and c.state == State.PASSIVE and not restarting:
            # a lockstep driver waits for this node's first command: tick again on the pair it sent
            self._tick_on(*self.ticks.latest_pair)

    # -------------------------------------------------------- callbacks
    def _wake(self, handle):
        """tick_on_sensors: the message the executor took, then every one queued on either sensor topic."""

        def callback(data: bytes) -> None:
            handle(data)
            drain_in_turn(self._sensor_streams)

        return callback

    def _sensor_bytes(self, kind: str):
        """tick_on_sensors: a sensor message as its bytes, judged by its stamp (decoded at a tick)."""
        topic = topics.JOINT_STATES if kind == "js" else topics.IMU

        def handle(data: bytes) -> None:
            stamp = header_stamp_ns(data)
            if self._stamp_before_zero(topic, stamp):
                return
            if kind == "js":
                self._latest_js_stamp_ns = stamp
            self._sensor_arrived(kind, data, stamp)

        return handle

    def on_joint_state(self, msg: JointState, arrived: Optional[float] = None) -> Optional[str]:
        """Returns why the message was rejected (None: taken)."""
        self._latest_js_stamp_ns = stamp_ns(msg.header.stamp)
        reason = self.controller.on_joint_state(*joint_state_arrays(msg), self.now() if arrived is None else arrived)
        if reason:
            self._warn("js", f"ignored /joint_states: {reason}")
        return reason

    def on_imu(self, msg: Imu, arrived: Optional[float] = None) -> Optional[str]:
        """Returns why the message was rejected (None: taken)."""
        reason = self.controller.on_imu(*imu_arrays(msg), self.now() if arrived is None else arrived)
        if reason:
            self._warn("imu", f"ignored /imu/data: {reason}")
        return reason

    def _stamp_before_zero(self, topic: str, stamp: int) -> bool:
        """tick_on_sensors: a stamp before the driver clock's zero can be no tick (the rest of a clock's
        misbehaviour is the tick scheduling's to judge); counted and named, and a stream of them makes no
        tick, which the watchdog faults."""
        if stamp >= 0:
            return False
        self.negative_stamps += 1
        self._warn(
            "negative" + topic,
            f"ignored {topic} ({self.negative_stamps} so far): stamped {stamp * 1e-9:.3f} s, before the driver "
            "clock's zero",
        )
        return True

    def on_set_parameters(self, params):
        """Runtime changes: `command` outside RUNNING, within the trained range; the rest is read-only."""
        from rcl_interfaces.msg import SetParametersResult

        c = self.controller
        for prm in params:
            if prm.name != "command":
                return SetParametersResult(successful=False, reason=f"{prm.name} cannot change at run time")
            lo, hi = self.artifact.interface.command_range
            value = prm.value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return SetParametersResult(successful=False, reason="command must be a number")
            if c.state == State.RUNNING:
                return SetParametersResult(successful=False, reason="the command cannot change while RUNNING")
            if not (lo - 1e-3 <= value <= hi + 1e-3):
                return SetParametersResult(
                    successful=False, reason=f"command {value} is outside the policy's trained range [{lo}, {hi}]"
                )
            c.cfg.command = float(min(max(value, lo), hi))
            self.get_logger().info(f"command set to {c.cfg.command} ({self.artifact.interface.command_name})")
        return SetParametersResult(successful=True)

    def _reset_state(self) -> None:
        """A fresh episode: new controller (the verified gains stay verified), no pending sensors."""
        verified, heartbeat = self.controller.gains_verified, self.controller.last_heartbeat
        self.controller = Controller(self.artifact, self.controller.cfg)
        self.controller.gains_verified, self.controller.last_heartbeat = verified, heartbeat
        self._last_state = None
        self._posture_said = False
        self._last_tick = None
        self._run_start_driver_ns = None
        self.ticks.drop_pending()

    def on_reset(self, request, response):
        """Back to PASSIVE (damping) with a fresh episode, forgetting the driver clock: between trials of a
        campaign, after the driver was reset. The verified gains stay verified."""
        self._reset_state()
        # tick_on_sensors: keep ticking on the old clock (damping) until the driver's reset restarts it
        self.ticks.expect_restart()
        self._last_state = State.PASSIVE
        self.pub_state.publish(String(data=State.PASSIVE.value))  # at once: a campaign waits for it
        response.success, response.message = True, "reset to PASSIVE"
        self.get_logger().info("reset to PASSIVE")
        return response

    def estop(self, source: str) -> None:
        """Latch ESTOP now: the next control tick (within one period) publishes damping."""
        was = self.controller.state
        self.controller.estop(self.now(), source)
        if was != State.ESTOP:
            self.get_logger().error(f"emergency stop ({source}) in {was.value}: damping until /policy/reset")

    def on_estop_service(self, request, response):
        self.estop("policy/estop service")
        response.success, response.message = True, "ESTOP: damping until /policy/reset"
        return response

    def on_estop_topic(self, msg: Bool) -> None:
        if msg.data:
            self.estop("estop topic")

    def on_joy(self, msg: Joy) -> None:
        """A gamepad: heartbeat (with the deadman held, if one is mapped), damp, reset, start, command axis.
        Buttons act on their press (a change to 1), so a held button acts once."""
        m, last = self.joy_map, self._joy_last

        def pressed(name):
            i = m[name]
            now_down = 0 <= i < len(msg.buttons) and msg.buttons[i] == 1
            was_down = last is not None and 0 <= i < len(last.buttons) and last.buttons[i] == 1
            return now_down and not was_down

        dead = m["deadman_button"]
        if dead < 0 or (dead < len(msg.buttons) and msg.buttons[dead] == 1):
            self.controller.operator_heartbeat(time.monotonic())
        if pressed("damp_button"):
            self.estop("gamepad damp button")
        elif pressed("reset_button"):
            self.on_reset(None, Trigger.Response())
        elif pressed("start_button"):
            ok, why = self.controller.start(self.now())
            if not ok:
                self.get_logger().warn(f"gamepad start: {why}")
        axis = m["command_axis"]
        if 0 <= axis < len(msg.axes) and self.controller.state != State.RUNNING:
            value = max(-1.0, min(1.0, float(msg.axes[axis])))
            if last is None or axis >= len(last.axes) or last.axes[axis] != msg.axes[axis]:
                lo, hi = self.artifact.interface.command_range
                self.controller.cfg.command = lo + 0.5 * (value + 1.0) * (hi - lo)
        self._joy_last = msg

    def on_start(self, request, response):
        ok, message = self.controller.start(self.now())
        response.success, response.message = ok, message
        return response

    def timer_tick(self) -> None:
        # the loop's period is the timer's: measured as it fires, before the sensors are taken
        self._timer_fired = self.now()
        self._drain_sensors()
        self.on_tick()

    def _command_message(self, position, stamp: int) -> JointState:
        """A joint_commands message: position targets, or damping (no positions, zero velocity targets).
        The two messages are built once and refilled: publish() serialises at once, so reuse is safe."""
        if position is None:
            msg = self._damping_msg
        else:
            msg = self._position_msg
            msg.position = position.tolist()
        fill_stamp(msg.header.stamp, stamp)
        return msg

    def on_tick(self) -> None:
        t_tick, wall0 = self.now(), time.perf_counter()
        stalls = self.controller.node_stalls
        cmd = self.controller.tick(t_tick, time.monotonic())
        if self.controller.node_stalls != stalls:
            self.get_logger().warn(
                f"this node did not run for {self.controller.last_stall:.3f} s: the stale-sensor "
                "check waits one tick for the sensors queued meanwhile",
                throttle_duration_sec=1.0,
            )
        # stamped in tick_on_sensors mode with the sensor time it was computed from
        msg = self._command_message(cmd.position, self.now_ns())
        if cmd.state != State.PASSIVE or self.controller.gains_verified:
            self.pub_cmd.publish(msg)
            self.commands_published += 1
        if cmd.state == State.RUNNING:  # timing of the policy loop, reported in /diagnostics
            done = time.perf_counter()
            self.compute.append(done - wall0)
            if self.tick_on_sensors:  # the sensor pair complete (its last message taken) -> command out
                self.latency.append(done - self._pair_wall)
            else:  # newest joint state's arrival -> command out: its age at the timer tick plus compute
                self.latency.append(self.now() - self.controller.t_js)
            fired = t_tick if self.tick_on_sensors else self._timer_fired
            if self._last_tick is not None:
                self.period.append(fired - self._last_tick)
            self._last_tick = fired
        if self.controller.posture_refused and not self._posture_said:
            self._posture_said = True  # once per reset: it stays down until the next one
            self.get_logger().warn(f"state PASSIVE: {self.controller.reason}")
            self.publish_diagnostics()
        if cmd.state != self._last_state:
            if cmd.state == State.READY:
                self.gc.warmed_up()  # stood up: the node's objects are all made
            self.gc.motion(cmd.state == State.RUNNING)
            if cmd.state == State.RUNNING:
                self._run_start_driver_ns = self._latest_js_stamp_ns
            self._last_state = cmd.state
            self.pub_state.publish(String(data=cmd.state.value))
            text = f"state {cmd.state.value}: {self.controller.reason} (node time {t_tick:.3f} s)"
            if cmd.state in (State.FAULT, State.ESTOP):  # rclpy wants one severity per call site
                self.get_logger().error(text)
            else:
                self.get_logger().info(text)
            self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        c = self.controller
        level = {State.FAULT: DiagnosticStatus.ERROR, State.PASSIVE: DiagnosticStatus.WARN}.get(
            c.state, DiagnosticStatus.OK
        )
        status = DiagnosticStatus(
            level=level, name="efgcl_policy_node", message=f"{c.state.value}: {c.reason}", hardware_id=robot.ROBOT_NAME
        )
        status.values = [
            KeyValue(key="state", value=c.state.value),
            KeyValue(key="reason", value=c.reason),
            KeyValue(key="gains_verified", value=str(c.gains_verified)),
            KeyValue(key="policy", value=self.artifact.path),
            KeyValue(key="commands_published", value=str(self.commands_published)),
        ]
        if c.run_start is not None:  # the policy start on this node's clock (the driver's with tick_on_sensors)
            status.values.append(KeyValue(key="run_start", value=f"{c.run_start:.6f}"))
        if self._run_start_driver_ns is not None:  # ... and on the driver's clock: the newest joint state's stamp
            status.values.append(KeyValue(key="run_start_driver_time", value=f"{self._run_start_driver_ns * 1e-9:.9f}"))
        for name, values in (
            ("obs_to_command_ms", self.latency),
            ("compute_ms", self.compute),
            ("period_ms", self.period),
        ):
            if values:
                v = np.asarray(values) * 1e3
                status.values += [
                    KeyValue(key=f"{name}_p50", value=f"{np.percentile(v, 50):.3f}"),
                    KeyValue(key=f"{name}_p99", value=f"{np.percentile(v, 99):.3f}"),
                    KeyValue(key=f"{name}_max", value=f"{v.max():.3f}"),
                    KeyValue(key=f"{name}_n", value=str(len(v))),
                ]
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.stamp()
        self.pub_diag.publish(arr)


def main(argv=None) -> int:
    usage = (
        "usage: ros2 run efgcl_policy_node policy_node [--ros-args -p policy:=FILE -p command:=VALUE ...]\n\n" + __doc__
    )
    import torch

    # one intra-op and one inter-op thread: beside a driver and a recorder on the same cores, two
    # threads turned a 0.02 ms forward pass into 10.8 ms (median)
    torch.set_num_threads(1)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:  # already set in this process
        pass
    return run_node(
        "policy_node",
        usage,
        PolicyNode,
        argv,
        build_errors=(ArtifactError, ValueError),
        on_exit=lambda node: print(f"policy_node: {node.commands_published} commands published", flush=True),
    )


if __name__ == "__main__":
    raise SystemExit(main())
