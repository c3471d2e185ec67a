"""Assist forces as data: where (links), how much (force vectors), when (window).

The paper's pattern F_assist(P, F, T): each point p_i (a link frame origin)
gets a world-frame force f_i during [t_start, t_end), scaled by the
curriculum's alpha. The env writes it into MuJoCo's ``xfrc_applied``, which
acts at the body's centre of mass, so the torque (p_frame - p_com) x f is
added to apply the force at the link's frame point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Dict, Optional, Tuple

import numpy as np

from efgcl_interface.arrays import device, namespace

GRAVITY = 9.81


def f_jump(height: float | np.ndarray, mass: float, duration: float, g: float = GRAVITY):
    """Total upward force that, pushed for ``duration`` on a free mass at rest,
    lifts it to an apex ``height`` above where the push began (paper appendix).

    During the push the mass rises with a = (f - m g) / m; afterwards it
    coasts to the apex. The area under the velocity triangle gives
    l = (f - m g) f dt^2 / (2 m^2 g), i.e. f^2 - m g f - 2 l m^2 g / dt^2 = 0.
    (The appendix's intermediate equation drops the factor 2 and the 1/m of
    the distance; its final formula, used here, is the correct root.)
    """
    xp = namespace(height)
    h = xp.asarray(height, dtype=xp.float64)
    return 0.5 * mass * g * (1.0 + xp.sqrt(1.0 + 8.0 * h / (g * duration**2)))


@dataclass
class AssistPattern:
    """An assist pattern: one force per link, a shared time window."""

    links: Tuple[str, ...]
    # one (3,) world-frame force per link in N; for Jump the z value is
    # replaced per env by f_jump(command) / len(links)
    force: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    window: Tuple[float, float] = (1.0, 1.1)
    jump_height_force: bool = False  # force from f_jump(command) instead of `force`
    # multiplies the force (1 = as designed); calibration.py sets it from the task target
    scale: float = 1.0

    def active(self, t: np.ndarray) -> np.ndarray:
        """Which envs are inside the window, for times t since their reset."""
        return (t >= self.window[0] - 1e-9) & (t < self.window[1] - 1e-9)

    def forces(self, command: np.ndarray, mass: float) -> np.ndarray:
        """(N, 3) force on each link for each env, before alpha (an array like ``command``, on its device)."""
        xp = namespace(command)
        out = xp.zeros((command.shape[0], 3), dtype=xp.float64, device=device(command))
        if self.jump_height_force:
            duration = self.window[1] - self.window[0]
            out[:, 2] = f_jump(command, mass, duration) / len(self.links)
        else:
            out[:, :] = xp.asarray(self.force, dtype=xp.float64, device=device(command))
        return out * self.scale

    @property
    def duration(self) -> float:
        return self.window[1] - self.window[0]

    def describe(self) -> str:
        if self.jump_height_force:
            force = "f_jump(command)" + ("" if self.scale == 1.0 else f" x {self.scale:.3f}")
        elif self.scale == 1.0:
            force = f"{self.force[2]:.0f} N up"
        else:
            force = f"{self.force[2] * self.scale:.0f} N up ({self.force[2]:.0f} N x {self.scale:.3f})"
        return f"{force} on each of {', '.join(self.links)}, t = {self.window[0]:.2f}-{self.window[1]:.2f} s"


# the keys of a training config's ``assist:`` section
ASSIST_KEYS = ("links", "force_z", "window", "scale", "auto_magnitude", "calibration")


def apply_overrides(pattern: AssistPattern, overrides: Optional[Dict]) -> AssistPattern:
    """The pattern with a training config's ``assist:`` section applied (ablations, calibration).

    Keys: ``links`` (body names), ``force_z`` (N up on each link), ``window`` ([start, end] s),
    ``scale`` (multiplier); ``auto_magnitude`` is resolved into ``scale`` by calibration.py first.
    """
    if not overrides:
        return pattern
    unknown = set(overrides) - set(ASSIST_KEYS)
    if unknown:
        raise ValueError(f"unknown assist override(s) {sorted(unknown)}; valid: {list(ASSIST_KEYS)}")
    if overrides.get("auto_magnitude") and "scale" not in overrides:
        raise ValueError("assist.auto_magnitude is set but not resolved: call calibration.resolve_auto_magnitude(cfg)")
    changes: Dict = {}
    if "links" in overrides:
        changes["links"] = tuple(overrides["links"])
    if "force_z" in overrides:
        if pattern.jump_height_force:
            raise ValueError("force_z does not apply to a pattern whose force comes from f_jump(command)")
        changes["force"] = (0.0, 0.0, float(overrides["force_z"]))
    if "window" in overrides:
        start, end = (float(v) for v in overrides["window"])
        if not end > start:
            raise ValueError(f"assist window {overrides['window']} must end after it starts")
        changes["window"] = (start, end)
    if "scale" in overrides:
        changes["scale"] = float(overrides["scale"])
    return replace(pattern, **changes)
