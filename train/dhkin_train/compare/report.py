"""The comparison's written outputs: ``report.md`` and ``results.csv`` (each atomically).

The report's text is generated from the measured numbers: each method's standing, the most
precise, the fastest to succeed and the cheapest per action, never a hand-written claim.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..run import atomic_write_csv, atomic_write_text

__all__ = ["results_rows", "table_markdown", "write_report", "write_results_csv"]


def _pct(r: dict[str, Any]) -> str:
    lo, hi = r["wilson_95"]
    return f"{100 * r['rate']:.1f}% ({100 * lo:.1f}–{100 * hi:.1f})"


def _m(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    return f"{x:.3g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.2e}"


def _int(x: int | None) -> str:
    return "–" if x is None else f"{x:,}"


def _thr(t: float) -> str:
    return f"{t * 100:g} cm" if t >= 0.01 else f"{t * 1000:g} mm"


def _is_grind(rows: Sequence[dict[str, Any]]) -> bool:
    return any("path_rms" in r for r in rows)


def table_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The comparison table (Markdown), one row per method."""
    if _is_grind(rows):
        head = [
            "method",
            "success (95% Wilson)",
            "path RMS (m, median)",
            "speed RMS (m/s, median)",
            "removed (mean)",
            "max gouge (m, max)",
            "collision episodes",
            "µs/action",
            "train steps",
            "train s",
        ]
        body = [
            [
                r["name"],
                _pct(r["success"]),
                _m(r["path_rms"]["median"]),
                _m(r["speed_rms"]["median"]),
                f"{100 * r['removed_fraction']['mean']:.1f}%",
                _m(r["max_gouge"]["max"]),
                str(r.get("collision_episodes", "–")),
                _m(r["us_per_action"]),
                _int(r["train_env_steps"]),
                _m(r["train_wall_time_s"]),
            ]
            for r in rows
        ]
    else:
        levels = list(rows[0]["within"]) if rows else []
        head = ["method", *[f"within {_thr(t)} (95% Wilson)" for t in levels]]
        head += ["median final error (m)", "p90 (m)", "steps to success (median)"]
        if any("rot_err" in r for r in rows):
            head.append("median rot error (rad)")
        head += ["µs/action", "train steps", "train s"]
        body = []
        for r in rows:
            line = [r["name"], *[_pct(r["within"][t]) for t in levels]]
            line += [
                _m(r["pos_err"]["median"]),
                _m(r["pos_err"]["p90"]),
                _m(r["first_success"]["median_steps"]),
            ]
            if "rot_err" in r:
                line.append(_m(r["rot_err"]["median"]))
            line += [_m(r["us_per_action"]), _int(r["train_env_steps"]), _m(r["train_wall_time_s"])]
            body.append(line)
    out = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    out += ["| " + " | ".join(line) + " |" for line in body]
    return "\n".join(out)


def _standing(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Sentences generated from the numbers."""
    lines: list[str] = []
    if not rows:
        return lines
    grind = _is_grind(rows)
    for r in rows:
        s = r["success"]
        text = f"- **{r['name']}** ({r['kind']}): {s['successes']}/{s['episodes']} successes"
        if not grind:
            parts = [f"{100 * v['rate']:.1f}% within {_thr(t)}" for t, v in r["within"].items()]
            text += f" at the env's threshold; {', '.join(parts)}"
            text += f"; median final error {_m(r['pos_err']['median'])} m"
        else:
            text += f"; path RMS {_m(r['path_rms']['median'])} m (median)"
            text += f", {100 * r['removed_fraction']['mean']:.1f}% of the layer removed on average"
            text += f", {r.get('collision_episodes', 0)} episodes with a collision"
        if r["train_env_steps"] is not None:
            text += (
                f"; trained for {r['train_env_steps']:,} env steps in "
                f"{_m(r['train_wall_time_s'])} s"
            )
        if r.get("model"):
            text += f"; models {r['model']}"
        lines.append(text + ".")
    if not grind:
        best = min(rows, key=lambda r: r["pos_err"]["median"])
        lines.append(
            f"- Most precise: **{best['name']}** (median final error "
            f"{_m(best['pos_err']['median'])} m)."
        )
    else:
        best = max(rows, key=lambda r: r["success"]["rate"])
        lines.append(
            f"- Most successful: **{best['name']}** ({100 * best['success']['rate']:.1f}%)."
        )
    fast = [r for r in rows if math.isfinite(r["first_success"]["median_steps"])]
    if fast:
        f = min(fast, key=lambda r: r["first_success"]["median_steps"])
        lines.append(
            f"- Fastest to its first success: **{f['name']}** (median "
            f"{_m(f['first_success']['median_steps'])} steps, over the "
            f"{f['first_success']['episodes']} episodes that succeeded)."
        )
    cheap = min(rows, key=lambda r: r["us_per_action"])
    lines.append(
        f"- Cheapest per action: **{cheap['name']}** ({_m(cheap['us_per_action'])} µs, "
        f"batched over {cheap['batch']} episodes)."
    )
    return lines


def results_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Flat rows for ``results.csv`` (one per method)."""
    flat: list[dict[str, Any]] = []
    for r in rows:
        f: dict[str, Any] = {
            "method": r["name"],
            "kind": r["kind"],
            "episodes": r["episodes"],
            "success_rate": r["success"]["rate"],
            "success_wilson_lo": r["success"]["wilson_95"][0],
            "success_wilson_hi": r["success"]["wilson_95"][1],
        }
        for t, v in r.get("within", {}).items():
            f[f"within_{t:g}m"] = v["rate"]
            f[f"within_{t:g}m_wilson_lo"] = v["wilson_95"][0]
            f[f"within_{t:g}m_wilson_hi"] = v["wilson_95"][1]
        for key in ("pos_err", "rot_err", "path_rms", "speed_rms", "removed_fraction", "max_gouge"):
            for stat, value in r.get(key, {}).items():
                f[f"{key}_{stat}"] = value
        f["collision_episodes"] = r.get("collision_episodes", "")
        f["first_success_median_steps"] = r["first_success"]["median_steps"]
        f["mean_return"] = r["mean_return"]
        f["us_per_action"] = r["us_per_action"]
        f["train_env_steps"] = "" if r["train_env_steps"] is None else r["train_env_steps"]
        f["train_wall_time_s"] = "" if r["train_wall_time_s"] is None else r["train_wall_time_s"]
        flat.append(f)
    return flat


def write_results_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """``results.csv``: :func:`results_rows`, written atomically."""
    atomic_write_csv(path, results_rows(rows))


def write_report(
    path: Path,
    title: str,
    setup: Sequence[str],
    rows: Sequence[dict[str, Any]],
    plots: Sequence[str],
) -> None:
    """``report.md``: the setup, the table, the generated standing and the plots."""
    text = [f"# {title}", "", *setup, "", table_markdown(rows), "", "## Where each method stands"]
    text += ["", *_standing(rows), ""]
    if plots:
        text += ["## Plots", ""] + [f"![{Path(p).stem}]({p})" for p in plots] + [""]
    atomic_write_text(path, "\n".join(text))
