"""``metrics.csv``: an SB3 logger output with fixed columns, appended row by row.

Each log dump of the SB3 logger (after a PPO rollout, every few off-policy episodes, after an
evaluation) becomes one row: env steps, wall time (s, continued across resumes), the
evaluation's success rate and mean return, the rollout statistics and the algorithm's losses.
Cells a dump does not hold are empty.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.logger import KVWriter

__all__ = ["COLUMNS", "Clock", "MetricsCSV", "columns_for"]

COLUMNS: tuple[str, ...] = (
    "env_steps",
    "wall_time_s",
    "eval/success_rate",
    "eval/mean_return",
    "rollout/ep_rew_mean",
    "rollout/ep_len_mean",
    "rollout/success_rate",
    "train/n_updates",
    "train/learning_rate",
)
"""Columns of every algorithm."""

_LOSSES: dict[str, tuple[str, ...]] = {
    "ppo": (
        "train/loss",
        "train/policy_gradient_loss",
        "train/value_loss",
        "train/entropy_loss",
        "train/approx_kl",
        "train/clip_fraction",
        "train/explained_variance",
        "train/std",
    ),
    "sac": ("train/actor_loss", "train/critic_loss", "train/ent_coef", "train/ent_coef_loss"),
    "tqc": ("train/actor_loss", "train/critic_loss", "train/ent_coef", "train/ent_coef_loss"),
    "td3": ("train/actor_loss", "train/critic_loss"),
    "apg": ("train/actor_loss", "train/critic_loss", "train/grad_norm", "train/skipped_updates"),
}


def columns_for(algo: str) -> tuple[str, ...]:
    """The ``metrics.csv`` columns of an algorithm."""
    return COLUMNS + _LOSSES.get(algo, ())


class Clock:
    """Wall time of a run, continued across resumes.

    Args:
        offset: Seconds already spent (the resumed checkpoint's ``wall_time_s``).
    """

    def __init__(self, offset: float = 0.0) -> None:
        self.offset = float(offset)
        self.start = time.perf_counter()

    def now(self) -> float:
        """Seconds of the run so far."""
        return self.offset + time.perf_counter() - self.start


class MetricsCSV(KVWriter):
    """SB3 logger output that appends one ``metrics.csv`` row per dump.

    Args:
        path: The CSV file; its header is written when it is new or empty.
        algo: The algorithm (picks the loss columns).
        clock: The run's wall clock.
    """

    def __init__(self, path: Path, algo: str, clock: Clock) -> None:
        self.columns = columns_for(algo)
        self.clock = clock
        new = not path.exists() or path.stat().st_size == 0
        self._fh = open(path, "a", newline="")  # noqa: SIM115  (closed by close())
        self._csv = csv.writer(self._fh)
        if new:
            self._csv.writerow(self.columns)
            self._fh.flush()

    def write(
        self, key_values: dict[str, Any], key_excluded: dict[str, Any], step: int = 0
    ) -> None:
        """Append the dump as one row."""
        row = [step, f"{self.clock.now():.3f}"]
        for col in self.columns[2:]:
            v = key_values.get(col, "")
            row.append(f"{v:.9g}" if isinstance(v, float) else v)
        self._csv.writerow(row)
        self._fh.flush()

    def close(self) -> None:
        """Close the file."""
        self._fh.close()
