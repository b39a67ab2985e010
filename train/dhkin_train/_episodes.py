"""Seeded evaluation episodes of anything with SB3's ``predict``.

Episode j is reset with ``seed + j``, so an evaluation is a fixed set of episodes; the episode's
success is ``info["is_success"]`` at its final step (the envs' rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

__all__ = ["EpisodeResults", "Predictor", "run_episodes", "wilson_interval"]


class Predictor(Protocol):
    """SB3's ``predict``."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Actions for a batch of observations."""
        ...


@dataclass(frozen=True)
class EpisodeResults:
    """Results of evaluation episodes.

    Attributes:
        success: (E,) bool, success at each episode's final step.
        returns: (E,) undiscounted returns.
        lengths: (E,) steps.
        final_pos_err: (E,) ``info["pos_err"]`` at the final step, m (NaN where absent).
    """

    success: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    final_pos_err: np.ndarray

    @property
    def success_rate(self) -> float:
        """Fraction of successful episodes."""
        return float(np.mean(self.success))

    @property
    def mean_return(self) -> float:
        """Mean undiscounted return."""
        return float(np.mean(self.returns))


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95% by default).

    Args:
        successes: Successful trials.
        n: Trials (> 0).
        z: Normal quantile.

    Returns:
        (low, high) in [0, 1].
    """
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def _stack(obs: list[Any]) -> Any:
    if isinstance(obs[0], dict):
        return {k: np.stack([o[k] for o in obs]) for k in obs[0]}
    return np.stack(obs)


def run_episodes(
    policy: Predictor,
    env_id: str,
    env_kwargs: dict[str, Any],
    episodes: int,
    seed: int,
    tolerance: float | None = None,
    batch: int = 50,
) -> EpisodeResults:
    """Run ``episodes`` seeded episodes with deterministic actions, ``batch`` at a time.

    Args:
        policy: Anything with SB3's ``predict`` taking a batch of raw observations.
        env_id: Registered env id.
        env_kwargs: Env keyword arguments.
        episodes: Number of episodes E.
        seed: Episode j is reset with ``seed + j``.
        tolerance: Success threshold (the env's ``success_tolerance``), m; None keeps the env's.
        batch: Episodes stepped together (one ``predict`` call per step).

    Returns:
        The per-episode results.
    """
    import dhkin_envs  # noqa: F401

    k = max(1, min(batch, episodes))
    envs = [gym.make(env_id, **env_kwargs) for _ in range(k)]
    if tolerance is not None:
        for env in envs:
            env.unwrapped.success_tolerance = tolerance  # type: ignore[attr-defined]
    success = np.zeros(episodes, bool)
    returns = np.zeros(episodes)
    lengths = np.zeros(episodes, np.int64)
    errors = np.full(episodes, np.nan)
    try:
        for start in range(0, episodes, k):
            ids = list(range(start, min(start + k, episodes)))
            obs = [envs[i].reset(seed=seed + j)[0] for i, j in enumerate(ids)]
            active = [True] * len(ids)
            while any(active):
                actions, _ = policy.predict(_stack(obs), deterministic=True)
                for i, j in enumerate(ids):
                    if not active[i]:
                        continue
                    o, r, term, trunc, info = envs[i].step(actions[i])
                    obs[i] = o
                    returns[j] += float(r)
                    lengths[j] += 1
                    if term or trunc:
                        active[i] = False
                        success[j] = bool(info.get("is_success", False))
                        errors[j] = float(info.get("pos_err", np.nan))
    finally:
        for env in envs:
            env.close()
    return EpisodeResults(success, returns, lengths, errors)
