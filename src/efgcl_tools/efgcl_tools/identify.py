"""Learn the reality gap from a robot's own recordings: the driver model's gap terms fitted to what a real robot
records, by MuJoCo's system identification toolbox (``mujoco.sysid``).

    ros2 run efgcl_tools identify BAG... --out DIR [--terms a,b] [--policy STUDENT.pt] [--force]

Reads ``joint_states`` (with the effort a driver reports), ``imu/data``, ``joint_commands`` and ``policy/state``
(efgcl_tools.identify_replay); nothing under ``sim/``. Two stages, each one ``mujoco.sysid.optimize`` over
``mujoco.sysid.Parameter``s, with the 95 % intervals of ``mujoco.sysid.calculate_intervals``:

1. **The motors** (command latency, motor strength, the torque-speed line), from the effort the driver reports:
   the driver model's torque equation (efgcl_interface.actuator.motor_torque) on the recorded joint states and
   commands. The latency is a whole number of physics steps in the driver model, which a finite-difference
   Jacobian cannot see, so it is scanned (every step up to MAX_LATENCY_S) and its interval is the set of
   latencies whose cost stays within the 95 % F-bound of the best. Without a recorded effort these terms join
   stage 2.
2. **The body** (the robot's mass scale and a payload, rotor inertia, foot friction, joint dry friction), by
   replaying the recorded commands through the MuJoCo driver (efgcl_driver_shell.engine on
   efgcl_sim_bridge.simulator) from the recorded start and matching joint positions, velocities, efforts and the
   gyro, over each recording's window (identify_replay.fit_window). A search by scans finds the basin first and
   the toolbox's optimizer polishes it (why: above START_GRID). The joints' dry friction shows only in a slow
   motion with the feet on the ground (efgcl_tools.excitation; identify_replay.recording_kind tells one by its
   content): where one is given, the friction and the load are fitted on it alone first, then every other term
   on all recordings with that friction held.

Where the toolbox does not fit: its rollout (``sysid_rollout``) drives MuJoCo actuators with the recorded
controls and its parameters modify an ``MjSpec``; this driver model is a PD loop at its own rate behind a
latency queue and a torque-speed line, in Python, so the residual here is our own replay and the parameters are
gap-vocabulary values. ``calculate_intervals`` assumes independent residuals and a right model; a replay's
residuals are correlated in time, so each interval is widened by the square root of their correlation time, and
a model-error floor (MODEL_ERROR) is added in quadrature.

Writes DIR/identified.json (terms with value and 95 % interval; the terms the recordings cannot tell apart),
DIR/gaps.yaml (a campaign gap file centred on the values), DIR/train_override.yaml (the training
randomisation), DIR/report.md with its plots.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from efgcl_interface.command import PHYSICS_RATE_HZ
from efgcl_interface.gaps import GAPS, NOMINAL
from kleiyn_description import robot

from . import identify_replay as ir

MAX_LATENCY_S = 0.05
# a term whose 95 % interval is wider than this share of its value is not told apart by the recordings
UNIDENTIFIED_SPREAD = 0.5
UNIDENTIFIED_HALF_WIDTH = {"payload_mass": 0.5}  # kg
# The model error of a replay fit, as a share of each value (95 % half-width), added in quadrature to the toolbox's
# statistical interval: that interval assumes the model is right and the residual is noise, and on the calibration
# draws (config/identify/draws.yaml, seed 34, five draws; not the recovery draws of seed 33) it was 10-100 times
# narrower than the errors. Each share: the largest relative error of the term over those draws x 1.5 (at least
# 0.5 %). Measured errors, largest of five: motor strength 0.1 %, no-load speed 2.6 %, rotor inertia 10.7 %, foot
# friction 3.6 %, joint friction 84 % (a 0.05 Nm friction in torques of 10-25 Nm), the robot's mass scale 4.8 %
# and the payload 1.0 kg (they trade against each other), their sum 1.1 %.
MODEL_ERROR = {
    "motor_strength": 0.005,
    "motor_no_load_speed": 0.039,
    "mass_scale": 0.072,
    "total_mass": 0.017,
    "rotor_inertia_scale": 0.16,
    "friction_scale": 0.054,
    "joint_friction_scale": 1.26,
}
# With a slow excitation among the recordings (identify_replay.recording_kind; efgcl_tools.excitation), the load and
# the joints' friction are fitted on it first and every term's error changes: the floors of that case, by the same
# rule on the same calibration draws (seed 34) recorded with a Jump, a Backflip and the excitation
# (scripts/identify_calibrate.py writes this line from those runs; "payload_kg" is the payload's, in kg).
MODEL_ERROR_EXCITED = {  # by scripts/identify_calibrate.py (results/identify.md)
    "motor_strength": 0.005,
    "motor_no_load_speed": 0.039,
    "mass_scale": 0.046,
    "total_mass": 0.012,
    "rotor_inertia_scale": 0.183,
    "friction_scale": 0.12,
    "joint_friction_scale": 0.133,
    "payload_kg": 1.0,
}
MODEL_ERROR_KG = 1.5  # payload_mass: 1.0 kg x 1.5
F95_1 = 3.84  # the 95 % bound of a chi-square with one degree of freedom (the latency's profile)


@dataclass(frozen=True)
class Fitted:
    """A gap term identify fits: the optimizer's variable, its bounds, and how it maps to the term's value."""

    term: str
    stage: str  # "motor" or "body"
    start: float
    low: float
    high: float
    inverse: bool = False  # the variable is 1 / value (the torque-speed line: no line is 0, not infinity)

    def value(self, x: float) -> float:
        if not self.inverse:
            return float(x)
        return 1.0 / x if x > 1e-9 else 0.0


FITTED: Tuple[Fitted, ...] = (
    Fitted("motor_strength", "motor", 1.0, 0.3, 3.0),
    # variable: 1 / no-load speed (s/rad), 0 = no line; a line at 5 rad/s is the slowest allowed
    Fitted("motor_no_load_speed", "motor", 0.01, 0.0, 0.2, inverse=True),
    Fitted("mass_scale", "body", 1.0, 0.5, 2.0),
    # a payload on the front trunk (kg, at the base origin): the legs' share of the mass is what tells it from a
    # heavier robot, and only partly (their sum is the number to trust: total_mass_kg)
    Fitted("payload_mass", "body", 0.2, 0.0, 10.0),
    Fitted("rotor_inertia_scale", "body", 1.0, 0.05, 10.0),
    # foot friction: a flip's push-off slips on a slippery floor (at 0.66 x, the Backflip's replay cost was
    # lowest at a 2.5 % lighter robot until the friction was fitted too)
    Fitted("friction_scale", "body", 1.0, 0.2, 3.0),
    Fitted("joint_friction_scale", "body", 1.0, 0.0, 20.0),
)
LATENCY = ir.LATENCY
IDENTIFIABLE = tuple(f.term for f in FITTED) + (LATENCY,)


class IdentifyError(ValueError):
    """Bad input to identify; the message is one line."""


def check_terms(text: Optional[str]) -> List[str]:
    if not text:
        return list(IDENTIFIABLE)
    out = []
    for name in (t.strip() for t in text.split(",")):
        if name not in GAPS:
            raise IdentifyError(f"--terms: {name!r} is not a gap term (the vocabulary: {', '.join(sorted(GAPS))})")
        if name not in IDENTIFIABLE:
            raise IdentifyError(
                f"--terms: identify does not fit {name} (it fits {', '.join(IDENTIFIABLE)}; sensor noise, bias and "
                "mounting are the estimator's to calibrate)"
            )
        out.append(name)
    return out


# ------------------------------------------------------------------ residuals, in worker processes
_RECS: List[ir.Recording] = []
_WINDOWS: List[int] = []
_SETTINGS: Dict = {}


def _init_worker(recs, windows, settings) -> None:
    global _RECS, _WINDOWS, _SETTINGS
    _RECS, _WINDOWS, _SETTINGS = recs, windows, settings


def _replay_residual(task) -> np.ndarray:
    """One recording's windowed replay residual under (values, latency)."""
    k, values, latency = task
    rec, n = _RECS[k], _WINDOWS[k]
    rep = ir.replay(rec, ir.gap_of(values, latency), "mujoco", _SETTINGS["kp"], _SETTINGS["kd"], _SETTINGS["pd_rate"])
    return ir.residual(ir.window(rec, n), ir.window_replay(rep, rec, n), _SETTINGS["use_effort"])


