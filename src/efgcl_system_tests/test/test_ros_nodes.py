"""ROS 2 nodes as separate processes over real DDS (loopback, one domain per test)."""

import math
from pathlib import Path

import pytest
from efgcl_testing.ros_harness import Proc, RosTestNode
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import DEFAULT_DRIVER_NODE
from kleiyn_description import robot

pytestmark = pytest.mark.ros  # separate processes over DDS

ROOT = Path(__file__).resolve().parents[3]
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.mark.parametrize(
    "package, executable", [("efgcl_sim_bridge", "sim_bridge"), ("efgcl_bullet_driver", "bullet_driver")]
)
def test_the_simulated_drivers_pass_the_driver_conformance_check(domain, procs, tmp_path, package, executable):
    """The MuJoCo bridge and the PyBullet driver (which imports no bridge code: src/efgcl_system_tests/test/test_executables.py)."""
    procs.append(Proc(package, executable, domain, {"command_timeout": 0.1}, tmp_path))
    check = Proc(
        "efgcl_tools",
        "driver_conformance",
        domain,
        log_dir=tmp_path,
        args=["--timeout", "30", "--driver-node", DEFAULT_DRIVER_NODE],  # either engine's node
    )
    procs.append(check)
    rc = check.popen.wait(timeout=120)
    out = check.output()
    assert rc == 0, out
    assert "driver conforms" in out and "[FAIL]" not in out
    # the driver's PD rate against what the installed Jump student requires (its driver_requirements)
    assert (
        f"[PASS] driver PD loop rate (pd_rate_hz) on '{DEFAULT_DRIVER_NODE}': 1000 Hz, at least the policy's 500 Hz"
        in out
    )
    bridge_log = procs[0].output()
    for reason in (
        "unknown ['bogus_joint']",
        "position has 12 values",
        "position contains NaN",
        "outside [-0.80, 0.80]",
        "velocity contains NaN or inf",
        "duplicates",
        "no valid joint_commands for 0.1 s: damping",
    ):
        assert reason in bridge_log, f"bridge did not report: {reason}"


class FakeDriver:
    """The test side plays the robot driver: parameters kp/kd/joint_names and sensor topics."""

    def __init__(self, tn: RosTestNode, kp=None, pd_rate_hz=1000.0):
        self.tn, node = tn, tn.node
        self.node = node
        node.declare_parameter("joint_names", list(robot.JOINT_NAMES))
        node.declare_parameter("kp", list(kp if kp is not None else robot.KP))
        node.declare_parameter("kd", robot.KD.tolist())
        if pd_rate_hz is not None:
            node.declare_parameter("pd_rate_hz", pd_rate_hz)
        self.pub_js = node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
        self.pub_imu = node.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
        self.q = robot.DEFAULT_POSE.copy()
        self.quat = [1.0, 0.0, 0.0, 0.0]
        self.send_js = self.send_imu = True
        self.states, self.commands = [], []
        node.create_subscription(String, "/policy/state", lambda m: self.states.append(m.data), STATE_QOS)
        node.create_subscription(JointState, "/joint_commands", self.commands.append, 10)
        node.create_timer(0.004, self.publish)

    def wait_ticks(self, n: int, what: str) -> None:
        """``n`` more of the policy node's control ticks (its commands): a negative check's window, counted in
        the node's own ticks, not in wall time that a loaded machine can spend without the node running."""
        n0 = len(self.commands)
        self.tn.spin_until(lambda: len(self.commands) >= n0 + n, 30, what)

    def publish(self):
        # stamped by this node's clock, as the contract wants (a policy node refuses stamps that do not advance)
        stamp = self.node.get_clock().now().to_msg()
        if self.send_js:
            js = JointState(
                name=list(robot.JOINT_NAMES), position=self.q.tolist(), velocity=[0.0] * 13, effort=[0.0] * 13
            )
            js.header.stamp = stamp
            self.pub_js.publish(js)
        if self.send_imu:
            imu = Imu()
            imu.header.stamp = stamp
            imu.orientation.w, imu.orientation.x, imu.orientation.y, imu.orientation.z = self.quat
            imu.linear_acceleration.z = 9.81
            self.pub_imu.publish(imu)


STARTUP_TIMEOUT = 180.0  # wall s for a node process to come up: a cap on an event, not a budget of the check


