"""Training env construction: SB3 ``DummyVecEnv`` / ``SubprocVecEnv``, or the torch vector env.

``vectorization: torch`` is ``gym.make_vec(env_id, num_envs=N,
vectorization_mode="vector_entry_point", autoreset_mode=SAME_STEP)`` wrapped in
``dhkin_envs.sb3.SB3VecEnv`` (then ``VecMonitor``); the other two wrap N single envs, each in
SB3's ``Monitor``. ``VecNormalize`` goes on top when the config asks for it.
"""

from __future__ import annotations

import functools
import importlib.util
from typing import TYPE_CHECKING, Any

import gymnasium as gym

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv

    from .config import TrainConfig

__all__ = ["make_single_env", "make_train_env", "torch_vector_missing", "wrap_normalize"]


def make_single_env(env_id: str, env_kwargs: dict[str, Any]) -> gym.Env[Any, Any]:
    """One monitored env (module level, so ``SubprocVecEnv`` can pickle its factory)."""
    from stable_baselines3.common.monitor import Monitor

    import dhkin_envs  # noqa: F401  (registers the ids in a fresh subprocess)

    return Monitor(gym.make(env_id, **env_kwargs))


def torch_vector_missing(env_id: str) -> str | None:
    """What ``vectorization: torch`` lacks for ``env_id`` in this installation, or None.

    Args:
        env_id: A registered id.

    Returns:
        None when the SB3 adapter and the env's ``vector_entry_point`` exist, else a phrase
        naming what is missing.
    """
    if importlib.util.find_spec("dhkin_envs.sb3") is None:
        return "dhkin_envs.sb3.SB3VecEnv (the SB3 adapter of the torch vector env), not installed"
    spec = gym.spec(env_id)
    if spec.vector_entry_point is None:
        return f"a vector_entry_point for {env_id} (the torch vector env), not registered"
    return None


def make_train_env(cfg: TrainConfig, seed: int) -> VecEnv:
    """The training VecEnv of a config, without ``VecNormalize``.

    Args:
        cfg: The config.
        seed: Seed of the first reset; copy i gets ``seed + i``.

    Returns:
        An SB3 VecEnv of ``cfg.n_envs`` copies.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if cfg.vectorization == "torch":
        from gymnasium.vector import AutoresetMode

        from dhkin_envs.sb3 import SB3VecEnv  # type: ignore[import-not-found,unused-ignore]

        vector = gym.make_vec(
            cfg.env_id,
            num_envs=cfg.n_envs,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.SAME_STEP,
            **cfg.env_kwargs,
        )
        venv: VecEnv = VecMonitor(SB3VecEnv(vector))
    else:
        factory = functools.partial(make_single_env, cfg.env_id, dict(cfg.env_kwargs))
        cls = SubprocVecEnv if cfg.vectorization == "subproc" else DummyVecEnv
        venv = cls([factory] * cfg.n_envs)
    venv.seed(seed)
    return venv


def wrap_normalize(venv: VecEnv, cfg: TrainConfig) -> VecEnv:
    """Wrap ``VecNormalize`` as the config says (its ``gamma`` is the algorithm's), or not."""
    from stable_baselines3.common.vec_env import VecNormalize

    if cfg.normalize is None:
        return venv
    gamma = float(cfg.hyperparams.get("gamma", 0.99))
    n = cfg.normalize
    return VecNormalize(
        venv,
        norm_obs=n.norm_obs,
        norm_reward=n.norm_reward,
        clip_obs=n.clip_obs,
        clip_reward=n.clip_reward,
        gamma=gamma,
    )