class Problem:
    """The recordings, their windows, and the pool that replays them (one replay per task, all cores)."""

    def __init__(self, recs, kp, kd, pd_rate, jobs: int):
        self.recs = recs
        self.windows = [ir.fit_window(r) for r in recs]
        self.kinds = [ir.recording_kind(r, n) for r, n in zip(recs, self.windows)]
        self.settings = {"kp": kp, "kd": kd, "pd_rate": pd_rate, "use_effort": True}
        _init_worker(recs, self.windows, self.settings)
        self.pool = None
        if jobs > 1:
            import multiprocessing

            self.pool = ProcessPoolExecutor(
                jobs,
                mp_context=multiprocessing.get_context("fork"),
                initializer=_init_worker,
                initargs=(recs, self.windows, self.settings),
            )
        self.evaluations = 0

    def stretches(self, which: Sequence[int] = ()) -> List[int]:
        """The time series a residual of all recordings (of those ``which`` indexes) lays end to end
        (identify_replay.stretches)."""
        use_effort = self.settings["use_effort"]
        chosen = list(which) or list(range(len(self.recs)))
        return [k for i in chosen for k in ir.residual_stretches(ir.window(self.recs[i], self.windows[i]), use_effort)]

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)

    def replay_residuals(self, points: Sequence[Tuple[Dict, float]], which: Sequence[int] = ()) -> List[np.ndarray]:
        """The concatenated residual of every recording (of those ``which`` indexes, if given) for each
        (values, latency) point."""
        chosen = list(which) or list(range(len(self.recs)))
        tasks = [(k, v, lat) for v, lat in points for k in chosen]
        self.evaluations += len(tasks)
        parts = list(self.pool.map(_replay_residual, tasks)) if self.pool else [_replay_residual(t) for t in tasks]
        n = len(chosen)
        return [np.concatenate(parts[i * n : (i + 1) * n]) for i in range(len(points))]


