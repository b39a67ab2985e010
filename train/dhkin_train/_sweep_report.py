"""A sweep's results, per configuration and overall.

Per configuration: the mean success over seeds with a t-interval and the pooled Wilson interval
over all its episodes; then the best configuration. Written as ``report.md``, ``results.csv``
(one row per configuration) and ``trials.csv`` (one row per trial).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._episodes import wilson_interval
from .run import atomic_write_csv, atomic_write_text

__all__ = [
    "ConfigSummary",
    "best_summary",
    "mean_t_interval",
    "summarize",
    "t_quantile_975",
    "table",
    "write_report",
]

# Two-sided 95% critical values of Student's t (the 0.975 quantile), df = 1 .. 30.
_T975 = (
    12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004,
    2.262157, 2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905,
    2.109816, 2.100922, 2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899,
    2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272,
)  # fmt: skip
_Z975 = 1.959963984540054


def t_quantile_975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom.

    A table for df <= 30, above it the Cornish-Fisher expansion in 1/df (Abramowitz and Stegun
    26.7.5), exact to about 1e-6 there.

    Args:
        df: Degrees of freedom (>= 1).

    Returns:
        The quantile (dimensionless).
    """
    if df < 1:
        raise ValueError(f"df: expected an integer >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160
    return z + g1 / df + g2 / df**2 + g3 / df**3 + g4 / df**4


def mean_t_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean and 95% t-interval of the mean of ``values`` (NaN bounds with fewer than 2).

    Args:
        values: Samples, one per seed.

    Returns:
        (mean, low, high); the interval is not clipped.
    """
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = sum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = t_quantile_975(n - 1) * sd / math.sqrt(n)
    return mean, mean - half, mean + half


@dataclass(frozen=True)
class ConfigSummary:
    """One configuration of a sweep, over its seeds.

    Attributes:
        config_id: ``c<i>``.
        values: Its grid values.
        seeds: Seeds whose trial finished.
        failed: Names of its trials that failed.
        success_mean: Mean over seeds of the held-out success rate.
        t95: 95% t-interval of that mean over seeds, clipped to [0, 1] (NaN with one seed).
        successes: Successful episodes, all seeds together.
        episodes: Episodes, all seeds together.
        wilson95: 95% Wilson interval of the pooled success rate.
        mean_return: Mean over seeds of the mean episode return.
    """

    config_id: str
    values: dict[str, Any]
    seeds: tuple[int, ...]
    failed: tuple[str, ...]
    success_mean: float
    t95: tuple[float, float]
    successes: int
    episodes: int
    wilson95: tuple[float, float]
    mean_return: float


def summarize(
    trials: Sequence[Mapping[str, Any]], configurations: Sequence[tuple[str, Mapping[str, Any]]]
) -> list[ConfigSummary]:
    """Aggregate trial records per configuration.

    Args:
        trials: One record per trial: ``config``, ``seed``, ``trial``, ``status`` (``ok`` or
            ``error``) and, when ok, ``success_rate``, ``successes``, ``episodes``,
            ``mean_return``.
        configurations: ``(config_id, values)`` of every configuration, in order.

    Returns:
        One summary per configuration, in order.
    """
    out = []
    for cid, values in configurations:
        mine = [t for t in trials if t["config"] == cid]
        ok = [t for t in mine if t["status"] == "ok"]
        mean, lo, hi = mean_t_interval([float(t["success_rate"]) for t in ok])
        k = sum(int(t["successes"]) for t in ok)
        n = sum(int(t["episodes"]) for t in ok)
        ret = [float(t["mean_return"]) for t in ok]
        out.append(
            ConfigSummary(
                config_id=cid,
                values=dict(values),
                seeds=tuple(int(t["seed"]) for t in ok),
                failed=tuple(str(t["trial"]) for t in mine if t["status"] != "ok"),
                success_mean=mean,
                t95=(max(lo, 0.0), min(hi, 1.0)) if len(ok) > 1 else (lo, hi),
                successes=k,
                episodes=n,
                wilson95=wilson_interval(k, n) if n else (math.nan, math.nan),
                mean_return=sum(ret) / len(ret) if ret else math.nan,
            )
        )
    return out


def best_summary(summaries: Sequence[ConfigSummary]) -> ConfigSummary | None:
    """The configuration with the highest mean success, ties broken by mean return.

    Returns None when no trial finished.
    """
    done = [s for s in summaries if s.seeds]
    return max(done, key=lambda s: (s.success_mean, s.mean_return)) if done else None


def _fmt(x: float, digits: int = 3) -> str:
    return "" if math.isnan(x) else f"{x:.{digits}f}"


def _interval(lo: float, hi: float) -> str:
    return "n/a" if math.isnan(lo) else f"[{lo:.3f}, {hi:.3f}]"


def _values(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items()) or "(base config)"


def table(summaries: Sequence[ConfigSummary]) -> str:
    """The per-configuration results as a Markdown table (what the command prints)."""
    best = best_summary(summaries)
    lines = [
        "| config | values | seeds | success (mean) | t 95% over seeds | pooled Wilson 95% "
        "| episodes | mean return | failed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s in summaries:
        mark = " **best**" if best is not None and s.config_id == best.config_id else ""
        lines.append(
            f"| {s.config_id}{mark} | {_values(s.values)} | {len(s.seeds)} "
            f"| {_fmt(s.success_mean)} | {_interval(*s.t95)} "
            f"| {_interval(*s.wilson95)} | {s.episodes} "
            f"| {_fmt(s.mean_return, 2)} | {len(s.failed)} |"
        )
    return "\n".join(lines) + "\n"


def write_report(
    out: Path,
    header: Mapping[str, Any],
    trials: Sequence[Mapping[str, Any]],
    summaries: Sequence[ConfigSummary],
) -> Path:
    """Write ``report.md``, ``results.csv`` and ``trials.csv`` into ``out``, each atomically.

    Args:
        out: The sweep folder.
        header: Settings shown at the top of the report (sweep file, base config, seeds ...).
        trials: The trial records (see :func:`summarize`; extra keys are written to
            ``trials.csv``).
        summaries: :func:`summarize`'s output.

    Returns:
        The path of ``report.md``.
    """
    out.mkdir(parents=True, exist_ok=True)
    best = best_summary(summaries)
    keys = list(summaries[0].values) if summaries else []
    rows = []
    for s in summaries:
        rows.append(
            {
                "config": s.config_id,
                **{k: s.values[k] for k in keys},
                "n_seeds": len(s.seeds),
                "seeds": " ".join(str(x) for x in s.seeds),
                "success_mean": _fmt(s.success_mean, 4),
                "success_t95_low": _fmt(s.t95[0], 4),
                "success_t95_high": _fmt(s.t95[1], 4),
                "successes": s.successes,
                "episodes": s.episodes,
                "wilson95_low": _fmt(s.wilson95[0], 4),
                "wilson95_high": _fmt(s.wilson95[1], 4),
                "mean_return": _fmt(s.mean_return, 4),
                "failed_trials": " ".join(s.failed),
                "best": best is not None and s.config_id == best.config_id,
            }
        )
    atomic_write_csv(out / "results.csv", rows)
    atomic_write_csv(out / "trials.csv", [dict(t) for t in trials])

    md = [f"# Sweep {header.get('name', '')}", ""]
    md += [f"- {k}: {v}" for k, v in header.items() if k != "name"]
    md += [
        "",
        "Success is each trial's best policy measured on held-out seeded episodes. Per "
        "configuration: the mean over seeds with its 95% t-interval (Student's t, n - 1 degrees "
        "of freedom, clipped to [0, 1]; n/a with one seed), and the 95% Wilson interval of all "
        "its episodes pooled.",
        "",
        table(summaries),
    ]
    if best is not None:
        md.append(
            f"Best configuration: **{best.config_id}** ({_values(best.values)}): mean success "
            f"{best.success_mean:.3f} over {len(best.seeds)} seed(s)."
        )
    else:
        md.append("Best configuration: none (no trial finished).")
    md += [
        "",
        "## Trials",
        "",
        "| trial | seed | status | success | Wilson 95% | env steps | resumes | run folder |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for t in trials:
        if t["status"] == "ok":
            md.append(
                f"| {t['trial']} | {t['seed']} | ok | {float(t['success_rate']):.3f} "
                f"| [{float(t['wilson95_low']):.3f}, {float(t['wilson95_high']):.3f}] "
                f"| {t['env_steps']} | {t['resumes']} | {t['run_dir']} |"
            )
        else:
            md.append(
                f"| {t['trial']} | {t['seed']} | failed: {t.get('error', '')} | | | | "
                f"| {t['run_dir']} |"
            )
    report = out / "report.md"
    atomic_write_text(report, "\n".join(md) + "\n")
    return report
