"""Operator safety (issue 24): an emergency stop that latches damping from any state until a reset, and a
deadman that damps when the operator's heartbeat stops; the controller alone, then the node over real DDS
(service, topic and gamepad)."""

import time
from pathlib import Path

import numpy as np
import pytest
from efgcl_testing.ros_harness import Proc, RosTestNode
from sensor_msgs.msg import Joy
from std_msgs.msg import Bool, Empty, String
from std_srvs.srv import Trigger
from test_ros_nodes import STATE_QOS, FakeDriver, _until_state, start_policy

from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import DEFAULT_DRIVER_NODE
from efgcl_policy_node.controller import Controller, ControllerConfig, State
from kleiyn_description import robot


def _controller(artifact_path, **cfg):
    c = Controller(load_artifact(str(artifact_path)), ControllerConfig(command=0.25, stand_up_duration=0.1, **cfg))
    c.gains_verified = True
    return c


def _feed(c, now):
    c.on_joint_state(list(robot.JOINT_NAMES), robot.DEFAULT_POSE, np.zeros(13), now)
    c.on_imu([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], now)


def _run_until(c, state, t, wall=None, limit=200):
    for _ in range(limit):
        t += 0.02
        _feed(c, t)
        cmd = c.tick(t, wall(t) if wall else None)
        if cmd.state == state:
            return cmd, t
    raise AssertionError(f"never reached {state}: {c.state} ({c.reason})")


def test_estop_latches_damping_from_any_state_until_a_reset(untrained_artifact):
    for target in (State.PASSIVE, State.STAND_UP, State.READY, State.RUNNING, State.FAULT):
        c = _controller(untrained_artifact)
        t = 0.0
        if target != State.PASSIVE:
            _, t = _run_until(c, State.STAND_UP, t)
        if target in (State.READY, State.RUNNING):
            _, t = _run_until(c, State.READY, t)
        if target == State.RUNNING:
            assert c.start(t)[0]
        if target == State.FAULT:
            c.fault(t, "test")
        c.estop(t, "test")
        for _ in range(50):  # latched: fresh sensors, a start request and time change nothing
            t += 0.02
            _feed(c, t)
            assert c.start(t)[0] is False
            cmd = c.tick(t)
            assert cmd.state == State.ESTOP and cmd.position is None, (target, cmd)
        assert "emergency stop: test" in c.transitions[-1]


def test_deadman_waits_for_the_operator_and_a_lost_heartbeat_latches_estop(untrained_artifact):
    c = _controller(untrained_artifact, require_operator=True, operator_timeout=0.3)
    t = 0.0
    for _ in range(20):  # no heartbeat: PASSIVE, damping, and it says why
        t += 0.02
        _feed(c, t)
        assert c.tick(t, wall_now=t).state == State.PASSIVE
    assert c.reason == "waiting for an operator heartbeat"
    beat = {"until": 1.5}

    def wall(now):  # the operator sends heartbeats every 50 ms until `until`
        if now <= beat["until"]:
            c.operator_heartbeat(now - (now % 0.05))
        return now

    _, t = _run_until(c, State.READY, t, wall)
    assert t < 1.5
    cmd, t_stop = _run_until(c, State.ESTOP, t, wall)
    last = c.last_heartbeat
    assert 1.4 < last <= 1.5 and cmd.position is None
    assert last + 0.3 < t_stop <= last + 0.3 + 0.02 + 1e-9  # damped at the first tick past the timeout
    beat["until"] = 99.0  # heartbeats again: still ESTOP
    for _ in range(20):
        t_stop += 0.02
        _feed(c, t_stop)
        assert c.tick(t_stop, wall(t_stop)).state == State.ESTOP


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _since(driver, t):
    """The policy node's commands stamped at or after ``t``."""
    return [m for m in driver.commands if _stamp(m) >= t]


