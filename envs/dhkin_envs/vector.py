"""Torch-batched vector envs: N copies of a task stepped together, optionally differentiable.

:class:`TaskVectorEnv` is the ``gymnasium.vector.VectorEnv`` view of a
:class:`~dhkin_envs.tasks.Task` at batch N on torch: one ``task.step`` (one batched FK call)
advances every copy. It runs the very task the single env (:class:`~dhkin_envs.TaskEnv`) runs,
so no reward, success or dynamics rule exists twice. Every registered id has one, reached with
``gym.make_vec(id, num_envs=N)`` (the spec's ``vector_entry_point``)::

    envs = gym.make_vec("dhkin/PlanarReach-v0", num_envs=4096)

Outputs are torch tensors on ``device`` (observations and rewards in ``dtype``, terminations
and truncations bool), or NumPy arrays with ``numpy=True``. Infos are a dict of (N,) arrays,
each with its ``_key`` mask, as Gymnasium's vector envs give them.

Randomness: copy i has its own NumPy generator, seeded with ``seed + i`` (or ``seed[i]``), and
draws its episodes from it alone, so copy i replays the single env reset with the same seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from dhkin.errors import InputShapeError, InputValueError

from ._batch import detached, put_rows
from ._single import TaskEnv
from ._xp import Array, TorchNamespace
from .grind import GrindEnv
from .reach import PlanarReachEnv, PlanarReachGoalEnv, PumaReachEnv, PumaReachGoalEnv
from .tasks._base import State, Task
from .tasks.reach import ReachGoalTask

__all__ = [
    "GrindVectorEnv",
    "PlanarReachGoalVectorEnv",
    "PlanarReachVectorEnv",
    "PumaReachGoalVectorEnv",
    "PumaReachVectorEnv",
    "TaskVectorEnv",
]

_DTYPES = {"float32": torch.float32, "float64": torch.float64}


def _dtype(value: object) -> torch.dtype:
    if isinstance(value, torch.dtype) and value in _DTYPES.values():
        return value
    if isinstance(value, str) and value in _DTYPES:
        return _DTYPES[value]
    raise InputValueError(
        f"dtype: expected torch.float32 or torch.float64 (or their names), got {value!r}"
    )


def _mode(value: object) -> AutoresetMode:
    try:
        return AutoresetMode(value)
    except ValueError:
        if isinstance(value, str) and value.upper() in AutoresetMode.__members__:
            return AutoresetMode[value.upper()]
        raise InputValueError(
            f"autoreset_mode: expected a gymnasium.vector.AutoresetMode (NEXT_STEP, SAME_STEP "
            f"or DISABLED), got {value!r}"
        ) from None


def _space_as(space: spaces.Space[Any], dtype: np.dtype[Any]) -> spaces.Space[Any]:
    """A float Box (or Dict of them) with the same bounds in ``dtype``."""
    if isinstance(space, spaces.Dict):
        return spaces.Dict({k: _space_as(v, dtype) for k, v in space.spaces.items()})
    assert isinstance(space, spaces.Box)
    if space.dtype == dtype:
        return space
    return spaces.Box(space.low.astype(dtype), space.high.astype(dtype), dtype=dtype)


class TaskVectorEnv(gym.vector.VectorEnv):
    """N copies of a :class:`~dhkin_envs.tasks.Task` as one torch ``VectorEnv``.

    Each :meth:`step` validates the (N, n) actions (named errors that list the bad copies;
    nothing changes), runs ``task.step`` on the whole batch, counts steps and truncates at
    ``max_episode_steps``, and resets the copies that ended (``autoreset_mode``).

    Autoreset (``metadata["autoreset_mode"]``):

    - ``NEXT_STEP`` (default): a copy that ended returns its final observation; the next
      :meth:`step` ignores its action and returns its reset observation with reward 0 and
      terminated = truncated = False (its infos are masked out).
    - ``SAME_STEP``: a copy that ends is reset within the step; the observation returned is
      the reset one, ``info["final_obs"]`` holds the batch's pre-reset observations and
      ``info["final_info"]`` the step's infos, valid where ``info["_final_obs"]`` (the mask
      of copies that ended; ``final_obs`` is a batched array, not an object array).
    - ``DISABLED``: no autoreset; reset copies with ``reset(options={"reset_mask": mask})``.

    Differentiable rollouts: with ``differentiable=True`` (torch outputs only) actions may
    require grad, and observations, rewards, infos and :attr:`state` carry the graph through
    the kinematics; :meth:`detach_state` cuts it between windows. Otherwise every step runs
    under ``torch.no_grad()``.

    Args:
        task: The task (shared with whoever else holds it: tolerances set on it apply).
        num_envs: N, the number of copies (>= 1).
        max_episode_steps: Time limit, steps (``gym.make_vec`` passes the spec's); default
            the task's.
        device: Torch device of the state and of torch outputs.
        dtype: ``torch.float32`` (default) or ``torch.float64``: state, observations, rewards
            and the declared spaces.
        numpy: Return NumPy arrays instead of torch tensors.
        differentiable: Keep the autograd graph through steps (torch outputs only).
        clip_gradient: Gradient of the joint-limit clip with ``differentiable=True``:
            ``"clamp"`` (true derivative, 0 against a limit; default) or
            ``"straight_through"`` (as if unclipped).
        autoreset_mode: A ``gymnasium.vector.AutoresetMode`` (or its value).
        render_mode: None or ``"rgb_array"`` (:meth:`render` gives one frame per copy).

    Attributes:
        task: The task.
        xp: The torch namespace the task runs on.
        max_episode_steps: The time limit.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": ["rgb_array"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        task: Task,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        device: torch.device | str = "cpu",
        dtype: torch.dtype | str = torch.float32,
        numpy: bool = False,
        differentiable: bool = False,
        clip_gradient: str = "clamp",
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputValueError(f"num_envs: expected an int >= 1, got {num_envs!r}")
        if max_episode_steps is None:
            max_episode_steps = task.max_episode_steps
        if (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int)
            or max_episode_steps < 1
        ):
            raise InputValueError(
                f"max_episode_steps: expected an int >= 1, got {max_episode_steps!r}"
            )
        if differentiable and numpy:
            raise InputValueError(
                "differentiable: the graph lives in torch tensors; use numpy=False with it"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputValueError(
                f"render_mode: expected None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.task = task
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.xp = TorchNamespace(_dtype(dtype), device, clip_gradient)
        self.numpy = bool(numpy)
        self.differentiable = bool(differentiable)
        self.render_mode = render_mode
        mode = _mode(autoreset_mode)
        self.metadata = {
            **type(self).metadata,
            "render_fps": max(1, round(1.0 / task.dt)),
            "autoreset_mode": mode,
        }
        np_dtype = np.dtype(str(self.xp.dtype).removeprefix("torch."))
        self.single_observation_space = _space_as(task.observation_space(), np_dtype)
        self.single_action_space = _space_as(task.action_space(), np_dtype)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._state: State | None = None
        dev = self.xp.device
        self._steps = torch.zeros(num_envs, dtype=torch.int64, device=dev)
        self._ended = torch.zeros(num_envs, dtype=torch.bool, device=dev)
        self._any_ended = False

    # -- properties ------------------------------------------------------------------------
    @property
    def autoreset_mode(self) -> AutoresetMode:
        """The instance's autoreset mode (``metadata["autoreset_mode"]``)."""
        mode: AutoresetMode = self.metadata["autoreset_mode"]
        return mode

    @property
    def device(self) -> torch.device:
        """The torch device of the state."""
        return self.xp.device

    @property
    def dtype(self) -> torch.dtype:
        """The floating dtype of the state and the outputs."""
        return self.xp.dtype

    @property
    def state(self) -> State:
        """The batch's current task state (with its graph when differentiable)."""
        if self._state is None:
            raise InputValueError("state: call reset() before step(), render() or state")
        return self._state

    @property
    def elapsed_steps(self) -> torch.Tensor:
        """Steps taken in each copy's current episode, (N,) int64 (a copy)."""
        return self._steps.clone()

    @property
    def success_tolerance(self) -> float:
        """The task's success threshold (settable: evaluation may override it)."""
        return self.task.success_tolerance

    @success_tolerance.setter
    def success_tolerance(self, value: float) -> None:
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and value > 0):
            raise InputValueError(f"success_tolerance: expected a positive number, got {value!r}")
        self.task.success_tolerance = float(value)

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every copy (or those of ``options["reset_mask"]``).

        Args:
            seed: An int seeds copy i with ``seed + i``; a list of N ints (or None, keeping a
                copy's generator) seeds them one by one; None keeps the generators (fresh
                random ones at the first reset).
            options: None, or ``{"reset_mask": (N,) bool}`` to reset only those copies (the
                others keep their state; their observation rows are the current ones).

        Returns:
            ``(obs, info)``; ``info`` is empty (the tasks' resets give none).
        """
        N = self.num_envs
        mask = self._reset_mask(options)
        self._seed(seed)
        assert self._rngs is not None
        with torch.set_grad_enabled(self.differentiable):
            if mask is None or self._state is None:
                self._state = self.task.reset(self._rngs, self.xp)
                self._steps = torch.zeros(N, dtype=torch.int64, device=self.device)
                self._ended = torch.zeros(N, dtype=torch.bool, device=self.device)
            else:
                rows = torch.nonzero(mask).flatten()
                if rows.numel():
                    self._state = self._reset_rows(self.state, rows)
                    self._steps = self._steps.index_fill(0, rows, 0)
                    self._ended = self._ended.index_fill(0, rows, False)
            self._any_ended = bool(self._ended.any())
            obs = self.task.observe(self._state)
        return self._fresh(obs), {}

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Advance every copy one step (see the class docstring for autoreset).

        Args:
            actions: (N, n) actions in [-1, 1] (values outside are clipped), a NumPy array or
                a torch tensor (which may require grad with ``differentiable=True``).

        Returns:
            ``(obs, rewards (N,), terminations (N,), truncations (N,), infos)``.

        Raises:
            InputShapeError, InputValueError: For a bad action (the message names the copies
                holding NaN or Inf); nothing changes.
        """
        state = self.state
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._any_ended:
            raise InputValueError(
                "step: with autoreset_mode=DISABLED, reset the copies that ended first, "
                "with reset(options={'reset_mask': mask})"
            )
        a = self._actions(actions)
        with torch.set_grad_enabled(self.differentiable):
            new, reward, terminated, info = self.task.step(state, a)
            steps = self._steps + 1
            truncated = steps >= self.max_episode_steps
            valid: torch.Tensor | None = None  # rows whose infos are this step's
            if mode == AutoresetMode.NEXT_STEP and self._any_ended:
                rows = torch.nonzero(self._ended).flatten()
                new = self._reset_rows(new, rows)
                reward = reward.index_fill(0, rows, 0.0)
                terminated = terminated.index_fill(0, rows, False)
                truncated = truncated.index_fill(0, rows, False)
                steps = steps.index_fill(0, rows, 0)
                valid = ~self._ended
            ended = terminated | truncated
            any_ended = bool(ended.any())
            obs = self.task.observe(new)
            infos: dict[str, Any]
            if mode == AutoresetMode.SAME_STEP and any_ended:
                rows = torch.nonzero(ended).flatten()
                final_obs = obs
                final_info = self._infos(info, ended)
                new = self._reset_rows(new, rows)
                steps = steps.index_fill(0, rows, 0)
                obs = self.task.observe(new)
                valid = ~ended
                infos = self._infos(info, valid)
                infos["final_obs"] = self._fresh(final_obs)
                infos["_final_obs"] = self._out(ended)
                infos["final_info"] = final_info
                infos["_final_info"] = self._out(ended.clone())
                ended = torch.zeros_like(ended)
                any_ended = False
            else:
                infos = self._infos(info, valid)
        self._state, self._steps = new, steps
        self._ended, self._any_ended = ended, any_ended
        return (
            self._fresh(obs),
            self._out(reward),
            self._out(terminated),
            self._out(truncated),
            infos,
        )

    def detach_state(self) -> None:
        """Cut the autograd graph: the state keeps its values, gradients stop here."""
        self._state = detached(self.state)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame (H, W, 3) uint8 per copy, with ``render_mode="rgb_array"``.

        The frames show each copy's arm and goal (or workpiece); unlike the single env's they
        draw no tool trail (the vector env keeps no per-copy history).
        """
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        from .render import render_frame

        state = self.state
        return tuple(render_frame(self.task.render_scene(state, i)) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        """Drop the state (nothing else to release)."""
        self._state = None

    # -- internals -------------------------------------------------------------------------
    def _seed(self, seed: int | Sequence[int | None] | None) -> None:
        N = self.num_envs
        if seed is None:
            if self._rngs is None:
                self._rngs = [seeding.np_random(None)[0] for _ in range(N)]
            return
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds: list[int | None] = [int(seed) + i for i in range(N)]
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        elif isinstance(seed, Sequence) and len(seed) == N:
            seeds = list(seed)
        else:
            raise InputValueError(
                f"seed: expected None, an int or a list of {N} ints (or None), got {seed!r}"
            )
        old: list[np.random.Generator | None] = [None] * N if self._rngs is None else [*self._rngs]
        rngs = []
        for s, rng in zip(seeds, old, strict=True):
            if s is None:
                rngs.append(rng if rng is not None else seeding.np_random(None)[0])
            else:
                rngs.append(seeding.np_random(int(s))[0])
        self._rngs = rngs

    def _reset_mask(self, options: dict[str, Any] | None) -> torch.Tensor | None:
        if not options:
            return None
        extra = sorted(set(options) - {"reset_mask"})
        if extra:
            raise InputValueError(f"options: expected only 'reset_mask', got {extra}")
        mask = torch.as_tensor(np.asarray(options["reset_mask"]), device=self.device)
        if mask.shape != (self.num_envs,) or mask.dtype != torch.bool:
            raise InputShapeError(
                f"options['reset_mask']: expected ({self.num_envs},) bools, got "
                f"{tuple(mask.shape)} {mask.dtype}"
            )
        return mask

    def _reset_rows(self, state: State, rows: torch.Tensor) -> State:
        assert self._rngs is not None
        rngs = [self._rngs[i] for i in rows.tolist()]
        return put_rows(self.task, state, rows, self.task.reset(rngs, self.xp))

    def _actions(self, actions: Any) -> Any:
        if isinstance(actions, np.ndarray) and actions.dtype.kind in "fiu":
            if not actions.flags.writeable:
                actions = actions.copy()  # torch.from_numpy warns on read-only arrays
            actions = torch.from_numpy(np.ascontiguousarray(actions))
        if isinstance(actions, torch.Tensor):
            if not actions.is_complex():
                actions = actions.to(device=self.device, dtype=self.dtype)
            if not self.differentiable:
                actions = actions.detach()
        return actions

    def _infos(self, info: dict[str, Array], valid: torch.Tensor | None) -> dict[str, Any]:
        """Gymnasium's vector infos: each (N,) value and its ``_key`` mask (fresh arrays)."""
        out: dict[str, Any] = {}
        for key, value in info.items():
            mask = (
                torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
                if valid is None
                else valid.clone()
            )
            out[key] = self._fresh(value)
            out["_" + key] = self._out(mask)
        return out

    def _out(self, x: Any) -> Any:
        if isinstance(x, dict):
            return {k: self._out(v) for k, v in x.items()}
        if self.numpy:
            return x.detach().cpu().numpy()
        return x

    def _fresh(self, x: Any) -> Any:
        """``_out`` of a copy: a task may hand out its state's own tensors (goals, counters)."""
        if isinstance(x, dict):
            return {k: self._fresh(v) for k, v in x.items()}
        return self._out(x.clone())


class _RegisteredVectorEnv(TaskVectorEnv):
    """The vector version of a registered single env: its keyword arguments build the task."""

    env_class: ClassVar[type[TaskEnv]]

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        device: torch.device | str = "cpu",
        dtype: torch.dtype | str = torch.float32,
        numpy: bool = False,
        differentiable: bool = False,
        clip_gradient: str = "clamp",
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        self.single_env = self.env_class(**kwargs, render_mode=render_mode)
        """A single env built from the same arguments; it shares :attr:`task`."""
        super().__init__(
            self.single_env.task,
            num_envs,
            max_episode_steps=max_episode_steps,
            device=device,
            dtype=dtype,
            numpy=numpy,
            differentiable=differentiable,
            clip_gradient=clip_gradient,
            autoreset_mode=autoreset_mode,
            render_mode=render_mode,
        )


class _GoalVectorEnv(_RegisteredVectorEnv):
    task: ReachGoalTask

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """The goal envs' reward of (..., g) goal vectors (HER relabelling).

        NumPy input gives the single env's ``compute_reward`` (a NumPy float array, exactly the
        step reward for the goals the observations hand out); torch input gives a tensor in
        its dtype, differentiable where the reward is (``reward_type="dense"``).
        """
        if isinstance(achieved_goal, torch.Tensor) or isinstance(desired_goal, torch.Tensor):
            a = torch.as_tensor(achieved_goal)
            d = torch.as_tensor(desired_goal, dtype=a.dtype, device=a.device)
            g = self.task.goal_dim
            if a.shape[-1:] != (g,) or d.shape[-1:] != (g,):
                raise InputValueError(
                    f"achieved_goal, desired_goal: expected shape (..., {g}), got "
                    f"{tuple(a.shape)} and {tuple(d.shape)}"
                )
            xp = TorchNamespace(a.dtype, a.device)
            return self.task.goal_reward(xp, a, d)
        single: Any = self.single_env
        return single.compute_reward(achieved_goal, desired_goal, info)


class PlanarReachVectorEnv(_RegisteredVectorEnv):
    """``dhkin/PlanarReach-v0`` at batch N (:class:`TaskVectorEnv` over its task).

    Takes :class:`~dhkin_envs.PlanarReachEnv`'s keyword arguments plus the vector ones.
    """

    env_class = PlanarReachEnv


class PumaReachVectorEnv(_RegisteredVectorEnv):
    """``dhkin/PumaReach-v0`` at batch N (:class:`TaskVectorEnv` over its task).

    Takes :class:`~dhkin_envs.PumaReachEnv`'s keyword arguments plus the vector ones.
    """

    env_class = PumaReachEnv


class PlanarReachGoalVectorEnv(_GoalVectorEnv):
    """``dhkin/PlanarReachGoal-v0`` at batch N, with ``compute_reward`` for HER.

    Takes :class:`~dhkin_envs.PlanarReachGoalEnv`'s keyword arguments plus the vector ones.
    """

    env_class = PlanarReachGoalEnv


class PumaReachGoalVectorEnv(_GoalVectorEnv):
    """``dhkin/PumaReachGoal-v0`` at batch N, with ``compute_reward`` for HER.

    Takes :class:`~dhkin_envs.PumaReachGoalEnv`'s keyword arguments plus the vector ones.
    """

    env_class = PumaReachGoalEnv


class GrindVectorEnv(_RegisteredVectorEnv):
    """``dhkin/Grind-v0`` at batch N (:class:`TaskVectorEnv` over its task).

    Takes :class:`~dhkin_envs.GrindEnv`'s keyword arguments plus the vector ones.

    Differentiable terms (``differentiable=True``; :class:`~dhkin_envs.tasks.grind.GrindTask`):
    the joints, the tool position and velocity, the progress, the height samples of the
    observation, and the reward terms for speed error, gouge depth and action smoothness have
    gradients almost everywhere (a saturated clip has gradient 0). Material removal is a
    minimum over the old height and the disc's edge per cell: its gradient flows only through
    the cells the disc cuts at that step, and is 0 while the disc is above the material. The
    collision term, termination, success and the counters (collisions, maximum gouge) are
    piecewise constant: gradient 0.
    """

    env_class = GrindEnv
