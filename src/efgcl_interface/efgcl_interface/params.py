"""Declared ROS parameters: every parameter of a node with a description, and read-only where a change
cannot take effect while the node runs (``ros2 param describe`` shows it; ``ros2 param set`` is refused
with the reason). rclpy is imported only when a node declares, so the contract stays ROS-free."""

from __future__ import annotations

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
    return node.declare_parameter(name, default, desc).value
