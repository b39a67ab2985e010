"""Train an SB3 agent from a config into a run folder, and resume one.

``algo: apg`` (first-order policy optimisation, not SB3) is handed to :mod:`dhkin_train.apg`.

The flow, in order: validate the config (before anything is written), make the run folder, seed
and set the thread count, build the envs (``VecNormalize`` on top), build the algorithm, attach
the logger (TensorBoard and ``metrics.csv``) and the run callback (checkpoints, evaluation, best
model), learn, then write the final checkpoint.

Resuming loads the last complete checkpoint (model, ``VecNormalize`` statistics, replay buffer),
restores the best score and the wall clock, cuts ``metrics.csv`` back to the checkpoint's step,
and learns the remaining steps with ``reset_num_timesteps=False``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from ._callbacks import RunCallback
from ._lookup import algorithm_class
from ._metrics import Clock, MetricsCSV
from ._vec import make_train_env, wrap_normalize
from .config import ConfigError, TrainConfig, load_config, parse_config
from .run import Checkpoint, RunDir

OnCheckpoint = Callable[[RunDir, Checkpoint], None]

__all__ = ["resume", "train", "train_file"]


def _env_spec(cfg: TrainConfig) -> dict[str, Any]:
    spec = gym.spec(cfg.env_id)
    return {
        "id": spec.id,
        "entry_point": str(spec.entry_point),
        "vector_entry_point": None
        if spec.vector_entry_point is None
        else str(spec.vector_entry_point),
        "max_episode_steps": spec.max_episode_steps,
        "kwargs": {**spec.kwargs, **cfg.env_kwargs},
        "vectorization": cfg.vectorization,
        "n_envs": cfg.n_envs,
    }


def _default_policy(venv: Any) -> str:
    return (
        "MultiInputPolicy" if isinstance(venv.observation_space, gym.spaces.Dict) else "MlpPolicy"
    )


def _learn(
    model: Any,
    run: RunDir,
    cfg: TrainConfig,
    clock: Clock,
    best: dict[str, Any] | None,
    progress_bar: bool,
    fresh: bool,
    on_checkpoint: OnCheckpoint | None = None,
) -> Any:
    from stable_baselines3.common.logger import Logger, TensorBoardOutputFormat

    metrics = MetricsCSV(run.metrics_file, cfg.algo, clock)
    logger = Logger(
        folder=str(run.tb_dir), output_formats=[TensorBoardOutputFormat(str(run.tb_dir)), metrics]
    )
    model.set_logger(logger)
    callback = RunCallback(run, cfg, clock, best, on_checkpoint)
    remaining = cfg.n_timesteps - int(model.num_timesteps)
    try:
        if remaining <= 0:  # a finished run: its last checkpoint came after the final evaluation
            return model
        model.learn(
            total_timesteps=remaining,
            callback=callback,
            reset_num_timesteps=fresh,
            progress_bar=progress_bar,
        )
        if cfg.evaluation.frequency > 0 and callback.last_eval != model.num_timesteps:
            callback.evaluate()  # the final model is always evaluated
        callback.checkpoint()
    finally:
        logger.close()
    return model


def train(
    cfg: TrainConfig,
    run_dir: str | Path,
    progress_bar: bool = True,
    on_checkpoint: OnCheckpoint | None = None,
) -> RunDir:
    """Train from a validated config into a new run folder.

    Args:
        cfg: The config (:func:`~dhkin_train.config.load_config`).
        run_dir: The run folder; it must not exist or be empty.
        progress_bar: Show SB3's progress bar (tqdm and rich).
        on_checkpoint: Called with the run folder and each complete checkpoint, or None.

    Returns:
        The run folder.
    """
    if cfg.algo == "apg":  # first-order policy optimisation, not SB3
        from .apg import train_apg

        return train_apg(cfg, run_dir, progress_bar)
    run = RunDir.create(run_dir, cfg.to_dict(), _env_spec(cfg))
    torch.set_num_threads(cfg.threads)
    venv = wrap_normalize(make_train_env(cfg, cfg.seed), cfg)
    kwargs = cfg.algo_kwargs(int(np.prod(venv.action_space.shape or (1,))))
    policy = kwargs.pop("policy", _default_policy(venv))
    model = algorithm_class(cfg.algo)(policy, venv, seed=cfg.seed, verbose=0, **kwargs)
    try:
        _learn(model, run, cfg, Clock(), None, progress_bar, True, on_checkpoint)
    finally:
        venv.close()
    return run


def train_file(
    path: str | Path,
    overrides: list[str] | None = None,
    run_dir: str | Path | None = None,
    progress_bar: bool = True,
) -> RunDir:
    """Load a config file (with ``--set`` overrides) and train it.

    Args:
        path: The YAML config.
        overrides: ``key=value`` strings.
        run_dir: The run folder; default ``runs/<config name>-seed<seed>``.
        progress_bar: Show the progress bar.

    Returns:
        The run folder.
    """
    cfg = load_config(path, overrides or [])
    if run_dir is None:
        run_dir = Path("runs") / f"{Path(path).stem}-seed{cfg.seed}"
    return train(cfg, run_dir, progress_bar)


def resume(
    run_dir: str | Path, progress_bar: bool = True, on_checkpoint: OnCheckpoint | None = None
) -> RunDir:
    """Continue a run from its last complete checkpoint.

    Args:
        run_dir: The run folder.
        progress_bar: Show the progress bar.
        on_checkpoint: Called with the run folder and each complete checkpoint, or None.

    Returns:
        The run folder.

    Raises:
        ConfigError: When the folder is not a run or has no complete checkpoint.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    run = RunDir(run_dir)
    cfg = parse_config(run.read_config(), str(run.config_file))
    if cfg.algo == "apg":
        from .apg import resume_apg

        return resume_apg(run, cfg, progress_bar)
    run.remove_partial()
    ck = run.latest_checkpoint()
    if ck is None:
        raise ConfigError(f"{run.path}: checkpoints: no complete checkpoint to resume from")
    torch.set_num_threads(cfg.threads)
    venv = make_train_env(cfg, cfg.seed + ck.step)
    if ck.vecnormalize is not None:
        venv = VecNormalize.load(str(ck.vecnormalize), venv)
    model = algorithm_class(cfg.algo).load(
        ck.model, env=venv, device=cfg.hyperparams.get("device", "auto")
    )
    model.set_random_seed(cfg.seed + ck.step)
    if ck.replay_buffer is not None:
        model.load_replay_buffer(ck.replay_buffer)
    run.truncate_metrics(ck.step)
    run.record_resume(ck)
    # the best model on disk (possibly saved after the checkpoint) is the one to beat
    best = run.best_score() or ck.state.get("best")
    try:
        _learn(
            model,
            run,
            cfg,
            Clock(ck.state.get("wall_time_s", 0.0)),
            best,
            progress_bar,
            False,
            on_checkpoint,
        )
    finally:
        venv.close()
    return run
