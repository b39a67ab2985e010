"""Running one method on the comparison's episodes: the batched env, one episode per copy.

Copy k of a float64 torch vector env is reset with seed ``seed + k``, so every method meets
the same start joints and goals (the same profiles on Grind). Each copy's first episode is
its one: whatever a copy does after that episode ends is discarded. Errors come from the
env's float64 state (its infos), not from float32 observations.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch

__all__ = ["EPISODE_KEYS", "Episodes", "run_method"]

EPISODE_KEYS: tuple[str, ...] = (
    "pos_err",
    "rot_err",
    "path_rms",
    "speed_rms",
    "removed_fraction",
    "max_gouge",
    "collisions",
)
"""Info entries kept from each episode's final step, where the env reports them."""


@dataclass
class Episodes:
    """What E episodes of one method gave.

    Attributes:
        success: (E,) the env's ``is_success`` at the final step.
        returns: (E,) undiscounted returns.
        lengths: (E,) steps.
        first_success: (E,) the step (1-based) of the first success, NaN if none.
        final: Final-step infos, each (E,) float64 (keys of :data:`EPISODE_KEYS` present).
        seconds_per_action: Wall time of ``predict`` per action, s (batch E).
        batch: Episodes per ``predict`` call.
    """

    success: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    first_success: np.ndarray
    final: dict[str, np.ndarray] = field(default_factory=dict)
    seconds_per_action: float = float("nan")
    batch: int = 0


def run_method(
    predictor: Any, env_id: str, env_kwargs: dict[str, Any], episodes: int, seed: int
) -> Episodes:
    """Run ``episodes`` seeded episodes of ``env_id`` with deterministic actions.

    Args:
        predictor: SB3's ``predict`` over raw (float64) observations; its recurrent state and
            ``episode_start`` are passed through.
        env_id: Registered env id (with a torch vector env).
        env_kwargs: Its keyword arguments.
        episodes: Number of episodes E (copies of the vector env).
        seed: Copy k is reset with ``seed + k``.

    Returns:
        The per-episode results.
    """
    import dhkin_envs  # noqa: F401  (registers the ids)

    envs = gym.make_vec(env_id, num_envs=episodes, dtype=torch.float64, numpy=True, **env_kwargs)
    E = episodes
    success = np.zeros(E, bool)
    returns = np.zeros(E)
    lengths = np.zeros(E, np.int64)
    first = np.full(E, np.nan)
    final: dict[str, np.ndarray] = {}
    done = np.zeros(E, bool)
    spent, calls = 0.0, 0
    try:
        obs, _ = envs.reset(seed=seed)
        state: Any = None
        starts = np.ones(E, bool)
        while not done.all():
            t0 = time.perf_counter()
            actions, state = predictor.predict(
                obs, state=state, episode_start=starts, deterministic=True
            )
            spent += time.perf_counter() - t0
            calls += 1
            obs, reward, term, trunc, info = envs.step(np.asarray(actions))
            live = ~done
            returns[live] += np.asarray(reward)[live]
            lengths[live] += 1
            ok = np.asarray(info["is_success"]).astype(bool)
            new_first = live & ok & np.isnan(first)
            first[new_first] = lengths[new_first]
            ended = live & (np.asarray(term) | np.asarray(trunc))
            success[ended] = ok[ended]
            for key in EPISODE_KEYS:
                if key in info:
                    col = final.setdefault(key, np.full(E, np.nan))
                    col[ended] = np.asarray(info[key]).astype(np.float64)[ended]
            done |= ended
            starts = ended
    finally:
        envs.close()
    return Episodes(success, returns, lengths, first, final, spent / max(calls, 1) / E, E)
