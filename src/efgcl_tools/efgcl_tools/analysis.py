"""Read a recorded run back (with mcap's own reader) and compute task metrics.

Used by the demo, the end-to-end test and the comparison report. Works on any
recording that follows the driver contract; ground-truth metrics need the
simulator's /sim/com and /sim/ground_truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
from efgcl_estimator.verdict import EstimatedRun, estimated_metrics

from efgcl_interface import topics
from efgcl_interface.joints import JointOrder
from efgcl_interface.success import SuccessTest, airborne_apex, airborne_time, tilt
from efgcl_interface.timebase import StampOrderError, check_increasing, last_restart, ns_to_seconds, stamp_ns


class RecordingError(ValueError):
    """The recording cannot be read; the message says why."""


@dataclass
class Run:
    path: str
    t_js: np.ndarray = field(default_factory=lambda: np.zeros(0))  # driver stamps
    js_log_t: np.ndarray = field(default_factory=lambda: np.zeros(0))  # recorder clock at arrival
    joint_names: List[str] = field(default_factory=list)
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    dq: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    t_cmd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q_cmd: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    t_imu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    imu_quat: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    imu_gyro: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    imu_acc: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    t_com: np.ndarray = field(default_factory=lambda: np.zeros(0))
    com: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    t_gt: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gt_quat: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    gt_ang_vel: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # base frame
    t_rot: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rotation: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # sim/rotation: rad about base x, y, z
    estimate: Optional["EstimatedRun"] = None  # the onboard estimate's topics, where recorded (efgcl_estimator)
    states: List = field(default_factory=list)  # (t, state)
    run_start: Optional[float] = None  # policy start on the driver clock, from /diagnostics
    run_start_last: Optional[float] = None  # the last one reported (a recording over several episodes)

    def state_time(self, state: str) -> Optional[float]:
        return next((t for t, s in self.states if s == state), None)


def _after_last_restart(rows):
    """The rows (stamp first) from the driver clock's last restart on."""
    return rows[last_restart([r[0] for r in rows]) :]


def recording_files(path: str):
    """(path, its MCAP files) of a recording, a file or a split bag's folder; RecordingError if it is neither."""
    from efgcl_recording.mcap_io import bag_files

    p = Path(path)
    if not p.exists():
        raise RecordingError(f"recording {p} does not exist")
    try:
        return p, bag_files(str(p))
    except ValueError as exc:
        raise RecordingError(str(exc)) from None


def corrupt(p: Path, exc: Exception) -> RecordingError:
    """The one-line refusal of a recording whose reading raised ``exc`` (the mcap reader raises many kinds on a
    corrupt chunk: zstd, struct, CRC, ...)."""
    first = (str(exc).strip().splitlines() or [""])[0][:160]
    return RecordingError(
        f"recording {p} is corrupt or truncated: {type(exc).__name__}: {first}"
        f" (a recording whose recorder was killed can be repaired: mcap_repair {p})"
    )


