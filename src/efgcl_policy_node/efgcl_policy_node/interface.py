"""The policy interface: observation, action mapping and artifact metadata.

This module is the one place where the observation a policy sees and the way
its action becomes joint targets are defined. The training env calls these
functions on batched arrays (N, ...) and the policy node calls them on a single
state (1, ...), so "train what you deploy" holds by construction. Only numpy is
needed here: no rclpy, no MuJoCo, no torch.

Observation (34 values, in this order; the paper's o^prop):
  joint_pos   13  q - default_pose            (rad, policy joint order)
  joint_vel   13  dq * 0.1                    (rad/s scaled)
  gravity      3  unit gravity in base frame  (IMU orientation, REP 103 axes)
  ang_vel      3  base angular rate * 0.25    (IMU gyro, base frame, rad/s)
  command      1  task command * command_scale
  tau          1  tau(t) = (t/l)^3 / (1 + (t/l)^3), t since the episode clock start
Action (13): joint targets q* = default_pose + action_scale * clip(a, -action_clip, action_clip),
then clipped to the joint range. The PD loop (kp, kd) runs in the motor driver.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Sequence, Tuple

import numpy as np

SCHEMA_VERSION = 1

# (name, size, scale): the layout is data so the artifact can carry it.
OBS_LAYOUT: Tuple[Tuple[str, int, float], ...] = (
    ("joint_pos", 13, 1.0),
    ("joint_vel", 13, 0.1),
    ("gravity", 3, 1.0),
    ("ang_vel", 3, 0.25),
    ("command", 1, 1.0),
    ("tau", 1, 1.0),
)
OBS_DIM = sum(size for _, size, _ in OBS_LAYOUT)


def time_encoding(t, lam: float):
    """The paper's tau(t, lambda) = t~^3 / (1 + t~^3), t~ = t / lambda; 0 for t <= 0."""
    tt = np.maximum(np.asarray(t, dtype=np.float64), 0.0) / lam
    c = tt**3
    return c / (1.0 + c)


def gravity_in_base(quat_wxyz: np.ndarray) -> np.ndarray:
    """Unit gravity (world -z) expressed in the base frame, for (N, 4) w-x-y-z quaternions."""
    q = np.asarray(quat_wxyz, dtype=np.float64)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # Third row of R(q) negated: R^T @ (0, 0, -1)
    gx = -2.0 * (x * z - w * y)
    gy = -2.0 * (y * z + w * x)
    gz = -(1.0 - 2.0 * (x * x + y * y))
    return np.stack([gx, gy, gz], axis=-1)


