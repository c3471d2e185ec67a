"""Lateral flip: one full turn about the roll axis (right side up), land and stand.

- x_t = the roll rotation accumulated from the base rate (right side up positive).
- Assist [paper]: 300 N upward on both right scapulae (FR, BR) at t = 1.0-1.1 s.
"""
import math

from ..assist import AssistPattern
from .base import TaskConfig


def make() -> TaskConfig:
    return TaskConfig(
        name="lateral_flip",
        target_variable="roll",
        command_name="target_angle",
        command_range=(2 * math.pi, 2 * math.pi),
        command_scale=1.0 / (2 * math.pi),
        s_x=math.pi**2,
        non_target_axes=(0.0, 1.0, 1.0),  # pitch and yaw rates are penalised, roll is the task
        assist=AssistPattern(links=("FR_scapula", "BR_scapula"), force=(0.0, 0.0, 300.0), window=(1.0, 1.1)),
        privileged=("height", "roll"),
        episode_length_s=2.5,
        target_tol=0.3,
    )
