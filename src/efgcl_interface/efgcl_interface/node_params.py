"""One parameter schema per node: each parameter's name, default, unit, range and description, once.

A node declares its parameters from its schema (``NodeSchema.declare_all``, through ``params.declare``, so
``ros2 param describe`` shows the same text), its config dataclass takes its defaults from it
(``efgcl_policy_node.controller.ControllerConfig``), and the shipped parameter files (config/nodes/*.yaml) and
docs/driver_contract.md's parameter tables are generated from it (``scripts/generate_params.py``; a test holds
them current). ros2_control's generate_parameter_library is the pattern, here as plain Python data: no build
step, and the contract stays ROS-free (rclpy is imported only when a node declares).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from kleiyn_description import robot

from . import topics
from .command import (
    COMMAND_TIMEOUT_S,
    COMMANDER_PARAMETER,
    DEFAULT_COMMANDER,
    DEFAULT_DRIVER_NODE,
    PHYSICS_RATE_HZ,
    RECORDER_NODE_PARAMETER,
    RECORDER_WAIT_S,
    SENSOR_RATE_HZ,
    SUPPORTED_GAPS_PARAMETER,
    WAIT_FOR_RECORDER_PARAMETER,
)
from .gains import PD_RATE_PARAMETER
from .gaps import GAP_TERMS, nominal

# Hz: any rate a parameter may name (a whole-nanosecond period each; 0 divided by zero, 1e-300 overflowed; the
# nodes check what must divide what)
RATE_RANGE = (1.0, 100_000.0)
# a node that takes every message of a sensor-rate stream: rclpy's EventsExecutor costs 13 us a message where the
# SingleThreadedExecutor costs 90 us (2026-12-24, 2-core VM, three raw readers of one stream), which was the
# largest share of a lockstep tick (results/benchmarks.md)
EVENTS_FOR_STREAMS = "rclpy executor: events (EventsExecutor) or single (SingleThreadedExecutor)"


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    unit: str = ""
    value_range: Optional[Tuple[float, float]] = None
    read_only: bool = True  # False: `ros2 param set` takes it while the node runs
    # False: not written to the shipped parameter file (the node's default comes from elsewhere at start: the
    # robot's gains, the engine's terms, another parameter), only documented
    in_file: bool = True
    default_text: str = ""  # the default as the docs say it, where the node computes it at start

    def describe(self) -> str:
        """The descriptor's text (``ros2 param describe``): the description with its unit."""
        return f"{self.description} ({self.unit})" if self.unit else self.description


class NodeSchema:
    """A node's parameters in declaration order."""

    def __init__(self, node: str, params: Iterable[Param], summary: str):
        self.node = node
        self.params: Dict[str, Param] = {}
        for p in params:
            if p.name in self.params:
                raise ValueError(f"{node}: parameter {p.name} is declared twice")
            self.params[p.name] = p
        self.summary = summary

    def __getitem__(self, name: str) -> Param:
        return self.params[name]

    def __iter__(self):
        return iter(self.params.values())

    def default(self, name: str) -> Any:
        return self.params[name].default

    def declare_all(
        self,
        node,
        defaults: Optional[Mapping[str, Any]] = None,
        constraints: Optional[Mapping[str, str]] = None,
        declare: Optional[Callable] = None,
        names: Optional[Iterable[str]] = None,
        exclude: Iterable[str] = (),
    ) -> Dict[str, Any]:
        """Declare the parameters ``names`` (default: all but ``exclude``) on ``node``, in the schema's order
        (``defaults``: the ones the node computes at start, by name; ``constraints``: additional_constraints
        text by name); their values by name. A bad override is one line (ValueError) naming the parameter and
        what it must be."""
        if declare is None:
            from .params import declare
        defaults, constraints = dict(defaults or {}), dict(constraints or {})
        chosen = set(self.params if names is None else names) - set(exclude)
        unknown = (set(defaults) | set(constraints) | chosen) - set(self.params)
        if unknown:
            raise KeyError(f"{self.node}: no parameter(s) {sorted(unknown)}")
        values = {}
        for p in self:
            if p.name not in chosen:
                continue
            values[p.name] = declare(
                node,
                p.name,
                defaults.get(p.name, p.default),
                p.describe(),
                read_only=p.read_only,
                value_range=p.value_range,
                constraints=constraints.get(p.name, ""),
            )
        return values

    # ------------------------------------------------------------- generated files
    def yaml_text(self, header: Sequence[str]) -> str:
        """The node's shipped parameter file: every parameter it reads from a file, at its default, with its
        description as a comment (ROS 2's ``--params-file`` layout, any namespace)."""
        lines = [f"# {h}" if h else "#" for h in header]
        lines += [f"/**/{self.node}:", "  ros__parameters:"]
        for p in self:
            if not p.in_file:
                continue
            entry = f"    {p.name}: {_yaml_value(p.default)}"
            lines.append(f"{entry:<36} # {' '.join(p.describe().split())}")
        return "\n".join(lines) + "\n"

    def markdown_table(self) -> str:
        rows = ["| parameter | default | range | settable | description |", "|---|---|---|---|---|"]
        for p in self:
            default = p.default_text or f"`{_yaml_value(p.default)}`"
            rng = f"[{p.value_range[0]:g}, {p.value_range[1]:g}]" if p.value_range else ""
            rows.append(
                f"| `{p.name}` | {default} | {rng} | {'' if p.read_only else 'yes'} | {_one_line(p.describe())} |"
            )
        return "\n".join(rows) + "\n"


