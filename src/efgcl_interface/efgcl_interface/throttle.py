"""Log lines throttled per kind of message (no ROS): rclpy's ``throttle_duration_sec`` is per call site, so one
flood of a kind would silence every other kind said from the same line. On the wall clock: a driver clock that
jumps or stops must not silence a node."""

from __future__ import annotations

import time
from typing import Callable, Dict, Hashable


class KindThrottle:
    def __init__(self, period_s: float = 1.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.period_s = period_s
        self.clock = clock
        self._last: Dict[Hashable, float] = {}

    def due(self, kind: Hashable) -> bool:
        """Whether a line of this kind may be said now (then it counts as said)."""
        now = self.clock()
        if now - self._last.get(kind, -float("inf")) > self.period_s:
            self._last[kind] = now
            return True
        return False


def kind_of(reason: str, length: int = 40) -> str:
    """A reason's kind: its first letters (a count or value inside it does not make a new kind)."""
    return "".join(c for c in reason[:length] if c.isalpha())
