"""ROS 2 node shell of a simulated KLEIYN driver behind the driver topic contract (docs/driver_contract.md);
the physics is an engine (efgcl_driver_shell.engine.Engine): MuJoCo in efgcl_sim_bridge, PyBullet in
efgcl_bullet_driver. Each of those packages' executable is this node with its engine:

    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p real_time_factor:=1.0
    ros2 run efgcl_bullet_driver bullet_driver --ros-args -p lockstep:=true -p pd_rate_hz:=500.0

Either engine's node is named ``driver`` (efgcl_interface.command.DEFAULT_DRIVER_NODE), as a robot's own driver
may be; a parameter file keyed by a former name (FORMER_DRIVER_NODES: ``sim_bridge``, ``bullet_driver``) still
applies, with a note.

Publishes joint_states and imu/data (sensor-data QoS, publish_rate Hz), /clock,
sim/ground_truth, sim/com and sim/rotation (the base's rotation so far, integrated at the physics rate);
subscribes joint_commands; serves sim/reset. For
viewers (Foxglove, RViz) it publishes robot_description (the URDF, latched),
/tf_static (the fixed feet and IMU frames, and world -> odom; latched) and /tf (world -> trunk_front,
unless publish_base_tf is false, and every moving joint's parent -> child link, from the simulated link poses,
stamped and sent with the first ground-truth sample of each tf_rate period, 50 Hz: a viewer's rate). All names are relative to the
node's namespace except /clock, /tf and /tf_static (global, as tf2_ros has them;
sim.launch.xml remaps them into a robot's namespace). A real-robot driver
that honours the same contract replaces it unchanged.

The PD loop runs at pd_rate_hz (default: every physics step), a whole fraction of physics_rate; between
its ticks the torque is held. The read-only parameter supported_gaps lists the gap terms the engine
models; a term it lacks is refused at start and when set (one line), never ignored.

Two ways to run the clock:
- paced (default): physics follows the wall clock times real_time_factor (<= 0:
  as fast as it goes); commands apply whenever they arrive, so a run depends on
  the machine's timing, like a real robot.
- lockstep: at every control tick (control_rate) the driver publishes the
  sensors and /clock, then waits until the command for that tick has arrived
  (header stamp == the tick's time; commands stamped otherwise are ignored)
  before it steps one control period. The command latency still applies, in
  simulated time. A command missing after lockstep_deadline wall seconds is a
  counted, logged miss (the last command is held). The policy's inputs
  (joint_states, imu/data) and /clock are published once a tick, at the tick,
  and reliably (a reliable publisher also serves best-effort subscribers), so no
  tick is lost on the way; sim/ground_truth and sim/com come at
  ground_truth_rate (100 Hz), sent while the policy computes. The first tick is published once a node that
  publishes joint_commands subscribes to the sensors; after start and after each
  reset the driver waits for the first command without a deadline. Same
  student, gap and seed: the same run, whatever the machine's load.

Reality-gap parameters and the noise seed can be changed while running; they
take effect at the next sim/reset (the model is rebuilt with them).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from efgcl_interface import topics
from efgcl_interface.actuator import pd_decimation
from efgcl_interface.cdr import ODOMETRY_FIELDS, CdrTemplate, header_stamp_ns, transform_fields, vector_fields
from efgcl_interface.command import (
    COMMANDER_PARAMETER,
    DEFAULT_DRIVER_NODE,
    FORMER_DRIVER_NODES,
    RECORDER_NODE_PARAMETER,
    RECORDER_WAIT_S,
    SUPPORTED_GAPS_PARAMETER,
    WAIT_FOR_RECORDER_PARAMETER,
    CommanderFilter,
    CommandGate,
    qualified_node_name,
)
from efgcl_interface.gains import PD_RATE_PARAMETER
from efgcl_interface.gaps import GAPS, GapError, check_gap_value, check_seed, is_nominal
from efgcl_interface.intake import intake_node, take_one
from efgcl_interface.joints import JointOrder
from efgcl_interface.node_main import ros_argument_values, run_node
from efgcl_interface.node_params import DRIVER_NODE
from efgcl_interface.tf import stamp_all, tf_message
from efgcl_interface.throttle import KindThrottle
from efgcl_interface.timebase import fill_stamp, ns_to_seconds, period_ns, stamp_ns
from kleiyn_description import kinematics, robot

from . import publisher_identity
from .engine import Engine, RealityGap

RECORDER_PARAMETERS = (WAIT_FOR_RECORDER_PARAMETER, RECORDER_NODE_PARAMETER)  # settable while running
NOT_SENT = 2**63 - 1  # tick_sent_ns while the tick's sensors are not out: no command answers them yet
# reliable publisher history in lockstep, for a lagging recorder: 8 s of the 500 Hz sensors, 40 s of the 100 Hz
# ground truth in simulated time (Fast DDS caps a writer at 5000 samples)
LOCKSTEP_DEPTH = 4000
# joint_commands queued for the driver: 400 ms of a 500 Hz stream of another node's, through which the
# commander's keep their place while this process is starved (20, 40 ms of it, lost them on a loaded machine:
# conformance saw the robot time out into damping); the executor takes all queued at each wake-up
# (publisher_identity.DRAIN_LIMIT), so the depth adds no delay
COMMAND_READER_DEPTH = 200
UNIDENTIFIED_WAIT_S = 1.0  # wall s a command waits for the ROS graph to name its publisher


def joint_state_values(sim: Engine, order, rng=None) -> np.ndarray:
    """The joint state's numbers in the driver's joint_names order: positions, velocities, efforts (rad, rad/s,
    Nm), as DriverMessages' JointState holds them."""
    q, dq, tau = sim.joint_state(rng)
    return np.concatenate([q[order], dq[order], tau[order]])


