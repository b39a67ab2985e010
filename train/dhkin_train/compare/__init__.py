"""``dhkin compare``: trained policies against IK controllers on the same seeded episodes.

:func:`compare` runs every method of a :class:`CompareConfig` on the same episodes (copy k of
the batched env reset with ``seed + k``), then writes into its output folder, each file
atomically: ``report.md``, ``results.csv``, ``config.yaml`` (the resolved config), PNG plots
and one GIF per method of episode 0. See docs/compare.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from dhkin.threads import torch_threads

from ..run import atomic_write_text
from .config import (
    COMPARE_SEED,
    CONTROLLERS,
    CompareConfig,
    MethodSpec,
    load_compare_config,
    parse_compare_config,
)
from .methods import Method, build_method
from .plots import plot_all, record_gif
from .report import table_markdown, write_report, write_results_csv
from .rollout import Episodes, run_method
from .summary import summarize

__all__ = [
    "COMPARE_SEED",
    "CONTROLLERS",
    "CompareConfig",
    "CompareResult",
    "MethodSpec",
    "compare",
    "load_compare_config",
    "parse_compare_config",
]


@dataclass
class CompareResult:
    """What :func:`compare` measured and wrote.

    Attributes:
        out: The output folder.
        rows: Per-method summaries (plain data; see :func:`.summary.summarize`).
        table: The comparison table, Markdown.
        seconds: Wall time of the whole comparison, s.
    """

    out: Path
    rows: list[dict[str, Any]]
    table: str
    seconds: float

    def row(self, name: str) -> dict[str, Any]:
        """The summary of the method called ``name``."""
        for r in self.rows:
            if r["name"] == name:
                return r
        raise KeyError(name)


def _env_constants(cfg: CompareConfig) -> tuple[float | None, float | None]:
    import gymnasium as gym

    env = gym.make(cfg.env_id, **cfg.env_kwargs)
    try:
        task = env.unwrapped.task  # type: ignore[attr-defined]
        tol = getattr(task, "success_tolerance", None)
        rot = task.rotation_tolerance if getattr(task, "orientation", False) else None
    finally:
        env.close()
    return tol, rot


def _default_out(cfg: CompareConfig) -> Path:
    stem = Path(cfg.source).stem if cfg.source != "<config>" else "compare"
    return Path("runs") / "compare" / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"


def compare(
    cfg: CompareConfig,
    out: str | Path | None = None,
    log: Callable[[str], None] | None = print,
    threads: int = 1,
    title: str | None = None,
) -> CompareResult:
    """Run every method of ``cfg`` on its episodes and write the report.

    Args:
        cfg: The validated config.
        out: Output folder (created; default ``runs/compare/<config>-<time>``).
        log: Progress lines (None: silent).
        threads: torch's intra-op threads while the methods act (restored after).
        title: The report's title (default: the env id).

    Returns:
        The measured rows and the table.

    Raises:
        ConfigError: A method that cannot be built (named with its key).
    """
    t0 = time.perf_counter()
    folder = Path(out) if out is not None else _default_out(cfg)
    folder.mkdir(parents=True, exist_ok=True)
    say = log or (lambda _msg: None)
    methods = [build_method(spec, cfg) for spec in cfg.methods]
    env_tol, rot_tol = _env_constants(cfg)
    results: list[Episodes] = []
    rows: list[dict[str, Any]] = []
    with torch_threads(threads):
        for m in methods:
            t = time.perf_counter()
            ep = run_method(m.predictor, cfg.env_id, cfg.env_kwargs, cfg.episodes, cfg.seed)
            results.append(ep)
            rows.append(summarize(m, ep, env_tol, cfg.thresholds, rot_tol))
            say(
                f"  {m.name}: {int(ep.success.sum())}/{cfg.episodes} successes "
                f"in {time.perf_counter() - t:.1f} s"
            )
        plots = plot_all(folder, methods, results, rows)
        if cfg.gif:
            plots += [record_gif(folder, m, cfg.env_id, cfg.env_kwargs, cfg.seed) for m in methods]
    atomic_write_text(folder / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    write_results_csv(folder / "results.csv", rows)
    setup = _setup_lines(cfg, env_tol, rot_tol, methods)
    write_report(folder / "report.md", title or f"Comparison on {cfg.env_id}", setup, rows, plots)
    seconds = time.perf_counter() - t0
    return CompareResult(folder, rows, table_markdown(rows), seconds)


def _setup_lines(
    cfg: CompareConfig, tol: float | None, rot: float | None, methods: Sequence[Method]
) -> list[str]:
    lines = [
        f"- env: `{cfg.env_id}` with `{cfg.env_kwargs or {}}`; {cfg.episodes} episodes, "
        f"episode k reset with seed {cfg.seed} + k (the same for every method), deterministic "
        "actions; controllers get raw observations, policies their training normalisation.",
        f"- success: the env's own (position within {tol} m"
        + (f" and rotation within {rot} rad" if rot is not None else "")
        + "); the thresholds are judged on the final step's float64 error.",
        "- intervals: 95% Wilson score intervals over episodes.",
        "- µs/action: wall time of `predict` per action, batched over the episodes, one torch "
        "thread.",
    ]
    for m in methods:
        if m.kind == "controller":
            lines.append(f"- {m.name}: `{m.spec.controller}` controller on {m.model_note}.")
        else:
            lines.append(f"- {m.name}: trained run `{m.spec.run}` ({m.spec.which} model).")
    return lines
