"""The main job, ``dhkin demo``: train RL policies, then compare them with IK on the same episodes.

1. PPO on ``dhkin/PlanarReach-v0`` through the batched torch env
   (``configs/train/planar_reach_ppo.yaml``), and a short PPO run on ``dhkin/Grind-v0``
   (``configs/train/grind_ppo.yaml`` with the demo's step budget);
2. ``dhkin compare`` on PlanarReach (PPO, analytic IK, numeric IK), on Grind (PPO, the
   resolved-rate IK controller) and on PlanarReach with a miscalibrated arm (the IK
   controllers on the nominal table, and calibrated);
3. the gate: the PlanarReach policy's success at the env's 5 cm threshold on the comparison's
   fixed episodes (at least 200) must reach ``gate``, or the demo fails (exit status 1).

The budget is printed first and measured as it goes: setup (passed in by ``make demo``),
training per env, comparison. Everything lands in one folder (default
``runs/demo/<time>``), with ``summary.md`` at its top.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dhkin.errors import InputValueError

from .run import atomic_write_text

__all__ = ["BUDGETS", "DemoBudget", "DemoResult", "configs_dir", "run_demo"]

MIN_GATE_EPISODES = 200
"""The gate is judged on at least this many fixed episodes."""


@dataclass(frozen=True)
class DemoBudget:
    """How much the demo trains and compares.

    Attributes:
        planar: ``--set`` overrides of the PlanarReach config (empty: the config as shipped).
        grind: ``--set`` overrides of the Grind config.
        episodes: Episodes per method in the reach comparisons.
        grind_episodes: Episodes per method on Grind.
        gif: Write one GIF per method (reach comparisons).
        grind_gif: Write one GIF per method on Grind (its episodes run up to 750 steps).
        reach_sets: ``--set`` overrides of the reach comparisons (the tiny budget shortens
            their episodes).
    """

    planar: tuple[str, ...] = ()
    grind: tuple[str, ...] = (
        "n_timesteps=200000",
        "vectorization=torch",  # 64 copies of the batched env: ~4x the config's 8 dummy envs
        "n_envs=64",
        "n_steps=64",
        "batch_size=512",
        "checkpoint_freq=100000",
        "evaluation.frequency=100000",
    )
    episodes: int = 500
    grind_episodes: int = 200
    gif: bool = True
    grind_gif: bool = True
    reach_sets: tuple[str, ...] = ()


BUDGETS: dict[str, DemoBudget] = {
    "full": DemoBudget(),
    "tiny": DemoBudget(
        planar=(
            "n_timesteps=4096",
            "n_envs=32",
            "batch_size=256",
            "checkpoint_freq=2048",
            "evaluation.episodes=4",
            "evaluation.frequency=2048",
        ),
        grind=(
            "n_timesteps=1024",
            "vectorization=torch",
            "n_envs=4",
            "n_steps=256",
            "batch_size=128",
            "n_epochs=1",
            "checkpoint_freq=1024",
            "evaluation.episodes=2",
            "evaluation.frequency=1024",
        ),
        episodes=12,
        grind_episodes=3,
        gif=True,
        grind_gif=False,
        reach_sets=("env_kwargs.max_episode_steps=25",),
    ),
}
"""``full``: the README's demo; ``tiny``: the pipeline end to end in seconds (tests)."""


@dataclass
class DemoResult:
    """What the demo did.

    Attributes:
        out: Its folder.
        status: The exit status (0, or 1 when the gate failed).
        timings: Seconds per phase.
        comparisons: Comparison name -> :class:`~dhkin_train.compare.CompareResult`.
        gate_rate: The PlanarReach policy's success rate the gate judged.
    """

    out: Path
    status: int
    timings: dict[str, float] = field(default_factory=dict)
    comparisons: dict[str, Any] = field(default_factory=dict)
    gate_rate: float = float("nan")


def configs_dir() -> Path:
    """The repository's ``configs/`` folder (the demo runs from a source checkout).

    Raises:
        InputValueError: When neither the current directory nor the package's checkout has one.
    """
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):
        if (base / "configs" / "train" / "planar_reach_ppo.yaml").is_file():
            return base / "configs"
    raise InputValueError(
        "configs: the demo needs the repository's configs/ folder (run it from a dhkin checkout)"
    )


