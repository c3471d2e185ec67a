"""What a driver accepts on joint_commands (the driver contract's command rules), as one gate every driver
built here uses, and the stale-command watchdog. No ROS, no physics engine.

A command is a JointState-like triple (names, position, velocity, effort).
Accepted: the robot's joint names (any order, each once), arrays of matching
length (position may be empty: damping mode; velocity/effort may be empty:
zero), finite values, positions inside the joint range (small margin),
velocity targets within the joint's velocity limit, no velocity or effort
target in damping mode (damping is passive). Anything else is rejected with a
reason of bounded length (sizes are checked before any per-name work, and at
most a few names are quoted); the last valid command stays active.
No valid command for ``timeout_s`` -> damping.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from kleiyn_description import robot

from .joints import JointOrder

RANGE_MARGIN = 0.05  # rad beyond the joint range that is still accepted (then clipped)


@dataclass
class MotorCommand:
    """A validated command in the robot's joint order; position None = damping mode."""

    position: Optional[np.ndarray]
    velocity: np.ndarray
    effort: np.ndarray


COMMAND_TIMEOUT_S = 0.1  # s of driver time without a valid command before a driver damps (driver_contract.md)


class CommandGate:
    def __init__(self, timeout_s: float = COMMAND_TIMEOUT_S, joint_names: Sequence[str] = robot.JOINT_NAMES):
        self.timeout_s = timeout_s
        self.joint_names = list(joint_names)
        self.order = JointOrder(joint_names)
        self.last_valid_time: Optional[float] = None
        self.rejected = 0
        self.accepted = 0
        self.timed_out = False

    def validate(self, names, position, velocity, effort) -> Tuple[Optional[MotorCommand], Optional[str]]:
        """(command in policy order, None) or (None, reason)."""
        n = len(self.joint_names)
        # sizes first: a message with 100,000 names costs no more than one with 14
        sizes = {"name": len(names), "position": len(position), "velocity": len(velocity), "effort": len(effort)}
        if sizes["name"] != n:
            return None, self.order.mismatch(names)
        for field in ("position", "velocity", "effort"):
            if sizes[field] not in (0, n):
                return None, f"{field} has {sizes[field]} values for {n} joints"
        reason = self.order.mismatch(names)
        if reason:
            return None, reason
        order = self.order.positions_of(names)
        arrays = {}
        for field, values, allow_empty in (
            ("position", position, True),
            ("velocity", velocity, True),
            ("effort", effort, True),
        ):
            values = np.asarray(values, dtype=np.float64)
            if values.size == 0 and allow_empty:
                arrays[field] = None
                continue
            if values.shape != (n,):
                return None, f"{field} has {values.size} values for {n} joints"
            if not np.all(np.isfinite(values)):
                return None, f"{field} contains NaN or inf"
            out = np.empty(n)
            out[order] = values
            arrays[field] = out
        pos = arrays["position"]
        if pos is not None:
            lo, hi = robot.JOINT_LOWER - RANGE_MARGIN, robot.JOINT_UPPER + RANGE_MARGIN
            bad = np.nonzero((pos < lo) | (pos > hi))[0]
            if len(bad):
                j = bad[0]
                return None, (
                    f"position target {pos[j]:.3f} rad for {self.joint_names[j]} is outside "
                    f"[{robot.JOINT_LOWER[j]:.2f}, {robot.JOINT_UPPER[j]:.2f}]"
                )
            pos = np.clip(pos, robot.JOINT_LOWER, robot.JOINT_UPPER)
        if pos is None and (
            arrays["velocity"] is not None
            and np.any(arrays["velocity"] != 0.0)
            or arrays["effort"] is not None
            and np.any(arrays["effort"] != 0.0)
        ):
            return None, "a damping command (no position targets) must not carry velocity or effort targets"
        vel = arrays["velocity"] if arrays["velocity"] is not None else np.zeros(n)
        eff = arrays["effort"] if arrays["effort"] is not None else np.zeros(n)
        fast = np.nonzero(np.abs(vel) > robot.VELOCITY_LIMITS + 1e-9)[0]
        if len(fast):
            j = fast[0]
            return None, (
                f"velocity target {vel[j]:.3g} rad/s for {self.joint_names[j]} is beyond its limit "
                f"{robot.VELOCITY_LIMITS[j]:.1f} rad/s"
            )
        if np.any(np.abs(eff) > robot.TORQUE_LIMITS + 1e-9):
            return None, "effort feed-forward beyond the torque limit"
        return MotorCommand(pos, vel, eff), None

    def offer(self, now: float, names, position, velocity, effort) -> Tuple[Optional[MotorCommand], Optional[str]]:
        cmd, reason = self.validate(names, position, velocity, effort)
        if cmd is None:
            self.rejected += 1
        else:
            self.accepted += 1
            self.last_valid_time = now
            self.timed_out = False
        return cmd, reason

    def reset(self) -> None:
        """A new episode of the driver: no valid command yet, no timeout pending (counts are kept)."""
        self.last_valid_time = None
        self.timed_out = False

    def check_timeout(self, now: float) -> bool:
        """True once, when the last valid command has become older than the timeout."""
        if self.last_valid_time is None or self.timed_out:
            return False
        if now - self.last_valid_time > self.timeout_s:
            self.timed_out = True
            return True
        return False


