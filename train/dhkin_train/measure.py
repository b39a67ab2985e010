"""Measure a run's policy on held-out seeded episodes: success with its Wilson interval.

``python -m dhkin_train.measure RUN_DIR [--episodes 500] [--seed 2000000000] [--tolerance 0.05]``
prints one YAML record: the success rate, its 95% Wilson interval, the median final position
error, the env steps and wall time of the training (from the run's last checkpoint). The default
seeds (``2e9 + j``) are neither the training seeds (``seed + i``) nor the periodic evaluation's
(``1e9 + j``), on which the best model was picked.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ._episodes import run_episodes, wilson_interval
from .policy import load_policy
from .run import RunDir

__all__ = ["MEASURE_SEED", "main", "measure"]

MEASURE_SEED = 2_000_000_000
"""First seed of the held-out measurement episodes."""


def measure(
    run_dir: str | Path,
    episodes: int = 500,
    seed: int = MEASURE_SEED,
    tolerance: float | None = None,
    which: str = "best",
) -> dict[str, Any]:
    """Success of a run's policy on ``episodes`` held-out seeded episodes.

    Args:
        run_dir: The run folder.
        episodes: Number of episodes.
        seed: Episode j is reset with ``seed + j``.
        tolerance: Success threshold, m; None uses the config's evaluation tolerance.
        which: ``"best"`` or ``"last"``.

    Returns:
        A record (plain data): ``success_rate``, ``wilson_95``, ``episodes``,
        ``median_final_pos_err_m``, ``model_env_steps`` (the measured model's step),
        ``env_steps`` and ``train_wall_time_s`` (the whole training) and the settings.
    """
    run = RunDir(run_dir)
    cfg = run.read_config()
    tol = tolerance if tolerance is not None else cfg["evaluation"].get("tolerance")
    policy = load_policy(run_dir, which)  # type: ignore[arg-type]
    res = run_episodes(policy, cfg["env_id"], cfg.get("env_kwargs") or {}, episodes, seed, tol)
    k = int(res.success.sum())
    lo, hi = wilson_interval(k, episodes)
    ck = run.latest_checkpoint()
    from_best = policy.path is not None and policy.path.resolve() == run.best_dir.resolve()
    best = run.best_score() if from_best else None
    policy_steps = best["num_timesteps"] if best is not None else (None if ck is None else ck.step)
    return {
        "env_id": cfg["env_id"],
        "algo": cfg["algo"],
        "model": which,
        "episodes": episodes,
        "seeds": f"{seed}..{seed + episodes - 1}",
        "tolerance_m": tol,
        "successes": k,
        "success_rate": round(k / episodes, 4),
        "wilson_95": [round(lo, 4), round(hi, 4)],
        "median_final_pos_err_m": round(float(np.nanmedian(res.final_pos_err)), 5),
        "mean_return": round(res.mean_return, 3),
        "model_env_steps": int(policy_steps) if policy_steps is not None else None,
        "env_steps": None if ck is None else ck.step,
        "train_wall_time_s": None if ck is None else round(float(ck.state["wall_time_s"]), 1),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Command line of :func:`measure`; prints the record as YAML."""
    parser = argparse.ArgumentParser(prog="python -m dhkin_train.measure", description=__doc__)
    parser.add_argument("run_dir")
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--seed", type=int, default=MEASURE_SEED)
    parser.add_argument("--tolerance", type=float, default=None)
    parser.add_argument("--which", choices=("best", "last"), default="best")
    args = parser.parse_args(argv)
    rec = measure(args.run_dir, args.episodes, args.seed, args.tolerance, args.which)
    print(yaml.safe_dump(rec, sort_keys=False), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