def start_policy(domain, tmp_path, artifact, **params):
    base = {"policy": str(artifact), "command": 0.25, "driver_node": DEFAULT_DRIVER_NODE, "stand_up_duration": 0.5}
    base.update(params)
    return Proc("efgcl_policy_node", "policy_node", domain, base, tmp_path)


def _until_state(tn, driver, state, timeout=40.0):
    # first the node's first state (PASSIVE, latched): a process that imports torch on a machine with more
    # runnable processes than cores took more than 40 s to get there (loaded CI); then the state itself
    tn.spin_until(lambda: bool(driver.states), STARTUP_TIMEOUT, "the policy node's first state (starting up)")
    tn.spin_until(
        lambda: driver.states and driver.states[-1] == state, timeout, f"policy state {state} (seen {driver.states})"
    )


def ready_policy(tn, procs, domain, tmp_path, artifact, driver=None, **params):
    """A policy node against ``driver`` (default: a FakeDriver on ``tn``), started and waited for until READY;
    (driver, node)."""
    driver = driver if driver is not None else FakeDriver(tn)
    node = start_policy(domain, tmp_path, artifact, **params)
    procs.append(node)
    _until_state(tn, driver, "READY")
    return driver, node


@pytest.mark.parametrize("fault", ["stale_imu", "stale_joint_states", "nan_joint_states", "tilt"])
def test_policy_node_safety_paths(domain, procs, tmp_path, untrained_artifact, fault):
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)  # named like the driver: the node reads its gains from here
    try:
        driver, node = ready_policy(tn, procs, domain, tmp_path, untrained_artifact)
        assert driver.commands and len(driver.commands[-1].position) == 13
        if fault == "stale_imu":
            driver.send_imu = False
        elif fault == "stale_joint_states":
            driver.send_js = False
        elif fault == "nan_joint_states":
            driver.q = driver.q.copy()
            driver.q[4] = math.nan
        else:
            driver.quat = [math.cos(0.5), math.sin(0.5), 0.0, 0.0]  # 1 rad roll
        _until_state(tn, driver, "FAULT", 20.0)
        n = len(driver.commands)
        tn.spin_until(lambda: len(driver.commands) >= n + 3, 10.0, "commands after the fault")
        last = driver.commands[-1]
        assert len(last.position) == 0 and list(last.velocity) == [0.0] * 13, "FAULT must command damping"
        expected = {
            "stale_imu": "imu stale",
            "stale_joint_states": "joint_states stale",
            "nan_joint_states": "joint_states contains NaN",
            "tilt": "orientation beyond limits",
        }[fault]
        tn.spin_until(lambda: expected in node.output(), 10.0, f"log line '{expected}'")
    finally:
        tn.close()


@pytest.mark.parametrize("allow_slower_pd_loop", [False, True])
def test_policy_node_refuses_a_driver_with_other_gains(
    domain, procs, tmp_path, untrained_artifact, allow_slower_pd_loop
):
    """allow_slower_pd_loop (a slow PD loop said, not refused) leaves the gain check as it is."""
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        kp = robot.KP.copy()
        kp[1] = 35.0
        driver = FakeDriver(tn, kp=kp, pd_rate_hz=100.0 if allow_slower_pd_loop else 1000.0)
        node = start_policy(domain, tmp_path, untrained_artifact, allow_slower_pd_loop=allow_slower_pd_loop)
        procs.append(node)
        _until_state(tn, driver, "FAULT")
        tn.spin_until(lambda: "PD gain mismatch" in node.output(), 10.0, "gain mismatch log")
        assert "FL_thigh_joint: driver kp 35" in node.output()
        assert all(len(c.position) == 0 for c in driver.commands), "no position command may reach a mismatched driver"
        assert "READY" not in driver.states and "RUNNING" not in driver.states
    finally:
        tn.close()