def decoded(files):
    """(schema, channel, message, decoded) of every file in turn."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    for file in files:
        with open(file, "rb") as f:
            yield from make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()


def load_run(path: str, after_restart: bool = False) -> Run:
    """Read a recording; refuses one whose sensor or /clock stamps do not strictly increase.
    ``after_restart``: a recording that spans a driver reset (a campaign trial) is read from the
    driver's last clock restart on, and must strictly increase from there."""
    p, files = recording_files(path)
    run = Run(str(p))
    js, cmd, imu, com, gt, rot, clock = [], [], [], [], [], [], []
    est = {name: [] for name in topics.ESTIMATED}  # (stamp, values) in recorded order, per estimated topic
    try:
        for _, channel, message, msg in decoded(files):
            topic = topics.base_name(channel.topic)
            log_t = message.log_time * 1e-9
            if topic == topics.JOINT_STATES:
                js.append((stamp_ns(msg.header.stamp), list(msg.name), list(msg.position), list(msg.velocity), log_t))
            elif topic == topics.JOINT_COMMANDS and len(msg.position):
                cmd.append((log_t, list(msg.name), list(msg.position)))
            elif topic == topics.IMU:
                o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
                imu.append((stamp_ns(msg.header.stamp), [o.w, o.x, o.y, o.z], [w.x, w.y, w.z], [a.x, a.y, a.z]))
            elif topic == topics.COM:
                com.append((stamp_ns(msg.header.stamp), [msg.point.x, msg.point.y, msg.point.z]))
            elif topic == topics.GROUND_TRUTH:
                o, w = msg.pose.pose.orientation, msg.twist.twist.angular
                gt.append((stamp_ns(msg.header.stamp), [o.w, o.x, o.y, o.z], [w.x, w.y, w.z]))
            elif topic == topics.ROTATION:
                rot.append((stamp_ns(msg.header.stamp), [msg.vector.x, msg.vector.y, msg.vector.z]))
            elif topic == topics.CLOCK:
                clock.append(stamp_ns(msg.clock))
            elif topic == topics.ODOM:
                o = msg.pose.pose.orientation
                est[topic].append((stamp_ns(msg.header.stamp), [o.w, o.x, o.y, o.z]))
            elif topic == topics.ESTIMATE_COM:
                est[topic].append((stamp_ns(msg.header.stamp), [msg.point.x, msg.point.y, msg.point.z]))
            elif topic == topics.ESTIMATE_ROTATION:
                est[topic].append((stamp_ns(msg.header.stamp), [msg.vector.x, msg.vector.y, msg.vector.z]))
            elif topic == topics.ESTIMATE_CONTACTS:
                est[topic].append((stamp_ns(msg.header.stamp), not any(e > 0.5 for e in msg.effort)))
            elif topic == topics.POLICY_STATE:
                run.states.append((log_t, msg.data))
            elif topic == topics.DIAGNOSTICS:
                for status in msg.status:
                    for kv in status.values:
                        if kv.key == "run_start_driver_time":
                            if run.run_start is None:
                                run.run_start = float(kv.value)
                            run.run_start_last = float(kv.value)
    except Exception as exc:  # the mcap reader raises many kinds on a corrupt chunk
        raise corrupt(p, exc) from None
    if not js:
        raise RecordingError(f"recording {p} has no {topics.JOINT_STATES}: not a driver-contract recording")
    if after_restart:
        js, imu, com, gt, rot = (_after_last_restart(rows) for rows in (js, imu, com, gt, rot))
        clock = clock[last_restart(clock) :]
        first = js[0][4]  # unstamped rows count from the recorder's arrival time of the first joint state
        cmd = [r for r in cmd if r[0] >= first]
        run.states = [r for r in run.states if r[0] >= first]
        run.run_start = run.run_start_last
    for name, stamps in (
        (topics.JOINT_STATES, [x[0] for x in js]),
        (topics.IMU, [x[0] for x in imu]),
        (topics.COM, [x[0] for x in com]),
        (topics.GROUND_TRUTH, [x[0] for x in gt]),
        (topics.ROTATION, [x[0] for x in rot]),
        (topics.CLOCK, clock),
    ):
        try:
            check_increasing(stamps, f"{name} stamps")
        except StampOrderError as exc:
            raise RecordingError(
                f"recording {p}: {exc}; the driver clock stepped back, so the run cannot be integrated or judged"
            ) from None
    run.joint_names = js[0][1]
    joint_order = JointOrder(run.joint_names)

    def order(names):
        reason = joint_order.mismatch(names, "the first joint state")
        if reason:
            raise RecordingError(f"recording {p}: {reason}")
        return joint_order.taken_from(names)

    if after_restart:
        est = {name: _after_last_restart(rows) for name, rows in est.items()}
    run.estimate = _estimated_run({name: dict(rows) for name, rows in est.items()})
    run.t_js = ns_to_seconds(np.array([x[0] for x in js], dtype=np.int64))
    run.js_log_t = np.array([x[4] for x in js])
    run.q = np.array([np.asarray(x[2])[order(x[1])] for x in js])
    run.dq = np.array([np.asarray(x[3])[order(x[1])] for x in js])
    if cmd:
        run.t_cmd = np.array([x[0] for x in cmd])
        run.q_cmd = np.array([np.asarray(x[2])[order(x[1])] for x in cmd])
    if imu:
        run.t_imu = ns_to_seconds(np.array([x[0] for x in imu], dtype=np.int64))
        run.imu_quat = np.array([x[1] for x in imu])
        run.imu_gyro = np.array([x[2] for x in imu])
        run.imu_acc = np.array([x[3] for x in imu])
    if com:
        run.t_com = ns_to_seconds(np.array([x[0] for x in com], dtype=np.int64))
        run.com = np.array([x[1] for x in com])
    if gt:
        run.t_gt = ns_to_seconds(np.array([x[0] for x in gt], dtype=np.int64))
        run.gt_quat = np.array([x[1] for x in gt])
        run.gt_ang_vel = np.array([x[2] for x in gt])
    if rot:
        run.t_rot = ns_to_seconds(np.array([x[0] for x in rot], dtype=np.int64))
        run.rotation = np.array([x[1] for x in rot])
    return run


