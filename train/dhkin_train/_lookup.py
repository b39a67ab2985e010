"""Named classes and structured values of configs: lookup tables, never ``eval``.

A config names a class (``activation_fn: tanh``, ``replay_buffer_class: HerReplayBuffer``) and
this module maps the name to the object; schedules and action noise are structured mappings
(``{schedule: linear, initial: 3.0e-4, final: 0.0}``) built into picklable objects here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

__all__ = [
    "ACTIVATIONS",
    "ALGORITHMS",
    "OFF_POLICY",
    "OPTIMIZERS",
    "REPLAY_BUFFERS",
    "ConstantSchedule",
    "LinearSchedule",
    "algorithm_class",
]

ALGORITHMS: tuple[str, ...] = ("ppo", "sac", "td3", "tqc", "apg")
"""Algorithms a config's ``algo`` may name (``apg``: :mod:`dhkin_train.apg`, not SB3)."""

OFF_POLICY: frozenset[str] = frozenset({"sac", "td3", "tqc"})
"""The algorithms with a replay buffer (they may use ``HerReplayBuffer``)."""

ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "tanh": torch.nn.Tanh,
    "relu": torch.nn.ReLU,
    "elu": torch.nn.ELU,
    "leaky_relu": torch.nn.LeakyReLU,
    "gelu": torch.nn.GELU,
    "silu": torch.nn.SiLU,
}
"""``policy_kwargs.activation_fn`` names."""

OPTIMIZERS: dict[str, type[torch.optim.Optimizer]] = {
    "adam": torch.optim.Adam,
    "adamw": torch.optim.AdamW,
    "rmsprop": torch.optim.RMSprop,
}
"""``policy_kwargs.optimizer_class`` names."""

REPLAY_BUFFERS: tuple[str, ...] = ("ReplayBuffer", "HerReplayBuffer")
"""``replay_buffer_class`` names."""


def algorithm_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib) class of an algorithm name.

    Args:
        algo: One of :data:`ALGORITHMS`.

    Returns:
        The class (``PPO``, ``SAC``, ``TD3`` or ``TQC``).
    """
    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


def replay_buffer_class(name: str) -> Any:
    """The SB3 replay buffer class of a name in :data:`REPLAY_BUFFERS`."""
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.buffers import ReplayBuffer

    return {"ReplayBuffer": ReplayBuffer, "HerReplayBuffer": HerReplayBuffer}[name]


@dataclass(frozen=True)
class ConstantSchedule:
    """A constant value, as an SB3 schedule of the remaining progress.

    Attributes:
        value: The value.
    """

    value: float

    def __call__(self, progress_remaining: float) -> float:
        """The value (``progress_remaining`` runs from 1 to 0 over training; unused)."""
        return self.value


@dataclass(frozen=True)
class LinearSchedule:
    """Linear interpolation from ``initial`` (start) to ``final`` (end of training).

    Attributes:
        initial: Value at the start (``progress_remaining = 1``).
        final: Value at the end (``progress_remaining = 0``).
    """

    initial: float
    final: float

    def __call__(self, progress_remaining: float) -> float:
        """The value at ``progress_remaining`` in [0, 1]."""
        return self.final + progress_remaining * (self.initial - self.final)


SCHEDULES: dict[str, tuple[str, ...]] = {"constant": ("value",), "linear": ("initial", "final")}
"""Schedule kinds and their required fields."""


def make_schedule(spec: Mapping[str, Any]) -> Callable[[float], float]:
    """Build a schedule from a validated mapping (see :data:`SCHEDULES`)."""
    if spec["schedule"] == "constant":
        return ConstantSchedule(float(spec["value"]))
    return LinearSchedule(float(spec["initial"]), float(spec["final"]))


NOISES: dict[str, tuple[str, ...]] = {"normal": ("sigma",), "ornstein_uhlenbeck": ("sigma",)}
"""Action-noise types and their required fields (``theta`` is optional for OU)."""


def make_action_noise(spec: Mapping[str, Any], n_actions: int) -> Any:
    """Build SB3 action noise from a validated mapping and the action dimension."""
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    mean = np.zeros(n_actions)
    sigma = float(spec["sigma"]) * np.ones(n_actions)
    if spec["type"] == "normal":
        return NormalActionNoise(mean, sigma)
    return OrnsteinUhlenbeckActionNoise(mean, sigma, theta=float(spec.get("theta", 0.15)))