def imu_values(sim: Engine, rng=None) -> np.ndarray:
    """REP 145: orientation of the IMU frame in the world (ENU, w-x-y-z), rates and specific force in the IMU
    frame, as DriverMessages' Imu holds them."""
    return np.concatenate(sim.imu(rng))


def static_transforms() -> TFMessage:
    """/tf_static: the URDF's fixed joints (feet, IMU), as robot_state_publisher sends them, and world -> odom,
    identity: the estimator's odom starts where the simulated robot starts (x, y 0 at the base, z 0 on the
    ground), so a viewer's fixed frame odom holds both the estimate and the ground truth."""
    odom = (topics.WORLD_FRAME, topics.ODOM_FRAME, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
    return tf_message(list(kinematics.fixed_transforms()) + [odom])


class DriverMessages:
    """The driver's sensor, clock and ground-truth messages, serialised once (efgcl_interface.cdr) and refilled
    with each sample's numbers: publishing bytes, not message objects, is what makes the driver's share of a
    lockstep tick cheap (results/benchmarks.md, issue 36). ``frames``: the TF it sends (link_transforms)."""

    def __init__(self, joint_names: Sequence[str], frame_imu: str, frames: Sequence):
        n = len(joint_names)
        self.js = CdrTemplate(
            JointState(name=list(joint_names), position=[0.0] * n, velocity=[0.0] * n, effort=[0.0] * n),
            ["position", "velocity", "effort"],
        )
        imu = Imu()
        imu.header.frame_id = frame_imu
        self.imu = CdrTemplate(
            imu,
            vector_fields("orientation", "wxyz")
            + vector_fields("angular_velocity")
            + vector_fields("linear_acceleration"),
        )
        self.clock = CdrTemplate(Clock(), [], stamps=("clock",))
        gt = Odometry()
        gt.header.frame_id, gt.child_frame_id = topics.WORLD_FRAME, robot.BASE_LINK
        self.gt = CdrTemplate(gt, ODOMETRY_FIELDS)
        com = PointStamped()
        com.header.frame_id = topics.WORLD_FRAME
        self.com = CdrTemplate(com, vector_fields("point"))
        rotation = Vector3Stamped()
        rotation.header.frame_id = robot.BASE_LINK
        self.rotation = CdrTemplate(rotation, vector_fields("vector"))
        k = range(len(frames))
        self.tf = CdrTemplate(
            tf_message(frames, frames_only=True),
            [f for i in k for f in transform_fields(f"transforms[{i}].transform")],
            stamps=[f"transforms[{i}].header.stamp" for i in k],
        )

    def sensors(self, sim: Engine, order, rng=None) -> Tuple[bytes, bytes, bytes]:
        """(joint_states, imu/data, clock) of the simulator's current state, one stamp (its time)."""
        t = sim.time_ns
        js = self.js.set(joint_state_values(sim, order, rng), t)  # the joints draw their noise before the IMU
        return js, self.imu.set(imu_values(sim, rng), t), self.clock.set(None, t)

    def truth(self, sim: Engine, frames=None) -> Tuple[bytes, bytes, bytes, Optional[bytes]]:
        """(ground truth, centre of mass, the rotation so far, TF of ``frames`` or None without them) of the
        current state, one stamp."""
        t = sim.time_ns
        pos, rot, lin, ang, com = sim.ground_truth()
        tf = None
        if frames is not None:
            tf = self.tf.set(np.concatenate([np.concatenate([xyz, q]) for _, _, xyz, q in frames]), t)
        return (
            self.gt.set(np.concatenate([pos, rot, lin, ang]), t),
            self.com.set(com, t),
            self.rotation.set(sim.base_rotation, t),
            tf,
        )


def unmodelled(engine: type, name: str, value) -> Optional[str]:
    """Why ``engine`` cannot take gap term ``name`` at ``value`` (None: it can): a term it does not model is
    refused, never ignored, unless it is at its nominal value (no gap to model)."""
    if name in engine.SUPPORTED_GAPS or is_nominal(name, value):
        return None
    return f"gap term {name}: {engine.NAME} does not model it"


class SimDriver(Node):
    def __init__(self, engine: type, node_name: str):
        super().__init__(node_name)
        self.engine = engine

        timeout, kp, kd = self._declare_parameters(engine)
        n = robot.NUM_JOINTS
        robot_order = JointOrder(robot.JOINT_NAMES)
        if robot_order.mismatch(self.joint_names) or len(kp) != n or len(kd) != n:
            raise ValueError(f"joint_names must be the robot's {n} joints and kp/kd {n} values each")
        self._check_periods()
        # the parameters are in joint_names order, the simulator in the robot's
        self.kp, self.kd = robot_order.from_named(self.joint_names, kp), robot_order.from_named(self.joint_names, kd)
        self.gate = CommandGate(timeout)
        self.catch_up_chunks = max(1, min(50, int(0.5 * timeout / ns_to_seconds(self.publish_ns))))
        self._build_sim()
        self._create_publishers()
        self._create_subscriptions()
        self._create_services()
        self._build_messages()
        # lockstep bookkeeping
        self.tick_satisfied = False
        self.await_first_command = True
        self.first_tick_pending = False  # lockstep: a reset's first tick waits for the recorder
        # lockstep: the system clock (ns, as DDS stamps a message's sending) when the current tick's sensors went
        # out. A command sent before that answers no sensors of this tick: after a reset, the old clock's tick at
        # 0 s carries the same stamp as the new one: an answer to it, still in flight, is no answer to the new one
        self.tick_sent_ns = NOT_SENT
        self.misses = 0
        self.ignored = 0  # lockstep: valid commands whose stamp was not the current tick's
        self._refusal_throttle = KindThrottle()
        self._rate_start = (time.monotonic(), 0.0)  # (wall, sim) at the last first command
        self._last_step_wall = None  # wall s when the last lockstep tick was stepped
        self.wall_start = time.monotonic()
        self.sim_start = self.sim.time
        self.get_logger().info(
            f"KLEIYN simulated driver ({engine.NAME}): physics {self.physics_rate:.0f} Hz, PD {self.pd_rate:.0f} Hz, "
            f"publish {self.publish_rate:.0f} Hz, "
            + (
                f"lockstep at {self.control_rate:.0f} Hz (deadline {self.lockstep_deadline} s wall)"
                if self.lockstep
                else f"real-time factor {self.real_time_factor}"
            )
            + f", command timeout {timeout} s, gap {self.sim.gap}"
        )

    def _declare_parameters(self, engine: type):
        """The node's parameters, each checked (one line and exit 2 before anything starts); (command timeout,
        kp, kd) as given, the rest as attributes."""
        # the parameters, declared from the driver's schema (efgcl_interface.node_params.DRIVER_NODE); the PD
        # rate defaults to the physics rate, and supported_gaps states this engine's terms
        self.physics_rate = DRIVER_NODE.declare_all(self, names=["physics_rate"])["physics_rate"]
        supported = sorted(engine.SUPPORTED_GAPS)
        v = DRIVER_NODE.declare_all(
            self,
            exclude=["physics_rate"],
            defaults={PD_RATE_PARAMETER: self.physics_rate, SUPPORTED_GAPS_PARAMETER: supported},
        )
        self.pd_rate = v[PD_RATE_PARAMETER]
        pd_decimation(1.0 / self.physics_rate, self.pd_rate)  # one line and exit 2 on a rate that does not divide
        for name in GAPS:
            check_gap_value(name, v[name])  # one line and exit 2 before anything starts
            refused = unmodelled(engine, name, v[name])
            if refused:
                raise ValueError(f"{refused} (supported: {', '.join(supported)})")
        self.publish_rate, self.real_time_factor = v["publish_rate"], v["real_time_factor"]
        self.lockstep, self.control_rate = bool(v["lockstep"]), v["control_rate"]
        self.sensors_between_ticks = bool(v["sensors_between_ticks"])
        self.ground_truth_rate, self.lockstep_deadline = v["ground_truth_rate"], float(v["lockstep_deadline"])
        self.tf_period_ns = period_ns(v["tf_rate"])
        self._tf_index = None  # the TF period of the last TF sampled (driver clock)
        self.joint_names, kp, kd = list(v["joint_names"]), list(v["kp"]), list(v["kd"])
        self.damping_kd = v["damping_kd"]
        commander = v[COMMANDER_PARAMETER]
        self.commanders = CommanderFilter(qualified_node_name(commander, self.get_namespace()) if commander else "")
        # lockstep: start only once the run's recorder reads every topic (a boolean, not a node name that may
        # be empty, so that a launch file switches the wait with the same argument that starts the recorder)
        self.wait_for_recorder = bool(v[WAIT_FOR_RECORDER_PARAMETER])
        self.recorder_node = v[RECORDER_NODE_PARAMETER]
        self.wait_for_estimator = bool(v["wait_for_estimator"])
        self.estimate_lag_ticks = int(v["estimate_lag_ticks"])
        self.estimated_ns = -1  # the newest odom stamp
        self.estimate_misses = 0  # ticks stepped without their estimate (after lockstep_deadline)
        self.publish_clock = v["publish_clock"]
        # one parent for the base frame: with a state estimator in the graph it places the base (odom -> base)
        self.publish_base_tf = v["publish_base_tf"]
        self.frame_imu = v["imu_frame"]
        self.seed = check_seed(v["seed"])
        return v["command_timeout"], kp, kd

    def _create_services(self) -> None:
        """sim/reset, diagnostics and the parameter callback."""
        self._graph_checked = -1e9
        self._unidentified = None  # (command, publisher GID, its send time, wall time) awaiting its publisher's name
        self.pub_diag = self.create_publisher(
            DiagnosticArray, topics.DIAGNOSTICS, topics.qos_profile(topics.DIAGNOSTICS_QOS)
        )
        self.create_timer(1.0, self.publish_diagnostics)
        self.create_service(
            Trigger, topics.SIM_RESET, self.on_reset, qos_profile=topics.qos_profile(topics.SERVICE_QOS)
        )
        self.add_on_set_parameters_callback(self.on_set_parameters)

    def _check_periods(self) -> None:
        """The rates as whole-nanosecond periods, each a multiple of the next faster one, or one line."""
        self.physics_ns = period_ns(self.physics_rate)
        self.publish_ns = period_ns(self.publish_rate)
        self.tick_ns = period_ns(self.control_rate)
        if self.publish_ns % self.physics_ns or self.tick_ns % self.publish_ns:
            raise ValueError(
                f"publish period {self.publish_ns} ns must be a multiple of the physics period "
                f"{self.physics_ns} ns and the control period {self.tick_ns} ns of the publish period"
            )
        self.steps_per_publish = self.publish_ns // self.physics_ns
        self.publishes_per_tick = self.tick_ns // self.publish_ns
        # lockstep: the ground truth at its own rate (100 Hz: apex within 0.1 mm and a flip's rotation within
        # 0.01 rad of 500 Hz on the shipped recordings, at a fifth of the messages a recorder must keep up with)
        truth_ns = period_ns(self.ground_truth_rate)
        if truth_ns % self.publish_ns or self.tick_ns % truth_ns:
            raise ValueError(
                f"ground_truth_rate {self.ground_truth_rate} Hz must divide publish_rate and be a "
                f"multiple of control_rate"
            )
        self.publishes_per_truth = truth_ns // self.publish_ns

    def _create_publishers(self) -> None:
        """Sensors, clock, ground truth, TF and the URDF; in lockstep every one reliable and deep."""
        if self.lockstep:
            sensor_qos = other_qos = topics.qos_profile(topics.DEFAULT_QOS, depth=LOCKSTEP_DEPTH)
        else:
            sensor_qos, other_qos = topics.qos_profile(topics.SENSOR_QOS), topics.qos_profile(topics.DEFAULT_QOS)
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, sensor_qos)
        self.pub_imu = self.create_publisher(Imu, topics.IMU, sensor_qos)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, other_qos)
        self.pub_gt = self.create_publisher(Odometry, topics.GROUND_TRUTH, other_qos)
        self.pub_com = self.create_publisher(PointStamped, topics.COM, other_qos)
        self.pub_rotation = self.create_publisher(Vector3Stamped, topics.ROTATION, other_qos)
        # what a viewer needs to show the robot: the URDF and static frames (latched), and the link poses
        latched = topics.qos_profile(topics.LATCHED_QOS)
        self.pub_tf = self.create_publisher(
            TFMessage, topics.TF, other_qos if self.lockstep else topics.qos_profile(topics.TF_QOS)
        )
        self.pub_tf_static = self.create_publisher(TFMessage, topics.TF_STATIC, latched)
        self.pub_description = self.create_publisher(String, topics.ROBOT_DESCRIPTION, latched)
        self.pub_description.publish(String(data=robot.urdf_path().read_text()))
        self.recorded_publishers = [
            self.pub_js,
            self.pub_imu,
            self.pub_clock,
            self.pub_gt,
            self.pub_com,
            self.pub_rotation,
            self.pub_tf,
            self.pub_tf_static,
            self.pub_description,
        ]
        self.tf_static = static_transforms()
        stamp_all(self.tf_static, self.sim.time_ns)
        self.pub_tf_static.publish(self.tf_static)

    def _create_subscriptions(self) -> None:
        # a reader's history is one queue for all writers: with keep-last-1, a 500 Hz stream from another node
        # displaced the commander's commands before they were taken (conformance: the robot timed out into
        # damping); COMMAND_READER_DEPTH keeps them through a flood of that rate (the last valid one from the
        # commander wins). Refused ones are only counted.
        self.sub_cmd = self.create_subscription(
            JointState,
            topics.JOINT_COMMANDS,
            self.on_command,
            topics.qos_profile(topics.COMMAND_QOS, depth=COMMAND_READER_DEPTH),
        )
        publisher_identity.take_with_publisher(self.sub_cmd)  # on_command gets each command's writer GID, send time
        self.sub_odom = self._estimate_intake = None
        if self.wait_for_estimator:
            # its stamp is all that is read: the estimate of which sample is done. The newest only (keep last 1),
            # as bytes, on a node of its own that the executor does not spin: the lockstep loop takes it when it
            # checks a tick, rather than being woken by each of 500 estimates a second
            self._estimate_intake = intake_node(self, "_estimate_intake")
            self.sub_odom = self._estimate_intake.create_subscription(
                Odometry, topics.ODOM, lambda _data: None, topics.qos_profile(topics.DEFAULT_QOS, depth=1), raw=True
            )

    def newest_estimate_ns(self) -> int:
        """The newest estimate's stamp (-1: none on this clock). One stamped after the driver's time is the old
        clock's (sent before a reset, taken after it) and does not count."""
        data = take_one(self.sub_odom)
        if data is not None:
            stamp = header_stamp_ns(data)
            if stamp <= self.sim.time_ns:
                self.estimated_ns = stamp
        return self.estimated_ns

    def destroy_node(self):
        if self._estimate_intake is not None:
            self._estimate_intake.destroy_node()
        return super().destroy_node()

    def _build_messages(self) -> None:
        self.publish_order = JointOrder(self.joint_names).taken_from(robot.JOINT_NAMES)
        self.messages = DriverMessages(self.joint_names, self.frame_imu, self.link_transforms())
        self.truth_buf: List[Tuple[bytes, ...]] = []  # a tick's ground-truth samples, serialised: sampled, then sent

    def _gap(self) -> RealityGap:
        values = {}
        for name in GAPS:
            v = self.get_parameter(name).value
            values[name] = tuple(float(x) for x in v) if hasattr(v, "__len__") else float(v)
        return RealityGap(**values)

    def _build_sim(self) -> None:
        self.seed = int(self.get_parameter("seed").value)
        self.sim = self.engine(
            ns_to_seconds(self.physics_ns), self._gap(), self.kp, self.kd, self.damping_kd, self.seed, self.pd_rate
        )

    def on_set_parameters(self, params):
        """Only the gap terms and the seed change while running, and only to values the contract accepts
        (checked here, so a bad value is refused with its reason instead of crashing the next reset)."""
        recorder = {}
        for prm in params:
            try:
                if prm.name == "seed":
                    check_seed(prm.value)
                elif prm.name in RECORDER_PARAMETERS:  # a campaign names each trial's recorder before its reset
                    recorder[prm.name] = prm.value
                elif prm.name in GAPS:
                    check_gap_value(prm.name, prm.value)
                    refused = unmodelled(self.engine, prm.name, prm.value)
                    if refused:
                        return SetParametersResult(successful=False, reason=refused)
                else:
                    return SetParametersResult(
                        successful=False,
                        reason=f"{prm.name} is read-only while running; only the reality-gap parameters, the "
                        f"seed (at the next sim/reset) and {', '.join(RECORDER_PARAMETERS)} can change",
                    )
            except GapError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        for name, value in recorder.items():
            setattr(self, name, value)
        return SetParametersResult(successful=True)

    # ---------------------------------------------------------------- loop
    def chunks_due(self) -> int:
        """Paced mode: how many publish periods to advance to catch the simulation up with the wall clock."""
        if self.real_time_factor <= 0:
            return 1
        target = self.sim_start + (time.monotonic() - self.wall_start) * self.real_time_factor
        chunks = int((target - self.sim.time) / ns_to_seconds(self.publish_ns))
        # after a stall, catch up gradually: at most half a command timeout of simulated time per tick
        return min(chunks, self.catch_up_chunks)

    def advance_one_publish_period(self) -> None:
        self.sim.step(self.steps_per_publish)
        self.check_command_timeout()
        self.publish_state()

    def check_command_timeout(self) -> None:
        if self.gate.check_timeout(self.sim.time):
            self.sim.set_damping()
            self.get_logger().warn(f"no valid {topics.JOINT_COMMANDS} for {self.gate.timeout_s} s: damping")

    def lockstep_cycle(self, executor, running) -> None:
        """Lockstep: wait for the command of the current tick (or the deadline), then step one control period."""
        if self.first_tick_pending:  # a start's or a reset's first tick, once the recorder (if waited for) matched
            wall0, named = time.monotonic(), self.recorder_node
            while running() and not self.recorder_present():
                executor.spin_once(timeout_sec=0.01)
                if self.recorder_node != named:  # named while held: its RECORDER_WAIT_S count from now
                    wall0, named = time.monotonic(), self.recorder_node
                # no recorder named: held until one is (a campaign between trials: the graph does not simulate
                # an aftermath nobody records while the campaign judges a trial and starts the next recorder)
                if named and time.monotonic() - wall0 > RECORDER_WAIT_S:
                    self.get_logger().warn(
                        f"lockstep: '{self.recorder_node}' not matched on every topic after {RECORDER_WAIT_S} s; "
                        "starting without it"
                    )
                    break
            self.first_tick_pending = False
            self.publish_state()
        self.tick_satisfied = False
        tick = self.sim.time_ns
        wall0 = time.monotonic()
        estimated_by = tick - self.estimate_lag_ticks * self.tick_ns  # the estimate needed before stepping
        while running() and not (
            self.tick_satisfied and (not self.wait_for_estimator or self.newest_estimate_ns() >= estimated_by)
        ):
            # commanded, the estimate awaited: it wakes nothing here, so it is looked for every 0.5 ms
            executor.spin_once(timeout_sec=0.0005 if self.tick_satisfied else 0.002)
            self.retry_unidentified()
            if self.sim.time_ns != tick or self.first_tick_pending:  # a reset: start over from its first tick
                return
            now = time.monotonic()
            # commanded, but not estimated (without an estimator in the lock, a first command that came after the
            # deadline, which it has not, was counted here as a tick without its estimate)
            if self.wait_for_estimator and self.tick_satisfied and now - wall0 > self.lockstep_deadline:
                self.estimate_misses += 1
                self.get_logger().warn(
                    f"lockstep: no {topics.ODOM} stamped {ns_to_seconds(max(0, estimated_by)):.3f} s within "
                    f"{self.lockstep_deadline} "
                    f"s (miss {self.estimate_misses}); stepping without it",
                    throttle_duration_sec=1.0,
                )
                break
            if not self.await_first_command and now - wall0 > self.lockstep_deadline:
                self.misses += 1
                self.get_logger().warn(
                    f"lockstep: no command for the tick at {ns_to_seconds(tick):.3f} s within "
                    f"{self.lockstep_deadline} s (miss {self.misses}); holding the last command",
                    throttle_duration_sec=1.0,
                )
                break
        if not running():
            return
        if self.await_first_command:
            self._rate_start = (time.monotonic(), self.sim.time)
        self.await_first_command = False
        # the ground truth is sampled at ground_truth_rate but sent after the tick's sensors, so this
        # process publishes it while the policy computes the next command
        self.truth_buf.clear()
        for k in range(self.publishes_per_tick):
            self.sim.step(self.steps_per_publish)
            self.check_command_timeout()
            if (k + 1) % self.publishes_per_truth == 0:
                self.truth_buf.append(self.sample_truth())
            if self.sensors_between_ticks and k + 1 < self.publishes_per_tick:
                js, imu, _ = self.sample_sensors(self.sim.between_rng)  # the tick's own sample draws as before
                self.pub_js.publish(js)
                self.pub_imu.publish(imu)
        self.publish_sensors(self.sample_sensors())
        for sample in self.truth_buf:
            self.publish_truth(sample)
        self._last_step_wall = time.monotonic()

    def controller_present(self) -> bool:
        """A node that publishes joint_commands and subscribes to both sensor topics (the policy, not a recorder)."""
        commanders = {
            (i.node_namespace, i.node_name)
            for i in self.get_publishers_info_by_topic(self.resolve_topic_name(topics.JOINT_COMMANDS))
        }
        for topic in (topics.JOINT_STATES, topics.IMU):
            readers = {
                (i.node_namespace, i.node_name)
                for i in self.get_subscriptions_info_by_topic(self.resolve_topic_name(topic))
            }
            commanders &= readers
        return bool(commanders)

    def recorder_present(self) -> bool:
        """The recorder reads every topic of a run, and this node's writers have matched every reader the
        graph shows (or wait_for_recorder is off). The graph can run ahead of the matching, and another
        node's view of it can run ahead of this node's: a campaign that saw its trial recorder and started the
        trial lost the recorder the first samples of /sim/com when the driver's writer matched it late."""
        if not self.wait_for_recorder:
            return True
        if not self.recorder_node or not topics.reads_all(self, self.recorder_node):
            return False
        return topics.writers_matched(self, self.recorded_publishers)

    def estimator_present(self) -> bool:
        """wait_for_estimator: the estimator reads the sensors (every reader the graph shows of them matched by
        this node's writers) and this node reads its odometry."""
        if not self.wait_for_estimator:
            return True
        return topics.writers_matched(self, (self.pub_js, self.pub_imu)) and self.sub_odom.get_publisher_count() > 0

    def wait_for_controller(self, executor, running) -> None:
        """Lockstep start: publish the first tick only once the policy can receive it (and the recorder, if
        one is named, records all of the run: at 5x real time a late subscription misses its start)."""
        self.get_logger().info(
            "lockstep: waiting for a node that publishes joint_commands and reads the sensors"
            + (f", and for '{self.recorder_node}' to subscribe" if self.wait_for_recorder else "")
        )
        while running() and not (self.controller_present() and self.recorder_present() and self.estimator_present()):
            executor.spin_once(timeout_sec=0.05)

    def publish_state(self) -> None:
        """Sample sensors and ground truth, then publish them."""
        sensors, truth = self.sample_sensors(), self.sample_truth()
        self.publish_sensors(sensors)
        self.publish_truth(truth)

    def sample_sensors(self, rng=None) -> Tuple[bytes, bytes, bytes]:
        """(joint_states, imu/data, clock) of the current state, serialised."""
        return self.messages.sensors(self.sim, self.publish_order, rng)

    def publish_sensors(self, sensors) -> None:
        js, imu, clock = sensors
        self.tick_sent_ns = time.time_ns()  # before the writes: a command answering them is sent after
        self.pub_js.publish(js)
        self.pub_imu.publish(imu)
        if self.publish_clock:
            self.pub_clock.publish(clock)

    def link_transforms(self):
        """The engine's transforms (world -> base first, then the moving joints'), less world -> base when
        the base's pose is the estimator's to publish."""
        frames = self.sim.link_transforms()
        return frames if self.publish_base_tf else frames[1:]

    def publish_truth(self, sample) -> None:
        gt, com, rotation, tf = sample
        self.pub_gt.publish(gt)
        self.pub_com.publish(com)
        self.pub_rotation.publish(rotation)
        if tf is not None:
            self.pub_tf.publish(tf)

    def sample_truth(self) -> Tuple[bytes, bytes, bytes, Optional[bytes]]:
        """Ground truth, centre of mass, the rotation so far, one stamp; and the TF tree of the true state with
        the first sample of each tf_rate period (driver clock; after a reset, again from its first)."""
        index = self.sim.time_ns // self.tf_period_ns
        frames = None
        if index != self._tf_index:
            frames, self._tf_index = self.link_transforms(), index
        return self.messages.truth(self.sim, frames)

    # ------------------------------------------------------------ callbacks
    def refresh_commanders(self) -> None:
        """The graph's publishers of joint_commands and their GIDs, for the commander filter."""
        infos = self.get_publishers_info_by_topic(self.resolve_topic_name(topics.JOINT_COMMANDS))
        self.commanders.update(
            (qualified_node_name(i.node_name, i.node_namespace), publisher_identity.gid_bytes(i.endpoint_gid))
            for i in infos
        )
        self._graph_checked = time.monotonic()

    def admit_commander(self, gid: bytes):
        """Whether this command's publisher is the one commander: True, False (refused, counted and logged), or
        None while the graph does not name its node yet (the command waits, see retry_unidentified)."""
        admitted, node = self.commanders.admit(gid)
        if admitted is None and time.monotonic() - self._graph_checked > 0.005:
            self.refresh_commanders()  # a publisher the graph had not named when last looked at
            admitted, node = self.commanders.admit(gid)
        if admitted is False:
            self._log_foreign(node)
        return admitted

    def retry_unidentified(self) -> None:
        """A command whose publisher the graph did not name yet (its node list arrives after its first data,
        and a lockstep tick's one command must not be lost to that): looked at again every few ms, applied once
        its node is the commander, refused once UNIDENTIFIED_WAIT_S wall seconds passed without a name."""
        if self._unidentified is None or time.monotonic() - self._graph_checked < 0.005:
            return
        msg, gid, sent_ns, since = self._unidentified
        self.refresh_commanders()
        admitted, node = self.commanders.admit(gid)
        if admitted is None and time.monotonic() - since < UNIDENTIFIED_WAIT_S:
            return
        self._unidentified = None
        if admitted:
            self.apply_command(msg, sent_ns)
        elif admitted is None:
            self.commanders.refuse_unidentified()
            self._log_refusal(
                "unidentified",
                f"refused {topics.JOINT_COMMANDS} ({self.commanders.refused_total} so far): its publisher is "
                f"not in the ROS graph after {UNIDENTIFIED_WAIT_S} s",
            )
        else:
            self._log_foreign(node)

    def _log_foreign(self, node: str) -> None:
        """A command of a node that is not the one commander, refused (counted by the filter)."""
        self._log_refusal(
            "commander" + node,
            f"refused {topics.JOINT_COMMANDS} ({self.commanders.refused_total} so far): "
            f"{self.commanders.why_refused(node)}; only {self.commanders.commander} commands the motors",
        )

    def _log_refusal(self, kind: str, text: str) -> None:
        # throttled per kind: every kind is reported, a bad stream cannot flood the log, and the texts
        # themselves are of bounded length
        if self._refusal_throttle.due(kind):
            self.get_logger().error(text)

    def publish_diagnostics(self) -> None:
        """The driver's command intake, once a second (wall): the commander, and what was refused."""
        self.refresh_commanders()  # a commander that left, or a second one that came, is seen within a second
        c = self.commanders
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if c.refused_total else DiagnosticStatus.OK,
            name=f"{self.get_name()}: command intake",
            message=f"commander {c.commander or '(any publisher)'}: {self.gate.accepted} accepted, "
            f"{self.gate.rejected} malformed, {c.refused_total} from others refused",
            hardware_id=robot.ROBOT_NAME,
        )
        status.values = [
            KeyValue(key="commander", value=c.commander),
            KeyValue(key="commands_accepted", value=str(self.gate.accepted)),
            KeyValue(key="commands_rejected", value=str(self.gate.rejected)),
            KeyValue(key="commands_refused", value=str(c.refused_total)),
            KeyValue(key="commands_unidentified", value=str(c.unidentified)),
        ] + [KeyValue(key=f"refused_from:{node}", value=str(n)) for node, n in sorted(c.refused.items())[:10]]
        arr = DiagnosticArray(status=[status])
        fill_stamp(arr.header.stamp, self.sim.time_ns)
        self.pub_diag.publish(arr)

    def on_command(self, msg: JointState, sender: publisher_identity.Sender) -> None:
        admitted = self.admit_commander(sender.gid)
        if admitted is None:
            self._unidentified = (msg, sender.gid, sender.sent_ns, time.monotonic())  # the newest waits for its name
        elif admitted:
            self.apply_command(msg, sender.sent_ns)

    def apply_command(self, msg: JointState, sent_ns: int) -> None:
        """A command of the commander: the contract's rules (CommandGate), then lockstep's rule: stamped with
        the current tick, sent after its sensors (``sent_ns``: the writer's source timestamp), the tick's first."""
        cmd, reason = self.gate.offer(self.sim.time, msg.name, msg.position, msg.velocity, msg.effort)
        if cmd is None:
            self._log_refusal(
                "".join(c for c in reason[:24] if c.isalpha()),
                f"rejected {topics.JOINT_COMMANDS} ({self.gate.rejected} so far): {reason}; "
                "holding the last valid command",
            )
            return
        if self.lockstep:
            stamp = stamp_ns(msg.header.stamp)
            early = sent_ns < self.tick_sent_ns
            if stamp != self.sim.time_ns or self.tick_satisfied or early:
                why = " (already commanded)" if self.tick_satisfied else " (sent before its sensors)" if early else ""
                self.get_logger().warn(
                    f"lockstep: ignored a command stamped {ns_to_seconds(stamp):.3f} s while at the tick "
                    f"{self.sim.time:.3f} s{why}",
                    throttle_duration_sec=1.0,
                )
                self.ignored += 1
                return
            self.tick_satisfied = True
        self.sim.command(cmd)

    def on_reset(self, request, response):
        self._build_sim()  # picks up changed reality-gap parameters
        self.estimated_ns = -1  # the estimate of the old clock does not count on the new one
        self.gate.reset()
        self.wall_start = time.monotonic()
        self.sim_start = self.sim.time
        self.await_first_command = True
        self.tick_satisfied = False
        self.tick_sent_ns = NOT_SENT
        if self.lockstep:
            # the loop publishes the first tick (once the recorder is matched, if one is waited for): one place,
            # once; a second sample of tick 0 drew the sensor noise once more and shifted the whole trial's draws
            self.first_tick_pending = True
        else:
            self.publish_state()
        response.success = True
        response.message = f"reset to the standing keyframe, motors damping; gap {self.sim.gap}"
        self.get_logger().info(response.message)
        return response


