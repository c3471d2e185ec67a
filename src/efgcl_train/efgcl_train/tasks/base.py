"""A task is a small config on the shared env: the paper's tasks differ only in
the target variable, its command, the assist pattern and the success test."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Tuple

from efgcl_interface.success import SuccessTest

from ..assist import AssistPattern


@dataclass
class TaskConfig:
    name: str
    # x_t of rho_task: 'jump_height' (max CoM rise while airborne), 'pitch' or 'roll' (accumulated)
    target_variable: str
    command_name: str
    command_range: Tuple[float, float]
    command_scale: float
    s_x: float  # rho_task scale [paper]
    non_target_axes: Tuple[float, float, float]  # 1 for each base axis (x, y, z) whose rate r_ang penalises
    assist: AssistPattern
    privileged: Tuple[str, ...]  # teacher-only observations [paper]
    episode_length_s: float = 2.0
    # success test [paper]: |x_final - target| < target_tol and |h_final| < landing_tol
    target_tol: float = 0.1
    landing_tol: float = 0.1
    # a real flight phase: all four feet off the ground this long in total (s)
    min_flight_time: float = 0.0
    # tau(t) lambda = the assist start time [paper]
    tau_lambda: float = 1.0
    # initial joint offsets, uniform +-, rad (episodes must differ)
    init_joint_noise: float = 0.1
    extra: dict = field(default_factory=dict)

    def success_test(self) -> SuccessTest:
        """The success test this task is judged by, everywhere (carried by the exported student)."""
        if self.target_variable == "jump_height":
            return SuccessTest("jump_height", self.target_tol, self.landing_tol, min_flight_time=self.min_flight_time)
        return SuccessTest(
            "rotation",
            self.target_tol,
            self.landing_tol,
            min_flight_time=self.min_flight_time,
            rotation_axis=self.target_variable,
        )

    def command_meaning(self) -> str:
        if self.target_variable == "jump_height":
            return (
                f"{self.command_name}: the commanded apex rise (m) of the whole-robot CoM above its standing "
                f"height, trained on {self.command_range[0]:g}-{self.command_range[1]:g}"
            )
        return f"{self.command_name}: the commanded rotation (rad) about {self.target_variable}"


def flip_task(name: str, axis: str, links: Tuple[str, ...], force_z: float) -> TaskConfig:
    """A full turn (2 pi) about `axis` ('pitch' or 'roll'), pushed by `force_z` N up on `links`:
    the flips differ only in the axis and the assist, as in the paper."""
    import math

    rates_penalised = {"pitch": (1.0, 0.0, 1.0), "roll": (0.0, 1.0, 1.0)}[axis]
    return TaskConfig(
        name=name,
        target_variable=axis,
        command_name="target_angle",
        command_range=(2 * math.pi, 2 * math.pi),
        command_scale=1.0 / (2 * math.pi),
        s_x=math.pi**2,  # [paper]
        non_target_axes=rates_penalised,
        assist=AssistPattern(links=links, force=(0.0, 0.0, force_z), window=(1.0, 1.1)),
        privileged=("height", axis),
        episode_length_s=2.5,
        target_tol=0.3,  # |theta - 2 pi| < 0.3 [paper]
    )