# One commander (driver contract): a driver obeys joint_commands from one node only, named by this read-only
# parameter of the driver (relative names are in the driver's namespace); the rest is refused and counted.
COMMANDER_PARAMETER = "commander_node"
DEFAULT_COMMANDER = "policy_node"
# the driver's node name in the simulated graph (either engine) and the policy node's default driver_node: the
# node whose kp, kd and joint_names the policy node verifies. Role-neutral, so that a robot's own driver can run
# under it too and the tools find it unchanged.
DEFAULT_DRIVER_NODE = "driver"
# the simulated drivers' former node names (until 2026-12-25: the MuJoCo bridge's, the PyBullet driver's): gap
# files and parameter files keyed by one still apply
FORMER_DRIVER_NODES = ("sim_bridge", "bullet_driver")
# the simulated driver's parameters that tools read or set (config/nodes/driver.yaml has the rest)
SUPPORTED_GAPS_PARAMETER = "supported_gaps"  # read-only: the gap terms its engine models
WAIT_FOR_RECORDER_PARAMETER = "wait_for_recorder"  # lockstep: start only once the recorder reads every topic
RECORDER_NODE_PARAMETER = "recorder_node"  # ... the recorder it waits for; both settable while it runs
RECORDER_WAIT_S = 10.0  # wall s a reset's first tick waits for a named recorder's matching before it goes on
# rates of the simulated drivers
PHYSICS_RATE_HZ = 1000.0  # physics, and the motor drivers' PD loop unless pd_rate_hz says less
SENSOR_RATE_HZ = 500.0  # joint_states and imu/data (driver_conformance holds any driver to at least this)
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # what rmw reports for a writer whose node it has not been told of yet


def qualified_node_name(name: str, namespace: str) -> str:
    """A node name as the graph reports it (namespace + name); a name with a leading / is absolute."""
    if name.startswith("/"):
        return name
    return namespace.rstrip("/") + "/" + name


class CommanderFilter:
    """Which publishers of joint_commands a driver obeys, message by message, by the DDS identity (GID) of
    each message's writer: only the one node it trusts. No ROS here: the driver feeds it the graph's
    (node, GID) pairs and each message's GID.

    A GID the graph has not named yet is refused (``None``: the caller looks at the graph again). Two writers
    on nodes of the trusted name (a second node calling itself the commander) are both refused: with no way
    to tell the real one, damping (no valid command) is the safe side. ``commander`` empty: any publisher
    (bring-up only; driver_conformance fails such a driver)."""

    def __init__(self, commander: str):
        self.commander = commander
        self.names: Dict[bytes, str] = {}
        self.refused: Dict[str, int] = {}  # publisher node -> commands refused
        self.unidentified = 0

    def update(self, endpoints: Iterable[Tuple[str, bytes]]) -> None:
        """The graph's publishers of joint_commands: (fully qualified node name, GID). The graph names a writer's
        node only once its participant's node list has arrived (rmw gives ``_NODE_NAME_UNKNOWN_`` until then,
        and for moments after, while a process adds entities): such a writer keeps the name it had, or stays
        unnamed."""
        names = {}
        for node, gid in endpoints:
            if UNKNOWN_NODE in node:
                if gid in self.names:
                    names[gid] = self.names[gid]
            else:
                names[gid] = node
        self.names = names

    @property
    def trusted(self) -> List[bytes]:
        return [gid for gid, node in self.names.items() if node == self.commander]

    def admit(self, gid: bytes) -> Tuple[Optional[bool], str]:
        """(True, node): obey; (False, node): refused and counted; (None, ''): a GID the graph has not named."""
        if not self.commander:
            return True, self.names.get(gid, "")
        node = self.names.get(gid)
        if node is None:
            return None, ""
        if node == self.commander and len(self.trusted) == 1:
            return True, node
        self.refused[node] = self.refused.get(node, 0) + 1
        return False, node

    def refuse_unidentified(self) -> None:
        self.unidentified += 1

    def why_refused(self, node: str) -> str:
        if node == self.commander:
            return f"{len(self.trusted)} publishers on nodes named {self.commander}: none is obeyed"
        return f"{node} is not the commander {self.commander}"

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values()) + self.unidentified