@pytest.mark.ros
def test_estop_during_motion_damps_at_the_next_tick_and_only_reset_undoes_it(
    domain, procs, tmp_path, untrained_artifact
):
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    try:
        driver = FakeDriver(tn)
        procs.append(start_policy(domain, tmp_path, untrained_artifact, auto_start=True, ready_duration=0.2))
        _until_state(tn, driver, "RUNNING")
        estop = tn.node.create_client(Trigger, "/policy/estop")
        answer = tn.call(estop, Trigger.Request())
        t_answer = time.time()  # the node latched ESTOP before it answered
        assert answer.success
        _until_state(tn, driver, "ESTOP", 10.0)
        tn.spin_until(lambda: len(_since(driver, t_answer)) >= 5, 10, "5 ticks after the e-stop")
        after = _since(driver, t_answer)
        assert all(len(m.position) == 0 for m in after), [len(m.position) for m in after]
        start = tn.node.create_client(Trigger, "/policy/start")
        assert not tn.call(start, Trigger.Request()).success  # nothing but the reset leaves ESTOP
        driver.wait_ticks(15, "15 ticks after /policy/start")
        assert driver.states[-1] == "ESTOP"
        reset = tn.node.create_client(Trigger, "/policy/reset")
        assert tn.call(reset, Trigger.Request()).success
        _until_state(tn, driver, "STAND_UP", 20.0)  # fresh: it stands up again
        # the e-stop topic too (a hardware button's driver)
        pub = tn.node.create_publisher(Bool, "/estop", 10)
        tn.wait_for_readers([pub], 10, "the node's /estop subscription")
        pub.publish(Bool(data=True))
        _until_state(tn, driver, "ESTOP", 10.0)
    finally:
        tn.close()


@pytest.mark.ros
def test_deadman_and_gamepad_through_dds(domain, procs, tmp_path, untrained_artifact):
    tn = RosTestNode(domain, DEFAULT_DRIVER_NODE)
    beating = {"on": False}
    try:
        driver = FakeDriver(tn)
        procs.append(
            start_policy(
                domain,
                tmp_path,
                untrained_artifact,
                require_operator=True,
                operator_timeout=0.3,
                joy_damp_button=1,
                joy_reset_button=6,
                joy_start_button=7,
                joy_deadman_button=4,
            )
        )
        beat = tn.node.create_publisher(Empty, "/operator/heartbeat", 10)
        tn.node.create_timer(0.05, lambda: beating["on"] and beat.publish(Empty()))
        _until_state(tn, driver, "PASSIVE")
        # fresh sensors, verified gains (it commands damping), but no operator: 1.5 s of ticks, and it does not
        # stand up
        driver.wait_ticks(75, "75 damping ticks in PASSIVE")
        assert set(driver.states) == {"PASSIVE"}, driver.states
        beating["on"] = True
        _until_state(tn, driver, "READY")
        beating["on"] = False  # the operator lets go
        t_lost = time.time()
        _until_state(tn, driver, "ESTOP", 10.0)
        tn.spin_until(lambda: len(_since(driver, t_lost + 0.3 + 0.05)) >= 5, 10, "5 ticks after the timeout")
        assert all(len(m.position) == 0 for m in _since(driver, t_lost + 0.3 + 0.05))
        beating["on"] = True  # heartbeats again: still ESTOP
        driver.wait_ticks(25, "25 ticks with heartbeats")
        assert driver.states[-1] == "ESTOP"
        # the gamepad: reset (BACK) leaves ESTOP; LB held is the heartbeat; START runs; B damps
        beating["on"] = False
        joy = tn.node.create_publisher(Joy, "/joy", 10)
        pad = {"buttons": [0] * 11}
        tn.node.create_timer(0.05, lambda: joy.publish(Joy(axes=[0.0] * 8, buttons=pad["buttons"])))

        def press_until(i, state, timeout, held=(4,)):
            """Button i held (with LB, the heartbeat) until the node reports ``state``, then let go: a press
            as long as the node needs to see it, whatever the machine's load."""
            pad["buttons"] = [1 if k == i or k in held else 0 for k in range(11)]
            _until_state(tn, driver, state, timeout)
            pad["buttons"] = [1 if k in held else 0 for k in range(11)]

        press_until(6, "READY", 20.0)
        press_until(7, "RUNNING", 10.0)
        press_until(1, "ESTOP", 10.0)
    finally:
        tn.close()


def _tilted(angle, axis=(1.0, 0.0, 0.0)):
    return [float(np.cos(angle / 2)), *(float(np.sin(angle / 2)) * np.asarray(axis))]


def _feed_pose(c, now, q, quat):
    assert c.on_joint_state(list(robot.JOINT_NAMES), q, np.zeros(13), now) is None
    assert c.on_imu(quat, [0.0, 0.0, 0.0], now) is None