def spin_driver(node: SimDriver, executor, running) -> None:
    """Lockstep: one control period at a time, as the controller commands. Paced: the publish periods of
    simulated time that are due, with the callbacks that are ready (commands, services) taken between
    them: a timer callback that caught up 25 periods at a time took one command in five while PyBullet ran
    at 0.75x real time beside two CPU-bound processes, and the stream timed out (0.1 s without a command)."""
    if node.lockstep:
        node.wait_for_controller(executor, running)
        node.first_tick_pending = True  # the first tick's sensors (the loop sends them; a reset meanwhile too)
        while running():
            node.lockstep_cycle(executor, running)
        return
    period = 0.0 if node.real_time_factor <= 0 else 1.0 / node.publish_rate
    due = time.monotonic()
    while running():
        executor.spin_once(timeout_sec=max(0.0, min(due - time.monotonic(), 0.1)))
        node.retry_unidentified()
        if time.monotonic() < due:
            continue
        # one state message per publish period of simulated time, also while catching up (consumers on
        # /clock see the same 500 Hz stream whatever the wall clock did), and what arrived between them
        for _ in range(node.chunks_due()):
            node.advance_one_publish_period()
            executor.spin_once(timeout_sec=0.0)
        due = max(due + period, time.monotonic() - 0.1)  # after a long stall, no burst of ticks


