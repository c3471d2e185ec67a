"""Lateral flip: one full turn about the roll axis (right side up), land and stand.

- x_t = the roll rotation accumulated from the base rate (right side up positive).
- Assist [paper]: 300 N upward on both right scapulae (FR, BR) at t = 1.0-1.1 s.
"""

from .base import flip_task


def make():
    return flip_task("lateral_flip", "roll", ("FR_scapula", "BR_scapula"), 300.0)
