"""Per-method numbers of a comparison.

Success at thresholds with Wilson intervals, error distributions, steps to first success,
Grind's quality measures, compute and training cost.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._episodes import wilson_interval
from .methods import Method
from .rollout import Episodes

__all__ = ["GRIND_KEYS", "summarize"]

GRIND_KEYS: tuple[str, ...] = ("path_rms", "speed_rms", "removed_fraction", "max_gouge")
"""Grind's final-step measures summarised per method."""


def _rate(ok: np.ndarray) -> dict[str, Any]:
    k, n = int(ok.sum()), int(ok.size)
    lo, hi = wilson_interval(k, n)
    return {"successes": k, "episodes": n, "rate": k / n, "wilson_95": (lo, hi)}


def _quantiles(x: np.ndarray) -> dict[str, float]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"median": float("nan"), "p90": float("nan"), "max": float("nan")}
    return {
        "median": float(np.median(x)),
        "p90": float(np.quantile(x, 0.9)),
        "max": float(np.max(x)),
    }


def summarize(
    method: Method,
    ep: Episodes,
    env_threshold: float | None,
    thresholds: tuple[float, ...],
    rotation_tolerance: float | None,
) -> dict[str, Any]:
    """One method's summary (plain data).

    Args:
        method: The method.
        ep: Its episodes.
        env_threshold: The env's position threshold, m (None for envs without one).
        thresholds: Further position thresholds, m.
        rotation_tolerance: The env's rotation threshold, rad, where goals have orientation
            (a threshold then also requires the rotation within it).

    Returns:
        ``name``, ``kind``, ``success`` (the env's own judgement), ``within`` (threshold (m)
        -> rate), ``pos_err``/``rot_err`` quantiles, ``first_success`` (median steps, count),
        Grind's measures, ``collision_episodes``, ``us_per_action`` and the training cost.
    """
    out: dict[str, Any] = {
        "name": method.name,
        "kind": method.kind,
        "model": method.model_note,
        "success": _rate(ep.success),
        "episodes": int(ep.success.size),
        "mean_return": float(np.mean(ep.returns)),
        "mean_length": float(np.mean(ep.lengths)),
        "us_per_action": ep.seconds_per_action * 1e6,
        "batch": ep.batch,
        "train_env_steps": method.train_env_steps,
        "train_wall_time_s": method.train_wall_time_s,
    }
    reached = ep.first_success[np.isfinite(ep.first_success)]
    out["first_success"] = {
        "median_steps": float(np.median(reached)) if reached.size else float("nan"),
        "episodes": int(reached.size),
    }
    pos = ep.final.get("pos_err")
    rot = ep.final.get("rot_err")
    if pos is not None:
        out["pos_err"] = _quantiles(pos)
    if rot is not None:
        out["rot_err"] = _quantiles(rot)
    is_grind = "path_rms" in ep.final
    if pos is not None and not is_grind:
        within: dict[float, dict[str, Any]] = {}
        levels = ([env_threshold] if env_threshold is not None else []) + list(thresholds)
        for t in levels:
            ok = pos <= t
            if rot is not None and rotation_tolerance is not None:
                ok = ok & (rot <= rotation_tolerance)
            within[float(t)] = _rate(ok)
        out["within"] = within
    if is_grind:
        for key in GRIND_KEYS:
            if key in ep.final:
                col = ep.final[key]
                out[key] = {"mean": float(np.nanmean(col)), **_quantiles(col)}
        if "collisions" in ep.final:
            out["collision_episodes"] = int(np.sum(ep.final["collisions"] > 0))
    return out