@dataclass
class PolicyInterface:
    """Everything deployment must agree with training on; carried by the artifact."""

    robot: str
    task: str
    joint_names: List[str]
    default_pose: List[float]
    kp: List[float]
    kd: List[float]
    torque_limits: List[float]
    joint_lower: List[float]
    joint_upper: List[float]
    action_scale: float
    action_clip: float
    control_dt: float
    tau_lambda: float
    command_name: str
    command_range: Tuple[float, float]
    command_scale: float
    episode_length_s: float
    obs_layout: List[Tuple[str, int, float]] = field(default_factory=lambda: [list(x) for x in OBS_LAYOUT])
    history_length: int = 1
    privileged_names: List[str] = field(default_factory=list)
    schema_version: int = SCHEMA_VERSION

    # --- serialisation -----------------------------------------------------
    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2, sort_keys=True)

    @classmethod
    def from_dict(cls, data: Dict) -> "PolicyInterface":
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"policy metadata has unknown fields {unknown}")
        try:
            obj = cls(**data)
        except TypeError as exc:
            raise ValueError(f"policy metadata is incomplete: {exc}") from None
        obj.command_range = tuple(obj.command_range)
        obj.obs_layout = [tuple(x) for x in obj.obs_layout]
        obj.check_sizes()
        return obj

    @classmethod
    def from_json(cls, text: str) -> "PolicyInterface":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"policy metadata is not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise ValueError("policy metadata must be a JSON object")
        return cls.from_dict(data)

    # --- validation ----------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def obs_dim(self) -> int:
        return sum(int(size) for _, size, _ in self.obs_layout) * int(self.history_length)

    def check_sizes(self) -> None:
        n = self.num_joints
        for name in ("default_pose", "kp", "kd", "torque_limits", "joint_lower", "joint_upper"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"policy metadata: {name} has {len(getattr(self, name))} values for {n} joints")
        sizes = {name: int(size) for name, size, _ in self.obs_layout}
        if sizes.get("joint_pos") != n or sizes.get("joint_vel") != n:
            raise ValueError(f"policy metadata: observation layout {sizes} does not match {n} joints")
        if self.schema_version != SCHEMA_VERSION:
            raise ValueError(f"policy metadata schema {self.schema_version}, this code reads {SCHEMA_VERSION}")

    def mismatches(self, robot_description: Dict) -> List[str]:
        """Differences from a robot description (``kleiyn_description.robot.description()``)."""
        out: List[str] = []
        if robot_description.get("robot") != self.robot:
            out.append(f"robot {self.robot!r} != {robot_description.get('robot')!r}")
        names = list(robot_description["joint_names"])
        if names != list(self.joint_names):
            if sorted(names) == sorted(self.joint_names):
                out.append(f"joint order differs: policy {self.joint_names} vs robot {names}")
            else:
                out.append(f"joint names differ: policy {self.joint_names} vs robot {names}")
            return out
        for key in ("default_pose", "kp", "kd", "torque_limits", "joint_lower", "joint_upper"):
            a = np.asarray(getattr(self, key), dtype=np.float64)
            b = np.asarray(robot_description[key], dtype=np.float64)
            if a.shape != b.shape or not np.allclose(a, b, rtol=0, atol=1e-6):
                out.append(f"{key} differs: policy {a.tolist()} vs robot {b.tolist()}")
        return out

    # --- the observation and action maps -----------------------------------
    def observation(self, q, dq, quat_wxyz, ang_vel, command, t) -> np.ndarray:
        """(N, obs_dim) float32 observation from (N, ...) states; see the module doc."""
        q = np.atleast_2d(np.asarray(q, dtype=np.float64))
        dq = np.atleast_2d(np.asarray(dq, dtype=np.float64))
        scales = {name: float(scale) for name, _, scale in self.obs_layout}
        n = q.shape[0]
        parts = {
            "joint_pos": (q - np.asarray(self.default_pose)) * scales["joint_pos"],
            "joint_vel": dq * scales["joint_vel"],
            "gravity": gravity_in_base(np.atleast_2d(quat_wxyz)) * scales["gravity"],
            "ang_vel": np.atleast_2d(np.asarray(ang_vel, dtype=np.float64)) * scales["ang_vel"],
            "command": np.broadcast_to(np.asarray(command, dtype=np.float64).reshape(-1, 1) * self.command_scale, (n, 1)) * scales["command"],
            "tau": np.broadcast_to(time_encoding(np.asarray(t).reshape(-1, 1), self.tau_lambda), (n, 1)) * scales["tau"],
        }
        return np.concatenate([parts[name] for name, _, _ in self.obs_layout], axis=1).astype(np.float32)

    def action_to_target(self, action) -> np.ndarray:
        """Joint position targets (N, 13) from raw policy actions (N, 13)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -self.action_clip, self.action_clip)
        target = np.asarray(self.default_pose) + self.action_scale * a
        return np.clip(target, np.asarray(self.joint_lower), np.asarray(self.joint_upper))


def interface_for(robot_description: Dict, task: str, command_name: str, command_range: Sequence[float],
                  command_scale: float, action_scale: float, action_clip: float, control_dt: float,
                  tau_lambda: float, episode_length_s: float, privileged_names: Sequence[str] = ()) -> PolicyInterface:
    """A PolicyInterface whose robot facts come from the robot description."""
    return PolicyInterface(
        robot=robot_description["robot"], task=task,
        joint_names=list(robot_description["joint_names"]),
        default_pose=list(robot_description["default_pose"]),
        kp=list(robot_description["kp"]), kd=list(robot_description["kd"]),
        torque_limits=list(robot_description["torque_limits"]),
        joint_lower=list(robot_description["joint_lower"]), joint_upper=list(robot_description["joint_upper"]),
        action_scale=float(action_scale), action_clip=float(action_clip), control_dt=float(control_dt),
        tau_lambda=float(tau_lambda), command_name=command_name,
        command_range=(float(command_range[0]), float(command_range[1])), command_scale=float(command_scale),
        episode_length_s=float(episode_length_s), privileged_names=list(privileged_names),
    )


class ObservationHistory:
    """The student's input: the last ``length`` observations, oldest first.

    At an episode start (or when the node starts the policy) the buffer is
    filled with the first observation, exactly as in training.
    """

    def __init__(self, num: int, obs_dim: int, length: int):
        self.length = int(length)
        self.buffer = np.zeros((num, self.length, obs_dim), dtype=np.float32)

    def reset(self, obs: np.ndarray, ids=None) -> None:
        ids = slice(None) if ids is None else ids
        self.buffer[ids] = np.asarray(obs, dtype=np.float32)[:, None, :]

    def push(self, obs: np.ndarray) -> np.ndarray:
        self.buffer[:, :-1] = self.buffer[:, 1:]
        self.buffer[:, -1] = obs
        return self.stacked()

    def stacked(self) -> np.ndarray:
        return self.buffer.reshape(self.buffer.shape[0], -1)
