"""The single-episode Gymnasium view of any :class:`~dhkin_envs.tasks.Task`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from dhkin.errors import InputValueError

from ._xp import NUMPY, Array
from .tasks._base import State, Task, validate_action

__all__ = ["TaskEnv"]


class TaskEnv(gym.Env):
    """One episode of a :class:`~dhkin_envs.tasks.Task` as a ``gymnasium.Env``.

    The task runs at batch 1 on NumPy (float64 state); observations are float32 and, like the
    infos, fresh objects at every call. The time limit is not enforced here: ``gym.make``
    wraps the env in ``TimeLimit`` with the registered ``max_episode_steps``. Subclasses (the
    registered envs) only build their task and document it.

    Args:
        task: The task.
        render_mode: None, or ``"rgb_array"``: :meth:`render` draws the task's
            :meth:`~dhkin_envs.tasks.Task.render_scene` (with the episode's tool path) with
            :func:`dhkin_envs.render.render_frame`.

    Attributes:
        task: The task (its tolerances may be changed between episodes, e.g. by evaluation).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(self, task: Task, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputValueError(
                f"render_mode: expected None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.task = task
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": max(1, round(1.0 / task.dt))}
        self.observation_space = task.observation_space()
        self.action_space = task.action_space()
        self._state: State | None = None
        self._trail: list[np.ndarray] = []  # tool points of the episode, kept when rendering

    # -- tolerance overrides for evaluation -------------------------------------------------
    @property
    def success_tolerance(self) -> float:
        """The task's success threshold (settable: evaluation may override it)."""
        return self.task.success_tolerance

    @success_tolerance.setter
    def success_tolerance(self, value: float) -> None:
        if not (isinstance(value, (int, float)) and value > 0):
            raise InputValueError(f"success_tolerance: expected a positive number, got {value!r}")
        self.task.success_tolerance = float(value)

    @property
    def state(self) -> State:
        """The current (batch-1) task state; read-only use (rendering, controllers' tests)."""
        if self._state is None:
            raise InputValueError("state: call reset() before step(), render() or state")
        return self._state

    # -- gymnasium API ----------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode, drawing only from ``self.np_random`` (seeded by ``seed``).

        Args:
            seed: Seed of the env's generator (only when given, as Gymnasium does).
            options: Not used; must be None or empty.
        """
        super().reset(seed=seed)
        if options:
            raise InputValueError(f"options: this env takes none, got {sorted(options)}")
        self._state = self.task.reset([self.np_random], NUMPY)
        if self.render_mode is not None:
            self._trail = [self.task.trail_point(self._state)]
        return self._observation(self._state), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Advance one step; a bad action raises a named error and changes nothing.

        Returns:
            ``(obs, reward, terminated, truncated, info)``; ``truncated`` is always False here
            (the ``TimeLimit`` wrapper sets it); ``info`` holds Python scalars.
        """
        state = self.state
        a = validate_action(NUMPY, action, 1, self.task.n, single=True)
        new, reward, terminated, info = self.task.transition(state, a)
        self._state = new
        if self.render_mode is not None:
            self._trail.append(self.task.trail_point(new))
        return (
            self._observation(new),
            float(reward[0]),
            bool(terminated[0]),
            False,
            {k: v[0].item() for k, v in info.items()},
        )

    def render(self) -> np.ndarray | None:
        """An RGB frame (H, W, 3) uint8 of the current state, with ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        from .render import render_frame

        trail = np.array(self._trail) if self._trail else None
        return render_frame(self.task.render_scene(self.state, 0, trail))

    def _observation(self, state: State) -> Any:
        obs: Array | dict[str, Array] = self.task.observe(state)
        if isinstance(obs, dict):
            return {k: v[0].astype(np.float32) for k, v in obs.items()}
        return obs[0].astype(np.float32)