def _correlation_time(r: np.ndarray, lengths: Sequence[int], max_lag: int = 1000) -> float:
    """The integrated autocorrelation time (samples) of a residual made of time series laid end to end: 1 + 2 x
    the sum of the autocorrelations up to their first negative one (the initial positive sequence), averaged over
    the series weighted by their sums of squares. A replay's errors last as long as the motion that causes them,
    so its residual holds far fewer independent samples than it has entries."""
    taus, weights, start = [], [], 0
    for n in lengths:
        x = r[start : start + n] - r[start : start + n].mean()
        start += n
        ss = float(x @ x)
        if n < 8 or ss <= 0:
            continue
        m = 1 << int(np.ceil(np.log2(2 * n)))
        f = np.fft.rfft(x, m)
        acf = np.fft.irfft(f * np.conj(f), m)[: min(n, max_lag)] / ss
        negative = np.nonzero(acf[1:] < 0)[0]
        stop = int(negative[0]) + 1 if negative.size else len(acf)
        taus.append(1.0 + 2.0 * float(np.sum(acf[1:stop])))
        weights.append(ss)
    return float(np.average(taus, weights=weights)) if taus else 1.0


def _intervals(sysid, residual: np.ndarray, jac: np.ndarray, lengths: Sequence[int]):
    """95 % half-widths of the toolbox, widened for the residuals' correlation in time (by sqrt of the
    correlation time, the number of entries per independent one); that time; the covariance, widened alike."""
    sigma, half = sysid.calculate_intervals([residual], jac)
    tau = _correlation_time(residual, lengths)
    return np.asarray(half) * math.sqrt(tau), tau, np.asarray(sigma) * tau