def _estimated_run(est: Dict[str, Dict]) -> Optional[EstimatedRun]:
    """The estimate's series from its four topics (stamp -> values; the samples all four hold); None when the
    recording has no estimate."""
    stamps = set(est[topics.ESTIMATE_COM])
    for name in topics.ESTIMATED:
        stamps &= set(est[name])
    if len(stamps) < 3:
        return None
    ordered = sorted(stamps)
    return EstimatedRun(
        t=ns_to_seconds(np.array(ordered, dtype=np.int64)),
        com=np.array([est[topics.ESTIMATE_COM][s] for s in ordered]),
        orientation=np.array([est[topics.ODOM][s] for s in ordered]),
        rotation=np.array([est[topics.ESTIMATE_ROTATION][s] for s in ordered]),
        flight=np.array([est[topics.ESTIMATE_CONTACTS][s] for s in ordered], dtype=bool),
    )


def estimate_from_sensors(run: Run) -> Optional[EstimatedRun]:
    """The onboard estimate of a recording made without the estimator: the estimator (efgcl_estimator, the
    node's and the `estimate` tool's code) over its joint states and IMU samples, paired by stamp."""
    from efgcl_estimator.estimator import SensorPairs, StateEstimator

    if not len(run.t_imu) or not len(run.imu_acc):
        return None
    pairs = SensorPairs(StateEstimator(run.joint_names))
    js_ns = np.round(run.t_js * 1e9).astype(np.int64)
    imu_ns = np.round(run.t_imu * 1e9).astype(np.int64)
    rows, i = [], 0
    for k, stamp in enumerate(js_ns):  # both streams in stamp order: each joint state, then the IMU up to it
        while i < len(imu_ns) and imu_ns[i] <= stamp:
            e, _ = pairs.imu(run.imu_quat[i], run.imu_gyro[i], run.imu_acc[i], int(imu_ns[i]))
            rows += [e] if e is not None else []
            i += 1
        e, _ = pairs.joint_state(run.joint_names, run.q[k], run.dq[k], int(stamp))
        rows += [e] if e is not None else []
    if len(rows) < 3:
        return None
    return EstimatedRun(
        t=ns_to_seconds(np.array([e.stamp_ns for e in rows], dtype=np.int64)),
        com=np.array([e.com for e in rows]),
        orientation=np.array([e.orientation for e in rows]),
        rotation=np.array([e.rotation for e in rows]),
        flight=np.array([e.flight for e in rows], dtype=bool),
    )


