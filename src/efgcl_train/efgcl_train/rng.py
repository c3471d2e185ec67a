"""The env's random draws, on the device its arrays live on.

``HostRandom`` is numpy's Generator (the CPU backend, as before the warp backend existed: a seed gives the same
episodes as ever); ``DeviceRandom`` is a torch Generator on the physics device (the warp backend), so resets
and sensor noise are drawn where the state is. The same seed gives different draws on the two: compare the
backends from copied states, not from a shared seed.
"""

from __future__ import annotations

import numpy as np


def _shape(shape) -> tuple:
    return tuple(shape) if isinstance(shape, (tuple, list)) else (int(shape),)


class HostRandom:
    def __init__(self, seed: int):
        self.generator = np.random.default_rng(seed)

    def uniform(self, low: float, high: float, shape) -> np.ndarray:
        return self.generator.uniform(low, high, shape)

    def normal(self, std: float, shape) -> np.ndarray:
        """Zero-mean normal draws with standard deviation ``std``."""
        return self.generator.normal(0.0, std, shape)

    def integers(self, low: int, high: int, shape) -> np.ndarray:
        """Integers in [low, high)."""
        return self.generator.integers(low, high, shape)

    def state(self):
        return self.generator.bit_generator.state

    def set_state(self, state) -> None:
        if not isinstance(state, dict):
            raise ValueError("this checkpoint's env RNG state is a torch Generator's (a warp-backend run)")
        self.generator.bit_generator.state = state


class DeviceRandom:
    def __init__(self, seed: int, device: str):
        import torch

        self.torch, self.device = torch, torch.device(device)
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(int(seed))

    def uniform(self, low: float, high: float, shape):
        u = self.torch.rand(_shape(shape), generator=self.generator, device=self.device, dtype=self.torch.float64)
        return low + (high - low) * u

    def normal(self, std: float, shape):
        n = self.torch.randn(_shape(shape), generator=self.generator, device=self.device, dtype=self.torch.float64)
        return std * n

    def integers(self, low: int, high: int, shape):
        return self.torch.randint(int(low), int(high), _shape(shape), generator=self.generator, device=self.device)

    def state(self):
        return self.generator.get_state()

    def set_state(self, state) -> None:
        if isinstance(state, dict):
            raise ValueError("this checkpoint's env RNG state is numpy's (a cpu-backend run)")
        self.generator.set_state(state)


def make_random(host_arrays: bool, seed: int, device: str):
    """numpy's Generator for an env of numpy arrays, else a torch Generator on ``device``."""
    return HostRandom(seed) if host_arrays else DeviceRandom(seed, device)
