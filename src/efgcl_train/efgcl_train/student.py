"""The proprioceptive student: an MLP over a short observation history.

Why a history MLP and not a recurrent net: five frames (0.1 s) carry the
velocities and the jump phase the privileged height and rotation are inferred
from; the module stays stateless, so the policy node, a replay and training
compute the same action from the same inputs, and TorchScript export is plain.
The normaliser's statistics are frozen buffers of the module, so the exported
file needs nothing else.
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn


class StudentPolicy(nn.Module):
    def __init__(
        self,
        obs_dim: int,
        history: int,
        num_actions: int,
        num_privileged: int,
        hidden_dims: Sequence[int] = (256, 128, 64),
    ):
        super().__init__()
        in_dim = obs_dim * history
        self.register_buffer("obs_mean", torch.zeros(in_dim))
        self.register_buffer("obs_std", torch.ones(in_dim))
        layers = []
        last = in_dim
        for h in hidden_dims:
            layers += [nn.Linear(last, h), nn.ELU()]
            last = h
        self.backbone = nn.Sequential(*layers)
        self.action_head = nn.Linear(last, num_actions)
        self.recon_head = nn.Linear(last, num_privileged)

    def _latent(self, obs_history: torch.Tensor) -> torch.Tensor:
        return self.backbone((obs_history - self.obs_mean) / self.obs_std)

    def forward(self, obs_history: torch.Tensor) -> torch.Tensor:
        """Actions (N, 13) from stacked histories (N, history * 34)."""
        return self.action_head(self._latent(obs_history))

    @torch.jit.export
    def act_and_reconstruct(self, obs_history: torch.Tensor):
        z = self._latent(obs_history)
        return self.action_head(z), self.recon_head(z)

    def set_normalizer(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        self.obs_mean.copy_(mean)
        self.obs_std.copy_(std.clamp_min(1e-2))