@pytest.mark.parametrize(
    "pd_rate_hz, allow_slower_pd_loop, reason",
    [
        (
            100.0,
            False,
            f"PD loop of driver '{DEFAULT_DRIVER_NODE}' refused: the driver's PD loop runs at 100 Hz, slower than the 200 Hz",
        ),
        (None, False, "the driver does not declare all of joint_names, kp, kd, pd_rate_hz"),
        # measuring runs a slower loop, not one that states no rate in Hz
        (-100.0, True, f"PD loop of driver '{DEFAULT_DRIVER_NODE}' refused: the driver's pd_rate_hz is -100.0"),
    ],
)
def test_policy_node_refuses_a_driver_whose_pd_loop_is_slower_than_training(
    domain, procs, tmp_path, untrained_artifact, pd_rate_hz, allow_slower_pd_loop, reason
):
    """Right gains, but a PD loop slower than the artifact's conventions.pd_rate_hz (or none stated)."""
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver = FakeDriver(tn, pd_rate_hz=pd_rate_hz)
        node = start_policy(domain, tmp_path, untrained_artifact, allow_slower_pd_loop=allow_slower_pd_loop)
        procs.append(node)
        _until_state(tn, driver, "FAULT")
        tn.spin_until(lambda: reason in node.output(), 10.0, "the PD rate refusal in the node's log")
        assert all(len(c.position) == 0 for c in driver.commands), "no position command may reach that driver"
        assert "READY" not in driver.states and "RUNNING" not in driver.states
    finally:
        tn.close()


def test_allow_slower_pd_loop_runs_a_student_on_a_slower_pd_loop_and_says_so(
    domain, procs, tmp_path, untrained_artifact
):
    """allow_slower_pd_loop (campaign --measure-pd-rate): the 100 Hz driver the test above refuses is used, with a warning
    that names both rates (the gains are still checked: test_policy_node_refuses_a_driver_with_other_gains)."""
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver, node = ready_policy(
            tn, procs, domain, tmp_path, untrained_artifact, FakeDriver(tn, pd_rate_hz=100.0), allow_slower_pd_loop=True
        )
        assert driver.commands and len(driver.commands[-1].position) == 13
        out = node.output()
        assert "allow_slower_pd_loop: the driver's PD loop runs at 100 Hz, slower than the 200 Hz" in out, out[-2000:]
        assert "its PD loop runs at 100 Hz (the policy is measured at 100 Hz)" in out, out[-2000:]
    finally:
        tn.close()


@pytest.mark.parametrize("task, stated", [("jump", 500.0), ("lateral_flip", 1000.0)])
def test_a_committed_student_holds_a_500hz_driver_to_the_rate_its_campaigns_measured(
    domain, procs, tmp_path, task, stated
):
    """The committed students train with the PD at 1 kHz; driver_requirements measured them at 500 Hz: the Jump
    holds >= 90 % there on both engines (it states 500 Hz), the Lateral-flip 88 % on PyBullet (it states 1 kHz).
    The policy node goes by what the file states: a 500 Hz driver is used for the one and refused for the other."""
    student = ROOT / "policies" / f"{task}_student.pt"
    interface = load_artifact(str(student)).interface
    conventions = interface.conventions
    assert (conventions["pd_rate_hz"], conventions["driver_requirements"]["min_pd_rate_hz"]) == (1000.0, stated)
    low, high = interface.command_range
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver = FakeDriver(tn, pd_rate_hz=500.0)
        node = start_policy(domain, tmp_path, student, command=(low + high) / 2)
        procs.append(node)
        if stated <= 500.0:
            _until_state(tn, driver, "READY")
            assert driver.commands and len(driver.commands[-1].position) == 13
            return
        _until_state(tn, driver, "FAULT")
        reason = "the driver's PD loop runs at 500 Hz, slower than the 1000 Hz the policy requires"
        tn.spin_until(lambda: reason in node.output(), 10.0, "the PD rate refusal in the node's log")
        assert all(len(c.position) == 0 for c in driver.commands), "no position command may reach that driver"
    finally:
        tn.close()


def test_driver_conformance_holds_the_bridge_to_the_lateral_flip_students_1khz(domain, procs, tmp_path):
    """driver_conformance --policy: the MuJoCo bridge with its PD loop at 500 Hz fails the committed Lateral-flip
    student's stated 1 kHz (its driver_requirements), and says which rate and why."""
    procs.append(Proc("efgcl_sim_bridge", "sim_bridge", domain, {"pd_rate_hz": 500.0}, tmp_path))
    check = Proc(
        "efgcl_tools",
        "driver_conformance",
        domain,
        log_dir=tmp_path,
        args=["--timeout", "30", "--policy", str(ROOT / "policies" / "lateral_flip_student.pt")],
    )
    procs.append(check)
    rc = check.popen.wait(timeout=120)
    out = check.output()
    assert rc == 1 and "driver does NOT conform" in out, out
    assert (
        f"[FAIL] driver PD loop rate (pd_rate_hz) on '{DEFAULT_DRIVER_NODE}': the driver's PD loop runs at 500 Hz, "
        "slower than the 1000 Hz the policy requires" in out
    ), out
    assert f"[PASS] driver parameters joint_names/kp/kd on '{DEFAULT_DRIVER_NODE}'" in out  # only the rate fails


