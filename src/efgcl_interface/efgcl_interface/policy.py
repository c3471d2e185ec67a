"""The policy interface: observation, action mapping and artifact metadata.

This module is the one place where the observation a policy sees and the way
its action becomes joint targets are defined. The training env calls these
functions on batched arrays (N, ...) and the policy node calls them on a single
state (1, ...), so "train what you deploy" holds by construction. Only numpy is
needed here: no rclpy, no MuJoCo, no torch. The maps are written against the array API (arrays.py), so
the MuJoCo Warp env calls the same functions on torch tensors on its device.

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
import math
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .arrays import device, namespace

SCHEMA_VERSION = 2  # 2: the success test and the observation/deployment conventions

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


def _float64(xp, value, like=None):
    """``value`` as a float64 array of namespace ``xp`` (on the device of ``like`` when given)."""
    return xp.asarray(value, dtype=xp.float64, device=None if like is None else device(like))


def _rows(xp, value, like=None):
    """``value`` as a float64 (N, k) array: a single state (k,) becomes (1, k)."""
    x = _float64(xp, value, like)
    return xp.reshape(x, (1, -1)) if x.ndim < 2 else x


def time_encoding(t, lam: float):
    """The paper's tau(t, lambda) = t~^3 / (1 + t~^3), t~ = t / lambda; 0 for t <= 0."""
    xp = namespace(t)
    tt = xp.clip(_float64(xp, t), 0.0, None) / lam
    c = tt**3
    return c / (1.0 + c)


