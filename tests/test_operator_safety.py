"""Operator safety (issue 24): an emergency stop that latches damping from any state until a reset, and a
deadman that damps when the operator's heartbeat stops; the controller alone, then the node over real DDS
(service, topic and gamepad)."""

import time

import numpy as np
import pytest
from efgcl_tools.ros_harness import RosTestNode
from sensor_msgs.msg import Joy
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger
from test_ros_nodes import FakeDriver, _until_state, start_policy

from efgcl_interface.artifact import load_artifact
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


def _call(tn, client, timeout=30):
    tn.spin_until(client.service_is_ready, timeout, client.srv_name)
    future = client.call_async(Trigger.Request())
    tn.spin_until(future.done, timeout, f"{client.srv_name} to answer")
    return future.result()


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


@pytest.mark.ros
def test_estop_during_motion_damps_at_the_next_tick_and_only_reset_undoes_it(
    domain, procs, tmp_path, untrained_artifact
):
    tn = RosTestNode(domain, "sim_bridge")
    try:
        driver = FakeDriver(tn)
        procs.append(start_policy(domain, tmp_path, untrained_artifact, auto_start=True, ready_duration=0.2))
        _until_state(tn, driver, "RUNNING")
        estop = tn.node.create_client(Trigger, "/policy/estop")
        answer = _call(tn, estop)
        t_answer = time.time()  # the node latched ESTOP before it answered
        assert answer.success
        _until_state(tn, driver, "ESTOP", 10.0)
        tn.spin_for(0.3)
        after = [m for m in driver.commands if _stamp(m) >= t_answer]
        assert len(after) >= 5 and all(len(m.position) == 0 for m in after), [len(m.position) for m in after]
        start = tn.node.create_client(Trigger, "/policy/start")
        assert not _call(tn, start).success  # nothing but the reset leaves ESTOP
        tn.spin_for(0.3)
        assert driver.states[-1] == "ESTOP"
        reset = tn.node.create_client(Trigger, "/policy/reset")
        assert _call(tn, reset).success
        _until_state(tn, driver, "STAND_UP", 20.0)  # fresh: it stands up again
        # the e-stop topic too (a hardware button's driver)
        pub = tn.node.create_publisher(Bool, "/estop", 10)
        tn.spin_until(lambda: pub.get_subscription_count() > 0, 10, "the node's /estop subscription")
        pub.publish(Bool(data=True))
        _until_state(tn, driver, "ESTOP", 10.0)
    finally:
        tn.close()


@pytest.mark.ros
def test_deadman_and_gamepad_through_dds(domain, procs, tmp_path, untrained_artifact):
    tn = RosTestNode(domain, "sim_bridge")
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
        tn.spin_for(1.5)  # fresh sensors, verified gains, but no operator: it does not stand up
        assert set(driver.states) == {"PASSIVE"}, driver.states
        beating["on"] = True
        _until_state(tn, driver, "READY")
        beating["on"] = False  # the operator lets go
        t_lost = time.time()
        _until_state(tn, driver, "ESTOP", 10.0)
        tn.spin_for(0.3)
        damped = [m for m in driver.commands if _stamp(m) >= t_lost + 0.3 + 0.05]
        assert damped and all(len(m.position) == 0 for m in damped)
        beating["on"] = True  # heartbeats again: still ESTOP
        tn.spin_for(0.5)
        assert driver.states[-1] == "ESTOP"
        # the gamepad: reset (BACK) leaves ESTOP; LB held is the heartbeat; START runs; B damps
        beating["on"] = False
        joy = tn.node.create_publisher(Joy, "/joy", 10)
        pad = {"buttons": [0] * 11}
        tn.node.create_timer(0.05, lambda: joy.publish(Joy(axes=[0.0] * 8, buttons=pad["buttons"])))

        def press(i, held=(4,)):
            pad["buttons"] = [1 if k == i or k in held else 0 for k in range(11)]
            tn.spin_for(0.2)
            pad["buttons"] = [1 if k in held else 0 for k in range(11)]
            tn.spin_for(0.1)

        pad["buttons"] = [1 if k == 4 else 0 for k in range(11)]
        tn.spin_for(0.3)
        press(6)
        _until_state(tn, driver, "READY", 20.0)
        press(7)
        _until_state(tn, driver, "RUNNING", 10.0)
        press(1)
        _until_state(tn, driver, "ESTOP", 10.0)
    finally:
        tn.close()
