"""Joint-state + IMU pairs by stamp (no ROS): what a driver stamps alike is one sample of the robot. The two
topics may arrive in either order; a pair completes when the second half arrives, and anything older than a
completed pair can no longer complete and is dropped. The policy node's sensor ticks and the state estimator
pair their sensors with it."""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

JS, IMU = "js", "imu"


class StampPairs:
    def __init__(self, limit: int):
        self.limit = limit  # half pairs kept per topic: a driver whose topics never share a stamp keeps the newest
        self.pending: Dict[str, Dict[int, Any]] = {JS: {}, IMU: {}}

    def clear(self) -> None:
        self.pending = {JS: {}, IMU: {}}

    def add(self, kind: str, data: Any, stamp: int) -> Optional[Tuple[Any, Any]]:
        """A half pair (``kind`` JS or IMU); the completed (joint state, IMU) when its other half is in."""
        mine, other = self.pending[kind], self.pending[IMU if kind == JS else JS]
        if stamp not in other:
            mine[stamp] = data
            if len(mine) > self.limit:
                del mine[min(mine)]
            return None
        half = other.pop(stamp)
        for buf in self.pending.values():  # nothing older can pair any more
            for old in [k for k in buf if k < stamp]:
                del buf[old]
        return (data, half) if kind == JS else (half, data)
