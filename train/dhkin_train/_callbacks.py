"""SB3 callbacks of a run: periodic atomic checkpoints and seeded evaluation with the best model.

Both act between updates (at the start of a rollout), so a checkpoint is the model right after
an update, with nothing half collected.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from ._episodes import run_episodes
from ._metrics import Clock
from .config import TrainConfig
from .policy import RunPolicy
from .run import Checkpoint, RunDir

__all__ = ["RunCallback", "better", "normalized_predictor"]


def better(score: dict[str, Any], best: dict[str, Any] | None) -> bool:
    """Whether ``score`` beats ``best``: higher success rate, ties broken by mean return."""
    if best is None:
        return True
    a = (score["success_rate"], score["mean_return"])
    b = (best["success_rate"], best["mean_return"])
    return a > b


def normalized_predictor(model: Any, venv: Any) -> RunPolicy:
    """A predictor of raw observations for a model trained under ``venv`` (its VecNormalize)."""
    from stable_baselines3.common.vec_env import VecNormalize

    return RunPolicy(model, venv if isinstance(venv, VecNormalize) else None, None)


class RunCallback(BaseCallback):
    """Checkpoints every ``checkpoint_freq`` env steps and evaluates every ``frequency``.

    Args:
        run: The run folder.
        cfg: The config.
        clock: The run's wall clock.
        best: The best score so far (restored on resume), or None.
        on_checkpoint: Called with the run folder and each checkpoint once it is complete
            (a sweep reports progress to Ray Tune through it); None for nothing.
    """

    def __init__(
        self,
        run: RunDir,
        cfg: TrainConfig,
        clock: Clock,
        best: dict[str, Any] | None,
        on_checkpoint: Callable[[RunDir, Checkpoint], None] | None = None,
    ):
        super().__init__()
        self.run, self.cfg, self.clock, self.best = run, cfg, clock, best
        self.on_checkpoint = on_checkpoint
        self.next_checkpoint = 0
        self.next_eval = 0
        self.last_eval = -1

    def _init_callback(self) -> None:
        n = self.model.num_timesteps
        f, e = self.cfg.checkpoint_freq, self.cfg.evaluation.frequency
        self.next_checkpoint = (n // f + 1) * f if f else -1
        self.next_eval = (n // e + 1) * e if e else -1

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        n = self.model.num_timesteps
        if self.next_eval > 0 and n >= self.next_eval:
            self.evaluate()
            self.next_eval = (
                n // self.cfg.evaluation.frequency + 1
            ) * self.cfg.evaluation.frequency
        if self.next_checkpoint > 0 and n >= self.next_checkpoint:
            self.checkpoint()
            f = self.cfg.checkpoint_freq
            self.next_checkpoint = (n // f + 1) * f

    def evaluate(self) -> dict[str, Any]:
        """Evaluate now, log ``eval/*``, and save the best model if this one beats it."""
        ev = self.cfg.evaluation
        venv = self.model.get_env()
        res = run_episodes(
            normalized_predictor(self.model, venv),
            self.cfg.env_id,
            self.cfg.env_kwargs,
            ev.episodes,
            ev.seed,
            ev.tolerance,
        )
        score = {
            "success_rate": res.success_rate,
            "mean_return": res.mean_return,
            "episodes": ev.episodes,
            "num_timesteps": int(self.model.num_timesteps),
        }
        self.last_eval = int(self.model.num_timesteps)
        self.logger.record("eval/success_rate", res.success_rate)
        self.logger.record("eval/mean_return", res.mean_return)
        self.logger.dump(self.model.num_timesteps)
        if better(score, self.best):
            self.best = score
            self.run.save_best(self.model, venv, score)
        return score

    def checkpoint(self) -> None:
        """Write a checkpoint now."""
        state = {
            "num_timesteps": int(self.model.num_timesteps),
            "wall_time_s": self.clock.now(),
            "best": self.best,
        }
        ck = self.run.save_checkpoint(self.model, self.model.get_env(), state)
        if self.on_checkpoint is not None:
            self.on_checkpoint(self.run, ck)
