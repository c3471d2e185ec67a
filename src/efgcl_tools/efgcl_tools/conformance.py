"""Driver conformance check: run it against any KLEIYN driver (the sim bridge
today, the real-robot driver tomorrow) before a policy touches it.

    ros2 run efgcl_tools driver_conformance --driver-node driver [--policy STUDENT.pt]

Checks the contract of docs/driver_contract.md: joint names and array sizes,
units and limits, sensor-data QoS, >= 500 Hz by header stamps that strictly increase, IMU frame and
REP 145 conventions, the driver's kp/kd/joint_names parameters, its PD loop rate (pd_rate_hz) against
the rate the policy was trained with (default: the installed Jump student's), that a
malformed command is rejected while the last valid one is held, that the driver obeys
one commander (its commander_node parameter) and ignores valid commands from any other
node, and that stale commands end in damping. The check commands as the driver's
commander (a node of that name, so no policy node may run meanwhile). The robot must be
able to stand (or hang) at the default pose: the check commands it there. Exit code 0
only if all pass.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import List, Tuple

import numpy as np
import rclpy
import rclpy.executors
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from efgcl_interface import topics
from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import COMMAND_TIMEOUT_S, COMMANDER_PARAMETER, DEFAULT_DRIVER_NODE, SENSOR_RATE_HZ
from efgcl_interface.gains import (
    DRIVER_PARAMETERS,
    PD_RATE_PARAMETER,
    gain_problem,
    gains_from_reply,
    pd_rate_problem,
    required_pd_rate,
)
from efgcl_interface.joints import JointOrder
from efgcl_interface.timebase import first_backward_step, stamp_ns, stamp_seconds
from kleiyn_description import robot

from .graph import share_dir, student_path

STREAM_ATTEMPTS = 3  # measurements of a streamed check, while this process's own stream had a gap
STREAM_GAP_LIMIT = 0.8  # a gap of this share of the command timeout between two of its commands voids one


class Checker:
    def __init__(self, node, driver_node: str, timeout: float, trained_pd_rate: float, why: str = "was trained with"):
        self.node = node
        self.trained_pd_rate, self.why = trained_pd_rate, why
        self.driver_node = driver_node
        self.timeout = timeout
        self.js: List[Tuple[float, JointState]] = []
        self.imu: List[Tuple[float, Imu]] = []
        node.create_subscription(
            JointState,
            topics.JOINT_STATES,
            lambda m: self.js.append((time.monotonic(), m)),
            topics.qos_profile(topics.SENSOR_QOS),
        )
        node.create_subscription(
            Imu, topics.IMU, lambda m: self.imu.append((time.monotonic(), m)), topics.qos_profile(topics.SENSOR_QOS)
        )
        self.results: List[Tuple[str, bool, str]] = []
        self.executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self.nodes = [node]
        self.commander = None  # the node name the driver obeys (its commander_node), once read
        self.pub = None  # commands, from a node of the commander's name

    def add_node(self, name: str, namespace: str):
        node = rclpy.create_node(name, namespace=namespace or None, context=self.node.context)
        self.executor.add_node(node)
        self.nodes.append(node)
        return node.create_publisher(JointState, topics.JOINT_COMMANDS, topics.qos_profile(topics.COMMAND_QOS))

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes[1:]:
            node.destroy_node()

    def spin_until(self, cond, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if cond():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return cond()

    def check(self, name: str, ok: bool, detail: str) -> bool:
        self.results.append((name, bool(ok), detail))
        return ok

    def stamp(self, msg) -> float:
        return stamp_seconds(msg.header.stamp)

    def stream(self, seconds_sim: float, position, extra=None, extra_publisher=None) -> float:
        """Send position commands at 50 Hz for a span of driver time, and ``extra`` once half a period after the
        first as the commander; or, with ``extra_publisher``, ``extra`` from it all along (every 2 ms: a driver
        that obeyed it would follow it most of the time). Returns the longest wall time between two of the
        commander's commands: a driver runs at most at real time, so past the command timeout this process
        (starved on a loaded machine) let the driver damp, and the motion measured says nothing."""
        start = self.stamp(self.js[-1][1])
        next_send = next_extra = next_foreign = 0.0
        last_sent, longest = None, 0.0
        while self.stamp(self.js[-1][1]) - start < seconds_sim:
            now = time.monotonic()
            if now >= next_send:
                names = list(robot.JOINT_NAMES)
                self.pub.publish(JointState(name=names, position=[float(v) for v in position]))
                longest = max(longest, now - last_sent) if last_sent is not None else longest
                last_sent, next_send, next_extra = now, now + 0.02, now + 0.01
            if extra_publisher is not None:
                if now >= next_foreign:  # a 500 Hz stream (the spin below returns sooner when messages arrive)
                    extra_publisher.publish(extra)
                    next_foreign = now + 0.002
            elif extra is not None and now >= next_extra:  # half a period later: commands are keep-last-1
                self.pub.publish(extra)
                next_extra = math.inf
            self.executor.spin_once(timeout_sec=0.002)
        return longest

    def streamed_motion(self, streams) -> float:
        """The largest joint change over ``streams`` (calls of ``stream``), measured again (at most
        STREAM_ATTEMPTS times) while this process let a gap of the command timeout into its own stream."""
        for attempt in range(STREAM_ATTEMPTS):
            q_hold = self._joint_positions()
            longest = max(stream() for stream in streams)
            moved = float(np.max(np.abs(self._joint_positions() - q_hold)))
            if longest < STREAM_GAP_LIMIT * COMMAND_TIMEOUT_S or attempt + 1 == STREAM_ATTEMPTS:
                return moved
            print(
                f"[conformance] this process paused {longest:.3f} s between two commands (the command timeout "
                f"is {COMMAND_TIMEOUT_S} s): measured again",
                flush=True,
            )

    def efforts(self, seconds_sim: float) -> np.ndarray:
        """Mean |effort| per joint over the latest span of driver time."""
        end = self.stamp(self.js[-1][1])
        sel = [m for _, m in self.js if self.stamp(m) >= end - seconds_sim]
        return np.mean([np.abs(np.asarray(m.effort)) for m in sel], axis=0)

    def run(self) -> bool:
        ok = self.check(
            "joint_states received",
            self.spin_until(lambda: len(self.js) > 50, self.timeout),
            f"{len(self.js)} messages",
        )
        ok &= self.check(
            "imu received", self.spin_until(lambda: len(self.imu) > 50, self.timeout), f"{len(self.imu)} messages"
        )
        if not ok:
            return False
        infos = self.node.get_publishers_info_by_topic(
            self.node.resolve_topic_name(topics.JOINT_STATES)
        ) + self.node.get_publishers_info_by_topic(self.node.resolve_topic_name(topics.IMU))
        best_effort = all(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
        self.check(
            "sensor-data QoS (best effort)",
            best_effort and len(infos) >= 2,
            ", ".join(f"{i.node_name}: {i.qos_profile.reliability.name}" for i in infos),
        )
        msg = self.js[-1][1]
        self.check("joint names", sorted(msg.name) == sorted(robot.JOINT_NAMES), f"{list(msg.name)}")
        n = robot.NUM_JOINTS
        sizes = (len(msg.position), len(msg.velocity), len(msg.effort))
        self.check("position/velocity/effort sizes", sizes == (n, n, n), f"{sizes}")
        q = {n: v for n, v in zip(msg.name, msg.position)}
        inside = all(
            robot.JOINT_LOWER[i] - 0.1 <= q.get(n, math.nan) <= robot.JOINT_UPPER[i] + 0.1
            for i, n in enumerate(robot.JOINT_NAMES)
        )
        self.check("positions in rad inside the joint limits", inside, "")
        stamps = np.array([self.stamp(m) for _, m in self.js[-200:]])
        dt = float(np.median(np.diff(stamps))) if len(stamps) > 2 else math.inf
        need = f">= {SENSOR_RATE_HZ:.0f} Hz (header stamps)"
        self.check(f"joint_states {need}", dt <= 1.0 / SENSOR_RATE_HZ + 1e-6, f"median period {dt * 1e3:.2f} ms")
        istamps = np.array([self.stamp(m) for _, m in self.imu[-200:]])
        idt = float(np.median(np.diff(istamps))) if len(istamps) > 2 else math.inf
        self.check(f"imu {need}", idt <= 1.0 / SENSOR_RATE_HZ + 1e-6, f"median period {idt * 1e3:.2f} ms")
        for topic, msgs in ((topics.JOINT_STATES, self.js), (topics.IMU, self.imu)):
            ns = [stamp_ns(m.header.stamp) for _, m in msgs]
            i = first_backward_step(ns)
            self.check(
                f"{topic} stamps strictly increase",
                i is None,
                f"{len(ns)} messages"
                if i is None
                else f"message {i}: {ns[i] * 1e-9:.9f} s after {ns[i - 1] * 1e-9:.9f} s",
            )
        imu = self.imu[-1][1]
        qn = math.sqrt(imu.orientation.x**2 + imu.orientation.y**2 + imu.orientation.z**2 + imu.orientation.w**2)
        self.check("imu frame_id set", bool(imu.header.frame_id), imu.header.frame_id)
        self.check("imu orientation is a unit quaternion", abs(qn - 1) < 1e-3, f"norm {qn:.4f}")

        params = AsyncParameterClient(self.node, self.driver_node)
        ready = self.spin_until(params.services_are_ready, self.timeout)
        detail = rate_detail = commander_detail = "no parameter service"
        good = rate_good = False
        if ready:
            fut = params.get_parameters(list(DRIVER_PARAMETERS) + [COMMANDER_PARAMETER])
            self.spin_until(fut.done, self.timeout)
            if fut.done():
                values = fut.result().values
                commander = values[-1].string_value if values[-1].type == 4 else ""  # ParameterType.STRING
                commander_detail = (
                    f"'{commander}'" if commander else f"no {COMMANDER_PARAMETER}: the driver obeys any publisher"
                )
                self.commander = commander or None
                try:
                    names, kp, kd, pd_rate = gains_from_reply(values[:-1])
                    detail = gain_problem(JointOrder(robot.JOINT_NAMES), names, kp, kd, robot.KP, robot.KD, "KLEIYN")
                    rate_detail = pd_rate_problem(pd_rate, self.trained_pd_rate, why=self.why)
                except ValueError as exc:
                    detail = rate_detail = str(exc)
                good, rate_good = detail is None, rate_detail is None
                detail = detail or "joint_names, kp and kd as the robot description's"
                rate_detail = rate_detail or f"{pd_rate:g} Hz, at least the policy's {self.trained_pd_rate:g} Hz"
        self.check(f"driver parameters joint_names/kp/kd on '{self.driver_node}'", good, detail)
        self.check(f"driver PD loop rate ({PD_RATE_PARAMETER}) on '{self.driver_node}'", rate_good, rate_detail)
        self.check(f"one commander ({COMMANDER_PARAMETER}) on '{self.driver_node}'", self.commander, commander_detail)
        if not self.commander:
            return False
        namespace, _, name = self.commander.rpartition("/")
        self.pub = self.add_node(name, namespace or self.node.get_namespace())

        # hold the default pose, then send malformed commands in between valid ones
        self.stream(1.5, robot.DEFAULT_POSE)
        hold = self.efforts(0.3)
        bad_target = robot.DEFAULT_POSE + np.where(np.arange(robot.NUM_JOINTS) % 3 == 1, 0.6, 0.0)
        malformed = [
            JointState(name=list(robot.JOINT_NAMES)[:-1] + ["bogus_joint"], position=bad_target.tolist()),
            JointState(name=list(robot.JOINT_NAMES), position=bad_target.tolist()[:-1]),
            JointState(name=list(robot.JOINT_NAMES), position=[math.nan] + bad_target.tolist()[1:]),
            JointState(name=list(robot.JOINT_NAMES), position=(bad_target + 10.0).tolist()),
            JointState(
                name=list(robot.JOINT_NAMES), position=bad_target.tolist(), velocity=[math.inf] * robot.NUM_JOINTS
            ),
            JointState(name=list(robot.JOINT_NAMES)[:-1] + [robot.JOINT_NAMES[0]], position=bad_target.tolist()),
        ]
        moved = self.streamed_motion(
            [lambda bad=bad: self.stream(0.3, robot.DEFAULT_POSE, extra=bad) for bad in malformed]
        )
        self.check(
            "malformed commands rejected, last valid held",
            moved < 0.1,
            f"max joint change {moved:.3f} rad while malformed commands were interleaved",
        )
        # valid commands from another node, in between the commander's: ignored
        foreign = self.add_node(self.node.get_name() + "_foreign", self.node.get_namespace())
        self.spin_until(lambda: foreign.get_subscription_count() > 0, self.timeout)
        foreign_target = JointState(name=list(robot.JOINT_NAMES), position=bad_target.tolist())
        moved = self.streamed_motion(
            [lambda: self.stream(1.0, robot.DEFAULT_POSE, extra=foreign_target, extra_publisher=foreign)]
        )
        self.check(
            f"commands of another node than '{self.commander}' ignored",
            moved < 0.1,
            f"max joint change {moved:.3f} rad while another node sent valid targets 0.6 rad away",
        )
        # stop commanding: the driver must fall back to damping
        t_stop = self.stamp(self.js[-1][1])
        self.spin_until(lambda: self.stamp(self.js[-1][1]) > t_stop + 0.5, self.timeout)
        damp = self.efforts(0.1)
        calf = [i for i, n in enumerate(robot.JOINT_NAMES) if n.endswith("calf_joint")]
        held, after = float(np.mean(hold[calf])), float(np.mean(damp[calf]))
        self.check(
            "stale commands -> damping",
            after < 0.5 * held,
            f"calf |effort| {held:.2f} Nm holding -> {after:.2f} Nm 0.4 s after the last command",
        )
        return all(r[1] for r in self.results)

    def _joint_positions(self) -> np.ndarray:
        m = self.js[-1][1]
        q = dict(zip(m.name, m.position))
        return np.array([q[n] for n in robot.JOINT_NAMES])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="driver_conformance", description=__doc__.splitlines()[0])
    parser.add_argument("--driver-node", default=DEFAULT_DRIVER_NODE, help="node name that holds kp/kd/joint_names")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds to wait for each topic/service")
    parser.add_argument(
        "--policy",
        default=None,
        help="student whose PD rate the driver must serve (default: the installed Jump student)",
    )
    args, ros_args = parser.parse_known_args(sys.argv[1:] if argv is None else argv)
    try:
        policy = args.policy or str(student_path(share_dir(), "jump"))
        trained_pd_rate, why = required_pd_rate(load_artifact(policy).interface.conventions)
    except (ValueError, OSError, KeyError) as exc:
        print(f"driver_conformance: --policy: {exc}", file=sys.stderr)
        return 2
    rclpy.init(args=[sys.argv[0]] + ros_args)
    node = rclpy.create_node("driver_conformance")
    checker = Checker(node, args.driver_node, args.timeout, trained_pd_rate, why)
    try:
        ok = checker.run()
    finally:
        checker.close()
        for name, passed, detail in checker.results:
            print(f"[{'PASS' if passed else 'FAIL'}] {name}: {detail}")
        node.destroy_node()
        rclpy.try_shutdown()
    print("driver conforms" if ok else "driver does NOT conform")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
