"""A motion judged from the onboard estimate, by the student's own success test (efgcl_interface.success): what a
robot with encoders and an IMU can say of its own jump or flip. numpy only; the same arithmetic as the ground-truth
judgement of efgcl_tools.analysis, on the estimated centre of mass, orientation, rotation and flight phase."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import numpy as np

from efgcl_interface.success import SuccessTest, airborne_apex, airborne_time, tilt


@dataclass
class EstimatedRun:
    """The estimate's time series (driver clock, s), as the estimator publishes it."""

    t: np.ndarray  # (n,)
    com: np.ndarray  # (n, 3) whole-body centre of mass, odom frame
    orientation: np.ndarray  # (n, 4) base, w-x-y-z
    rotation: np.ndarray  # (n, 3) rad accumulated about base x, y, z
    flight: np.ndarray  # (n,) bool: no foot on the ground

    def __len__(self) -> int:
        return len(self.t)


def estimated_metrics(run: EstimatedRun, test: SuccessTest, target: float, t0: float, episode_length: float) -> Dict:
    """The task metrics of the motion that started at ``t0`` (driver clock), from the estimate."""
    if len(run) < 3:
        raise ValueError("the recording holds no estimate (run the estimator, or `estimate` it offline)")
    before = (run.t >= t0 - 0.5) & (run.t < t0)
    sel = (run.t >= t0) & (run.t <= t0 + episode_length)
    if not sel.any():
        raise ValueError("no estimate during the motion")
    base = float(np.median(run.com[before, 2])) if before.any() else float(run.com[sel][0, 2])
    end = np.nonzero(sel)[0][-1]
    h_end = float(run.com[end, 2] - base)
    tilt_end = float(tilt(run.orientation[end]))
    dt = np.diff(run.t[sel], append=run.t[sel][-1])
    flight = float(airborne_time(run.flight[sel], dt))
    out = {
        "target": target,
        "landing_height_error_m": h_end,
        "tilt_at_end_rad": tilt_end,
        "landed_upright": bool(tilt_end < test.upright_tilt),
        "ballistic_time_s": flight,
        "policy_start_driver_time_s": t0,
        "source": "onboard estimate",
        "success_test": test.describe(),
    }
    if test.kind == "jump_height":
        x = float(airborne_apex(run.com[sel, 2] - base, run.flight[sel]))
        out.update({"apex_m": x, "apex_error_m": x - target})
    else:
        first = np.nonzero(sel)[0][0]
        start = first - 1 if first > 0 else first  # the rotation accumulated from the sample before the start
        x = float(test.rotation_sign * (run.rotation[end, test.axis_index] - run.rotation[start, test.axis_index]))
        out.update({"axis": test.rotation_axis, "rotation_rad": x, "rotation_error_rad": x - target})
    out["success"] = bool(test.judge(target, x, h_end, tilt_end, flight))
    return out