def report_exit(node: SimDriver) -> None:
    if node.lockstep:
        # up to the last tick stepped: the wait for a command that never came (the policy stopped first) and the
        # shutdown are not the loop's speed
        wall0, sim0 = node._rate_start
        wall1 = node._last_step_wall if node._last_step_wall is not None else time.monotonic()
        rate = (node.sim.time - sim0) / max(wall1 - wall0, 1e-9)
        print(
            f"{node.get_name()}: lockstep ended at {node.sim.time:.3f} s simulated, {node.misses} missed ticks, "
            f"{node.estimate_misses} without their estimate, "
            f"{rate:.2f}x real time from the last start to the last tick; commands: {node.gate.accepted} accepted, "
            f"{node.gate.rejected} rejected, {node.ignored} ignored (stamped for another tick), "
            f"{node.commanders.refused_total} from others than {node.commanders.commander or 'any'} refused",
            flush=True,
        )


def node_name_in(args: Sequence[str], default: str) -> str:
    """The node's name as the command line's ROS arguments remap it (``-r __node:=NAME``), else ``default``."""
    name = default
    for _, rule in ros_argument_values(args, ("-r", "--remap")):
        lhs, sep, rhs = rule.partition(":=")
        if sep and lhs in ("__node", "__name"):
            name = rhs
    return name


