"""Read a recorded run back (with mcap's own reader) and compute task metrics.

Used by the demo, the end-to-end test and the comparison report. Works on any
recording that follows the driver contract; ground-truth metrics need the
simulator's /sim/com and /sim/ground_truth.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
from .stamps import stamp_seconds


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
    t_com: np.ndarray = field(default_factory=lambda: np.zeros(0))
    com: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    t_gt: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gt_quat: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    gt_ang_vel: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # base frame
    states: List = field(default_factory=list)  # (t, state)

    def state_time(self, state: str) -> Optional[float]:
        return next((t for t, s in self.states if s == state), None)


def _stamp(msg) -> float:
    return stamp_seconds(msg.header.stamp)


def load_run(path: str) -> Run:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"recording {p} does not exist")
    run = Run(str(p))
    js, cmd, imu, com, gt = [], [], [], [], []
    try:
        with open(p, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, message, msg in reader.iter_decoded_messages():
                topic = channel.topic
                log_t = message.log_time * 1e-9
                if topic == "/joint_states":
                    js.append((_stamp(msg), list(msg.name), list(msg.position), list(msg.velocity), log_t))
                elif topic == "/joint_commands" and len(msg.position):
                    cmd.append((log_t, list(msg.name), list(msg.position)))
                elif topic == "/imu/data":
                    o, w = msg.orientation, msg.angular_velocity
                    imu.append((_stamp(msg), [o.w, o.x, o.y, o.z], [w.x, w.y, w.z]))
                elif topic == "/sim/com":
                    com.append((_stamp(msg), [msg.point.x, msg.point.y, msg.point.z]))
                elif topic == "/sim/ground_truth":
                    o, w = msg.pose.pose.orientation, msg.twist.twist.angular
                    gt.append((_stamp(msg), [o.w, o.x, o.y, o.z], [w.x, w.y, w.z]))
                elif topic == "/policy/state":
                    run.states.append((log_t, msg.data))
    except (McapError, EOFError, ValueError, OSError, AssertionError, KeyError) as exc:
        raise RecordingError(f"recording {p} is corrupt or truncated: {type(exc).__name__}: {exc}") from None
    if not js:
        raise RecordingError(f"recording {p} has no /joint_states: not a driver-contract recording")
    run.joint_names = js[0][1]
    order = lambda names: [names.index(n) for n in run.joint_names]  # noqa: E731
    run.t_js = np.array([x[0] for x in js])
    run.js_log_t = np.array([x[4] for x in js])
    run.q = np.array([np.asarray(x[2])[order(x[1])] for x in js])
    run.dq = np.array([np.asarray(x[3])[order(x[1])] for x in js])
    if cmd:
        run.t_cmd = np.array([x[0] for x in cmd])
        run.q_cmd = np.array([np.asarray(x[2])[order(x[1])] for x in cmd])
    if imu:
        run.t_imu = np.array([x[0] for x in imu])
        run.imu_quat = np.array([x[1] for x in imu])
        run.imu_gyro = np.array([x[2] for x in imu])
    if com:
        run.t_com = np.array([x[0] for x in com])
        run.com = np.array([x[1] for x in com])
    if gt:
        run.t_gt = np.array([x[0] for x in gt])
        run.gt_quat = np.array([x[1] for x in gt])
        run.gt_ang_vel = np.array([x[2] for x in gt])
    return run


def tilt_of(quat_wxyz: np.ndarray) -> np.ndarray:
    """Angle between the body z axis and world z, for (N, 4) quaternions."""
    w, x, y, z = quat_wxyz.T
    return np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))


UPRIGHT_TILT = 0.35  # rad: landed upright below this tilt of the base


@dataclass
class Motion:
    """The policy's motion window on the driver clock, with the ground truth around it."""

    t0: float  # policy start
    base_com_z: float  # CoM height while standing before the start (median of the last 0.5 s)
    h_end: float  # CoM height error at the end of the motion
    tilt_end: float  # base tilt at the end of the motion


def motion_window(run: Run, episode_length: float) -> Motion:
    if not len(run.t_gt) or not len(run.t_com):
        raise RecordingError(f"{run.path} has no ground truth (/sim/ground_truth, /sim/com)")
    start = run.state_time("RUNNING")
    if start is None:
        raise RecordingError(f"{run.path}: the policy never reached RUNNING (states {[s for _, s in run.states]})")
    t0 = driver_time_at(run, start)
    if not np.any((run.t_com >= t0) & (run.t_com <= t0 + episode_length)):
        raise RecordingError(f"{run.path}: no ground truth during the motion")
    before = (run.t_com >= t0 - 0.5) & (run.t_com < t0)
    base = float(np.median(run.com[before, 2])) if before.any() else float(run.com[run.t_com >= t0][0, 2])
    h_end = float(run.com[run.t_com <= t0 + episode_length][-1, 2] - base)
    tilt_end = float(tilt_of(run.gt_quat[run.t_gt <= t0 + episode_length][-1:])[0])
    return Motion(t0, base, h_end, tilt_end)


def _landing(m: Motion) -> Dict:
    return {"landing_height_error_m": m.h_end, "tilt_at_end_rad": m.tilt_end,
            "landed_upright": bool(m.tilt_end < UPRIGHT_TILT), "policy_start_driver_time_s": m.t0}


def jump_metrics(run: Run, target: float, episode_length: float = 2.0) -> Dict:
    """Apex of the CoM rise after the policy start, landing height and uprightness (ground truth)."""
    m = motion_window(run, episode_length)
    sel = (run.t_com >= m.t0) & (run.t_com <= m.t0 + episode_length)
    apex = float(run.com[sel, 2].max() - m.base_com_z)
    ok = abs(apex - target) < 0.1 and abs(m.h_end) < 0.1 and m.tilt_end < UPRIGHT_TILT
    return {"target_m": target, "apex_m": apex, "apex_error_m": apex - target, **_landing(m), "success": bool(ok)}


def flip_metrics(run: Run, axis: str, target: float = 2 * math.pi, episode_length: float = 2.5) -> Dict:
    """Rotation accumulated from the ground-truth base rate during the motion (as in training:
    backflip = nose up = -y, lateral flip = right side up = -x), landing height and uprightness."""
    m = motion_window(run, episode_length)
    sel = (run.t_gt >= m.t0) & (run.t_gt <= m.t0 + episode_length)
    t, w = run.t_gt[sel], run.gt_ang_vel[sel, {"pitch": 1, "roll": 0}[axis]]
    rotation = float(-np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(t)))
    ok = abs(rotation - target) < 0.3 and abs(m.h_end) < 0.1 and m.tilt_end < UPRIGHT_TILT
    return {"axis": axis, "target_rad": target, "rotation_rad": rotation, "rotation_error_rad": rotation - target,
            **_landing(m), "success": bool(ok)}


def driver_time_at(run: Run, recorder_time: float) -> float:
    """Driver-clock time at a recorder-clock instant (events such as /policy/state carry no stamp):
    interpolated between the arrival times and stamps of the joint states."""
    return float(np.interp(recorder_time, run.js_log_t, run.t_js))
