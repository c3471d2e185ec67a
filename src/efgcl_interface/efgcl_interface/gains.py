"""The driver's PD loop against what a policy was trained with: one check, for the policy node (before it
stands the robot up) and for the driver conformance check.

A driver states its gains as three parameters (``GAIN_PARAMETERS``) in the order of its ``joint_names``; they
are compared, by name, with the expected gains in the policy's joint order. It states the rate of its PD
loop as ``pd_rate_hz``. A student states the rate of the PD law it was trained with (``conventions.pd_rate_hz``:
200 Hz, every physics step, for the servo-trained students; the driver-actuator env's PD rate, 1 kHz by default,
for those trained with efgcl_interface.actuator, ``conventions.actuator``); what a driver must serve is the artifact's
``conventions.driver_requirements.min_pd_rate_hz`` where it states one (measured by campaigns on two physics
engines, docs/driver_contract.md), else that training rate. A driver whose loop runs slower is refused.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np

from .joints import JointOrder

GAIN_PARAMETERS = ("joint_names", "kp", "kd")  # the driver node's parameters that state its PD gains
GAIN_TOLERANCE = 1e-6
PD_RATE_PARAMETER = "pd_rate_hz"  # the driver node's parameter that states how often its PD law runs (Hz)
DRIVER_PARAMETERS = GAIN_PARAMETERS + (PD_RATE_PARAMETER,)  # what the node and driver_conformance query


PARAMETER_INTEGER, PARAMETER_DOUBLE = 2, 3  # rcl_interfaces/msg/ParameterType (the contract imports no ROS)


def gains_from_reply(values) -> Tuple[List[str], List[float], List[float], Optional[float]]:
    """(joint_names, kp, kd, pd_rate_hz) from a GetParameters reply for DRIVER_PARAMETERS (rcl_interfaces
    ParameterValue); pd_rate_hz is None where the driver declares it, but not as a number."""
    values = list(values)
    if not values:  # rclpy and rclcpp answer nothing at all when one of the names is not declared
        raise ValueError(
            f"the driver does not declare all of {', '.join(DRIVER_PARAMETERS)} (its parameter service answered "
            f"none; {PD_RATE_PARAMETER} states how often its PD loop runs, in Hz)"
        )
    if len(values) != len(DRIVER_PARAMETERS):
        raise ValueError(f"expected {', '.join(DRIVER_PARAMETERS)}, got {len(values)} values")
    rate = values[3]
    pd_rate = {PARAMETER_DOUBLE: rate.double_value, PARAMETER_INTEGER: float(rate.integer_value)}.get(rate.type)
    return (
        list(values[0].string_array_value),
        list(values[1].double_array_value),
        list(values[2].double_array_value),
        pd_rate,
    )


def required_pd_rate(conventions: dict) -> Tuple[float, str]:
    """(the slowest PD loop a student runs on, why): its measured requirement where the artifact states one,
    else the rate it was trained with."""
    stated = (conventions.get("driver_requirements") or {}).get("min_pd_rate_hz")
    if stated is not None:
        return float(stated), "requires (its driver_requirements, measured)"
    return float(conventions["pd_rate_hz"]), "was trained with"


def pd_rate_problem(
    driver_rate: Optional[float], trained_rate: float, whose: str = "the policy", why: str = "was trained with"
) -> Optional[str]:
    """Why the driver's PD loop rate does not serve a policy that needs its PD at ``trained_rate`` Hz (it
    ``why``: was trained with, or requires); None when the driver's loop runs at least that often."""
    if driver_rate is None:
        return f"the driver's {PD_RATE_PARAMETER} is not a number: it must state its PD loop rate in Hz"
    if not np.isfinite(driver_rate) or driver_rate <= 0:
        return f"the driver's {PD_RATE_PARAMETER} is {driver_rate!r}, not a rate in Hz"
    if driver_rate < trained_rate - GAIN_TOLERANCE:
        return f"the driver's PD loop runs at {driver_rate:g} Hz, slower than the {trained_rate:g} Hz {whose} {why}"
    return None


def gain_layout_problem(order: JointOrder, names: Sequence[str], kp, kd, whose: str = "the policy") -> Optional[str]:
    """Why the driver's gains cannot be compared at all (sizes, joint names); None when they can."""
    if len(kp) != len(names) or len(kd) != len(names):
        return f"the driver reports {len(names)} joint_names but {len(kp)} kp and {len(kd)} kd values"
    reason = order.mismatch(names, whose)
    return f"the driver's {reason}" if reason else None


def gain_value_problem(
    order: JointOrder,
    names: Sequence[str],
    kp: Sequence[float],
    kd: Sequence[float],
    expected_kp: Sequence[float],
    expected_kd: Sequence[float],
    whose: str = "the policy",
) -> Optional[str]:
    """Why the driver's gains (``kp``/``kd`` in ``names`` order, which pass ``gain_layout_problem``) are not
    ``expected_kp``/``expected_kd`` (in ``order``); None when they agree within GAIN_TOLERANCE. One line,
    bounded: at most three joints are named."""
    kp, kd = order.from_named(names, kp), order.from_named(names, kd)
    bad = [
        f"{n}: driver kp {a:g} kd {b:g} vs {whose} kp {x:g} kd {y:g}"
        for n, a, b, x, y in zip(order.names, kp, kd, expected_kp, expected_kd)
        if abs(a - x) > GAIN_TOLERANCE or abs(b - y) > GAIN_TOLERANCE or not np.isfinite([a, b]).all()
    ]
    if bad:
        more = f"; ... {len(bad) - 3} more" if len(bad) > 3 else ""
        return f"PD gain mismatch between the driver and {whose}: " + "; ".join(bad[:3]) + more
    return None


def gain_problem(
    order: JointOrder, names, kp, kd, expected_kp, expected_kd, whose: str = "the policy"
) -> Optional[str]:
    """Either problem of the driver's gains (layout first), or None."""
    return gain_layout_problem(order, names, kp, kd, whose) or gain_value_problem(
        order, names, kp, kd, expected_kp, expected_kd, whose
    )