def params_files_renamed(args: Sequence[str], node_name: str, folder: str) -> Tuple[List[str], List[str]]:
    """The command line with each ``--params-file`` that keys a section by the driver's former node name
    (FORMER_DRIVER_NODES: ``sim_bridge:``, ``/**/bullet_driver:``, ...) replaced by a copy in ``folder`` keyed by
    ``node_name``, so that the file still applies where rcl would silently skip it; and one note per file
    replaced. The order of the arguments, and so which value wins, is kept."""
    import yaml

    out, notes = list(args), []
    for i, arg in ros_argument_values(args, ("--params-file",)):
        try:
            data = yaml.safe_load(Path(arg).read_text())
        except (OSError, UnicodeDecodeError, yaml.YAMLError):
            continue  # rcl refuses it with its own line
        if not isinstance(data, dict):
            continue
        renamed, former = {}, []
        for key, section in data.items():
            head, _, last = str(key).rpartition("/")
            if last in FORMER_DRIVER_NODES and last != node_name:
                key = f"{head}/{node_name}" if head or str(key).startswith("/") else node_name
                if last not in former:
                    former.append(last)
            renamed[key] = section
        if former:
            copy = Path(folder) / f"{len(notes)}_{Path(arg).name}"
            copy.write_text(yaml.safe_dump(renamed, sort_keys=False))
            out[i] = str(copy)
            notes.append(
                f"{node_name}: {arg} names the driver by its former name {' and '.join(map(repr, former))}: read as "
                f"{node_name!r} (rename its key to drop this note)"
            )
    return out, notes


def run_driver(engine: type, package: str, executable: str, argv=None) -> int:
    """A package's executable: this shell with its engine, through the one node lifecycle (run_node), as the
    node DEFAULT_DRIVER_NODE whichever the engine. A parameter file keyed by the driver's former node name
    still applies (params_files_renamed)."""
    import sys
    import tempfile

    node_name = DEFAULT_DRIVER_NODE
    usage = f"usage: ros2 run {package} {executable} [--ros-args -p NAME:=VALUE ...]\n\n" + __doc__
    args = list(sys.argv if argv is None else argv)
    name = node_name_in(args, node_name)
    with tempfile.TemporaryDirectory(prefix="efgcl_driver_params_") as folder:
        args, notes = params_files_renamed(args, name, folder)
        for note in notes:
            print(note, file=sys.stderr, flush=True)
        return run_node(
            node_name,
            usage,
            lambda: SimDriver(engine, node_name),
            args,
            spin=spin_driver,
            on_exit=report_exit,
            executor_factory=publisher_identity.make_executor,
        )
