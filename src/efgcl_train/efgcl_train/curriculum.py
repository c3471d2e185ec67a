"""Success-rate based adaptive curriculum (the paper's Algorithm 1).

At stage i the assist is scaled by alpha_i = max(0, 1 - eps * i). PPO trains at
stage i until the success rate measured with that assist reaches zeta; then the
stage advances by one. This module only counts: the trainer feeds it one
success rate per PPO iteration (or None when no episode finished).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Dict, Optional


@dataclass
class AdaptiveCurriculum:
    zeta: float = 0.6  # success-rate threshold [paper]
    eps: float = 0.01  # decay step [paper]
    enabled: bool = True  # False: the baseline (alpha stays 0)
    schedule: str = "paper"  # "paper" | "margin"
    margin_gain: float = 4.0  # margin schedule: step at success rate 1 = eps * (1 + margin_gain)
    stage: int = 0
    decay: float = 0.0  # margin schedule: total alpha removed so far

    def __post_init__(self) -> None:
        if self.schedule not in ("paper", "margin"):
            raise ValueError(f"unknown curriculum schedule {self.schedule!r} (paper | margin)")

    @property
    def alpha(self) -> float:
        if not self.enabled:
            return 0.0
        if self.schedule == "margin":
            return max(0.0, 1.0 - self.decay)
        return max(0.0, 1.0 - self.eps * self.stage)  # from the integer stage: exactly 0 after 1/eps stages

    @property
    def finished(self) -> bool:
        """True once the assist is gone (alpha == 0)."""
        return self.alpha <= 0.0

    def update(self, success_rate: Optional[float]) -> bool:
        """Feed one iteration's success rate; returns True if the stage advanced."""
        if not self.enabled or success_rate is None or self.finished:
            return False
        if success_rate >= self.zeta:
            self.stage += 1
            margin = (success_rate - self.zeta) / max(1e-9, 1.0 - self.zeta)
            self.decay += self.eps * (1.0 + self.margin_gain * min(1.0, margin))
            return True
        return False

    def restart_at(self, alpha: float) -> None:
        """Bring the spotter back: the schedule restarts where the assist is ``alpha`` (0 < alpha <= 1) and fades
        from there as Algorithm 1 has it. For a fine-tune on a harder robot, where plain PPO from a teacher that
        no longer succeeds has no successes to learn from (results/closed_loop.md)."""
        if not self.enabled:
            raise ValueError("the baseline has no curriculum to restart (method: baseline)")
        if not 0.0 < alpha <= 1.0:
            raise ValueError(f"an assist to restart at must be in (0, 1], not {alpha:g}")
        self.stage = int(round((1.0 - alpha) / self.eps))
        self.decay = 1.0 - alpha

    def state_dict(self) -> Dict:
        return asdict(self)

    def load_state_dict(self, state: Dict) -> None:
        for key, value in state.items():
            setattr(self, key, value)