def _jacobian(fn, x: np.ndarray, r0: np.ndarray, lo: np.ndarray, hi: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Forward differences of ``fn`` (all columns in one call, so a pool replays them at once), each variable
    stepped by its own ``steps`` (inward at a bound), large enough to step over a contact solver's noise
    (mujoco.minimize.jacobian_fd takes one step for all variables)."""
    cols = []
    X = np.repeat(x[:, None], len(x), axis=1)
    signs = np.where(x + steps > hi, -1.0, 1.0)
    X[np.arange(len(x)), np.arange(len(x))] += signs * steps
    R = fn(X)
    for j in range(len(x)):
        cols.append((R[:, j] - r0) / (signs[j] * steps[j]))
    return np.stack(cols, axis=1)


# ------------------------------------------------------------------ stage 1: the motors, from the effort
def _motor_residual(recs, windows, kp, kd, pd_rate, latency, strength, no_load) -> np.ndarray:
    parts = []
    for rec, n in zip(recs, windows):
        e = ir.motor_model_effort(rec, latency, strength, no_load, kp, kd, pd_rate)
        parts.append(((e - rec.effort) / ir.SIGNAL_SCALE["effort"])[:n])
    return ir.flat(parts)


def fit_motors(recs, windows, kp, kd, pd_rate, terms, log) -> Dict:
    from mujoco import sysid

    fits = [f for f in FITTED if f.stage == "motor" and f.term in terms]
    params = sysid.ParameterDict()
    for f in fits:
        params.add(sysid.Parameter(f.term, f.start, f.low, f.high))
    names = [f.term for f in fits]

    def values_of(x):
        v = {"motor_strength": 1.0, "motor_no_load_speed": 0.0}
        v.update({f.term: f.value(xi) for f, xi in zip(fits, x)})
        return v

    def res(latency, x):
        v = values_of(x)
        return _motor_residual(recs, windows, kp, kd, pd_rate, latency, v["motor_strength"], v["motor_no_load_speed"])

    step = ir.PHYSICS_DT
    latencies = np.arange(0.0, MAX_LATENCY_S + step / 2, step) if LATENCY in terms else np.array([0.0])
    x0 = params.as_vector()

    def fit_at(latency):
        def rfn(x, _params):
            X = x.reshape(len(x), -1)
            R = np.stack([res(latency, X[:, j]) for j in range(X.shape[1])], axis=1)
            return [R if x.ndim > 1 else R[:, 0]], None, None

        if not fits:
            return x0, res(latency, x0)
        opt, _ = sysid.optimize(params, rfn, optimizer="mujoco", verbose=False, max_iters=50, x_scale="jac")
        x = opt.as_vector()
        return x, res(latency, x)

    # the latency's profile at the start values, then a fit at the best few
    profile = np.array([float(np.sum(res(lat, x0) ** 2)) for lat in latencies])
    candidates = latencies[np.argsort(profile)[:3]] if len(latencies) > 1 else latencies
    best = None
    for lat in candidates:
        x, r = fit_at(lat)
        cost = float(r @ r)
        if best is None or cost < best[2]:
            best = (lat, x, cost, r)
    latency, x, cost, r = best
    # the profile again at the fitted motor values: its 95 % set is the latency's interval
    profile = np.array([float(np.sum(res(lat, x) ** 2)) for lat in latencies])
    lengths = ir.stretches([np.empty((n, robot.NUM_JOINTS)) for n in windows])  # _motor_residual's layout
    n_eff = r.size / _correlation_time(r, lengths)
    inside = latencies[profile <= profile.min() * (1.0 + F95_1 / max(n_eff - len(x), 1.0))]
    # the effort is sampled at whole physics steps: latencies between two scanned ones give the same cost as the
    # upper one, so the best set reaches one step below its smallest member (exclusive)
    plateau = latencies[profile == profile.min()]
    latency = float((plateau.min() - step + plateau.max()) / 2) if plateau.min() >= step else 0.0
    low = max(float(inside.min()) - step, 0.0)
    out = {"latency": latency, "latency_interval": (low, float(inside.max())), "values": {}}
    out["latency_profile"] = (latencies.tolist(), profile.tolist())
    if fits:
        steps = np.maximum(np.abs(x) * 1e-3, 1e-5)
        lo, hi = (np.array([getattr(f, a) for f in fits]) for a in ("low", "high"))
        J = _jacobian(
            lambda X: np.stack([res(latency, X[:, j]) for j in range(X.shape[1])], axis=1), x, r, lo, hi, steps
        )
        half, _, _ = _intervals(sysid, r, J, lengths)
        for f, xi, h in zip(fits, x, half):
            out["values"][f.term] = (xi, h)
    out["cost"] = cost
    log(f"motors: latency {latency * 1e3:.0f} ms, " + ", ".join(f"{n} {values_of(x)[n]:.4g}" for n in names))
    return out


# ------------------------------------------------------------------ stage 2: the body, by replay
def fit_body(
    problem: Problem,
    motor_values: Dict[str, float],
    latency: float,
    terms,
    log,
    which: Sequence[int] = (),
    start_values: Optional[Dict[str, float]] = None,
) -> Dict:
    """The body terms of ``terms`` by replay, over the recordings ``which`` indexes (all, if empty), from the
    fitted variables ``start_values`` where given (else the terms' start values, and a scan of the mass first)."""
    from mujoco import sysid

    fits = [f for f in FITTED if f.stage == "body" and f.term in terms]
    fits += [f for f in FITTED if f.stage == "motor" and f.term in terms and f.term not in motor_values]
    params = sysid.ParameterDict()
    for f in fits:
        params.add(sysid.Parameter(f.term, (start_values or {}).get(f.term, f.start), f.low, f.high))

    def values_of(x):
        v = dict(motor_values)
        v.update({f.term: f.value(xi) for f, xi in zip(fits, x)})
        return v

    def batch(X):
        points = [(values_of(X[:, j]), latency) for j in range(X.shape[1])]
        return np.stack(problem.replay_residuals(points, which), axis=1)

    excitation = bool(which) and all(problem.kinds[k] == "excitation" for k in which)
    objective: List[float] = []

    def rfn(x, _params):
        R = batch(x.reshape(len(x), -1))
        if x.ndim == 1:
            objective.append(float(R[:, 0] @ R[:, 0]))
        return [R if x.ndim > 1 else R[:, 0]], None, None

    if not fits:
        return {"values": {}, "objective": []}
    x0 = params.as_vector()
    # the toolbox's optimizers are local and stall on this cost (see _scan_search): scans find the basin, then
    # mujoco.sysid.optimize polishes from there
    start = _scan_search(fits, batch, x0, log, excitation, scan_mass=start_values is None)
    for f, xi in zip(fits, start):
        params[f.term].update_from_vector(np.array([xi]))
    opt, _ = sysid.optimize(params, rfn, optimizer="mujoco", verbose=False, max_iters=8, eps=1e-2)
    x = opt.as_vector()
    r = batch(x[:, None])[:, 0]
    r_start = batch(start[:, None])[:, 0]
    if float(r_start @ r_start) < float(r @ r):
        x, r = start, r_start
    log(f"body: scans to {np.round(start, 4).tolist()}, optimize to {np.round(x, 4).tolist()}, cost {float(r @ r):.5g}")
    lo, hi = (np.array([getattr(f, a) for f in fits]) for a in ("low", "high"))
    J = _jacobian(batch, x, r, lo, hi, np.maximum(np.abs(x) * 0.02, 1e-3))
    half, tau, sigma = _intervals(sysid, r, J, problem.stretches(which))
    d = np.sqrt(np.abs(np.diag(sigma)))
    correlation = sigma / np.outer(d, d)
    names = [f.term for f in fits]
    total_mass = None
    if "mass_scale" in names:  # the robot's mass and the payload: their sum, with its own interval
        g = np.zeros(len(fits))
        g[names.index("mass_scale")] = robot.TOTAL_MASS
        payload = 0.0
        if "payload_mass" in names:
            g[names.index("payload_mass")] = 1.0
            payload = float(x[names.index("payload_mass")])
        value = robot.TOTAL_MASS * float(x[names.index("mass_scale")]) + payload
        total_mass = (value, 1.96 * math.sqrt(max(float(g @ sigma @ g), 0.0)))
    log(f"body: residual correlation time {tau:.0f} samples")
    log(f"body: {problem.evaluations} replays, " + ", ".join(f"{f.term} {f.value(xi):.4g}" for f, xi in zip(fits, x)))
    return {
        "values": {f.term: (xi, h) for f, xi, h in zip(fits, x, half)},
        "objective": objective,
        "correlation": correlation,
        "names": names,
        "total_mass": total_mass,
    }


# Where the toolbox does not fit: its optimizers (mujoco.minimize's Levenberg-Marquardt, scipy's trust region) are
# local and take finite differences, and a replay through contacts is rough at the 1 % scale. Measured on the
# identification draws: from the nominal values the mujoco backend stopped at 1.06 x the rotor inertia of a robot at
# 0.73 x ("insufficient reduction", its regulariser at 1e5); with 3 % steps scipy's stopped after 13 evaluations,
# 1.4 % lower in cost. So a search by scans goes first: the mass (the stand fixes it), the foot friction, a grid of
# rotor inertia x joint friction, then passes over each term on narrowing factors; the toolbox polishes the end
# (and its end is kept only if it is lower).
START_GRID = {"rotor_inertia_scale": (0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8), "joint_friction_scale": (0.5, 1.0, 2.0, 4.0)}
# what the slow strokes of an excitation fix before any flip is replayed: the load and the joints' friction
EXCITATION_TERMS = ("mass_scale", "payload_mass", "joint_friction_scale")
EXCITATION_PAYLOADS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5)  # kg
EXCITATION_FRICTION = (0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6)
SCAN_FACTORS = ((0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.43), (0.9, 0.95, 0.98, 1.0, 1.02, 1.05, 1.1))
PAYLOAD_STEPS = ((-0.8, -0.4, -0.2, 0.0, 0.2, 0.4, 0.8), (-0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2))  # kg


def _scan(x: np.ndarray, k: int, values, batch, lo: float, hi: float) -> np.ndarray:
    """x with its k-th variable moved to the best of ``values`` (clipped to its bounds)."""
    values = np.unique(np.clip(np.asarray(values, dtype=float), lo, hi))
    X = np.repeat(x[:, None], len(values), axis=1)
    X[k] = values
    R = batch(X)
    out = x.copy()
    out[k] = values[int(np.argmin(np.sum(R * R, axis=0)))]
    return out


def _scan_search(fits, batch, x0: np.ndarray, log, excitation: bool = False, scan_mass: bool = True) -> np.ndarray:
    """From x0: the mass (unless ``scan_mass`` is off: x0 holds a fitted one), then, on an excitation, the split of
    the total between the robot and a payload and the joints' friction over their ranges; on motions, the foot
    friction and the grid of START_GRID; then passes over every term on narrowing factors."""
    import itertools

    names = [f.term for f in fits]
    x = _scan_load(fits, batch, x0.copy()) if scan_mass else x0.copy()
    if excitation:
        if "payload_mass" in names and "mass_scale" in names:
            x = _scan_split(fits, batch, x)
        if "joint_friction_scale" in names:
            k = names.index("joint_friction_scale")
            x = _scan(x, k, EXCITATION_FRICTION, batch, fits[k].low, fits[k].high)
        return _scan_passes(fits, batch, x, names, log, "the excitation")
    if "friction_scale" in names:
        k = names.index("friction_scale")
        x = _scan(x, k, (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.15, 1.3, 1.5), batch, fits[k].low, fits[k].high)
    grid = [(names.index(n), values) for n, values in START_GRID.items() if n in names]
    if grid:
        points = list(itertools.product(*[v for _, v in grid]))
        X = np.repeat(x[:, None], len(points), axis=1)
        for j, p in enumerate(points):
            for (k, _), v in zip(grid, p):
                X[k, j] = v
        R = batch(X)
        x = X[:, int(np.argmin(np.sum(R * R, axis=0)))]
    return _scan_passes(fits, batch, x, names, log, "the recordings")


def _scan_load(fits, batch, x: np.ndarray) -> np.ndarray:
    """The mass (a stand fixes it) in 1 % steps."""
    names = [f.term for f in fits]
    if "mass_scale" in names:
        k = names.index("mass_scale")
        x = _scan(x, k, np.linspace(0.7, 1.3, 61), batch, fits[k].low, fits[k].high)
    return x


def _scan_split(fits, batch, x: np.ndarray) -> np.ndarray:
    """The payload over its range with the total mass held (the robot's mass scale takes the rest): a stand fixes
    the total, and a coordinate scan of either term alone would only slide along that valley."""
    names = [f.term for f in fits]
    km, kp = names.index("mass_scale"), names.index("payload_mass")
    total = robot.TOTAL_MASS * x[km] + x[kp]
    payloads = np.clip(np.array(EXCITATION_PAYLOADS), fits[kp].low, fits[kp].high)
    X = np.repeat(x[:, None], len(payloads), axis=1)
    X[kp] = payloads
    X[km] = np.clip((total - payloads) / robot.TOTAL_MASS, fits[km].low, fits[km].high)
    R = batch(X)
    return X[:, int(np.argmin(np.sum(R * R, axis=0)))]


def _scan_passes(fits, batch, x: np.ndarray, terms: Sequence[str], log, what: str) -> np.ndarray:
    """Passes over ``terms`` on narrowing factors (the payload in kg steps)."""
    for factors, steps in zip(SCAN_FACTORS, PAYLOAD_STEPS):
        for k, f in enumerate(fits):
            if f.term not in terms:
                continue
            values = x[k] + np.array(steps) if f.term == "payload_mass" else x[k] * np.array(factors)
            if f.inverse and x[k] <= 1e-9:
                continue
            x = _scan(x, k, values, batch, f.low, f.high)
        log(f"body: scans on {what} at " + ", ".join(f"{n} {v:.4g}" for n, v in zip([f.term for f in fits], x)))
    return x


# ------------------------------------------------------------------ results
def term_entry(f: Fitted, x: float, half: float) -> Tuple[Optional[Dict], Optional[str]]:
    """The identified.json entry of a fitted variable (value and 95 % interval in the term's unit) and, for one
    the recordings do not tell, why (the entry then holds the interval they leave it, where that is finite, or
    is None)."""
    if not math.isfinite(half):
        return None, "the recordings do not constrain it (an infinite interval)"
    lo_x, hi_x = max(x - half, f.low), min(x + half, f.high)
    if f.inverse:  # 1 / speed: no line inside the interval means no upper end
        value = f.value(x)
        if lo_x <= 1e-9:
            return None, (
                "no torque-speed line shows below the joint speeds these recordings reach "
                f"(1/speed {x:.4g} +- {half:.2g} s/rad includes 0)"
            )
        low, high = 1.0 / hi_x, 1.0 / lo_x
    else:
        value, low, high = f.value(x), lo_x, hi_x
    entry = {"value": value, "low": low, "high": high}
    if f.term in UNIDENTIFIED_HALF_WIDTH:  # a term whose nominal is 0: an absolute bound
        if (high - low) / 2 > UNIDENTIFIED_HALF_WIDTH[f.term]:
            bound = UNIDENTIFIED_HALF_WIDTH[f.term]
            return entry, f"its 95 % interval [{low:.3g}, {high:.3g}] is wider than +-{bound:g}"
    elif value <= 0 or (high - low) / 2 > UNIDENTIFIED_SPREAD * abs(value):
        return (
            entry,
            f"its 95 % interval [{low:.3g}, {high:.3g}] is wider than +-{UNIDENTIFIED_SPREAD:.0%} of {value:.3g}",
        )
    return entry, None


def identify(recs: Sequence[ir.Recording], out: Path, terms, kp, kd, pd_rate: float, jobs: int, log=print) -> Dict:
    """Fit ``terms`` to the recordings; write DIR's files; the results as identified.json holds them."""
    t_start = time.monotonic()
    problem = Problem(recs, kp, kd, pd_rate, jobs)
    log("recordings: " + ", ".join(f"{r.name} ({k})" for r, k in zip(recs, problem.kinds)))
    try:
        with_effort = all(r.effort is not None for r in recs)
        motor_terms = [t for t in terms if t in ("motor_strength", "motor_no_load_speed", LATENCY)]
        motors = None
        motor_values: Dict[str, float] = {}
        latency = 0.0
        if with_effort and motor_terms:
            motors = fit_motors(recs, problem.windows, kp, kd, pd_rate, terms, log)
            latency = motors["latency"]
            motor_values = {n: Fitted_by(n).value(x) for n, (x, _) in motors["values"].items()}
        elif LATENCY in terms:
            raise IdentifyError(
                "the recordings carry no joint effort: the command latency is identified from the effort a driver "
                f"reports (drop {LATENCY} from --terms, or record a driver that fills joint_states.effort)"
            )
        for n in ("motor_strength", "motor_no_load_speed"):  # not asked for: held nominal
            if n not in terms:
                motor_values.setdefault(n, NOMINAL.get(n, 0.0))
        excitations = [k for k, kind in enumerate(problem.kinds) if kind == "excitation"]
        staged = bool(excitations) and "joint_friction_scale" in terms  # the fit MODEL_ERROR_EXCITED was made for
        if staged:
            # the joints' friction from the slow strokes alone, with the load they show (on them the cost is
            # smooth; a flip's replay through its contacts is rough enough in these terms to hold a search far from
            # the truth: seed 34's draw 0 came to friction 1.09 for 2.75 and a payload of 0.36 kg for 1.02, at 2.4 x
            # the cost of the true values); then everything else on all recordings, that friction held
            load = fit_body(
                problem, motor_values, latency, [t for t in terms if t in EXCITATION_TERMS], log, excitations
            )
            friction = load["values"]["joint_friction_scale"]
            held = dict(motor_values, joint_friction_scale=float(friction[0]))
            rest = [t for t in terms if t != "joint_friction_scale"]
            start = {n: x for n, (x, _) in load["values"].items() if n != "joint_friction_scale"}
            body = fit_body(problem, held, latency, rest, log, start_values=start)
            body["values"]["joint_friction_scale"] = friction
        else:
            body = fit_body(problem, motor_values, latency, terms, log)
        results = _collect(motors, body, staged)
        before = [ir.replay(r, ir.gap_of({}, 0.0), "mujoco", kp, kd, pd_rate) for r in recs]
        values = _fitted_values(motors, body)  # the replay's values, identified or not (json terms: the same values)
        after = [ir.replay(r, ir.gap_of(values, latency), "mujoco", kp, kd, pd_rate) for r in recs]
    finally:
        problem.close()
    results["fitted_values"] = dict(values, command_latency=latency)
    results["total_mass_kg"] = _total_mass(body, staged)
    results["recordings"] = [
        {
            "path": r.path,
            "kind": kind,
            "duration_s": r.duration,
            "window_s": ir.ns_to_seconds(int(r.t_ns[n - 1] - r.t_ns[0])),
            "joint_rmse_nominal_rad": ir.joint_rmse(ir.window(r, n), ir.window_replay(b, r, n)).tolist(),
            "joint_rmse_identified_rad": ir.joint_rmse(ir.window(r, n), ir.window_replay(a, r, n)).tolist(),
        }
        for r, n, kind, b, a in zip(recs, problem.windows, problem.kinds, before, after)
    ]
    results["signals"] = ["joint_states position", "joint_states velocity", "imu/data angular_velocity"] + (
        ["joint_states effort"] if with_effort else []
    )
    results["replays"] = problem.evaluations
    results["wall_s"] = time.monotonic() - t_start
    from .identify_report import write_outputs

    write_outputs(out, results, motors, body)
    return results


def Fitted_by(name: str) -> Fitted:
    return next(f for f in FITTED if f.term == name)


def _fitted_values(motors, body) -> Dict[str, float]:
    out = {}
    for stage in (motors, body):
        for n, (x, _) in (stage or {}).get("values", {}).items():
            out[n] = Fitted_by(n).value(x)
    return out


def model_errors(excited: bool) -> Dict[str, float]:
    """The model-error floors (shares of each value; "payload_kg" in kg) of recordings with or without a slow
    excitation among them."""
    return dict(MODEL_ERROR_EXCITED) if excited else dict(MODEL_ERROR, payload_kg=MODEL_ERROR_KG)


def with_model_error(name: str, x: float, half: float, excited: bool = False) -> float:
    """A fitted variable's 95 % half-width with the model-error floor of MODEL_ERROR (MODEL_ERROR_EXCITED where a
    slow excitation is among the recordings) added in quadrature."""
    # a share of 1/speed is, to first order, the same share of the speed
    shares = model_errors(excited)
    floor = shares["payload_kg"] if name == "payload_mass" else shares.get(name, 0.0) * abs(x)
    return math.sqrt(half * half + floor * floor)


def _collect(motors, body, excited: bool = False) -> Dict:
    terms, unknown = {}, []
    for stage in (motors, body):
        for n, (x, h) in (stage or {}).get("values", {}).items():
            entry, why = term_entry(Fitted_by(n), x, with_model_error(n, x, h, excited))
            if why is None:
                terms[n] = {k: float(v) for k, v in entry.items()}
            else:  # with the interval the recordings leave it, where finite: training draws it over that
                unknown.append({"term": n, "why": why, **{k: float(entry[k]) for k in ("low", "high") if entry}})
    # the toolbox's own 95 % half-widths (widened for the residuals' correlation), before the model-error floor: in
    # the variable's unit (1 / speed for the torque-speed line), what MODEL_ERROR is calibrated against
    statistical = {n: float(h) for stage in (motors, body) for n, (_, h) in (stage or {}).get("values", {}).items()}
    if motors is not None:
        lo, hi = motors["latency_interval"]
        terms[LATENCY] = {"value": motors["latency"], "low": lo, "high": hi}
    # pairs the fit could not separate (|correlation| > 0.95 at the optimum)
    if body and body.get("names"):
        C, names = body["correlation"], body["names"]
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                if abs(C[i, j]) > 0.95:
                    unknown.append({"term": f"{names[i]} / {names[j]}", "why": f"correlated {C[i, j]:+.2f} in the fit"})
    return {"terms": terms, "not_identified": unknown, "statistical_half_width": statistical}


def _total_mass(body, excited: bool = False) -> Optional[Dict]:
    if not body or not body.get("total_mass"):
        return None
    value, half = body["total_mass"]
    half = math.sqrt(half * half + (model_errors(excited)["total_mass"] * value) ** 2)
    return {"value": value, "low": value - half, "high": value + half}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="identify", description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="+", help="recordings (.mcap or a split bag's folder), /sim/* not needed")
    parser.add_argument(
        "--out", required=True, help="folder for identified.json, gaps.yaml, train_override.yaml, report.md"
    )
    parser.add_argument("--terms", default="", help=f"comma-separated subset of {', '.join(IDENTIFIABLE)}")
    parser.add_argument(
        "--policy", default="", help="student artifact whose PD gains the driver ran (default: the contract's)"
    )
    parser.add_argument("--pd-rate", type=float, default=PHYSICS_RATE_HZ, help="Hz of the driver's PD loop")
    parser.add_argument("--jobs", type=int, default=2, help="replays at once (processes)")
    parser.add_argument("--force", action="store_true", help="replace earlier results in --out")
    args = parser.parse_args(argv)
    from efgcl_interface.outputs import OutputRefused, check_output_dir

    try:
        terms = check_terms(args.terms)
        out = check_output_dir(args.out, args.force)
        if args.jobs < 1:
            raise IdentifyError(f"--jobs {args.jobs}: needs at least 1")
        kp, kd = robot.KP, robot.KD
        if args.policy:
            from efgcl_interface.artifact import load_artifact

            iface = load_artifact(args.policy).interface
            kp, kd = np.asarray(iface.kp, dtype=float), np.asarray(iface.kd, dtype=float)
        from efgcl_interface.actuator import pd_decimation

        pd_decimation(ir.PHYSICS_DT, args.pd_rate)
        recs = [ir.load_recording(p) for p in args.bags]  # every refusal before any fitting starts
    except (IdentifyError, ir.RecordingError, OutputRefused, ValueError, OSError) as exc:
        print(f"identify: {exc}", file=sys.stderr)
        return 2
    try:
        results = identify(recs, out, terms, kp, kd, args.pd_rate, args.jobs, log=lambda m: print(f"[identify] {m}"))
    except IdentifyError as exc:
        print(f"identify: {exc}", file=sys.stderr)
        return 2
    for name, t in results["terms"].items():
        print(f"[identify] {name}: {t['value']:.4g} [{t['low']:.4g}, {t['high']:.4g}]")
    for u in results["not_identified"]:
        print(f"[identify] not identified: {u['term']}: {u['why']}")
    print(
        f"[identify] wrote {out}/identified.json, gaps.yaml, train_override.yaml, report.md ({results['wall_s']:.0f} s)"
    )
    print(f"RESULT identify_wall_s={results['wall_s']:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