def judge_run(run: Run, test: SuccessTest, target: float, episode_length: float) -> Dict:
    """A recorded motion's verdicts: from the onboard estimate (what a robot can say: the recorded estimate, or
    the estimator run over the recorded sensors) and from ground truth (what the simulator knows) where the
    recording has it, and whether they agree. ``success``: the ground truth's where it exists (it checks the
    estimate), else the estimate's; ``source`` names it."""
    out: Dict = {}
    gt = est = None
    if len(run.t_gt) and len(run.t_com):
        gt = motion_metrics(run, test, target, episode_length)
    t0 = policy_start(run)
    estimate, note = run.estimate, None
    if estimate is not None and estimate.t[-1] < min(t0 + episode_length, run.t_js[-1]):
        # the node's estimate was recorded only in part (a node behind a lockstep graph when its recorder
        # stopped): the estimator's own code over the recorded sensors instead, and said
        note = (
            f"the recorded estimate ends at {estimate.t[-1]:.3f} s, before the motion's end: estimated from the "
            "recorded sensors"
        )
        estimate = None
    elif estimate is not None and estimate.t[0] > t0:
        # it starts after the motion's start (a recorder that matched the estimator's writers late: seen for the
        # first 1.0 s of a campaign's first trial under load; the stand before the motion is where it is missed)
        note = (
            f"the recorded estimate starts at {estimate.t[0]:.3f} s, after the motion's start at {t0:.3f} s: "
            "estimated from the recorded sensors"
        )
        estimate = None
    recorded = estimate is not None
    if estimate is None:
        estimate = estimate_from_sensors(run)
    if estimate is not None:
        try:
            est = estimated_metrics(estimate, test, target, t0, episode_length)
        except ValueError as exc:  # no estimate of the motion: no onboard verdict, said
            out["estimate_error"] = str(exc)
        else:
            est["estimate_recorded"] = recorded
            if note:
                est["estimate_note"] = note
    if gt is None and est is None:
        if "estimate_error" in out:
            raise RecordingError(f"{run.path}: {out['estimate_error']}")
        raise RecordingError(
            f"{run.path} has neither ground truth ({topics.GROUND_TRUTH}, {topics.COM}) nor the sensors to "
            f"estimate from ({topics.JOINT_STATES}, {topics.IMU})"
        )
    out.update(gt if gt is not None else est)
    out["source"] = "ground truth" if gt is not None else "onboard estimate"
    if est is not None:
        out["estimate"] = est
    if gt is not None and est is not None:
        out["verdicts_agree"] = bool(gt["success"] == est["success"])
    return out


GRAVITY = 9.81
BALLISTIC_TOL = 1.0  # m/s^2: the CoM is in free flight while its vertical acceleration is within this of -g


@dataclass
class Motion:
    """The policy's motion window on the driver clock, with the ground truth around it."""

    t0: float  # policy start
    base_com_z: float  # CoM height while standing before the start (median of the last 0.5 s)
    h_end: float  # CoM height error at the end of the motion
    tilt_end: float  # base tilt at the end of the motion


def policy_start(run: Run) -> float:
    """The policy start on the driver clock: the node's own report (/diagnostics run_start, the driver's
    stamp in sensor-synchronous mode) when present, else the RUNNING event mapped onto the driver clock."""
    if run.run_start is not None:
        return run.run_start
    from efgcl_policy_node.controller import State

    start = run.state_time(State.RUNNING)
    if start is None:
        raise RecordingError(f"{run.path}: the policy never reached RUNNING (states {[s for _, s in run.states]})")
    return driver_time_at(run, start)


def motion_window(run: Run, episode_length: float) -> Motion:
    if not len(run.t_gt) or not len(run.t_com):
        raise RecordingError(f"{run.path} has no ground truth ({topics.GROUND_TRUTH}, {topics.COM})")
    t0 = policy_start(run)
    if not np.any((run.t_com >= t0) & (run.t_com <= t0 + episode_length)):
        raise RecordingError(f"{run.path}: no ground truth during the motion")
    before = (run.t_com >= t0 - 0.5) & (run.t_com < t0)
    base = float(np.median(run.com[before, 2])) if before.any() else float(run.com[run.t_com >= t0][0, 2])
    h_end = float(run.com[run.t_com <= t0 + episode_length][-1, 2] - base)
    tilt_end = float(tilt(run.gt_quat[run.t_gt <= t0 + episode_length][-1]))
    return Motion(t0, base, h_end, tilt_end)


def free_fall(t: np.ndarray, z: np.ndarray):
    """A recording's airborne detector: for samples 1..n-2, whether the CoM falls freely (its vertical
    acceleration within BALLISTIC_TOL of -g: no contact force acts), and each one's duration."""
    if len(t) < 3:
        return np.zeros(0, dtype=bool), np.zeros(0)
    dt = np.diff(t)
    acc = np.diff(np.diff(z) / dt) / dt[1:]
    return np.abs(acc + GRAVITY) < BALLISTIC_TOL, dt[1:]


