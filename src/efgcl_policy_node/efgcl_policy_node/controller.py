"""The policy node's logic without ROS: sensor intake, state machine, safety.

States (as in rl_sar / unitree deploy):
  PASSIVE   damping; waits for fresh sensors and verified PD gains, and stands the robot up only from an
            upright base (IMU tilt within the task's stand-up limit) with every foot below the body (leg
            kinematics). A robot found otherwise (fallen, e-stopped mid-motion) stays PASSIVE and says why,
            until a reset (a fresh controller) looks again: righting it by hand never makes it stand up
            on its own.
  STAND_UP  interpolates the joint targets from the measured pose to the default pose, then holds it
            until the robot stands (tilt and base height from the legs within the task's standing
            limits), for at most settle_time; one that does not stand by then is a FAULT
  READY     holds the default pose, entered only standing; `start()` (or auto_start, start_at) begins
            the motion only while the robot still stands
  RUNNING   the policy at 50 Hz; the episode clock t starts at 0, so tau(t) and
            the motion timing match training
  HOLD      the motion's episode length has passed: holds the default pose
  FAULT     damping, with the reason; stale/missing sensors (> 2 control
            periods), NaN in observation or action, orientation beyond limits.
            Staleness is judged only when this node itself kept time: after a
            tick that came later than the limit (the node stalled), the check
            waits one tick for the sensors queued meanwhile.
  ESTOP     damping, latched from any state by an operator's emergency stop, or
            by a lost operator heartbeat when one is required (the deadman);
            only a reset (a fresh controller) leaves it.
Every tick returns the command to publish: position targets, or damping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import List, Optional, Sequence

import numpy as np

from efgcl_interface.artifact import PolicyArtifact
from efgcl_interface.joints import JointOrder
from efgcl_interface.node_params import POLICY_NODE
from efgcl_interface.policy import ObservationHistory
from kleiyn_description import kinematics, robot


def imu_arrays(msg):
    """(w-x-y-z orientation, angular velocity) from a sensor_msgs/Imu (ROS stores x-y-z-w)."""
    o, w = msg.orientation, msg.angular_velocity
    return [o.w, o.x, o.y, o.z], [w.x, w.y, w.z]


def joint_state_arrays(msg):
    """(names, position, velocity) from a sensor_msgs/JointState."""
    return list(msg.name), msg.position, msg.velocity


class State(str, Enum):
    PASSIVE = "PASSIVE"
    STAND_UP = "STAND_UP"
    READY = "READY"
    RUNNING = "RUNNING"
    HOLD = "HOLD"
    FAULT = "FAULT"
    ESTOP = "ESTOP"


def _param(name: str):
    """A field whose default is the policy node's parameter of that name (efgcl_interface.node_params)."""
    return field(default=POLICY_NODE.default(name), metadata={"description": POLICY_NODE[name].describe()})


@dataclass
class ControllerConfig:
    """The controller's settings: each one a policy-node parameter, its default and meaning in the schema."""

    command: float  # the task command (target height in m, target angle in rad)
    stand_up_duration: float = _param("stand_up_duration")
    # s after the interpolation for the robot to stand (tilt and height within the task's standing limits);
    # not a parameter: the standing test's own patience
    settle_time: float = 1.0
    ready_duration: float = _param("ready_duration")
    auto_start: bool = _param("auto_start")
    start_at: float = _param("start_at")
    sensor_timeout_periods: float = _param("sensor_timeout_periods")
    max_tilt: float = _param("max_tilt")
    # < 0: the student's task's limit (SuccessTest.running_tilt_limit: 1.2 for a jump, none for a flip, which
    # turns over); 0 disables
    max_tilt_running: Optional[float] = _param("max_tilt_running")
    # in HOLD, after the motion: a stumble on landing may tilt the base past max_tilt for a moment; holding the
    # pose lets it recover, where damping would let it fall. Beyond this it is a fall. < 0: the task's
    # (SuccessTest.hold_tilt_limit)
    max_tilt_hold: Optional[float] = _param("max_tilt_hold")
    # the deadman: with require_operator, no stand-up and no motion without an operator heartbeat younger than
    # operator_timeout wall seconds; one that stops latches ESTOP
    require_operator: bool = _param("require_operator")
    operator_timeout: float = _param("operator_timeout")


CONTROLLER_PARAMETERS = [f.name for f in fields(ControllerConfig) if f.name in POLICY_NODE.params]


@dataclass
class Command:
    state: State
    position: Optional[np.ndarray]  # None: damping
    t: float = 0.0