def _yaml_value(value: Any) -> str:
    import json

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value) if (not value or value[0] in "[{*&!|>'\"%@`-?:#" or ": " in value) else value
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else str(value)


def _one_line(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


# ------------------------------------------------------------------ the policy node
# a gamepad (sensor_msgs/Joy): button and axis indices; -1 leaves a function unmapped
JOY_FUNCTIONS = (
    ("start_button", "start (READY -> RUNNING)"),
    ("reset_button", "reset (back to PASSIVE, leaves ESTOP)"),
    ("damp_button", "emergency stop (latched damping)"),
    ("deadman_button", "deadman: a Joy message is a heartbeat only while it is held (-1: any message)"),
    ("command_axis", "axis setting the command over the trained range outside RUNNING"),
)
EXECUTOR_KINDS = ("single", "events")
GC_POLICIES = ("default", "outside_motions")

POLICY_NODE = NodeSchema(
    "policy_node",
    [
        Param("policy", "policies/jump_student.pt", "the exported student (.pt with its metadata)"),
        Param(
            "command",
            -1.0,
            "the task command, in the student's command unit (below 0: the middle of the trained range); "
            "settable outside RUNNING",
            read_only=False,
            default_text="the middle of the student's trained range",
        ),
        Param("stand_up_duration", 2.0, "interpolation to the default pose", "s", (0.1, 30.0)),
        Param("ready_duration", 1.0, "in READY before auto_start fires", "s", (0.0, 60.0)),
        Param("auto_start", False, "start the motion ready_duration s after standing up"),
        Param("sensor_timeout_periods", 2.0, "sensors are stale after this many control periods", "", (1.0, 1000.0)),
        Param("start_at", -1.0, ">= 0: start RUNNING at the first tick at or after this time (replays)", "s"),
        Param("max_tilt", 0.8, "base tilt that faults outside RUNNING and HOLD", "rad", (0.0, 3.2)),
        Param(
            "max_tilt_running",
            -1.0,
            "tilt that faults in RUNNING (< 0: the student's task's limit, none for a flip; 0: off)",
            "rad",
            (-1.0, 3.2),
        ),
        Param(
            "max_tilt_hold",
            -1.0,
            "tilt that faults in HOLD (a landing stumble below it is held; < 0: the task's)",
            "rad",
            (-1.0, 3.2),
        ),
        Param("require_operator", False, "the deadman: no stand-up or motion without an operator heartbeat"),
        Param("operator_timeout", 0.5, "wall time after the last heartbeat before ESTOP", "s", (0.05, 10.0)),
        *(
            Param(f"joy_{name}", -1, f"Joy index of the {what} (-1: none)", "", (-1, 63))
            for name, what in JOY_FUNCTIONS
        ),
        # real-time settings of this process (ros2_control's controller_manager has the same three); the
        # defaults change nothing, robot.launch.xml turns them on
        Param("thread_priority", 0, "SCHED_FIFO priority of the control thread (0: off)", "", (0, 99)),
        Param("cpu_affinity", [-1], "CPUs this process may run on ([-1]: all)"),
        Param("lock_memory", False, "mlockall: no page faults in the control loop"),
        Param("gc_policy", "default", "default | outside_motions (frozen after warm-up, off while RUNNING)"),
        Param("driver_node", DEFAULT_DRIVER_NODE, "the driver node whose kp/kd/joint_names are verified"),
        Param("allow_unverified_gains", False, "skip the PD gain check (warns)"),
        # the one way to learn whether a student trained at 1 kHz also holds at 500 Hz: a campaign on the simulated
        # drivers runs it there (campaign --measure-pd-rate) and driver_requirements writes what it measured
        Param(
            "allow_slower_pd_loop",
            False,
            "a campaign measuring the PD rate a student needs (driver_requirements): a driver's PD loop slower than "
            "the student's is said, not refused; the gains are still checked. Never on a robot",
        ),
        Param(
            "executor",
            "single",
            "rclpy executor: single (SingleThreadedExecutor) or events (EventsExecutor; sim.launch.xml's lockstep "
            "graph, where the sensors drive the ticks)",
        ),
        Param("tick_on_sensors", False, "tick on the driver's sensor stamps instead of a timer"),
        Param(
            "sensor_watchdog_timeout",
            0.0,
            "tick_on_sensors: wall time without a control tick before FAULT (<= 0: sensor_timeout_periods "
            "control periods)",
            "s",
        ),
        Param("sensor_reliable", False, "subscribe the sensors reliably (a lockstep driver publishes so)"),
    ],
    "the 50 Hz control loop (efgcl_policy_node policy_node)",
)


# ------------------------------------------------------------------ the simulated driver
def _gap_param(term) -> Param:
    value = nominal(term)
    return Param(
        term.name,
        list(value) if term.size else value,
        f"reality gap: {term.description}, in [{term.low:g}, {term.high:g}] (changes apply at the next sim/reset)",
        term.unit,
        read_only=False,
    )


DRIVER_NODE = NodeSchema(
    DEFAULT_DRIVER_NODE,
    [
        Param("physics_rate", PHYSICS_RATE_HZ, "physics and the motor drivers' PD loop", "Hz", RATE_RANGE),
        # the driver contract's statement of the PD loop rate, checked by the policy node against the student's
        Param(
            PD_RATE_PARAMETER,
            PHYSICS_RATE_HZ,
            "the motor drivers' PD loop (a divisor of physics_rate)",
            "Hz",
            RATE_RANGE,
            in_file=False,
            default_text="physics_rate",
        ),
        Param("publish_rate", SENSOR_RATE_HZ, "joint_states/imu (paced) and the ground truth", "Hz", RATE_RANGE),
        Param("real_time_factor", 1.0, "paced mode: simulated s per wall s (<= 0: as fast as it goes)"),
        Param("lockstep", False, "step one control period per policy command (see the node doc)"),
        Param("control_rate", 1.0 / robot.CONTROL_DT, "the policy's ticks (lockstep)", "Hz", RATE_RANGE),
        Param(
            "sensors_between_ticks",
            False,
            "lockstep: publish joint_states and imu/data at every publish period, not only at the ticks (an "
            "estimator's rate, as a robot's driver sends them; the ticks' samples stay the same)",
        ),
        Param(
            "ground_truth_rate", 100.0, "lockstep: sim/ground_truth and sim/com (paced: publish_rate)", "Hz", RATE_RANGE
        ),
        Param(
            "tf_rate",
            topics.TF_RATE_HZ,
            "TF of the true state at most this often, on the driver's clock (a viewer's rate; sim/ground_truth "
            "keeps its own)",
            "Hz",
            RATE_RANGE,
        ),
        Param(
            "lockstep_deadline",
            1.0,
            "lockstep: wall time to wait for a tick's command before a counted miss",
            "s",
            (0.01, 60.0),
        ),  # fmt: skip
        Param(
            "command_timeout",
            COMMAND_TIMEOUT_S,
            "driver time without a valid command before damping",
            "s",
            (0.001, 10.0),
        ),
        Param(
            "joint_names",
            list(robot.JOINT_NAMES),
            "the joints' order of kp, kd and the topics",
            in_file=False,
            default_text="kleiyn_description's joint order",
        ),  # fmt: skip
        *(
            Param(
                name,
                [float(v) for v in values],
                f"PD {what} per joint, in joint_names order",
                unit,
                in_file=False,
                default_text="kleiyn_description's gains",
            )
            for name, values, what, unit in (
                ("kp", robot.KP, "stiffness", "Nm/rad"),
                ("kd", robot.KD, "damping", "Nm s/rad"),
            )
        ),
        Param("damping_kd", 1.0, "damping of the damping mode", "Nm s/rad"),
        Param(
            COMMANDER_PARAMETER,
            DEFAULT_COMMANDER,
            "the one node whose joint_commands drive the motors (relative: in this node's namespace; the rest "
            "is refused and counted; empty: any publisher, for bring-up only)",
        ),
        Param(
            SUPPORTED_GAPS_PARAMETER,
            [""],
            "the gap terms the engine models (read-only)",
            in_file=False,
            default_text="the engine's terms",
        ),  # fmt: skip
        *(_gap_param(t) for t in GAP_TERMS),
        Param(
            WAIT_FOR_RECORDER_PARAMETER,
            False,
            "lockstep: start (and start again after sim/reset) only once the node recorder_node reads every topic "
            "of a run",
            read_only=False,
        ),
        Param(
            RECORDER_NODE_PARAMETER,
            "mcap_recorder",
            f"the recorder that wait_for_recorder waits for (up to {RECORDER_WAIT_S:g} s after it is named); empty: "
            "the first tick is held until one is named",
            read_only=False,
        ),
        # lockstep: a state estimator in the graph is in the lock too. It is outside the policy's command loop,
        # and at 500 Hz of sensors it fell seconds of driver time behind a graph running ahead of real time
        Param(
            "wait_for_estimator",
            False,
            f"lockstep: step a tick only once {topics.ODOM} is stamped with the tick's sensors (the estimator "
            "has taken every sample up to them)",
        ),
        # 1: the estimator works on one tick while the driver steps the next (1.3x the graph's speed, measured)
        Param(
            "estimate_lag_ticks",
            1,
            "lockstep with wait_for_estimator: the estimate may trail the tick by this many control periods (0: "
            "it must reach the tick's sensors; more lets the estimator work on one tick while the driver steps the "
            "next)",
            "ticks",
            (0, 100),
        ),
        Param("publish_clock", True, "publish simulated time on /clock"),
        Param(
            "publish_base_tf",
            True,
            "publish TF world -> base from ground truth (false where a state estimator publishes odom -> base)",
        ),
        Param("imu_frame", "imu_link", "frame_id of imu/data"),
        Param("seed", 0, "seed of the sensor noise and the drawn gap terms (at the next sim/reset)", read_only=False),
    ],
    "the simulated robot's driver, either engine (efgcl_sim_bridge sim_bridge, efgcl_bullet_driver bullet_driver), named driver",
)

# ------------------------------------------------------------------ the robot side's other nodes
URDF_DEFAULT = "kleiyn_description's URDF"

ESTIMATOR_NODE = NodeSchema(
    "state_estimator",
    [
        Param(
            "urdf_file",
            str(robot.urdf_path()),
            "the robot's URDF (its kinematics and masses)",
            in_file=False,
            default_text=URDF_DEFAULT,
        ),  # fmt: skip
        Param("publish_tf", True, "publish TF odom -> base (off beside a simulator that publishes world -> base)"),
        Param(
            "tf_rate",
            topics.TF_RATE_HZ,
            "TF odom -> base at most this often, on the sensors' clock (a viewer's rate; odom carries every estimate)",
            "Hz",
            RATE_RANGE,
        ),
        Param("odom_frame", topics.ODOM_FRAME, "frame_id of odom (REP 105)"),
        Param(
            "stale_after", 0.1, "without a sensor pair before the estimate is said to have stopped", "s", (0.01, 10.0)
        ),
        Param("sensor_reliable", False, "subscribe the sensors reliably (a lockstep driver publishes so)"),
        Param("executor", "events", EVENTS_FOR_STREAMS),
        # the writer's side of a recording's start: a recorder that subscribed is in the graph before this node's
        # writers have matched it, and what is sent meanwhile never reaches it (a campaign's first trial lost its
        # first second of estimates so, on a loaded machine)
        Param(
            WAIT_FOR_RECORDER_PARAMETER,
            False,
            "hold the estimates, in order and none dropped, until the node recorder_node reads every estimate topic "
            f"and this node's writers have matched every reader of them (at most {RECORDER_WAIT_S:g} s after it is "
            "named or set again), so that the recording holds the first estimate",
            read_only=False,
        ),
        Param(
            RECORDER_NODE_PARAMETER,
            "mcap_recorder",
            "the recorder that wait_for_recorder waits for; empty: none waited for",
            read_only=False,
        ),
    ],
    "the onboard state estimate from encoders and IMU (efgcl_estimator state_estimator)",
)

MIN_SPLIT_SIZE = 64 * 1024  # bytes: the recorder's smallest max_bag_size (a file of one message each below it)
RECORDER_NODE = NodeSchema(
    "mcap_recorder",
    [
        Param("topics", [""], "topics to record; empty: all (in a namespace: all of that namespace)"),
        Param("include", "", "record only topics whose name matches this regular expression"),
        Param("exclude", "", "do not record topics whose name matches this regular expression"),
        Param(
            "output",
            "bags/run_%Y%m%d_%H%M%S.mcap",
            "the MCAP file (split: its folder); set while recording: the file so far is finished and the recording "
            "goes on in this one, which starts with the newest message of each transient-local topic",
            in_file=False,
            read_only=False,
            default_text="`bags/run_` and the start's date and time, `.mcap`",
        ),  # fmt: skip
        Param("chunk_size", 1 << 20, "an MCAP chunk before zstd", "bytes", (1024, 1 << 28)),
        Param(
            "max_bag_size",
            0,
            f"per file before the next (0: one file; else at least {MIN_SPLIT_SIZE})",
            "bytes",
            (0, 2**62),
        ),  # fmt: skip
        Param("flush_period", 1.0, "between writes of the open chunk", "s", (0.05, 60.0)),
        Param("max_bag_duration", 0.0, "per file before the next (0: one file)", "s", (0.0, 1e7)),
        Param("overwrite", False, "replace an existing output (else the recorder refuses to start)"),
        Param("executor", "events", EVENTS_FOR_STREAMS),
    ],
    "the MCAP recorder (efgcl_recording mcap_recorder)",
)

REPLAY_NODE = NodeSchema(
    "mcap_replay",
    [
        Param("bag", "", "the recording: an MCAP file or a rosbag2 bag folder"),
        Param("rate", 1.0, "playback speed (x real time)", "", (0.001, 1000.0)),
        Param("start_offset", 0.0, "into the recording to start at", "s", (0.0, 1e9)),
        Param("topics", [""], "topics to replay (empty: all)"),
        Param("loop", False, "start over at the end"),
        Param("publish_clock", False, "publish the recording's time on /clock"),
        # like rosbag2's delay: do not start before this many subscribers matched each topic (10 s at most)
        Param("wait_for_subscribers", 0, "subscribers each topic must have before the start", "", (0, 1000)),
    ],
    "the MCAP replay (efgcl_recording mcap_replay)",
)

STATE_PUBLISHER_NODE = NodeSchema(
    "state_publisher",
    [Param("urdf_file", str(robot.urdf_path()), "the robot's URDF", in_file=False, default_text=URDF_DEFAULT)],
    "the links' transforms from joint_states and the URDF (efgcl_policy_node state_publisher)",
)

SCHEMAS: List[NodeSchema] = [POLICY_NODE, DRIVER_NODE, ESTIMATOR_NODE, RECORDER_NODE, REPLAY_NODE, STATE_PUBLISHER_NODE]

# ------------------------------------------------------------------ generated files
GENERATED_HEADER = (
    "generated from efgcl_interface.node_params by scripts/generate_params.py: edit the schema, not this file"
)
PARAMETER_FILES = {
    "config/nodes/policy_node.yaml": (
        POLICY_NODE,
        [
            "ros2 run efgcl_policy_node policy_node --ros-args --params-file config/nodes/policy_node.yaml",
            "Every parameter at its default; the launch files set policy, command and the mode on top of it.",
            GENERATED_HEADER,
        ],
    ),
    "config/nodes/driver.yaml": (
        DRIVER_NODE,
        [
            "ros2 run efgcl_sim_bridge sim_bridge --ros-args --params-file config/nodes/driver.yaml",
            "The nominal robot: every reality-gap parameter off. kp/kd default to kleiyn_description's gains.",
            f"Either engine runs as the node '{DEFAULT_DRIVER_NODE}' (sim.launch.xml driver:=mujoco|bullet).",
            GENERATED_HEADER,
        ],
    ),
}
DOC = "docs/driver_contract.md"


def doc_markers(schema: NodeSchema) -> Tuple[str, str]:
    return f"<!-- parameters of {schema.node}: generated, see node_params.py -->", f"<!-- end of {schema.node} -->"


def generated_texts(read: Callable[[str], str]) -> Dict[str, str]:
    """Every generated file's text by repository path (``read(path)``: a file's current text; the doc's
    tables replace what stands between their markers)."""
    out = {path: schema.yaml_text(header) for path, (schema, header) in PARAMETER_FILES.items()}
    doc = read(DOC)
    for schema in SCHEMAS:
        begin, end = doc_markers(schema)
        if begin not in doc or end not in doc:
            raise ValueError(f"{DOC} has no markers {begin!r} ... {end!r}")
        head, rest = doc.split(begin, 1)
        _, tail = rest.split(end, 1)
        table = f"`{schema.node}`: {schema.summary}.\n\n" + schema.markdown_table()
        doc = head + begin + "\n" + table + end + tail
    out[DOC] = doc
    return out
