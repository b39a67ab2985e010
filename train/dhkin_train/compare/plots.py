"""The comparison's figures (PNG, written atomically) and one GIF per method.

- learning curves of the trained methods: evaluation success against env steps and against
  wall time, with each controller's success as a level line;
- final error distributions per method (box plots, log scale);
- success against threshold (the fraction of episodes within each position threshold);
- on Grind, box plots of path RMS error and removed fraction instead.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .methods import Method
from .rollout import Episodes

__all__ = ["plot_all", "record_gif"]


def _save(fig: Any, path: Path) -> str:
    tmp = path.with_name(f".tmp-{path.name}")
    fig.savefig(tmp, dpi=110, format="png")
    os.replace(tmp, path)
    return path.name


def _curve(metrics_csv: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    steps, wall, success = [], [], []
    with open(metrics_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            value = row.get("eval/success_rate", "")
            if value not in ("", None):
                steps.append(float(row["env_steps"]))
                wall.append(float(row["wall_time_s"]))
                success.append(float(value))
    return np.array(steps), np.array(wall), np.array(success)


def plot_all(
    out: Path,
    methods: Sequence[Method],
    episodes: Sequence[Episodes],
    rows: Sequence[dict[str, Any]],
) -> list[str]:
    """Write the figures into ``out``; returns their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [m.name for m in methods]
    files: list[str] = []
    trained = [m for m in methods if m.metrics_csv is not None]
    if trained:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for m in trained:
            steps, wall, success = _curve(Path(m.metrics_csv))
            tol = m.eval_tolerance
            label = m.name if tol is None else f"{m.name} (evaluated within {100 * tol:g} cm)"
            axes[0].plot(steps, success, marker="o", label=label)
            axes[1].plot(wall, success, marker="o", label=label)
        for m, r in zip(methods, rows, strict=True):
            if m.kind == "controller":
                for ax in axes:
                    ax.axhline(r["success"]["rate"], ls="--", lw=1, color="gray")
                axes[0].annotate(m.name, (0, r["success"]["rate"]), fontsize=7, color="gray")
        axes[0].set_xlabel("env steps")
        axes[1].set_xlabel("wall time (s)")
        for ax in axes:
            ax.set_ylabel("evaluation success")
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle("learning curves: each run's periodic evaluation, at its own threshold")
        fig.tight_layout()
        files.append(_save(fig, out / "learning_curves.png"))
        plt.close(fig)
    grind = any("path_rms" in e.final for e in episodes)
    if grind:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        axes[0].boxplot([e.final["path_rms"] for e in episodes], tick_labels=names)
        axes[0].set_yscale("log")
        axes[0].set_ylabel("path RMS error (m)")
        axes[1].boxplot([e.final["removed_fraction"] for e in episodes], tick_labels=names)
        axes[1].set_ylabel("removed fraction of the layer")
        fig.tight_layout()
        files.append(_save(fig, out / "errors.png"))
        plt.close(fig)
        return files
    floor = 1e-12
    errs = [np.maximum(e.final["pos_err"], floor) for e in episodes]
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.boxplot(errs, tick_labels=names)
    ax.set_yscale("log")
    ax.set_ylabel(f"final position error (m, floored at {floor:g})")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    files.append(_save(fig, out / "errors.png"))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    grid = np.logspace(-12, 0, 200)
    for name, e in zip(names, errs, strict=True):
        ax.plot(grid, [(e <= t).mean() for t in grid], label=name)
    ax.set_xscale("log")
    ax.set_xlabel("position threshold (m)")
    ax.set_ylabel("fraction of episodes within it")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.append(_save(fig, out / "success_vs_threshold.png"))
    plt.close(fig)
    return files


def record_gif(
    out: Path, method: Method, env_id: str, env_kwargs: dict[str, Any], seed: int
) -> str:
    """A GIF of the method's episode reset with ``seed``; returns its file name."""
    import gymnasium as gym

    from dhkin_envs import record

    name = f"{method.name}.gif"
    env = gym.make(env_id, render_mode="rgb_array", **env_kwargs)
    try:
        record(env, method.predictor, out / name, seed=seed)  # atomic itself
    finally:
        env.close()
    return name
