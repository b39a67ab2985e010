"""Stable-Baselines3 adapter: a Gymnasium vector env in ``SAME_STEP`` mode as an SB3 ``VecEnv``.

:class:`SB3VecEnv` hands SB3 what its ``DummyVecEnv`` would, without a Python env per copy::

    envs = gym.make_vec("dhkin/PlanarReach-v0", num_envs=1024,
                        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    model = PPO("MlpPolicy", SB3VecEnv(envs))

- observations as NumPy arrays (dicts of arrays for goal envs), rewards float32, dones bool;
- same-step autoreset: at a copy's last step the observation is the next episode's first, and
  ``info["terminal_observation"]`` holds the last one;
- at terminal steps ``info["TimeLimit.truncated"]`` (truncated and not terminated, so PPO
  bootstraps and replay buffers treat timeouts as such), ``info["is_success"]`` (so
  ``EvalCallback`` and ``VecMonitor`` report success) and the other per-step infos of the task;
- ``reset_infos``, seeds and options from ``seed()`` / ``set_options()`` used at the next reset.

Info dicts are cheap: a non-terminal copy gets an empty dict (the per-step batched infos of the
last step stay available as :attr:`SB3VecEnv.step_infos`), so building them costs one empty
dict per copy plus a few entries per episode end.

This is the only module of ``dhkin_envs`` that imports Stable-Baselines3.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from dhkin.errors import InputValueError

__all__ = ["SB3VecEnv"]


def _np(x: Any) -> Any:
    """NumPy view of a batched output (tensor, array, or a dict of them)."""
    if isinstance(x, dict):
        return {k: _np(v) for k, v in x.items()}
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    return np.asarray(x)


def _scalar(x: Any) -> Any:
    return x.item() if isinstance(x, np.generic) else x


class SB3VecEnv(VecEnv):
    """A Gymnasium ``VectorEnv`` with ``SAME_STEP`` autoreset as an SB3 ``VecEnv``.

    Works with the torch vector envs of :mod:`dhkin_envs.vector` (torch or NumPy outputs) and
    with Gymnasium's own vector envs in ``SAME_STEP`` mode.

    The copies of a vector env share one Python object, so :meth:`get_attr`, :meth:`set_attr`
    and :meth:`env_method` act on the vector env: ``get_attr`` gives its attribute for each
    index asked, ``set_attr`` sets it for every copy (only all indices can be set), and
    ``env_method`` calls the method once and returns its result for each index (so
    ``env_method("compute_reward", achieved, desired, infos, indices=[0])`` is one vectorised
    call, as ``HerReplayBuffer`` expects). ``env_is_wrapped`` is False for any Gymnasium
    wrapper (the copies are not ``gym.Env`` objects).

    Args:
        vector_env: The vector env, with ``metadata["autoreset_mode"]`` ``SAME_STEP``.

    Attributes:
        venv: The vector env.
        step_infos: The vector env's batched infos of the last step (a dict of (N,) arrays
            with ``_key`` masks), for diagnostics of every copy at every step.

    Raises:
        InputValueError: If ``vector_env`` is not a ``gymnasium.vector.VectorEnv`` in
            ``SAME_STEP`` autoreset mode.
    """

    def __init__(self, vector_env: gym.vector.VectorEnv) -> None:
        if not isinstance(vector_env, gym.vector.VectorEnv):
            raise InputValueError(
                f"vector_env: expected a gymnasium.vector.VectorEnv, got "
                f"{type(vector_env).__name__}"
            )
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise InputValueError(
                f"vector_env: SB3 autoresets in the same step (terminal_observation in the "
                f"infos); expected metadata['autoreset_mode'] = AutoresetMode.SAME_STEP, got "
                f"{mode!r}; build it with gym.make_vec(id, num_envs=N, "
                f"autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP)"
            )
        self.venv = vector_env
        self.step_infos: dict[str, Any] = {}
        self._actions: Any = None
        super().__init__(
            vector_env.num_envs,
            vector_env.single_observation_space,
            vector_env.single_action_space,
        )

    # -- stepping --------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        """Reset every copy with the seeds and options set since the last reset."""
        seeds: Sequence[int | None] | None = self._seeds
        if all(s is None for s in self._seeds):
            seeds = None
        options = [o for o in self._options if o]
        if options and any(o != options[0] for o in self._options):
            raise InputValueError(
                "options: a vector env takes one options dict for all copies; "
                "set_options() was given different ones"
            )
        obs, info = self.venv.reset(
            seed=seeds,  # type: ignore[arg-type]  # a list, as Gymnasium's vector envs take
            options=options[0] if options else None,
        )
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self._split(info, None)
        return _np(obs)

    def step_async(self, actions: np.ndarray) -> None:
        """Store the (N, ...) actions for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step every copy; ended copies are already reset (see the module docstring)."""
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        self.step_infos = info
        obs, term, trunc = _np(obs), _np(term), _np(trunc)
        dones = term | trunc
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(dones)
        if ended.size:
            final_obs = info.get("final_obs")
            final_info = info.get("final_info", {})
            if not (isinstance(final_obs, np.ndarray) and final_obs.dtype == object):
                final_obs = _np(final_obs)  # batched (a torch vector env); else one per copy
            values = {k: _np(v) for k, v in final_info.items() if not k.startswith("_")}
            masks = {k: _np(final_info["_" + k]) for k in values if "_" + k in final_info}
            resets = self._split(info, ended)
            for i in ended.tolist():
                d = infos[i]
                for key, arr in values.items():
                    if key in masks and not masks[key][i]:
                        continue
                    d[key] = _scalar(arr[i])
                if isinstance(final_obs, dict):
                    d["terminal_observation"] = {k: v[i] for k, v in final_obs.items()}
                else:
                    d["terminal_observation"] = final_obs[i]
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                self.reset_infos[i] = resets[i]
        return obs, _np(rew).astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    # -- attributes and methods -------------------------------------------------------------
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute ``attr_name``, once per index."""
        value = getattr(self._target(attr_name), attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the vector env's attribute for every copy (``indices`` None or all of them)."""
        chosen = sorted(set(self._get_indices(indices)))
        if chosen != list(range(self.num_envs)):
            raise InputValueError(
                f"indices: the {self.num_envs} copies share one vector env, so an attribute "
                f"is set for all of them; got indices {chosen}"
            )
        setattr(self._target(attr_name), attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call the vector env's method once; its result for each index."""
        result = getattr(self._target(method_name), method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """False for each index: the copies are not wrapped ``gym.Env`` objects."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One RGB frame per copy (the vector env needs ``render_mode="rgb_array"``)."""
        frames: Any = self.venv.render()
        if frames is None:
            return [None] * self.num_envs
        return list(frames)

    # -- internals -------------------------------------------------------------------------
    def _target(self, name: str) -> Any:
        """The vector env, or the env under its Gymnasium vector wrappers, holding ``name``."""
        env: Any = self.venv
        while not hasattr(env, name) and isinstance(env, gym.vector.VectorWrapper):
            env = env.env
        if not hasattr(env, name):
            raise AttributeError(f"{type(self.venv).__name__} has no attribute {name!r}")
        return env

    def _split(self, info: dict[str, Any], rows: np.ndarray | None) -> list[dict[str, Any]]:
        """Per-copy dicts of a vector info dict's entries that are valid, for ``rows``."""
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
        if not keys:
            return out
        idx = range(self.num_envs) if rows is None else rows.tolist()
        for key in keys:
            arr = _np(info[key])
            mask = _np(info.get("_" + key, np.ones(self.num_envs, bool)))
            for i in idx:
                if mask[i]:
                    out[i][key] = _scalar(arr[i])
        return out
