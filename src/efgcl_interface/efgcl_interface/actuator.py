"""The motor drivers' actuator model: the one definition training and the simulated drivers evaluate.

A KLEIYN motor driver runs a PD loop in torque mode at its own rate (``pd_rate``, a whole fraction of the
physics rate; between its ticks the torque is held, as a real driver's loop holds it):

    tau = kp (q* - q) + kd (dq* - dq) + tau_ff, clipped at the torque limit,

and, with a torque-speed line (``no_load_speed`` > 0), the torque that drives a joint (same sign as its
speed) falls linearly to 0 at the no-load speed (back-EMF at a fixed bus voltage); braking keeps the full
limit. A damping command (no position targets) is passive: kp = 0 and no velocity target.

Who evaluates it: the simulated drivers' PD loop (efgcl_driver_shell.engine, on MuJoCo and PyBullet), the
training env's ``actuator: driver`` (efgcl_train.env, numpy or torch arrays of every env at once), and
identification's motor model (efgcl_tools.identify_replay). Written against the array API
(efgcl_interface.arrays): numpy arrays on the drivers and the CPU env, torch tensors on the warp env's device.
"""

from __future__ import annotations

import math
from typing import Optional

from .arrays import namespace
from .timebase import seconds_to_ns

ACTUATOR_MODELS = ("position", "driver")
# position: MuJoCo's position servos inside every physics step (implicit damping), the students of rounds one
#   to three; driver: this module's equations at the driver's PD rate, torques into motor actuators


def as_torque_motors(model) -> None:
    """A MuJoCo model's actuators as torque motors (ctrl is the torque; their force range stays the torque limit):
    the PD law is this module's, outside MuJoCo. The MuJoCo driver and the training env's driver actuators build
    their models so."""
    model.actuator_gainprm[:, :] = 0.0
    model.actuator_gainprm[:, 0] = 1.0
    model.actuator_biasprm[:, :] = 0.0
    model.actuator_ctrllimited[:] = 0


def motor_torque(q, dq, position, velocity, effort, kp, kd, damping_kd, torque_limit, no_load_speed):
    """The motor driver's torque: one sample ((13,) arrays) or many ((n, 13)). ``position`` None: damping.
    ``no_load_speed``: a number (0: no torque-speed line) or an array broadcast against ``dq`` ((n, 1): one per
    env; an entry <= 0 has no line)."""
    xp = namespace(q, dq)
    if position is None:  # damping is passive: a velocity target cannot drive the joints
        tau = -damping_kd * dq
    else:
        tau = kp * (position - q) + kd * (velocity - dq) + effort
    limit = torque_limit
    if isinstance(no_load_speed, (int, float)):
        line, speed = no_load_speed > 0, no_load_speed
    else:  # per env: an entry without a line divides by infinity (a speed share of 1)
        line, speed = True, xp.where(no_load_speed > 0, no_load_speed, math.inf)
    if line:
        # a motor's driving torque falls linearly with speed (back-EMF at a fixed bus voltage); braking
        # (torque against the motion) keeps the full limit
        driving = xp.sign(tau) == xp.sign(dq)
        speed_share = xp.clip(1.0 - xp.abs(dq) / speed, 0.0, 1.0)
        limit = xp.where(driving, limit * speed_share, limit)
    return xp.clip(tau, -limit, limit)


def pd_decimation(physics_dt: float, pd_rate: Optional[float]) -> int:
    """Physics steps per PD tick: the PD period must be a whole number of physics steps (None: every step)."""
    if pd_rate is None:
        return 1
    physics_ns = seconds_to_ns(physics_dt)
    pd_ns = seconds_to_ns(1.0 / pd_rate) if pd_rate > 0 and math.isfinite(pd_rate) else 0
    if pd_ns <= 0 or pd_ns % physics_ns:
        raise ValueError(
            f"PD rate {pd_rate:g} Hz: its period must be a whole number of physics steps of {physics_ns} ns "
            f"(a divisor of the physics rate {1e9 / physics_ns:g} Hz)"
        )
    return pd_ns // physics_ns
