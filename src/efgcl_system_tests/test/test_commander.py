"""One commander (issue 35): a driver obeys joint_commands from the one node it is told to trust, by each
message's DDS writer identity, and refuses and counts the rest. The filter alone, then the issue's case over real
DDS: a second process on the domain sends 50 Hz position targets while the policy node is e-stopped."""

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from efgcl_testing.ros_harness import Proc, RosTestNode
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from test_ros_nodes import STATE_QOS

from efgcl_interface.command import DEFAULT_DRIVER_NODE, CommanderFilter, qualified_node_name
from kleiyn_description import robot


def test_the_filter_obeys_one_node_by_its_writers_identity():
    f = CommanderFilter(qualified_node_name("policy_node", "/robot1"))
    assert f.commander == "/robot1/policy_node"
    policy, other = b"\x01" * 16, b"\x02" * 16
    f.update([("/robot1/policy_node", policy), ("/robot1/teleop", other)])
    assert f.admit(policy) == (True, "/robot1/policy_node")
    assert f.admit(other) == (False, "/robot1/teleop") and f.refused == {"/robot1/teleop": 1}
    assert f.admit(b"\x03" * 16) == (None, "")  # not in the graph yet: the driver looks again, then refuses
    # a second node calling itself the commander: neither is obeyed (no way to tell the real one)
    f.update([("/robot1/policy_node", policy), ("/robot1/policy_node", b"\x04" * 16)])
    assert f.admit(policy)[0] is False and "2 publishers on nodes named /robot1/policy_node" in f.why_refused(
        "/robot1/policy_node"
    )
    assert f.refused_total == 2
    assert CommanderFilter("").admit(other)[0] is True  # bring-up: any publisher
    # the graph names a writer's node only once its node list arrived, and for moments not while its process
    # adds entities: a name known stays known, an unnamed writer waits (None), it is not refused as foreign
    g = CommanderFilter("/policy_node")
    unknown = "_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_"
    g.update([(unknown, policy)])
    assert g.admit(policy) == (None, "")
    g.update([("/policy_node", policy)])
    g.update([(unknown, policy)])
    assert g.admit(policy) == (True, "/policy_node") and g.refused_total == 0
    assert qualified_node_name("/abs/name", "/robot1") == "/abs/name"
    assert qualified_node_name("policy_node", "/") == "/policy_node"


@pytest.mark.ros
def test_a_foreign_publisher_cannot_drive_the_robot_while_the_policy_node_is_estopped(
    domain, procs, tmp_path, untrained_artifact
):
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {}, tmp_path)
    procs.append(bridge)
    procs.append(
        Proc(
            "efgcl_policy_node",
            "policy_node",
            domain,
            {"policy": str(untrained_artifact), "command": 0.25, "stand_up_duration": 0.5},
            tmp_path,
        )
    )
    tn = RosTestNode(domain, "intruder")
    try:
        from std_msgs.msg import String

        states, joints, diag = [], [], {}
        tn.node.create_subscription(String, "/policy/state", lambda m: states.append(m.data), STATE_QOS)
        tn.node.create_subscription(JointState, "/joint_states", joints.append, qos_profile_sensor_data)

        def on_diag(msg):
            for status in msg.status:
                if status.name == f"{DEFAULT_DRIVER_NODE}: command intake":
                    diag.update({kv.key: kv.value for kv in status.values})

        tn.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
        # READY is latched (transient local) and may reach us before our /joint_states reader matched: both
        tn.spin_until(lambda: states and states[-1] == "READY" and joints, 240, f"READY and joints (seen {states})")
        assert tn.call(tn.node.create_client(Trigger, "/policy/estop"), Trigger.Request()).success
        tn.spin_until(lambda: states[-1] == "ESTOP", 10, "ESTOP")
        # the foreign target, at 50 Hz: the standing pose, which the robot holds if the driver obeys it
        target = robot.DEFAULT_POSE.copy()
        pub = tn.node.create_publisher(JointState, "/joint_commands", 10)
        tn.node.create_timer(
            0.02, lambda: pub.publish(JointState(name=list(robot.JOINT_NAMES), position=target.tolist()))
        )
        t0 = joints[-1].header.stamp.sec + 1e-9 * joints[-1].header.stamp.nanosec
        tn.spin_until(
            lambda: joints[-1].header.stamp.sec + 1e-9 * joints[-1].header.stamp.nanosec > t0 + 2.0,
            60,
            "2 s of driver time",
        )
        tn.spin_until(lambda: int(diag.get("commands_refused", "0")) >= 50, 30, f"the refusals counted ({diag})")
        q = dict(zip(joints[-1].name, joints[-1].position))
        calves = [i for i, n in enumerate(robot.JOINT_NAMES) if n.endswith("calf_joint")]
        off = np.array([abs(q[robot.JOINT_NAMES[i]] - target[i]) for i in calves])
        # obeyed, the joints came within 0.07-0.14 rad of a foreign target (the round-three report); damped as
        # the e-stop says, the robot sinks onto its belly, the knees folding 0.9-1.2 rad away from standing
        assert off.min() > 0.5, off
        assert diag["commander"] == "/policy_node" and int(diag["refused_from:/intruder"]) >= 50, diag
        assert "/intruder is not the commander /policy_node" in bridge.output()
        assert states[-1] == "ESTOP"
    finally:
        tn.close()