def ballistic_time(t: np.ndarray, z: np.ndarray) -> float:
    """Seconds in which the CoM falls freely: the flight time, as success.airborne_time counts it."""
    free, dt = free_fall(t, z)
    return float(airborne_time(free, dt)) if len(free) else 0.0


def motion_metrics(run: Run, test: SuccessTest, target: float, episode_length: float) -> Dict:
    """The task metrics of a recorded motion, judged by the student's own success test (ground truth)."""
    m = motion_window(run, episode_length)
    sel = (run.t_com >= m.t0) & (run.t_com <= m.t0 + episode_length)
    flight = ballistic_time(run.t_com[sel], run.com[sel, 2])
    dt = np.diff(run.t_com[sel])
    gaps = int(np.sum(dt > 1.5 * np.median(dt))) if len(dt) else 0  # lost ground-truth samples: say so
    out = {
        "target": target,
        "landing_height_error_m": m.h_end,
        "tilt_at_end_rad": m.tilt_end,
        "ground_truth_gaps": gaps,
        "landed_upright": bool(m.tilt_end < test.upright_tilt),
        "ballistic_time_s": flight,
        "policy_start_driver_time_s": m.t0,
        "success_test": test.describe(),
    }
    if test.kind == "jump_height":
        # the highest rise while airborne (success.airborne_apex, as training measures it)
        free, _ = free_fall(run.t_com[sel], run.com[sel, 2])
        x = float(airborne_apex(run.com[sel, 2][1:-1] - m.base_com_z, free))
        out.update({"apex_m": x, "apex_error_m": x - target})
    else:
        if len(run.t_rot):  # the driver's own integral at the physics rate: from the start to the episode's end
            before, upto = run.t_rot <= m.t0, run.t_rot <= m.t0 + episode_length
            start = run.rotation[before][-1] if before.any() else run.rotation[0]
            x = float(test.rotation_sign * (run.rotation[upto][-1, test.axis_index] - start[test.axis_index]))
        else:  # an older recording: the sampled base rate integrated afterwards
            g = (run.t_gt >= m.t0) & (run.t_gt <= m.t0 + episode_length)
            t, w = run.t_gt[g], run.gt_ang_vel[g, test.axis_index]
            x = float(test.rotation_sign * np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(t)))
        out.update({"axis": test.rotation_axis, "rotation_rad": x, "rotation_error_rad": x - target})
    out["success"] = bool(test.judge(target, x, m.h_end, m.tilt_end, flight))
    if gaps:  # lost ground-truth samples make the flight time and the rotation unreliable: no verdict of success
        out["success"] = False
        out["judgement_error"] = f"{gaps} gaps in the recorded ground truth during the motion (samples lost)"
    return out


def describe_metrics(m: Dict) -> str:
    """One line: the task variable against its target, the landing, the verdict."""
    if "apex_m" in m:
        what = f"apex {m['apex_m']:.3f} m vs target {m['target']:.3f} m (error {m['apex_error_m']:+.3f} m)"
    else:
        what = f"rotation {m['rotation_rad']:.2f} rad vs target {m['target']:.2f} rad (error {m['rotation_error_rad']:+.2f})"
    return (
        f"{what}, landing height error {m['landing_height_error_m']:+.3f} m, "
        f"{'landed upright' if m['landed_upright'] else 'did NOT land upright'} (tilt {m['tilt_at_end_rad']:.2f} rad), "
        f"{m['ballistic_time_s']:.2f} s ballistic: {'SUCCESS' if m['success'] else 'FAILURE'}"
        + (f" ({m['judgement_error']})" if "judgement_error" in m else "")
    )


def driver_time_at(run: Run, recorder_time: float) -> float:
    """Driver-clock time at a recorder-clock instant (events such as /policy/state carry no stamp):
    interpolated between the arrival times and stamps of the joint states."""
    return float(np.interp(recorder_time, run.js_log_t, run.t_js))