# a robot collapsed on its belly after damping (MuJoCo, 2 s from the standing keyframe): knees folded, feet below
FOLDED = robot.DEFAULT_POSE + np.array([0, 0.7, -1.1] * 4 + [0.0])


def test_a_fallen_robot_is_not_stood_up_and_righting_it_by_hand_does_not_either(untrained_artifact):
    c = _controller(untrained_artifact)
    t = 0.0
    for _ in range(50):  # on its side after an e-stop: 0.63 rad of roll, as in the round-three report
        t += 0.02
        _feed_pose(c, t, FOLDED, _tilted(0.63))
        cmd = c.tick(t)
        assert cmd.state == State.PASSIVE and cmd.position is None
    assert "not upright (tilt 0.63 rad > 0.35 rad)" in c.reason and "reset" in c.reason
    for _ in range(50):  # set upright by hand: still down, until a reset looks again
        t += 0.02
        _feed_pose(c, t, FOLDED, _tilted(0.0))
        assert c.tick(t).state == State.PASSIVE
    fresh = _controller(untrained_artifact)  # what /policy/reset makes
    _feed_pose(fresh, t, FOLDED, _tilted(0.0))
    assert fresh.tick(t).state == State.STAND_UP  # from its belly, upright, feet below: it gets up


def test_a_robot_with_a_foot_above_its_body_is_not_stood_up(untrained_artifact):
    c = _controller(untrained_artifact)
    q = robot.DEFAULT_POSE.copy()
    q[1], q[2] = 3.1, -0.6  # FL thigh swung over the back: the foot above the trunk
    _feed_pose(c, 0.02, q, _tilted(0.0))
    assert c.tick(0.02).state == State.PASSIVE
    assert "FL_foot is not below the body" in c.reason


def test_ready_and_start_need_the_robot_standing(untrained_artifact):
    # joints that never reach the default pose (a weak or blocked leg): no READY, a FAULT after the settle time
    c = _controller(untrained_artifact, settle_time=0.5)
    t, states = 0.0, []
    while c.state not in (State.FAULT, State.READY) and t < 5.0:
        t += 0.02
        _feed_pose(c, t, FOLDED, _tilted(0.0))
        states.append(c.tick(t).state)
    assert c.state == State.FAULT and State.READY not in states
    assert "did not stand up: not at its standing height" in c.reason
    assert 0.1 + 0.5 - 1e-9 <= t - 0.02 <= 0.1 + 0.5 + 0.04
    # standing, then pushed over to 0.3 rad while READY: start is refused, auto_start waits
    c = _controller(untrained_artifact, auto_start=True, ready_duration=0.1)
    _, t = _run_until(c, State.READY, 0.0)
    assert c.base_height() == pytest.approx(c.standing_height) and c.standing_height == pytest.approx(0.373, abs=1e-3)
    for _ in range(20):
        t += 0.02
        _feed_pose(c, t, robot.DEFAULT_POSE, _tilted(0.3, (0.0, 1.0, 0.0)))
        assert c.tick(t).state == State.READY
    ok, why = c.start(t)
    assert not ok and "not standing upright (tilt 0.30 rad > 0.20 rad)" in why
    assert c.reason.startswith("start held: not standing upright")
    t += 0.02
    _feed_pose(c, t, robot.DEFAULT_POSE, _tilted(0.0))
    assert c.tick(t).state == State.RUNNING  # upright again: auto_start goes on


def _truth_tilt_height(odom):
    o = odom.pose.pose.orientation
    tilt = float(np.arccos(np.clip(1.0 - 2.0 * (o.x**2 + o.y**2), -1.0, 1.0)))
    return tilt, float(odom.pose.pose.position.z)


