"""One time representation from the simulator to every stamp: integer nanoseconds.

A float of seconds cannot carry a physics clock: ``int(2.9999999999998)`` is 2
while the fraction rounds to 1e9 ns, so a (sec, nanosec) built from floats
steps back one second at whole seconds. Here the simulator counts physics
steps, a step is a whole number of nanoseconds, and stamps are split with
``divmod``; every conversion in the stack goes through this module.
No ROS import: ``fill_stamp`` writes any object with ``sec``/``nanosec``
(builtin_interfaces/Time), ``stamp_ns`` reads one.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

NS_PER_S = 1_000_000_000


class StampOrderError(ValueError):
    """Stamps that should strictly increase do not; the message says where."""


def seconds_to_ns(seconds: float) -> int:
    """Seconds (float) to the nearest integer nanosecond."""
    return int(round(float(seconds) * NS_PER_S))


def ns_to_seconds(ns) -> float:
    """Nanoseconds (int or int array) to seconds (float or float array), for arithmetic only."""
    if isinstance(ns, np.ndarray):
        return ns.astype(np.float64) / NS_PER_S
    return int(ns) / NS_PER_S


def period_ns(rate_hz: float) -> int:
    """The period of a rate as whole nanoseconds; refuses rates whose period is not a whole number of ns."""
    if not rate_hz > 0:
        raise ValueError(f"rate {rate_hz} Hz must be > 0")
    ns = seconds_to_ns(1.0 / rate_hz)
    if abs(ns * rate_hz - NS_PER_S) > 1e-3 * rate_hz:
        raise ValueError(f"{rate_hz} Hz has no whole-nanosecond period")
    return ns


def split_ns(ns: int):
    """(sec, nanosec) of a non-negative integer nanosecond time, as builtin_interfaces/Time holds it."""
    ns = int(ns)
    if ns < 0:
        raise ValueError(f"negative time {ns} ns has no ROS stamp")
    return divmod(ns, NS_PER_S)


def fill_stamp(stamp, ns: int):
    """Write integer nanoseconds into a builtin_interfaces/Time (or anything with sec/nanosec)."""
    stamp.sec, stamp.nanosec = split_ns(ns)
    return stamp


def stamp_ns(stamp) -> int:
    """A builtin_interfaces/Time (or anything with sec/nanosec) as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_seconds(stamp) -> float:
    """A stamp in seconds, for arithmetic on the float side (never back into a stamp)."""
    return ns_to_seconds(stamp_ns(stamp))


def first_backward_step(stamps_ns: Sequence[int]):
    """Index i of the first stamp that is not greater than its predecessor (i >= 1), or None."""
    a = np.asarray(stamps_ns, dtype=np.int64)
    if a.size < 2:
        return None
    bad = np.nonzero(np.diff(a) <= 0)[0]
    return int(bad[0]) + 1 if bad.size else None


def last_restart(stamps_ns: Sequence[int]) -> int:
    """Index where the clock last restarted (the last stamp not above its predecessor), 0 if it never did."""
    a = np.asarray(stamps_ns, dtype=np.int64)
    back = np.nonzero(np.diff(a) <= 0)[0] if a.size > 1 else np.zeros(0, dtype=np.int64)
    return int(back[-1]) + 1 if back.size else 0


def check_increasing(stamps_ns: Sequence[int], what: str = "stamps") -> None:
    """Raise StampOrderError unless the stamps strictly increase."""
    i = first_backward_step(stamps_ns)
    if i is not None:
        a = np.asarray(stamps_ns, dtype=np.int64)
        raise StampOrderError(
            f"{what} do not strictly increase: message {i} is stamped {a[i] / NS_PER_S:.9f} s after "
            f"{a[i - 1] / NS_PER_S:.9f} s ({(a[i] - a[i - 1]) / NS_PER_S:+.9f} s)"
        )
