"""Backflip: one full backward turn (2 pi about the pitch axis), land and stand.

- x_t = the pitch rotation accumulated from the base rate each physics
  substep (nose up positive), not an Euler angle, so a full turn reads 2 pi.
- Assist [paper]: 175 N upward on both front scapulae at t = 1.0-1.1 s.
- Termination only on trunk-floor contact (checked every substep): a tilt
  limit would end every flip.
"""

from .base import flip_task


def make():
    return flip_task("backflip", "pitch", ("FL_scapula", "FR_scapula"), 175.0)
