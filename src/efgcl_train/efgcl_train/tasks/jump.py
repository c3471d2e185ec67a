"""Jump: reach a commanded CoM height rise, land and stand.

Choices where the paper is ambiguous:
- h is the CoM height minus the settled standing CoM height (the paper's
  "root height", read as the error from standing). A body-point height can be
  raised 0.2 m by stretching and pitching without leaving the ground, so:
- x_t = h_max is the highest h reached while all four feet are off the ground
  (0 before the first flight): standing tall earns no task reward.
- Success adds a real flight phase (>= 0.05 s with all feet in the air) to the
  paper's |h_max - h_target| < 0.1 and |h| < 0.1.
- The target-height range 0.10-0.40 m is an assumption: wider than twice the
  0.1 m tolerance, so that one fixed jump cannot pass for every command (with
  0.15-0.30 m a policy that always jumped 0.20 m scored 99 %), and within what
  KLEIYN's 24.8 Nm legs reach (results/jump.md).
"""

from ..assist import AssistPattern
from .base import TaskConfig

SCAPULAE = ("FL_scapula", "FR_scapula", "BL_scapula", "BR_scapula")


def make() -> TaskConfig:
    return TaskConfig(
        name="jump",
        target_variable="jump_height",
        command_name="target_height",
        command_range=(0.10, 0.40),
        command_scale=1.0,
        s_x=0.01,
        non_target_axes=(1.0, 1.0, 1.0),
        # f_jump(h_target)/4 upward on each scapula, t = 1.0-1.1 s [paper]
        assist=AssistPattern(links=SCAPULAE, window=(1.0, 1.1), jump_height_force=True),
        privileged=("height", "max_height"),
        episode_length_s=2.0,
        min_flight_time=0.05,
    )
