"""Backflip: one full backward turn (2 pi about the pitch axis), land and stand.

- x_t = the pitch rotation accumulated from the base rate each physics
  substep (nose up positive), not an Euler angle, so a full turn reads 2 pi.
- Assist [paper]: 175 N upward on both front scapulae at t = 1.0-1.1 s.
- Termination only on trunk-floor contact (checked every substep): a tilt
  limit would end every flip.
"""
import math

from ..assist import AssistPattern
from .base import TaskConfig


def make() -> TaskConfig:
    return TaskConfig(
        name="backflip",
        target_variable="pitch",
        command_name="target_angle",
        command_range=(2 * math.pi, 2 * math.pi),
        command_scale=1.0 / (2 * math.pi),
        s_x=math.pi**2,
        non_target_axes=(1.0, 0.0, 1.0),  # roll and yaw rates are penalised, pitch is the task
        assist=AssistPattern(links=("FL_scapula", "FR_scapula"), force=(0.0, 0.0, 175.0), window=(1.0, 1.1)),
        privileged=("height", "pitch"),
        episode_length_s=2.5,
        target_tol=0.3,
    )
