"""Topic and service names of the driver contract, and their QoS as plain data.

Names are relative, so a node's namespace (``__ns:=/robot1``) moves the whole
graph; ``/clock`` and ``/diagnostics`` stay global, as ROS tools expect them.
QoS is data here (no rclpy import); ``qos_profile(spec)`` builds the rclpy
profile where a node needs one.
"""

from __future__ import annotations

from typing import Dict

JOINT_STATES = "joint_states"  # sensor_msgs/JointState, driver -> policy
IMU = "imu/data"  # sensor_msgs/Imu, driver -> policy
JOINT_COMMANDS = "joint_commands"  # sensor_msgs/JointState, policy -> driver
CLOCK = "/clock"  # rosgraph_msgs/Clock, simulator time
GROUND_TRUTH = "sim/ground_truth"  # nav_msgs/Odometry, simulator only
COM = "sim/com"  # geometry_msgs/PointStamped, simulator only: whole-robot centre of mass
# geometry_msgs/Vector3Stamped, simulator only: rad the base turned about its own x, y, z since the driver's
# (re)start, integrated at the physics rate (a flip's rotation; integrating the sampled ground truth afterwards is
# off by the impacts between samples)
ROTATION = "sim/rotation"
POLICY_STATE = "policy/state"  # std_msgs/String, latched
DIAGNOSTICS = "/diagnostics"  # diagnostic_msgs/DiagnosticArray
SIM_RESET = "sim/reset"  # std_srvs/Trigger
POLICY_START = "policy/start"  # std_srvs/Trigger
POLICY_RESET = "policy/reset"  # std_srvs/Trigger
# operator safety: an emergency stop (latched damping until policy/reset) and the deadman's heartbeat
POLICY_ESTOP = "policy/estop"  # std_srvs/Trigger
ESTOP = "estop"  # std_msgs/Bool: true stops (a hardware e-stop button's driver, a GUI)
OPERATOR_HEARTBEAT = "operator/heartbeat"  # std_msgs/Empty, from an operator console
JOY = "joy"  # sensor_msgs/Joy, from a gamepad node (joy_node): buttons and axes as in joy_mapping.yaml
# what ROS viewers (Foxglove's 3D panel, RViz) need to show the robot: tf2_ros's topics, global like
# /clock; the URDF as robot_state_publisher offers it (relative: a robot per namespace)
TF = "/tf"  # tf2_msgs/TFMessage: odom -> base link (estimator) or world -> base link (simulator's ground truth),
# parent -> child link of every moving joint
# at most TF_RATE_HZ on the publisher's driver clock (a node's tf_rate): the rate a viewer draws at; the
# numbers a tool computes with have their own topics at their rates (odom, sim/ground_truth). With each sample,
# TF was about half of the driver's publishing and a fifth of the estimator's messages (issue 36).
TF_RATE_HZ = 50.0
TF_STATIC = "/tf_static"  # tf2_msgs/TFMessage, latched: the fixed joints (feet, IMU); a simulator's world -> odom
# the frames (REP 105): odom, where the onboard estimate places the base (x, y 0 where it started, z 0 on the
# ground), and a simulator's world, which it names identical to odom at each start (a reset starts both again)
ODOM_FRAME = "odom"
WORLD_FRAME = "world"
ROBOT_DESCRIPTION = "robot_description"  # std_msgs/String, latched: the URDF
# the onboard estimate (efgcl_estimator), from joint_states and imu/data alone, at their rate
ODOM = "odom"  # nav_msgs/Odometry: frame odom, child the base link (REP 105), covariances filled
ESTIMATE_COM = "estimate/com"  # geometry_msgs/PointStamped, odom frame: the whole-body centre of mass
ESTIMATE_ROTATION = "estimate/rotation"  # geometry_msgs/Vector3Stamped: rad accumulated about base x, y, z
# sensor_msgs/JointState, one entry per foot: position = height of the foot above the ground plane (m),
# velocity = its speed (m/s), effort = 1 in contact, 0 not; no foot in contact is the flight phase
ESTIMATE_CONTACTS = "estimate/contacts"
ESTIMATED = (ODOM, ESTIMATE_COM, ESTIMATE_ROTATION, ESTIMATE_CONTACTS)

