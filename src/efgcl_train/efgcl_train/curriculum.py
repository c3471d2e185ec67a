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
    stage: int = 0

    @property
    def alpha(self) -> float:
        if not self.enabled:
            return 0.0
        return max(0.0, 1.0 - self.eps * self.stage)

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
            return True
        return False

    def state_dict(self) -> Dict:
        return asdict(self)

    def load_state_dict(self, state: Dict) -> None:
        for key, value in state.items():
            setattr(self, key, value)
