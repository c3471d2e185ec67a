"""A recording of any driver, read as a real robot records it, and its commands replayed through a simulated
driver's engine: what ``identify`` fits and what the replay gate checks.

Only the robot's own topics are read: ``joint_states`` (position, velocity, and effort where the driver fills
it), ``imu/data``, ``joint_commands`` and ``policy/state``. Nothing under ``sim/`` is read here; ground truth,
where a recording has it, is for reports only (``identify``'s truth check reads the campaign summary).

The replay starts from the recording's first joint state, at rest on the standing keyframe with the recorded
joint angles, and delivers every recorded command at its stamp (the driver clock's tick it was computed for,
the lockstep rule; a real driver's command is stamped with the node's time), through the engine's own command
latency, PD loop, torque limits and torque-speed line (``efgcl_driver_shell.engine``): the one driver model the
simulated drivers run. Its joint states and IMU are sampled at the recorded stamps, without noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Dict, List, Optional, Sequence

import numpy as np
from efgcl_driver_shell.engine import RealityGap

from efgcl_interface import topics
from efgcl_interface.command import PHYSICS_RATE_HZ
from efgcl_interface.joints import JointOrder
from efgcl_interface.timebase import last_restart, ns_to_seconds, stamp_ns
from kleiyn_description import robot

from .analysis import RecordingError, corrupt, decoded, recording_files
from .engine_rollout import PHYSICS_DT, engine_class

LATENCY = "command_latency"  # the gap term of the command latency
NEEDED = (topics.JOINT_STATES, topics.IMU, topics.JOINT_COMMANDS)
MIN_DURATION_S = 1.0  # shorter than this, a recording holds no motion to identify anything from
# what a residual is divided by: about the size of a well-fitting replay's error in each signal (the sensor
# noise of config/campaign/default.yaml, a few times over), so that the signals weigh alike
SIGNAL_SCALE = {"q": 0.01, "dq": 0.3, "effort": 1.0, "gyro": 0.1}


@dataclass
class Recording:
    path: str
    t_ns: np.ndarray  # joint-state stamps (driver clock, from its last restart)
    q: np.ndarray  # (n, 13), robot joint order
    dq: np.ndarray
    effort: Optional[np.ndarray]  # None where the driver leaves effort empty
    t_imu_ns: np.ndarray
    gyro: np.ndarray  # (n, 3) as the IMU reads it (mounting and bias included)
    acc: np.ndarray
    imu_quat: np.ndarray  # (n, 4) w-x-y-z, as the IMU reports it
    t_cmd_ns: np.ndarray  # command stamps
    cmd: List[Optional[np.ndarray]]  # joint targets (robot order), None: damping
    states: List = field(default_factory=list)  # (recorder time s, policy state)

    @property
    def duration(self) -> float:
        return ns_to_seconds(int(self.t_ns[-1] - self.t_ns[0])) if len(self.t_ns) > 1 else 0.0

    @property
    def name(self) -> str:
        from pathlib import Path

        return Path(self.path).stem


def _reorder(order: JointOrder, names: Sequence[str], values: Sequence[float], what: str) -> np.ndarray:
    reason = order.mismatch(list(names), what)
    if reason:
        raise RecordingError(reason)
    return np.asarray(order.from_named(list(names), values), dtype=np.float64)


def load_recording(path: str) -> Recording:
    """The robot-side topics of one recording (a file or a split bag's folder), from its driver's last restart."""
    p, files = recording_files(path)
    js, imu, cmd, states = [], [], [], []
    present = set()
    try:
        for _, channel, message, msg in decoded(files):
            topic = topics.base_name(channel.topic)
            present.add(topic)
            if topic == topics.JOINT_STATES:
                js.append((stamp_ns(msg.header.stamp), list(msg.name), msg.position, msg.velocity, msg.effort))
            elif topic == topics.IMU:
                o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
                imu.append((stamp_ns(msg.header.stamp), (w.x, w.y, w.z), (a.x, a.y, a.z), (o.w, o.x, o.y, o.z)))
            elif topic == topics.JOINT_COMMANDS:
                cmd.append((stamp_ns(msg.header.stamp), list(msg.name), msg.position))
            elif topic == topics.POLICY_STATE:
                states.append((message.log_time * 1e-9, msg.data))
    except Exception as exc:  # the mcap reader raises many kinds on a corrupt chunk
        raise corrupt(p, exc) from None
    missing = [t for t in NEEDED if t not in present]
    if missing:
        raise RecordingError(
            f"recording {p} has no {', '.join(missing)}: identification needs {', '.join(NEEDED)} "
            "(what a driver and the policy node publish)"
        )
    # a recording over several episodes (a campaign trial): from the driver clock's last restart on
    start = last_restart([r[0] for r in js])
    js = js[start:]
    t0 = js[0][0]
    imu = [r for r in imu[last_restart([r[0] for r in imu]) :] if r[0] >= t0]
    cmd = [r for r in cmd[last_restart([r[0] for r in cmd]) :] if r[0] >= t0]  # commands stamped on the old clock too
    order = JointOrder(list(robot.JOINT_NAMES))
    q = np.array([_reorder(order, r[1], r[2], "a joint state") for r in js])
    dq = np.array([_reorder(order, r[1], r[3], "a joint state") for r in js])
    efforts = [r[4] for r in js]
    effort = None
    if all(len(e) == robot.NUM_JOINTS for e in efforts):
        effort = np.array([_reorder(order, r[1], r[4], "a joint state") for r in js])
    targets: List[Optional[np.ndarray]] = []
    for _, names, position in cmd:
        targets.append(_reorder(order, names, position, "a joint command") if len(position) else None)
    rec = Recording(
        path=str(p),
        t_ns=np.array([r[0] for r in js], dtype=np.int64),
        q=q,
        dq=dq,
        effort=effort,
        t_imu_ns=np.array([r[0] for r in imu], dtype=np.int64),
        gyro=np.array([r[1] for r in imu], dtype=np.float64).reshape(-1, 3),
        acc=np.array([r[2] for r in imu], dtype=np.float64).reshape(-1, 3),
        imu_quat=np.array([r[3] for r in imu], dtype=np.float64).reshape(-1, 4),
        t_cmd_ns=np.array([r[0] for r in cmd], dtype=np.int64),
        cmd=targets,
        states=states,
    )
    if rec.duration < MIN_DURATION_S or sum(c is not None for c in rec.cmd) < 2:
        raise RecordingError(
            f"recording {p} holds {rec.duration:.2f} s of joint states and "
            f"{sum(c is not None for c in rec.cmd)} position commands: too short to identify anything "
            f"(needs >= {MIN_DURATION_S:g} s with commands)"
        )
    return rec


@dataclass
class Replay:
    """A replay's signals at the recording's stamps."""

    q: np.ndarray
    dq: np.ndarray
    effort: np.ndarray
    gyro: np.ndarray  # at the IMU stamps, base frame, no bias


def gap_of(values: Dict[str, float], latency_s: float = 0.0) -> RealityGap:
    """A RealityGap with the given terms (gap vocabulary names), everything else nominal and noise-free."""
    kwargs = {name: float(v) for name, v in values.items() if name != "command_latency"}
    return replace(RealityGap(), command_latency=float(latency_s), **kwargs)


def replay(
    rec: Recording,
    gap: RealityGap,
    engine: str = "mujoco",
    kp: Optional[np.ndarray] = None,
    kd: Optional[np.ndarray] = None,
    pd_rate: float = PHYSICS_RATE_HZ,
    physics_dt: float = PHYSICS_DT,
) -> Replay:
    """The recording's commands through an engine under ``gap``, sampled at the recording's stamps."""
    from efgcl_interface.command import MotorCommand

    sim = engine_class(engine)(physics_dt, gap, kp, kd, 1.0, 0, pd_rate)
    keyframe_q = sim.true_joints()[0].copy()
    sim.reset_physics(rec.q[0] - keyframe_q)  # the recorded start: the keyframe at the recorded joint angles
    dt_ns = sim.physics_dt_ns
    sim.step_count = int(rec.t_ns[0] // dt_ns)  # the driver clock of the first sample
    zero = np.zeros(robot.NUM_JOINTS)
    n, ni = len(rec.t_ns), len(rec.t_imu_ns)
    q, dq, effort = (np.zeros((n, robot.NUM_JOINTS)) for _ in range(3))
    gyro = np.zeros((ni, 3))
    ci, ii = 0, 0
    t_cmd, cmds = rec.t_cmd_ns, rec.cmd
    for k in range(n):
        t = int(rec.t_ns[k])
        while sim.time_ns < t:
            while ci < len(t_cmd) and t_cmd[ci] <= sim.time_ns:
                target = cmds[ci]
                sim.set_damping() if target is None else sim.command(MotorCommand(target, zero, zero))
                ci += 1
            sim.step(1)
        qk, dqk = sim.true_joints()
        q[k], dq[k], effort[k] = qk, dqk, sim.last_torque
        while ii < ni and rec.t_imu_ns[ii] <= t:  # the drivers stamp the IMU with the joint state's stamp
            gyro[ii] = sim.true_imu()[1]
            ii += 1
    gyro[ii:] = sim.true_imu()[1]
    return Replay(q, dq, effort, gyro)


def residual_parts(rec: Recording, rep: Replay, use_effort: bool = True) -> List[np.ndarray]:
    """The replay minus the recording per signal, (samples, channels) each, divided by its scale (SIGNAL_SCALE).
    The gyro is compared less its mean (a constant bias and a mounting tilt are the estimator's to calibrate, not
    a driver-model term)."""
    parts = [(rep.q - rec.q) / SIGNAL_SCALE["q"], (rep.dq - rec.dq) / SIGNAL_SCALE["dq"]]
    if use_effort and rec.effort is not None:
        parts.append((rep.effort - rec.effort) / SIGNAL_SCALE["effort"])
    if len(rec.gyro):
        d = rep.gyro - rec.gyro
        parts.append((d - d.mean(axis=0)) / SIGNAL_SCALE["gyro"])
    return parts


def flat(parts: Sequence[np.ndarray]) -> np.ndarray:
    """One vector, each channel's samples in time order (so each channel is one stretch of it)."""
    return np.concatenate([p.ravel(order="F") for p in parts])


def stretches(parts: Sequence[np.ndarray]) -> List[int]:
    """The lengths of the time series ``flat`` lays end to end."""
    return [p.shape[0] for p in parts for _ in range(p.shape[1])]


def residual_stretches(rec: Recording, use_effort: bool = True) -> List[int]:
    """The stretches of ``residual(rec, rep)`` for any replay ``rep`` of ``rec`` (residual_parts' layout, read off
    the recording replayed as itself)."""
    effort = rec.effort if rec.effort is not None else np.zeros_like(rec.q)
    return stretches(residual_parts(rec, Replay(rec.q, rec.dq, effort, rec.gyro), use_effort))


def residual(rec: Recording, rep: Replay, use_effort: bool = True) -> np.ndarray:
    return flat(residual_parts(rec, rep, use_effort))


def joint_rmse(rec: Recording, rep: Replay) -> np.ndarray:
    """Per-joint RMSE of the replayed joint positions (rad), robot joint order."""
    return np.sqrt(np.mean((rep.q - rec.q) ** 2, axis=0))


def active_commands(rec: Recording, latency_ns: int, at_ns: np.ndarray) -> np.ndarray:
    """For each time in ``at_ns``: the index of the command the motors held then (-1: damping), by the engine's
    rules (a position command reaches the motors ``latency_ns`` after its stamp; a damping command at once, and
    it drops the commands still on their way)."""
    index = np.full(len(at_ns), -1, dtype=np.int64)
    arrivals = []  # (time it reaches the motors, command index)
    for i, (stamp, target) in enumerate(zip(rec.t_cmd_ns, rec.cmd)):
        if target is None:
            arrivals = [(a, j) for a, j in arrivals if a < stamp]  # what reached the motors before stays history
            arrivals.append((int(stamp), -1))
        else:
            arrivals.append((int(stamp) + latency_ns, i))
    arrivals.sort(key=lambda a: a[0])
    times = np.array([a[0] for a in arrivals], dtype=np.int64)
    which = np.array([a[1] for a in arrivals], dtype=np.int64)
    k = np.searchsorted(times, at_ns, side="right") - 1
    held = k >= 0
    index[held] = which[k[held]]
    return index


def motor_model_effort(
    rec: Recording,
    latency_s: float,
    motor_strength: float,
    no_load_speed: float,
    kp: Optional[np.ndarray] = None,
    kd: Optional[np.ndarray] = None,
    pd_rate: float = PHYSICS_RATE_HZ,
    physics_dt: float = PHYSICS_DT,
) -> np.ndarray:
    """The effort a driver reports at each joint state (the torque of its last PD tick) by the driver model's
    equations (efgcl_interface.actuator.motor_torque), evaluated on the recorded joint states and commands: the
    motor side of the gap, without the rigid-body dynamics. The state at the PD tick is the recorded one moved
    back along its velocity."""
    from efgcl_interface.actuator import motor_torque
    from efgcl_interface.timebase import seconds_to_ns

    kp = robot.KP if kp is None else kp
    kd = robot.KD if kd is None else kd
    dt_ns = seconds_to_ns(physics_dt)
    pd_ns = seconds_to_ns(1.0 / pd_rate)
    tick = ((rec.t_ns - dt_ns) // pd_ns) * pd_ns
    back = ns_to_seconds(1) * (rec.t_ns - tick)[:, None]
    q, dq = rec.q - rec.dq * back, rec.dq
    idx = active_commands(rec, seconds_to_ns(latency_s), tick)
    targets = np.array([c if c is not None else robot.DEFAULT_POSE for c in rec.cmd])  # a damping row: unused
    zero = np.zeros_like(q)
    limit = robot.TORQUE_LIMITS * motor_strength
    driven = motor_torque(q, dq, targets[np.maximum(idx, 0)], zero, zero, kp, kd, 1.0, limit, no_load_speed)
    damped = motor_torque(q, dq, None, zero, zero, kp, kd, 1.0, limit, no_load_speed)
    return np.where((idx >= 0)[:, None], driven, damped)  # -1: damping (active_commands)


def fit_window(rec: Recording) -> int:
    """How many joint states of the recording a replay is compared over: all of a stand; of a motion with a
    flight, up to the touchdown that ends its longest flight (a flip's windup can hop first). An open-loop replay
    of a landing diverges from the recording with the smallest difference in where a foot strikes, and the
    residual after it says more about that luck than about the parameters (with 0.15 s of the landing in the
    window, the cost over rotor inertia and joint friction was rough, with minima far from the true values; up
    to the touchdown it is smooth, its minimum at the truth). The flight phase is the onboard estimator's (efgcl_estimator),
    from the recorded sensors: what a real robot's recording allows."""
    from efgcl_estimator.estimator import SensorPairs, StateEstimator

    pairs = SensorPairs(StateEstimator())
    names = list(robot.JOINT_NAMES)
    events = sorted(
        [(int(t), 0, k) for k, t in enumerate(rec.t_ns)] + [(int(t), 1, k) for k, t in enumerate(rec.t_imu_ns)]
    )
    flying, takeoff, longest = False, 0, (0, None)  # (flight ns, touchdown stamp)
    for stamp, kind, k in events:
        if kind == 0:
            estimate, _ = pairs.joint_state(names, rec.q[k], rec.dq[k], stamp)
        else:
            estimate, _ = pairs.imu(rec.imu_quat[k], rec.gyro[k], rec.acc[k], stamp)
        if estimate is None:
            continue
        if estimate.flight and not flying:
            flying, takeoff = True, stamp
        elif flying and not estimate.flight:
            flying = False
            if stamp - takeoff > longest[0]:
                longest = (stamp - takeoff, stamp)
    if longest[1] is None:
        return len(rec.t_ns)
    return int(np.searchsorted(rec.t_ns, longest[1], side="right"))


# a recording whose commands turn back this many times (the median joint), with no flight, is a slow excitation
EXCITATION_REVERSALS = 4
REVERSAL_HYSTERESIS = 0.02  # rad a target must move back before it counts as a turn (a stand-up's never does)


def reversals(rec: Recording) -> int:
    """How often the commanded joint targets turn back (by more than REVERSAL_HYSTERESIS), for the median joint:
    0 for a stand-up and a stand (their targets move one way, then hold), several for a squat."""
    targets = np.array([c for c in rec.cmd if c is not None])
    counts = []
    for x in targets.T:
        turns, direction, extreme = 0, 0, x[0] if len(x) else 0.0  # direction 0: not moved by the hysteresis yet
        for v in x:
            if direction == 0:
                if abs(v - extreme) > REVERSAL_HYSTERESIS:
                    direction, extreme = (1 if v > extreme else -1), v
            elif (v - extreme) * direction > 0:  # further the same way
                extreme = v
            elif abs(v - extreme) > REVERSAL_HYSTERESIS:  # back by more than the hysteresis: a turn
                turns, direction, extreme = turns + 1, -direction, v
        counts.append(turns)
    return int(np.median(counts)) if counts else 0


def recording_kind(rec: Recording, window_n: int) -> str:
    """What a recording identifies, by its content (results/identify.md): "motion" (a flight: the motors and the
    rotor inertia), "excitation" (no flight, the joints turning back and forth slowly: the joints' dry
    friction), or "stand"."""
    if window_n < len(rec.t_ns):
        return "motion"
    return "excitation" if reversals(rec) >= EXCITATION_REVERSALS else "stand"


def window(rec: Recording, n: int) -> Recording:
    """The recording's first ``n`` joint states (and the IMU samples up to the last of them)."""
    m = int(np.searchsorted(rec.t_imu_ns, rec.t_ns[n - 1], side="right"))
    return replace(
        rec,
        t_ns=rec.t_ns[:n],
        q=rec.q[:n],
        dq=rec.dq[:n],
        effort=None if rec.effort is None else rec.effort[:n],
        t_imu_ns=rec.t_imu_ns[:m],
        gyro=rec.gyro[:m],
        acc=rec.acc[:m],
        imu_quat=rec.imu_quat[:m],
    )


def window_replay(rep: Replay, rec: Recording, n: int) -> Replay:
    m = int(np.searchsorted(rec.t_imu_ns, rec.t_ns[n - 1], side="right"))
    return Replay(rep.q[:n], rep.dq[:n], rep.effort[:n], rep.gyro[:m])