# the topics of a run (the recorder takes all topics; base_name maps a namespaced name back to one of these)
RECORDED = (
    JOINT_STATES,
    IMU,
    JOINT_COMMANDS,
    POLICY_STATE,
    DIAGNOSTICS,
    GROUND_TRUTH,
    COM,
    ROTATION,
    CLOCK,
    TF,
    TF_STATIC,
    ROBOT_DESCRIPTION,
    *ESTIMATED,
)
# what a run is judged from: a run's recorder must read all of these before the run starts
# (the TF topics too: a recording shows the robot from its first tick)
JUDGED = (
    JOINT_STATES,
    IMU,
    GROUND_TRUTH,
    COM,
    ROTATION,
    JOINT_COMMANDS,
    POLICY_STATE,
    DIAGNOSTICS,
    TF,
    TF_STATIC,
    ROBOT_DESCRIPTION,
)
# sensor topics whose header stamps must strictly increase
STAMPED_SENSORS = (JOINT_STATES, IMU, GROUND_TRUTH, COM)

# QoS as data: reliability, durability, depth
SENSOR_QOS: Dict = {"reliability": "best_effort", "durability": "volatile", "depth": 5}
COMMAND_QOS: Dict = {"reliability": "reliable", "durability": "volatile", "depth": 1}
STATE_QOS: Dict = {
    "reliability": "reliable",
    "durability": "transient_local",
    "depth": 10,
}  # a late reader gets the recent transitions
DEFAULT_QOS: Dict = {"reliability": "reliable", "durability": "volatile", "depth": 10}
# tf2_ros's broadcaster QoS: dynamic transforms reliable, depth 100; static ones and the URDF latched
TF_QOS: Dict = {"reliability": "reliable", "durability": "volatile", "depth": 100}
LATCHED_QOS: Dict = {"reliability": "reliable", "durability": "transient_local", "depth": 1}
# diagnostics carry the policy start on the driver clock: deep enough for a recorder that lags behind
DIAGNOSTICS_QOS: Dict = {"reliability": "reliable", "durability": "volatile", "depth": 100}
# services (reset, start, e-stop): rclpy's default keeps 10 requests, and 40 of 50 concurrent /sim/reset calls
# were dropped with their callers waiting forever; 1000 queued requests are answered in turn
SERVICE_QOS: Dict = {"reliability": "reliable", "durability": "volatile", "depth": 1000}


def qos_profile(spec: Dict, depth: int = None):
    """The rclpy QoSProfile of a QoS spec above (``depth`` overrides the spec's)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=int(depth if depth is not None else spec["depth"]),
        reliability={"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}[
            spec["reliability"]
        ],
        durability={"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}[
            spec["durability"]
        ],
    )


def reads_all(graph_node, node_name: str, names=JUDGED) -> bool:
    """Whether the node called ``node_name`` subscribes to every topic, as ``graph_node``'s discovery sees it
    (names resolve in graph_node's namespace)."""
    return all(
        any(
            i.node_name == node_name
            for i in graph_node.get_subscriptions_info_by_topic(graph_node.resolve_topic_name(t))
        )
        for t in names
    )


def writers_matched(graph_node, publishers) -> bool:
    """Whether each of ``graph_node``'s ``publishers`` has matched every reader the graph shows of its topic.
    The graph can run ahead of the matching: a reader listed there may not receive a message sent now."""
    return all(p.get_subscription_count() >= graph_node.count_subscribers(p.topic_name) for p in publishers)


def base_name(topic: str) -> str:
    """A recorded topic without its namespace: '/robot1/joint_states' -> 'joint_states'."""
    topic = topic.strip("/")
    for name in sorted(RECORDED, key=len, reverse=True):
        n = name.strip("/")
        if topic == n or topic.endswith("/" + n):
            return name
    return topic


NAMESPACE_MAX_LENGTH = 200  # rmw refuses a fully qualified node name over 255 characters


def check_namespace(namespace: str) -> str:
    """A robot namespace as the launch files and the nodes take it ('', 'robot1', 'fleet/robot1', or with a
    leading '/'), by rmw's rules: tokens of letters, digits and '_' not starting with a digit, one '/' apart."""
    import re

    ns = namespace.strip()
    if ns in ("", "/"):
        return ""
    body = ns[1:] if ns.startswith("/") else ns
    if len(ns) > NAMESPACE_MAX_LENGTH or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*", body):
        shown = ns if len(ns) <= 60 else ns[:57] + "..."
        raise ValueError(
            f"namespace {shown!r} is not a ROS namespace: tokens of letters, digits and '_' (not starting with a "
            f"digit), one '/' apart, at most {NAMESPACE_MAX_LENGTH} characters"
        )
    return body