def _minutes(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def run_demo(
    out: str | Path | None = None,
    budget: str = "full",
    gate: float | None = 0.95,
    setup_seconds: float | None = None,
    log: Callable[[str], None] = print,
    progress_bar: bool = False,
) -> DemoResult:
    """Train, compare and gate (see the module docstring).

    Args:
        out: The demo's folder (default ``runs/demo/<time>``); it must not hold a demo yet.
        budget: A key of :data:`BUDGETS`.
        gate: Least PlanarReach success rate at 5 cm, or None for no gate.
        setup_seconds: The setup's wall time, to print in the budget (``make demo`` measures it).
        log: Where progress lines go.
        progress_bar: SB3's progress bar during training.

    Returns:
        The result; ``status`` is 1 when the gate failed.

    Raises:
        InputValueError: An unknown budget, a gate outside [0, 1], or a gate judged on fewer
            than 200 episodes.
    """
    from .compare import compare, load_compare_config
    from .config import load_config
    from .train import train

    if budget not in BUDGETS:
        raise InputValueError(f"budget: expected one of {', '.join(BUDGETS)}, got {budget!r}")
    b = BUDGETS[budget]
    if gate is not None and not 0.0 <= gate <= 1.0:
        raise InputValueError(f"gate: expected a success rate in [0, 1], got {gate}")
    if gate is not None and b.episodes < MIN_GATE_EPISODES:
        raise InputValueError(
            f"gate: the {budget} budget compares {b.episodes} episodes; the gate needs "
            f">= {MIN_GATE_EPISODES} (turn it off with gate=None / --gate off)"
        )
    configs = configs_dir()
    folder = (
        Path(out) if out is not None else Path("runs") / "demo" / time.strftime("%Y%m%d-%H%M%S")
    )
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / "summary.md").exists():
        raise InputValueError(f"out: {folder} already holds a demo (summary.md)")
    planar_cfg = load_config(configs / "train" / "planar_reach_ppo.yaml", list(b.planar))
    grind_cfg = load_config(configs / "train" / "grind_ppo.yaml", list(b.grind))
    res = DemoResult(folder, 0)
    if setup_seconds is not None:
        res.timings["setup"] = setup_seconds
    log(f"dhkin demo ({budget} budget) -> {folder}")
    log("budget:")
    if setup_seconds is not None:
        log(f"  setup:                 {_minutes(setup_seconds)} (done)")
    log(
        f"  train PlanarReach PPO: {planar_cfg.n_timesteps:,} env steps, "
        f"{planar_cfg.n_envs} copies of the torch batched env"
    )
    log(
        f"  train Grind PPO:       {grind_cfg.n_timesteps:,} env steps, {grind_cfg.n_envs} copies "
        f"({grind_cfg.vectorization})"
    )
    log(
        f"  compare:               {b.episodes} PlanarReach episodes x 3 methods, the same with a "
        f"miscalibrated arm x 4, {b.grind_episodes} Grind episodes x 2"
    )
    if gate is not None:
        log(f"  gate:                  PlanarReach PPO >= {100 * gate:.0f}% within 5 cm")

    runs = {"planar": folder / "planar_reach_ppo", "grind": folder / "grind_ppo"}
    for key, cfg, label in (("planar", planar_cfg, "PlanarReach"), ("grind", grind_cfg, "Grind")):
        t = time.perf_counter()
        log(f"training {label} PPO ...")
        train(cfg, runs[key], progress_bar=progress_bar)
        res.timings[f"train {label}"] = time.perf_counter() - t
        log(f"  done in {_minutes(res.timings[f'train {label}'])}")

    jobs = (
        ("planar_reach", "planar", b.episodes, b.gif, b.reach_sets),
        ("grind", "grind", b.grind_episodes, b.grind_gif, ()),
        ("planar_reach_model_error", "planar", b.episodes, False, b.reach_sets),
    )
    t = time.perf_counter()
    for name, run_key, episodes, gif, extra in jobs:
        sets = [
            f"methods.ppo.run={runs[run_key]}",
            f"episodes={episodes}",
            f"gif={str(gif).lower()}",
            *extra,
        ]
        cmp_cfg = load_compare_config(configs / "compare" / f"{name}.yaml", sets)
        log(f"comparing on {cmp_cfg.env_id} ({name}) ...")
        res.comparisons[name] = compare(
            cmp_cfg, folder / "compare" / name, log=log, title=f"{name}: {cmp_cfg.env_id}"
        )
    res.timings["compare"] = time.perf_counter() - t

    planar = res.comparisons["planar_reach"].row("ppo")
    res.gate_rate = float(planar["success"]["rate"])
    verdict = ""
    if gate is not None and res.gate_rate < gate:
        res.status = 1
        verdict = (
            f"GATE FAILED: the PlanarReach PPO policy reached {100 * res.gate_rate:.1f}% within "
            f"5 cm on {planar['episodes']} episodes, below the {100 * gate:.0f}% gate"
        )
    elif gate is not None:
        verdict = (
            f"gate passed: PlanarReach PPO {100 * res.gate_rate:.1f}% within 5 cm on "
            f"{planar['episodes']} episodes (gate {100 * gate:.0f}%)"
        )
    _write_summary(folder, res, budget, verdict)
    for name, c in res.comparisons.items():
        log(f"\n{name} ({c.out / 'report.md'}):\n{c.table}")
    log("\ntime: " + ", ".join(f"{k} {_minutes(v)}" for k, v in res.timings.items()))
    if verdict:
        log(verdict)
    log(f"report: {folder / 'summary.md'}")
    return res


def _write_summary(folder: Path, res: DemoResult, budget: str, verdict: str) -> None:
    lines = [
        f"# dhkin demo ({budget} budget), {time.strftime('%Y-%m-%d %H:%M')}",
        "",
        f"Machine: {_machine()}.",
        "",
        "| phase | wall time |",
        "| --- | --- |",
        *[f"| {k} | {_minutes(v)} |" for k, v in res.timings.items()],
        "",
    ]
    if verdict:
        lines += [verdict + ".", ""]
    for name, c in res.comparisons.items():
        lines += [f"## {name}", "", f"Report: [{name}/report.md](compare/{name}/report.md)", ""]
        lines += [c.table, ""]
    atomic_write_text(folder / "summary.md", "\n".join(lines))


def _machine() -> str:
    import os
    import platform

    import torch

    return (
        f"{platform.machine()}, {os.cpu_count()} CPU cores, Python {sys.version.split()[0]}, "
        f"torch {torch.__version__}, {torch.get_num_threads()} torch threads"
    )