def gravity_in_base(quat_wxyz):
    """Unit gravity (world -z) expressed in the base frame, for (N, 4) w-x-y-z quaternions."""
    xp = namespace(quat_wxyz)
    q = _float64(xp, quat_wxyz)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # Third row of R(q) negated: R^T @ (0, 0, -1)
    gx = -2.0 * (x * z - w * y)
    gy = -2.0 * (y * z + w * x)
    gz = -(1.0 - 2.0 * (x * x + y * y))
    return xp.stack([gx, gy, gz], axis=-1)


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
    # the task's success test (efgcl_interface.success.SuccessTest as a dict)
    success: Dict = field(default_factory=dict)
    # what a runner needs besides the numbers above, so that the .pt file and the MJCF suffice (see conventions())
    conventions: Dict = field(default_factory=dict)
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
        obj.check_values()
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

    def success_test(self):
        from .success import SuccessTest

        return SuccessTest.from_dict(self.success)

    # --- validation ----------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def obs_dim(self) -> int:
        return sum(int(size) for _, size, _ in self.obs_layout) * int(self.history_length)

    def check_values(self) -> None:
        """Types and ranges of every field: a bad artifact is refused on load with one line, never
        by a ZeroDivisionError or TypeError in the control loop."""

        def number(name, value, positive=False, allow_zero=False):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"policy metadata: {name} must be a finite number, got {value!r}")
            if positive and not (value > 0 or (allow_zero and value == 0)):
                raise ValueError(f"policy metadata: {name} must be > 0, got {value!r}")

        for name in ("robot", "task", "command_name"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise ValueError(f"policy metadata: {name} must be a non-empty string")
        if (
            not isinstance(self.joint_names, list)
            or not all(isinstance(x, str) for x in self.joint_names)
            or not self.joint_names
        ):
            raise ValueError("policy metadata: joint_names must be a list of joint names")
        for name in ("default_pose", "kp", "kd", "torque_limits", "joint_lower", "joint_upper"):
            values = getattr(self, name)
            if not isinstance(values, (list, tuple)):
                raise ValueError(f"policy metadata: {name} must be a list of numbers, got {type(values).__name__}")
            for v in values:
                number(name, v)
        for name in ("action_scale", "action_clip", "control_dt", "tau_lambda", "episode_length_s"):
            number(name, getattr(self, name), positive=True)
        number("command_scale", self.command_scale)
        r = self.command_range
        if not isinstance(r, (list, tuple)) or len(r) != 2:
            raise ValueError(f"policy metadata: command_range must be [low, high], got {r!r}")
        for v in r:
            number("command_range", v)
        if r[0] > r[1]:
            raise ValueError(f"policy metadata: command_range {list(r)} has low > high")
        if isinstance(self.history_length, bool) or not isinstance(self.history_length, int) or self.history_length < 1:
            raise ValueError(f"policy metadata: history_length must be an integer >= 1, got {self.history_length!r}")
        if not isinstance(self.obs_layout, (list, tuple)) or not self.obs_layout:
            raise ValueError("policy metadata: obs_layout must be a list of [name, size, scale]")
        for entry in self.obs_layout:
            if (
                not isinstance(entry, (list, tuple))
                or len(entry) != 3
                or not isinstance(entry[0], str)
                or isinstance(entry[1], bool)
                or not isinstance(entry[1], int)
                or entry[1] < 1
            ):
                raise ValueError(f"policy metadata: obs_layout entry {entry!r} is not [name, size >= 1, scale]")
            number(f"obs_layout scale of {entry[0]}", entry[2])
        if not isinstance(self.conventions, dict):
            raise ValueError("policy metadata: conventions must be an object")
        from .success import SuccessTest

        SuccessTest.from_dict(self.success)  # raises with the reason
        known = {name for name, _, _ in OBS_LAYOUT}
        unknown = [e[0] for e in self.obs_layout if e[0] not in known]
        if unknown:
            raise ValueError(
                f"policy metadata: obs_layout has unknown terms {unknown}; this code builds {sorted(known)}"
            )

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
    def _arrays(self, xp, where) -> Dict:
        """The numbers of the maps as arrays of namespace ``xp`` on device ``where``, made once per namespace and
        device (the interface is not changed after first use): the policy node calls the maps every 20 ms, and
        rebuilding them each time was most of a tick."""
        caches = self.__dict__.setdefault("_array_cache", {})
        key = (xp.__name__, str(where))
        cache = caches.get(key)
        if cache is None:
            start, slices = 0, {}
            for name, size, scale in self.obs_layout:
                slices[name] = (start, start + int(size), float(scale))
                start += int(size)
            cache = caches[key] = {
                "default_pose": xp.asarray(self.default_pose, dtype=xp.float64, device=where),
                "lower": xp.asarray(self.joint_lower, dtype=xp.float64, device=where),
                "upper": xp.asarray(self.joint_upper, dtype=xp.float64, device=where),
                "slices": slices,
                "frame_dim": start,
            }
        return cache

    def observation(self, q, dq, quat_wxyz, ang_vel, command, t):
        """(N, obs_dim) float32 observation from (N, ...) states; see the module doc. numpy arrays in, numpy out;
        torch tensors in, torch out on their device."""
        xp = namespace(q)
        q = _rows(xp, q)
        a = self._arrays(xp, device(q))
        n = q.shape[0]
        out = xp.empty((n, a["frame_dim"]), dtype=xp.float32, device=device(q))
        s = a["slices"]

        def put(name, value):
            lo, hi, scale = s[name]
            out[:, lo:hi] = value * scale

        put("joint_pos", q - a["default_pose"])
        put("joint_vel", _rows(xp, dq, q))
        put("gravity", gravity_in_base(_rows(xp, quat_wxyz, q)))
        put("ang_vel", _rows(xp, ang_vel, q))
        put("command", xp.reshape(_float64(xp, command, q), (-1, 1)) * self.command_scale)
        put("tau", time_encoding(xp.reshape(_float64(xp, t, q), (-1, 1)), self.tau_lambda))
        return out

    def action_to_target(self, action):
        """Joint position targets (N, 13) from raw policy actions (N, 13) (numpy or torch, as the action)."""
        xp = namespace(action)
        action = _float64(xp, action)
        a = self._arrays(xp, device(action))
        clipped = xp.clip(action, -self.action_clip, self.action_clip)
        return xp.clip(a["default_pose"] + self.action_scale * clipped, a["lower"], a["upper"])


def conventions(
    command_meaning: str, pd_rate_hz: float, nominal_randomization: Dict, actuator: Optional[Dict] = None
) -> Dict:
    """The conventions an independent runner needs (they were read from source before schema 2). ``actuator``:
    the actuator model the student was trained with (efgcl_interface.actuator: model, physics_rate_hz)."""
    out = {
        "joint_pos": "q - default_pose (rad), joints in joint_names order",
        "joint_vel": "dq (rad/s) times its obs_layout scale",
        "gravity": "unit vector of world -z (gravity direction) expressed in the base frame, R(q)^T (0, 0, -1), "
        "from the IMU orientation; REP 103 axes, quaternion w-x-y-z",
        "ang_vel": "base angular rate from the IMU gyro (rad/s, base frame) times its obs_layout scale",
        "command": f"{command_meaning}; times command_scale",
        "tau": "tau(t) = (t/tau_lambda)^3 / (1 + (t/tau_lambda)^3), t in s since the policy started "
        "(the first RUNNING tick has t = 0); 0 for t <= 0",
        "history": "the last history_length observations concatenated oldest first; at the start every slot "
        "holds the first observation",
        "action": "q* = clip(default_pose + action_scale * clip(a, -action_clip, action_clip), joint_lower, joint_upper)",
        "pd_law": "tau = kp (q* - q) + kd (0 - dq), clipped at torque_limits, in the motor driver",
        "pd_rate_hz": float(pd_rate_hz),
        "control_rate_hz": None,  # filled from control_dt by interface_for
        "start": "stand at default_pose (interpolated from the measured pose over 2 s, then held >= 1 s), "
        "then run the policy from t = 0 at a control tick; after episode_length_s hold default_pose",
        "nominal_evaluation": nominal_randomization,
    }
    if actuator is not None:
        out["actuator"] = dict(actuator)
        if actuator.get("model") == "driver":
            out["pd_law"] = (
                "tau = kp (q* - q) + kd (0 - dq), clipped at torque_limits and, with motor_no_load_speed, at the "
                "torque-speed line while driving (efgcl_interface.actuator), in the motor driver at pd_rate_hz"
            )
    return out


def interface_for(
    robot_description: Dict,
    task: str,
    command_name: str,
    command_range: Sequence[float],
    command_scale: float,
    action_scale: float,
    action_clip: float,
    control_dt: float,
    tau_lambda: float,
    episode_length_s: float,
    privileged_names: Sequence[str] = (),
    success: Dict = None,
    conventions: Dict = None,
) -> PolicyInterface:
    """A PolicyInterface whose robot facts come from the robot description."""
    conv = dict(conventions or {})
    if "control_rate_hz" in conv:
        conv["control_rate_hz"] = 1.0 / float(control_dt)
    return PolicyInterface(
        robot=robot_description["robot"],
        task=task,
        joint_names=list(robot_description["joint_names"]),
        default_pose=list(robot_description["default_pose"]),
        kp=list(robot_description["kp"]),
        kd=list(robot_description["kd"]),
        torque_limits=list(robot_description["torque_limits"]),
        joint_lower=list(robot_description["joint_lower"]),
        joint_upper=list(robot_description["joint_upper"]),
        action_scale=float(action_scale),
        action_clip=float(action_clip),
        control_dt=float(control_dt),
        tau_lambda=float(tau_lambda),
        command_name=command_name,
        command_range=(float(command_range[0]), float(command_range[1])),
        command_scale=float(command_scale),
        episode_length_s=float(episode_length_s),
        privileged_names=list(privileged_names),
        success=dict(success or {}),
        conventions=conv,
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
