"""Joint order by name: the one place where values named in one order are brought into another.

A JointState may list the robot's joints in any order; the policy, the PD gains and the simulator each keep
one fixed order (``joint_names`` of the artifact, ``kleiyn_description.robot.JOINT_NAMES``). ``JointOrder``
holds such a fixed order and answers, for the names of a message, whether they are that order's joints
exactly (a bounded one-line reason if not) and the index array that converts between the two.
"""

from __future__ import annotations

from typing import Dict, Optional, Sequence, Tuple

import numpy as np

QUOTED_NAMES = 3  # names quoted in a reason; the rest are counted, so a reason never grows with the input


def few(names) -> str:
    """At most QUOTED_NAMES names (each cut to 40 characters), then a count."""
    names = [str(n)[:40] for n in names]
    head = ", ".join(repr(n) for n in names[:QUOTED_NAMES])
    more = len(names) - QUOTED_NAMES
    return f"[{head}{f', ... {more} more' if more > 0 else ''}]"


class JointOrder:
    """A fixed order of joint names, and the conversions of other orders of the same joints into it."""

    def __init__(self, names: Sequence[str]):
        self.names: Tuple[str, ...] = tuple(names)
        self.index: Dict[str, int] = {n: i for i, n in enumerate(self.names)}
        if len(self.index) != len(self.names):
            raise ValueError(f"joint names repeat: {list(self.names)}")
        self._cache: Dict[Tuple[str, ...], np.ndarray] = {}

    def __len__(self) -> int:
        return len(self.names)

    def mismatch(self, names: Sequence[str], whose: str = "the robot") -> Optional[str]:
        """Why ``names`` are not this order's joints, each once (None when they are); sizes are compared
        before any per-name work, so 100,000 names cost no more than 14. ``whose``: the owner of this order
        as the reason names it."""
        if len(names) != len(self.names):
            return f"{len(names)} joint names for {whose}'s {len(self.names)} joints"
        names = [str(n) for n in names]
        if sorted(names) == sorted(self.names):
            return None
        unknown = sorted(set(names) - set(self.names))
        missing = sorted(set(self.names) - set(names))
        dup = len(names) != len(set(names))
        return f"joint names do not match {whose}: unknown {few(unknown)}, missing {few(missing)}" + (
            ", duplicates" if dup else ""
        )

    def positions_of(self, names: Sequence[str]) -> np.ndarray:
        """For values listed in ``names`` order: where each lands in this order (``out[idx] = values``).
        ``names`` must pass ``mismatch``."""
        key = tuple(names)
        idx = self._cache.get(key)
        if idx is None:
            idx = np.array([self.index[n] for n in key], dtype=np.intp)
            if len(self._cache) < 16:  # a driver sends one order; a few are kept, never a growing set
                self._cache[key] = idx
        return idx

    def taken_from(self, names: Sequence[str]) -> np.ndarray:
        """For values listed in ``names`` order: the indices that read them in this order
        (``values[idx]``). ``names`` must pass ``mismatch``."""
        idx = np.empty(len(self.names), dtype=np.intp)
        idx[self.positions_of(names)] = np.arange(len(self.names))
        return idx

    def from_named(self, names: Sequence[str], values) -> np.ndarray:
        """``values`` (listed in ``names`` order) in this order."""
        return np.asarray(values)[self.taken_from(names)]