def test_policy_node_rejects_an_artifact_for_another_robot(domain, tmp_path):
    bad = tmp_path / "garbage.pt"
    bad.write_bytes(b"not a policy")
    node = Proc("efgcl_policy_node", "policy_node", domain, {"policy": str(bad)}, tmp_path)
    assert node.popen.wait(timeout=60) == 2
    assert "not a readable TorchScript archive" in node.output()


def test_policy_node_on_sim_time_and_the_bridge_reset_service(domain, procs, tmp_path, untrained_artifact):
    """use_sim_time: the node's 50 Hz loop and staleness run on the bridge's /clock; /sim/reset works."""
    import re

    from std_srvs.srv import Trigger

    procs.append(Proc("efgcl_sim_bridge", "sim_bridge", domain, {}, tmp_path))
    node = start_policy(domain, tmp_path, untrained_artifact, use_sim_time=True)
    procs.append(node)
    tn = RosTestNode(domain)
    try:
        tn.spin_until(lambda: "state READY" in node.output(), 90, "READY on sim time")
        times = [float(x) for x in re.findall(r"state READY: .*\(node time ([0-9.]+) s\)", node.output())]
        assert times and times[0] < 1000, "the node's clock is not the bridge's simulation time"
        client = tn.node.create_client(Trigger, "/sim/reset")
        tn.spin_until(client.service_is_ready, 30, "/sim/reset")
        future = client.call_async(Trigger.Request())
        tn.spin_until(future.done, 30, "the reset response")
        assert future.result().success and "standing keyframe" in future.result().message
    finally:
        tn.close()


def test_policy_node_parameters_are_declared_validated_and_applied(domain, procs, tmp_path, untrained_artifact):
    """Through the real parameter services: declared from the node's schema (every parameter of
    efgcl_interface.node_params.POLICY_NODE, with its text), `command` applied in READY within the trained range
    and refused outside it, read-only parameters refused with a reason."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, ListParameters, SetParameters

    from efgcl_interface.node_params import POLICY_NODE

    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver, node = ready_policy(tn, procs, domain, tmp_path, untrained_artifact)
        describe = tn.node.create_client(DescribeParameters, "/policy_node/describe_parameters")
        setp = tn.node.create_client(SetParameters, "/policy_node/set_parameters")
        tn.spin_until(lambda: describe.service_is_ready() and setp.service_is_ready(), 30, "parameter services")

        def call(client, request):
            future = client.call_async(request)
            tn.spin_until(future.done, 30, "the answer")
            return future.result()

        listed = tn.node.create_client(ListParameters, "/policy_node/list_parameters")
        tn.spin_until(listed.service_is_ready, 30, "list_parameters")
        names = set(call(listed, ListParameters.Request()).result.names)
        rclpy_own = {"use_sim_time", "start_type_description_service"}  # every rclpy node declares these
        assert names - rclpy_own == set(POLICY_NODE.params), names ^ set(POLICY_NODE.params)
        d = call(describe, DescribeParameters.Request(names=["command", "max_tilt", "stand_up_duration"]))
        command, tilt, stand = d.descriptors
        assert tilt.description == POLICY_NODE["max_tilt"].describe()
        assert not command.read_only and "[0.1, 0.4]" in command.additional_constraints
        assert tilt.read_only and tilt.description and tilt.floating_point_range[0].to_value == pytest.approx(3.2)
        assert stand.read_only

        def set_double(name, value):
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
            return call(setp, SetParameters.Request(parameters=[Parameter(name=name, value=v)])).results[0]

        ok = set_double("command", 0.3)
        assert ok.successful, ok.reason
        tn.spin_until(lambda: "command set to 0.3" in node.output(), 10, "the applied command in the log")
        bad = set_double("command", 0.9)
        assert not bad.successful and "outside the policy's trained range" in bad.reason
        ro = set_double("max_tilt", 1.5)
        assert not ro.successful and "read-only" in ro.reason.lower()
    finally:
        tn.close()