class Controller:
    def __init__(self, artifact: PolicyArtifact, cfg: ControllerConfig):
        self.artifact = artifact
        self.iface = artifact.interface
        self.cfg = cfg
        lo, hi = self.iface.command_range
        if not (lo - 1e-3 <= cfg.command <= hi + 1e-3):  # 1e-3: a rounded 2 pi is still 2 pi
            raise ValueError(f"command {cfg.command} is outside the policy's trained range [{lo}, {hi}]")
        cfg.command = float(min(max(cfg.command, lo), hi))
        test = self.iface.success_test()
        if cfg.max_tilt_running is None or cfg.max_tilt_running < 0:
            cfg.max_tilt_running = test.running_tilt_limit
        if cfg.max_tilt_hold is None or cfg.max_tilt_hold < 0:
            cfg.max_tilt_hold = test.hold_tilt_limit
        self.names: List[str] = list(self.iface.joint_names)
        self.order = JointOrder(self.names)
        self.default = np.asarray(self.iface.default_pose, dtype=np.float64)
        self.period = self.iface.control_dt
        self.state = State.PASSIVE
        self.reason = "waiting for sensors"
        self.gains_verified = False
        self.q = self.dq = None
        self.quat = self.gyro = None
        self.t_js = self.t_imu = None
        self.t_state = 0.0
        self.stand_from = None
        self.run_start = None
        self.last_target = self.default.copy()
        base_dim = self.iface.obs_dim // self.iface.history_length
        self.history = ObservationHistory(1, base_dim, self.iface.history_length)
        self._history_started = False  # the first RUNNING observation fills the whole history
        self.last_obs = None
        self.last_action = None
        self.transitions: List[str] = []
        self._last_tick_time: Optional[float] = None
        self.node_stalls = 0  # ticks whose stale check was deferred because this node itself had stalled
        self.last_stall = 0.0
        self._grace_until = -math.inf
        self.last_heartbeat: Optional[float] = None  # wall time of the operator's last heartbeat
        self.test = test
        self.legs = kinematics.BodyKinematics(self.names, robot.FOOT_NAMES, robot.BASE_LINK)
        self.standing_height = self.base_height(self.default, np.array([1.0, 0.0, 0.0, 0.0]))
        self.posture_refused: Optional[str] = None  # why this controller will not stand the robot up

    # ---------------------------------------------------------------- inputs
    def on_joint_state(self, names: Sequence[str], position, velocity, now: float) -> Optional[str]:
        """Store a joint-state message; returns a reason if it was rejected."""
        reason = self.order.mismatch(names, "the policy")
        if reason:
            return f"joint_states: {reason}"
        idx = self.order.positions_of(names)
        position = np.asarray(position, dtype=np.float64)
        velocity = np.asarray(velocity, dtype=np.float64)
        if position.shape != (len(idx),) or velocity.shape != (len(idx),):
            return f"joint_states has {position.size} positions and {velocity.size} velocities for {len(idx)} names"
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))):
            return "joint_states contains NaN or inf"
        q = np.empty(len(idx))
        dq = np.empty(len(idx))
        q[idx] = position
        dq[idx] = velocity
        self.q, self.dq, self.t_js = q, dq, now
        return None

    def on_imu(self, quat_wxyz, gyro, now: float) -> Optional[str]:
        quat = np.asarray(quat_wxyz, dtype=np.float64)
        norm = float(np.linalg.norm(quat))
        if not np.isfinite(norm) or abs(norm - 1.0) > 0.05:
            return f"imu orientation is not a unit quaternion (norm {norm:.3f})"
        if not np.all(np.isfinite(gyro)):
            return "imu angular velocity contains NaN or inf"
        self.quat, self.gyro, self.t_imu = quat / norm, np.asarray(gyro, dtype=np.float64), now
        return None

    def estop(self, now: float, source: str) -> Command:
        """The emergency stop: damping from any state, latched until a reset."""
        if self.state != State.ESTOP:
            self._enter(State.ESTOP, now, f"emergency stop: {source}")
        return Command(State.ESTOP, None)

    def operator_heartbeat(self, wall_now: float) -> None:
        self.last_heartbeat = wall_now

    def operator_present(self, wall_now: float) -> bool:
        """Whether an operator heartbeat is young enough (always, when none is required)."""
        if not self.cfg.require_operator:
            return True
        return self.last_heartbeat is not None and wall_now - self.last_heartbeat <= self.cfg.operator_timeout

    def check_operator(self, now: float, wall_now: float) -> None:
        """The deadman, judged before each tick: a lost heartbeat latches ESTOP once the robot was powered
        (PASSIVE is already damping: it only waits for the operator)."""
        if self.state in (State.PASSIVE, State.FAULT, State.ESTOP) or self.operator_present(wall_now):
            return
        age = "none received" if self.last_heartbeat is None else f"{wall_now - self.last_heartbeat:.2f} s old"
        self.estop(now, f"operator heartbeat lost ({age}, limit {self.cfg.operator_timeout} s)")

    def start(self, now: float):
        """The start trigger: READY -> RUNNING, with the robot standing."""
        if self.state != State.READY:
            return False, f"cannot start from {self.state.value}: start needs READY"
        if self.cfg.require_operator and self.last_heartbeat is None:
            return False, "cannot start: no operator heartbeat"
        problem = self.standing_problem()
        if problem:
            return False, f"cannot start: {problem}"
        self._enter(State.RUNNING, now, "start requested")
        return True, "running"

    # ---------------------------------------------------------- standing
    def _depths(self, q: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """How far each foot is below the base along gravity (m): the legs' kinematics turned by the IMU."""
        w, x, y, z = (float(v) for v in quat)
        down = -np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])
        return self.legs.foot_positions(q) @ down

    def base_height(self, q: Optional[np.ndarray] = None, quat: Optional[np.ndarray] = None) -> float:
        """The base's height above the ground from the legs, with the lowest foot on the ground (what a robot
        with encoders and an IMU knows of its height while it stands)."""
        q = self.q if q is None else q
        quat = self.quat if quat is None else quat
        return float(self._depths(q, quat).max()) + robot.FOOT_RADIUS

    def stand_up_problem(self) -> Optional[str]:
        """Why the robot must not be stood up from where it is (None: it may)."""
        tilt, limit = self.tilt(), self.test.stand_up_tilt_limit
        if tilt > limit:
            return f"the robot is not upright (tilt {tilt:.2f} rad > {limit:.2f} rad)"
        depths = self._depths(self.q, self.quat)
        if depths.min() <= 0.0:
            foot = robot.FOOT_NAMES[int(np.argmin(depths))]
            return f"{foot} is not below the body ({-depths.min():.3f} m above the base)"
        return None

    def standing_problem(self) -> Optional[str]:
        """Why the robot does not count as standing (None: upright at its standing height)."""
        tilt, limit = self.tilt(), self.test.standing_tilt_limit
        if tilt > limit:
            return f"not standing upright (tilt {tilt:.2f} rad > {limit:.2f} rad)"
        height, tol = self.base_height(), self.test.standing_height_tolerance
        if abs(height - self.standing_height) > tol:
            return (
                f"not at its standing height ({height:.3f} m from the legs, standing "
                f"{self.standing_height:.3f} +- {tol:.2f} m)"
            )
        return None

    # ----------------------------------------------------------------- logic
    def _enter(self, state: State, now: float, reason: str) -> None:
        if state != self.state:
            self.transitions.append(f"{self.state.value} -> {state.value}: {reason}")
        self.state, self.reason, self.t_state = state, reason, now
        if state == State.STAND_UP:
            self.stand_from = self.q.copy()
        if state == State.RUNNING:
            self.run_start = now
            self.history = ObservationHistory(1, self.history.buffer.shape[2], self.iface.history_length)
            self._history_started = False

    def fault(self, now: float, reason: str) -> Command:
        self._enter(State.FAULT, now, reason)
        return Command(State.FAULT, None)

    def tilt(self) -> float:
        """Angle between base z and world z: acos of -gravity_in_base(q)[2] = 1 - 2 (x^2 + y^2), in floats
        (a few numpy calls on 4 numbers cost more than the policy's forward pass after the node slept)."""
        _, x, y, _ = self.quat.tolist()
        return math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (x * x + y * y))))

    @property
    def stale_limit(self) -> float:
        """Seconds after which a sensor stream counts as stale."""
        return self.cfg.sensor_timeout_periods * self.period

    def _stale(self, now: float) -> Optional[str]:
        limit = self.stale_limit
        if self.t_js is None or now - self.t_js > limit:
            age = "never received" if self.t_js is None else f"{now - self.t_js:.3f} s old"
            return f"joint_states stale ({age}, limit {limit:.3f} s)"
        if self.t_imu is None or now - self.t_imu > limit:
            age = "never received" if self.t_imu is None else f"{now - self.t_imu:.3f} s old"
            return f"imu stale ({age}, limit {limit:.3f} s)"
        return None

    def observation(self, now: float) -> np.ndarray:
        """The single-frame observation of the current state, exactly as in training."""
        t = now - self.run_start if self.run_start is not None else 0.0
        return self.iface.observation(
            self.q[None], self.dq[None], self.quat[None], self.gyro[None], np.array([self.cfg.command]), np.array([t])
        )

    def tick(self, now: float, wall_now: Optional[float] = None) -> Command:
        """``wall_now``: the wall clock for the deadman (an operator's heartbeat is wall time, the control clock
        may be a simulator's); None: the operator is not judged this tick."""
        if wall_now is not None:
            self.check_operator(now, wall_now)
        if self.state in (State.FAULT, State.ESTOP):
            return Command(self.state, None)
        stale = self._stale(now)
        if self._last_tick_time is not None and now - self._last_tick_time > self.stale_limit:
            # this node itself did not run for longer than the limit (a stalled process: its DDS threads did
            # not read the sensors either): judge the driver only once a control period has passed since it
            # resumed, when the data queued meanwhile is in
            self.node_stalls += 1
            self.last_stall = now - self._last_tick_time
            self._grace_until = now + self.period
        self._last_tick_time = now
        if stale is not None and now < self._grace_until:
            return Command(self.state, None if self.state == State.PASSIVE else self.last_target)
        if self.state == State.PASSIVE:
            operator = wall_now is None or self.operator_present(wall_now)
            if stale is None and self.gains_verified and operator:
                # judged once: a robot refused stays down until a reset looks again
                self.posture_refused = self.posture_refused or self.stand_up_problem()
                if self.posture_refused:
                    self.reason = f"not standing up: {self.posture_refused}; right the robot, then reset"
                    return Command(State.PASSIVE, None)
                self._enter(State.STAND_UP, now, "sensors fresh, gains verified, upright")
            else:
                self.reason = stale or (
                    "PD gains of the driver not verified"
                    if not self.gains_verified
                    else "waiting for an operator heartbeat"
                )
                return Command(State.PASSIVE, None)
        if stale is not None:
            return self.fault(now, stale)
        limit = {State.RUNNING: self.cfg.max_tilt_running, State.HOLD: self.cfg.max_tilt_hold}.get(
            self.state, self.cfg.max_tilt
        )
        if limit and limit > 0 and (tilt := self.tilt()) > limit:
            return self.fault(now, f"orientation beyond limits: tilt {tilt:.2f} rad > {limit:.2f} rad")
        elapsed = now - self.t_state
        if self.state == State.STAND_UP:
            s = min(1.0, elapsed / self.cfg.stand_up_duration)
            target = (1 - s) * self.stand_from + s * self.default
            if s >= 1.0:
                problem = self.standing_problem()
                if problem is None:
                    self._enter(State.READY, now, "standing at the default pose")
                elif elapsed >= self.cfg.stand_up_duration + self.cfg.settle_time:
                    return self.fault(now, f"did not stand up: {problem}")
                else:
                    self.reason = f"holding the default pose until standing: {problem}"
            return self._out(target)
        if self.state == State.READY:
            due = (self.cfg.start_at >= 0 and now >= self.cfg.start_at - 1e-6) or (
                self.cfg.auto_start and elapsed >= self.cfg.ready_duration
            )
            problem = self.standing_problem() if due else None
            if due and problem is None:
                why = f"start_at {self.cfg.start_at:.3f} s" if self.cfg.start_at >= 0 else "auto start"
                self._enter(State.RUNNING, now, why)
            else:
                if problem:
                    self.reason = f"start held: {problem}"
                return self._out(self.default)
        if self.state == State.RUNNING:
            t = now - self.run_start
            if t >= self.iface.episode_length_s:
                self._enter(State.HOLD, now, f"motion done after {self.iface.episode_length_s:.2f} s")
                return self._out(self.default)
            obs = self.observation(now)
            if not np.all(np.isfinite(obs)):
                return self.fault(now, "NaN/inf in the observation")
            if not self._history_started:
                self.history.reset(obs)
                self._history_started = True
            else:
                self.history.push(obs)
            action = self.artifact.act(self.history.stacked())[0].astype(np.float64)
            if not np.all(np.isfinite(action)):
                return self.fault(now, "NaN/inf in the policy action")
            self.last_obs, self.last_action = obs[0], action
            return self._out(self.iface.action_to_target(action[None])[0], t)
        return self._out(self.default)  # HOLD

    def _out(self, target: np.ndarray, t: float = 0.0) -> Command:
        self.last_target = target
        return Command(self.state, target, t)
