"""Sweeps: seeds x a hyperparameter grid of ``dhkin train`` runs as Ray Tune trials.

``dhkin sweep configs/sweeps/<name>.yaml [--out DIR] [--address ray://HOST:PORT]`` (or
:func:`run_sweep`) validates every trial's training config (:mod:`dhkin_train.sweep_config`),
then runs each as one Ray Tune trial:

- one torch thread per trial (``threads: 1``), ``cpus_per_trial`` CPUs declared per trial
  (``tune.with_resources``);
- without an address, Ray starts on this machine with the config's ``num_cpus`` and no
  dashboard; with one, it joins that cluster (``ray://HOST:PORT`` through Ray Client, or
  ``HOST:PORT`` / ``auto`` from a cluster node), the config's ``runtime_env`` passed along;
- a trial is a ``dhkin train`` run in its own run folder ``OUT/trials/c<i>_seed<s>/``, whose
  atomic checkpoints are the resume state: a trial that Ray restarts after a failure (up to
  ``max_failures`` times) resumes from its last complete checkpoint, as
  ``dhkin train --resume`` does; running a sweep again over the same folder resumes its
  unfinished trials the same way, and finished ones are only measured again;
- after training, each trial measures its best policy on held-out seeded episodes
  (:func:`dhkin_train.measure.measure`) and reports the record to Tune; the driver collects
  them into ``OUT/report.md``, ``results.csv`` and ``trials.csv``.

Failure hook (tests). With the environment variable ``DHKIN_SWEEP_FAIL_ONCE=<trial name>``
(read by the driver and handed to the trials), that trial raises once, right after its first
checkpoint is complete; with ``<trial name>:kill`` its worker process kills itself (SIGKILL)
there instead. A marker file in its run folder makes it once.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import signal
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ._sweep_report import summarize, table, write_report
from .config import ConfigError, parse_config
from .run import Checkpoint, RunDir, atomic_write_text
from .sweep_config import SweepConfig, Trial, check_keys, load_sweep_config, plan_trials

__all__ = ["FAIL_ONCE_ENV", "InjectedFailureError", "SweepResult", "run_sweep"]

FAIL_ONCE_ENV = "DHKIN_SWEEP_FAIL_ONCE"
"""Environment variable of the injected-failure hook (see the module docstring)."""

_FAIL_MARKER = "injected_failure.txt"


class InjectedFailureError(RuntimeError):
    """The failure :data:`FAIL_ONCE_ENV` injects into a trial."""


@dataclass(frozen=True)
class SweepResult:
    """What a sweep wrote.

    Attributes:
        out: The sweep folder.
        report: ``report.md``.
        table: The per-configuration table (Markdown), as printed.
        failed: Names of the trials that failed beyond ``max_failures``.
    """

    out: Path
    report: Path
    table: str
    failed: tuple[str, ...]


@dataclass(frozen=True)
class _Plan:
    """What every trial needs, shipped to the workers once (``tune.with_parameters``)."""

    trials: dict[str, Trial]
    sweep: SweepConfig
    fail_once: str | None


def _trial_name(config_id: str, seed: int) -> str:
    return f"{config_id}_seed{seed}"


def _reporter(trial: Trial, fail_once: str | None) -> Any:
    from ray import tune

    def on_checkpoint(run: RunDir, ck: Checkpoint) -> None:
        best = ck.state.get("best") or {}
        tune.report(
            {
                "env_steps": ck.step,
                "best_eval_success": best.get("success_rate", float("nan")),
                "wall_time_s": float(ck.state.get("wall_time_s", 0.0)),
            }
        )
        marker = run.path / _FAIL_MARKER
        name, _, how = (fail_once or "").partition(":")
        if name == trial.name and not marker.exists():
            atomic_write_text(marker, f"failed after checkpoint {ck.path.name}\n")
            if how == "kill":  # the worker process dies, as on a lost node
                os.kill(os.getpid(), signal.SIGKILL)
            raise InjectedFailureError(f"{FAIL_ONCE_ENV}={fail_once}: failing after {ck.path.name}")

    return on_checkpoint


def run_trial(trial: Trial, sweep: SweepConfig, fail_once: str | None = None) -> dict[str, Any]:
    """Train one trial and measure its best policy on the held-out episodes.

    The trial resumes its run folder when that has a complete checkpoint short of the budget,
    and only measures a run that is trained to the end; a folder without a checkpoint (a start
    that died early) is removed and the trial starts afresh.

    Args:
        trial: The trial.
        sweep: Its sweep (for the measure settings).
        fail_once: The trial name of the injected failure, or None.

    Returns:
        The measure record (:func:`dhkin_train.measure.measure`) with ``resumes`` added.
    """
    from .measure import measure
    from .train import resume, train

    hook = _reporter(trial, fail_once)
    run = RunDir(trial.run_dir)
    if run.config_file.is_file():
        run.remove_partial()
        ck = run.latest_checkpoint()
        if ck is None:  # died before its first checkpoint: nothing to keep
            shutil.rmtree(run.path)
        elif ck.step < int(run.read_config()["n_timesteps"]):
            resume(run.path, progress_bar=False, on_checkpoint=hook)
        # else: trained to the end already (a sweep run again): only measured again
    if not run.config_file.is_file():
        train(parse_config(trial.data, trial.source), run.path, False, hook)
    m = sweep.measure
    rec = measure(run.path, m.episodes, m.seed, m.tolerance)
    rec["resumes"] = len(run.resumes())
    atomic_write_text(run.path / "measure.yaml", yaml.safe_dump(rec, sort_keys=False))
    return rec


def _trainable(params: Mapping[str, Any], plan: _Plan) -> None:
    """The Tune function trainable: one trial of ``plan``."""
    from ray import tune

    trial = plan.trials[_trial_name(params["config"], params["seed"])]
    rec = run_trial(trial, plan.sweep, plan.fail_once)
    lo, hi = rec["wilson_95"]
    tune.report(
        {
            "env_steps": rec["env_steps"],
            "success_rate": rec["success_rate"],
            "successes": rec["successes"],
            "episodes": rec["episodes"],
            "wilson95_low": lo,
            "wilson95_high": hi,
            "mean_return": rec["mean_return"],
            "median_final_pos_err_m": rec["median_final_pos_err_m"],
            "model_env_steps": rec["model_env_steps"],
            "train_wall_time_s": rec["train_wall_time_s"],
            "resumes": rec["resumes"],
            "measured": True,
        }
    )


_RECORD_KEYS = (
    "success_rate",
    "successes",
    "episodes",
    "wilson95_low",
    "wilson95_high",
    "mean_return",
    "median_final_pos_err_m",
    "env_steps",
    "model_env_steps",
    "train_wall_time_s",
    "resumes",
)


def _records(grid: Any, trials: list[Trial]) -> list[dict[str, Any]]:
    by_name: dict[str, Any] = {}
    for result in grid:
        cfg = result.config or {}
        by_name[_trial_name(cfg.get("config", "?"), cfg.get("seed", -1))] = result
    out = []
    for t in trials:
        rec: dict[str, Any] = {"trial": t.name, "config": t.config_id, "seed": t.seed, **t.values}
        result = by_name.get(t.name)
        metrics = (result.metrics or {}) if result is not None else {}
        if result is not None and result.error is None and metrics.get("measured"):
            rec["status"] = "ok"
            rec.update({k: metrics.get(k) for k in _RECORD_KEYS})
        else:
            err = "not run" if result is None else (result.error or "no final measure")
            rec["status"] = "error"
            rec["error"] = str(err).strip().splitlines()[-1][:200] if str(err).strip() else "?"
        rec["run_dir"] = str(t.run_dir)
        out.append(rec)
    return out


def run_sweep(
    config_path: str | Path,
    out: str | Path | None = None,
    address: str | None = None,
    storage: str | None = None,
    verbose: int = 1,
    overrides: Sequence[str] = (),
) -> SweepResult:
    """Run a sweep: every trial as a Ray Tune trial, then the report.

    When Ray is already initialised in this process, that session is used as it is (``address``
    and ``num_cpus`` are then ignored); otherwise this starts (or joins) one and shuts it down
    at the end.

    Args:
        config_path: The sweep config (``configs/sweeps/*.yaml``).
        out: The sweep folder (default ``runs/sweeps/<name>``): the trials' run folders, the
            report; on a multi-node cluster a path every node can reach (a shared filesystem).
        address: A Ray cluster to join (``ray://HOST:PORT``, ``HOST:PORT`` or ``auto``), or
            None to start Ray on this machine.
        storage: Tune's ``storage_path`` (its experiment state; a shared path or a URI such as
            ``s3://bucket/sweeps`` on a cluster), default the sweep folder.
        verbose: Tune's verbosity (0 silent, 1 status updates, 2 more).
        overrides: ``key=value`` training-config overrides for every trial, applied after the
            sweep config's ``set`` (a smaller budget for a smoke test, say).

    Returns:
        The sweep folder, report, table and failed trials.

    Raises:
        ConfigError: On a sweep config, or a trial's training config, that cannot load (before
            Ray starts).
    """
    sweep = load_sweep_config(config_path)
    if overrides:
        check_keys([o.partition("=")[0] for o in overrides], sweep.source, "--set")
        sweep = dataclasses.replace(sweep, overrides=(*sweep.overrides, *overrides))
    out_dir = (Path(out) if out is not None else Path("runs") / "sweeps" / sweep.name).resolve()
    trials = plan_trials(sweep, out_dir)
    fail_once = os.environ.get(FAIL_ONCE_ENV) or None
    if fail_once is not None and fail_once.removesuffix(":kill") not in {t.name for t in trials}:
        raise ConfigError(
            f"{sweep.source}: {FAIL_ONCE_ENV}: no trial named {fail_once!r} "
            f"(trials: {', '.join(t.name for t in trials)})"
        )
    plan = _Plan({t.name: t for t in trials}, sweep, fail_once)

    import ray
    from ray import tune

    started = not ray.is_initialized()
    if started:
        if address:
            ray.init(address=address, runtime_env=sweep.runtime_env)
        else:
            ray.init(
                address="local",
                num_cpus=sweep.num_cpus or os.cpu_count() or 1,
                include_dashboard=False,
                runtime_env=sweep.runtime_env,
            )
    try:
        configs = sweep.configurations()
        trainable = tune.with_resources(
            tune.with_parameters(_trainable, plan=plan), {"cpu": sweep.cpus_per_trial}
        )
        tuner = tune.Tuner(
            trainable,
            param_space={
                "config": tune.grid_search([f"c{i}" for i in range(len(configs))]),
                "seed": tune.grid_search(list(sweep.seeds)),
            },
            tune_config=tune.TuneConfig(
                trial_name_creator=lambda t: _trial_name(t.config["config"], t.config["seed"]),
                trial_dirname_creator=lambda t: _trial_name(t.config["config"], t.config["seed"]),
            ),
            run_config=tune.RunConfig(
                name="ray",
                storage_path=storage or str(out_dir),
                failure_config=tune.FailureConfig(max_failures=sweep.max_failures),
                verbose=verbose,
            ),
        )
        grid = tuner.fit()
    finally:
        if started:
            ray.shutdown()

    records = _records(grid, trials)
    summaries = summarize(records, [(f"c{i}", v) for i, v in enumerate(configs)])
    header = {
        "name": sweep.name,
        "sweep config": sweep.source,
        "base training config": str(sweep.train_config),
        "set": ", ".join(sweep.overrides) or "(nothing)",
        "grid": ", ".join(f"{k}: {list(v)}" for k, v in sweep.grid.items()) or "(none)",
        "seeds": list(sweep.seeds),
        "measure": f"{sweep.measure.episodes} episodes per trial from seed {sweep.measure.seed}, "
        f"tolerance {sweep.measure.tolerance or 'of the training config'}",
    }
    report = write_report(out_dir, header, records, summaries)
    failed = tuple(r["trial"] for r in records if r["status"] != "ok")
    return SweepResult(out_dir, report, table(summaries), failed)
