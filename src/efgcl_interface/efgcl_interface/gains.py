"""The driver's PD gains against what a policy was trained with: one check, for the policy node (before it
stands the robot up) and for the driver conformance check.

A driver states its gains as three parameters (``GAIN_PARAMETERS``) in the order of its ``joint_names``; they
are compared, by name, with the expected gains in the policy's joint order.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np

from .joints import JointOrder

GAIN_PARAMETERS = ("joint_names", "kp", "kd")  # the driver node's parameters that state its PD gains
GAIN_TOLERANCE = 1e-6


def gains_from_reply(values) -> Tuple[List[str], List[float], List[float]]:
    """(joint_names, kp, kd) from a GetParameters reply for GAIN_PARAMETERS (rcl_interfaces ParameterValue)."""
    values = list(values)
    if len(values) != len(GAIN_PARAMETERS):
        raise ValueError(f"expected {', '.join(GAIN_PARAMETERS)}, got {len(values)} values")
    return (
        list(values[0].string_array_value),
        list(values[1].double_array_value),
        list(values[2].double_array_value),
    )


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
