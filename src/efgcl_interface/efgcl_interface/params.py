"""Declared ROS parameters: every parameter of a node with a description, and read-only where a change
cannot take effect while the node runs (``ros2 param describe`` shows it; ``ros2 param set`` is refused
with the reason). rclpy is imported only when a node declares, so the contract stays ROS-free."""

from __future__ import annotations

import math
from typing import Any, Optional, Tuple


def declare(
    node,
    name: str,
    default: Any,
    description: str,
    *,
    read_only: bool = True,
    value_range: Optional[Tuple[float, float]] = None,
    constraints: str = "",
):
    """Declare ``name`` on ``node`` with a descriptor; returns its value (the override, else the default)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    desc = ParameterDescriptor(
        name=name, description=description, read_only=read_only, additional_constraints=constraints
    )
    if value_range is not None:
        lo, hi = value_range
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f"{name}: a range needs a numeric parameter")
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            desc.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    from rclpy.exceptions import ParameterException

    given = getattr(node, "_parameter_overrides", {}).get(name)  # the command line's / file's value, if any
    given = given.value if given is not None else None
    try:
        value = node.declare_parameter(name, default, desc).value
    except ParameterException as exc:
        # one line naming the parameter, the value given and what it must be (rclpy's own text is a
        # traceback-sized sentence)
        if value_range is not None:
            need = f"a number in [{value_range[0]}, {value_range[1]}]"
        else:
            need = f"a {_kind(default)}"
        raise ValueError(f"parameter {name}:={given!r} is not {need} ({type(exc).__name__})") from None
    check_finite(name, value)
    return value


def _kind(default: Any) -> str:
    if isinstance(default, bool):
        return "boolean (true/false)"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "number (write 1.0, not 1)"
    if isinstance(default, str):
        return "string"
    if isinstance(default, (list, tuple)) and default:
        return f"list of {_kind(default[0]).split(' (')[0]}s"
    return type(default).__name__


def check_finite(name: str, value: Any) -> None:
    """A number, or every number of a list, is finite (a NaN passes every range check and every comparison)."""
    values = value if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"parameter {name}:={value!r} is not finite")