@pytest.mark.ros
@pytest.mark.parametrize("task, command", [("jump", 0.3), ("lateral_flip", 6.283)])
def test_estop_mid_motion_then_reset_starts_only_a_robot_standing_upright(domain, procs, tmp_path, task, command):
    """The round-three report: e-stopped mid-jump, the robot collapsed, and /policy/reset stood it up at once
    (READY at 0.63 rad of tilt, start accepted). Now a reset stands up only an upright robot with its feet
    below it, READY and start need it standing; the simulator's ground truth checks every acceptance. The
    jump is stopped at its flight (it lands on its belly: it may get up), the lateral flip as its roll gets under
    way, at 0.6 rad (it lands on its side, 1.8 rad in 5 of 5 runs, 2 of them beside two busy loops: it must stay
    down). Stopped at 1.2 rad, the body's momentum sometimes finished the roll: it lay 0.30 rad from upright, and
    the test failed in CI for a fall it had not made)."""
    from nav_msgs.msg import Odometry

    from efgcl_interface import topics

    student = Path(__file__).resolve().parents[3] / "policies" / f"{task}_student.pt"
    # paced, as on a robot (a /policy/reset without a driver reset: in lockstep the node waits for the driver's
    # clock to restart), but on the simulated clock at half speed: a loaded machine slows the run, it does not
    # starve the policy's ticks (on the wall clock, beside a campaign, the flip did not come off)
    procs.append(Proc("efgcl_sim_bridge", "sim_bridge", domain, {"real_time_factor": 0.5}, tmp_path))
    policy = Proc(
        "efgcl_policy_node",
        "policy_node",
        domain,
        {"policy": str(student), "command": command, "auto_start": True, "ready_duration": 0.5, "use_sim_time": True},
        tmp_path,
    )
    procs.append(policy)
    tn = RosTestNode(domain)
    try:
        states, truth = [], []
        tn.node.create_subscription(String, "/policy/state", lambda m: states.append((m.data, truth[-1:])), STATE_QOS)
        tn.node.create_subscription(Odometry, "/" + topics.GROUND_TRUTH, truth.append, 100)
        clients = {n: tn.node.create_client(Trigger, f"/policy/{n}") for n in ("estop", "reset", "start")}
        tn.spin_until(lambda: states and states[-1][0] == "RUNNING", 240, f"RUNNING (seen {[s for s, _ in states]})")
        standing = _truth_tilt_height(truth[-1])[1]
        if task == "jump":
            tn.spin_until(lambda: _truth_tilt_height(truth[-1])[1] > standing + 0.1, 30, "the jump's flight")
        else:
            tn.spin_until(lambda: _truth_tilt_height(truth[-1])[0] > 0.6, 30, "the flip under way")
        assert tn.call(clients["estop"], Trigger.Request()).success  # mid-air
        tn.spin_until(lambda: states[-1][0] == "ESTOP", 10, "ESTOP")
        t_estop = truth[-1].header.stamp.sec
        tn.spin_until(lambda: truth[-1].header.stamp.sec >= t_estop + 2, 30, "2 s of the collapse")
        fallen_tilt, fallen_height = _truth_tilt_height(truth[-1])
        assert fallen_height < 0.2, fallen_height  # damped: it is down
        mark = len(states)
        assert tn.call(clients["reset"], Trigger.Request()).success
        t_reset = truth[-1].header.stamp.sec
        tn.spin_until(lambda: truth[-1].header.stamp.sec >= t_reset + 4, 30, "4 s after the reset")
        after = [s for s, _ in states[mark:]]
        assert after[0] == "PASSIVE"
        if task == "lateral_flip":
            assert fallen_tilt > 0.35, fallen_tilt  # on its side
        if fallen_tilt > 0.35:  # not upright: it stays down, and says why
            assert after == ["PASSIVE"], after
            assert "not standing up: the robot is not upright" in policy.output()
        for state, sample in states[mark:]:
            if state in ("READY", "RUNNING"):
                tilt, height = _truth_tilt_height(sample[0])
                assert tilt < 0.2 and abs(height - robot.STANDING_BASE_HEIGHT) < 0.1, (tilt, height)
        answer = tn.call(clients["start"], Trigger.Request())
        if answer.success:  # accepted only standing upright at its height
            tilt, height = _truth_tilt_height(truth[-1])
            assert tilt < 0.2 and abs(height - robot.STANDING_BASE_HEIGHT) < 0.1, (tilt, height, after)
        else:
            assert "start needs READY" in answer.message or "cannot start" in answer.message
        print(
            f"fallen: tilt {fallen_tilt:.2f} rad, height {fallen_height:.3f} m; after the reset {after}; "
            f"start {answer.success}: {answer.message}"
        )
    finally:
        tn.close()
