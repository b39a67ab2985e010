"""Running a controller over seeded episodes as one batch of its env's task (test helper)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from dhkin_envs._xp import NUMPY


def batch_success(env: gym.Env[Any, Any], controller: Any, episodes: int) -> float:
    """Final-step success over seeded episodes 0..episodes-1, run as one batch of the task.

    Episode i of the batch is the single env's episode reset with seed i (tested in
    test_envs_tasks); observations are rounded to float32 as the env hands them out.
    """
    task = env.unwrapped.task  # type: ignore[attr-defined]
    state = task.reset([np.random.default_rng(s) for s in range(episodes)], NUMPY)
    memory, starts = None, np.ones(episodes, bool)
    info: dict[str, np.ndarray] = {}
    assert env.spec is not None and env.spec.max_episode_steps is not None
    for _ in range(env.spec.max_episode_steps):
        obs = task.observe(state)
        if isinstance(obs, dict):
            obs = {k: v.astype(np.float32) for k, v in obs.items()}
        else:
            obs = obs.astype(np.float32)
        action, memory = controller.predict(obs, memory, starts)
        starts[:] = False
        state, _, _, info = task.step(state, action)
    return float(np.mean(info["is_success"]))
