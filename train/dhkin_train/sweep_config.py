"""Sweep configs: seeds x a grid of training-config values, validated into a :class:`SweepConfig`.

A sweep config (``configs/sweeps/<name>.yaml``) names one training config and what to vary::

    train_config: ../train/planar_reach_ppo.yaml   # relative to this file (or absolute)
    set: {n_timesteps: 300000}                     # overrides for every trial (dotted keys)
    seeds: [0, 1, 2]
    grid: {learning_rate.initial: [1.0e-3, 3.0e-4]}
    num_cpus: 6            # local Ray only (default: this machine's cores)
    cpus_per_trial: 1      # Ray resources declared per trial
    max_failures: 2        # restarts of a failed trial (it resumes from its last checkpoint)
    measure: {episodes: 500, seed: 2000000000, tolerance: 0.05}   # the final held-out measure
    runtime_env: {...}     # optional, passed to ray.init (workers of a remote cluster)

Each configuration of the grid (the product of its value lists, in file order) runs once per
seed; each trial's training config is the base config with ``set``, its grid values, its seed
and ``threads: 1`` applied as ``--set`` overrides, and every trial is validated here, before
Ray starts. Every error is a :class:`~dhkin_train.config.ConfigError` whose one line starts
``FILE: KEY:``.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .config import ConfigError, _read_yaml, apply_overrides, parse_config
from .measure import MEASURE_SEED
from .run import RunDir

__all__ = [
    "MeasureConfig",
    "SweepConfig",
    "Trial",
    "check_keys",
    "load_sweep_config",
    "plan_trials",
]

_KEYS = (
    "train_config",
    "name",
    "set",
    "seeds",
    "grid",
    "num_cpus",
    "cpus_per_trial",
    "max_failures",
    "measure",
    "runtime_env",
)
_FORBIDDEN = {"seed": "use seeds: [...]", "threads": "a sweep runs one torch thread per trial"}


@dataclass(frozen=True)
class MeasureConfig:
    """The held-out measurement of each trial's best policy after training.

    Attributes:
        episodes: Seeded episodes per trial.
        seed: Episode j is reset with ``seed + j`` (default: neither training nor evaluation
            seeds).
        tolerance: Success threshold in metres, or None for the training config's evaluation
            tolerance.
    """

    episodes: int = 500
    seed: int = MEASURE_SEED
    tolerance: float | None = None


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep config.

    Attributes:
        name: The sweep's name (default: the file's stem); the default output folder is
            ``runs/sweeps/<name>``.
        train_config: The base training config file.
        overrides: ``key=value`` overrides applied to every trial (from ``set``).
        seeds: The seeds, each run for every configuration.
        grid: Dotted training-config keys and the values each takes, in file order.
        num_cpus: CPUs of a local Ray instance (None: all of this machine's).
        cpus_per_trial: CPUs Ray reserves for each trial.
        max_failures: How many times Ray restarts a failed trial.
        measure: The final held-out measurement.
        runtime_env: Ray runtime environment (a mapping passed to ``ray.init``), or None.
        source: The file the config came from (for messages).
    """

    name: str
    train_config: Path
    seeds: tuple[int, ...]
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()
    num_cpus: int | None = None
    cpus_per_trial: float = 1.0
    max_failures: int = 2
    measure: MeasureConfig = field(default_factory=MeasureConfig)
    runtime_env: dict[str, Any] | None = None
    source: str = "<sweep>"

    def configurations(self) -> list[dict[str, Any]]:
        """The grid's configurations, in the order of the product of the value lists.

        Returns:
            One mapping of key to value per configuration (one empty mapping without a grid).
        """
        keys = list(self.grid)
        return [
            dict(zip(keys, combo, strict=True)) for combo in itertools.product(*self.grid.values())
        ]


@dataclass(frozen=True)
class Trial:
    """One trial of a sweep: one configuration of the grid with one seed.

    Attributes:
        name: ``c<configuration>_seed<seed>``, also the name of its run folder.
        config_id: ``c<i>``, the configuration's index in :meth:`SweepConfig.configurations`.
        values: The configuration's grid values.
        seed: The seed.
        overrides: The ``--set`` overrides that make its training config from the base one.
        data: Its training config, overrides applied (validated).
        run_dir: Its run folder (absolute).
        source: Where its config came from (for messages).
    """

    name: str
    config_id: str
    values: dict[str, Any]
    seed: int
    overrides: tuple[str, ...]
    data: dict[str, Any]
    run_dir: Path
    source: str


def _yaml_value(value: Any) -> str:
    return str(yaml.safe_dump(value, default_flow_style=True)).removesuffix("\n...\n").strip()


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_keys(keys: Any, src: str, where: str) -> None:
    """Refuse override keys that are not dotted names, or that a sweep sets itself.

    Args:
        keys: The keys.
        src: The sweep file (for messages).
        where: Where they come from (``grid``, ``set``, ``--set``).

    Raises:
        ConfigError: Naming the key.
    """
    for key in keys:
        if not isinstance(key, str) or not key:
            raise ConfigError(f"{src}: {where}: expected dotted config keys, got {key!r}")
        top = key.split(".")[0]
        if top in _FORBIDDEN:
            raise ConfigError(f"{src}: {where}.{key}: not allowed in a sweep ({_FORBIDDEN[top]})")


def _measure(raw: Any, src: str) -> MeasureConfig:
    if raw is None:
        return MeasureConfig()
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{src}: measure: expected a mapping of episodes, seed, tolerance")
    allowed = ("episodes", "seed", "tolerance")
    for k in raw:
        if k not in allowed:
            raise ConfigError(
                f"{src}: measure.{k}: unknown key (expected one of episodes, seed, tolerance)"
            )
    episodes = raw.get("episodes", 500)
    seed = raw.get("seed", MEASURE_SEED)
    tol = raw.get("tolerance")
    if not (_is_int(episodes) and episodes >= 1):
        raise ConfigError(f"{src}: measure.episodes: expected an integer >= 1, got {episodes!r}")
    if not (_is_int(seed) and seed >= 0):
        raise ConfigError(f"{src}: measure.seed: expected an integer >= 0, got {seed!r}")
    if tol is not None and (not isinstance(tol, (int, float)) or isinstance(tol, bool) or tol <= 0):
        raise ConfigError(f"{src}: measure.tolerance: expected a number > 0 (m), got {tol!r}")
    return MeasureConfig(episodes, seed, None if tol is None else float(tol))


def load_sweep_config(path: str | Path) -> SweepConfig:
    """Read and validate a sweep config (:func:`plan_trials` checks the trials themselves).

    Args:
        path: The YAML file.

    Returns:
        The validated sweep config.

    Raises:
        ConfigError: One line naming the file and the key.
    """
    p = Path(path)
    src = str(path)
    data = _read_yaml(p)
    for key in data:
        if key not in _KEYS:
            raise ConfigError(f"{src}: {key}: unknown key (expected one of {', '.join(_KEYS)})")
    if "train_config" not in data:
        raise ConfigError(f"{src}: train_config: required key is missing")
    base = data["train_config"]
    if not isinstance(base, str):
        raise ConfigError(f"{src}: train_config: expected a file name, got {base!r}")
    base_path = Path(os.path.normpath(base if Path(base).is_absolute() else p.parent / base))
    if not base_path.is_file():
        raise ConfigError(f"{src}: train_config: {base_path} not found")
    name = data.get("name", p.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise ConfigError(f"{src}: name: expected a folder name, got {name!r}")

    seeds = data.get("seeds")
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(_is_int(s) and s >= 0 for s in seeds)
        or len(set(seeds)) != len(seeds)
    ):
        raise ConfigError(
            f"{src}: seeds: expected a non-empty list of distinct integers >= 0, got {seeds!r}"
        )

    grid_raw = data.get("grid") or {}
    if not isinstance(grid_raw, Mapping):
        raise ConfigError(f"{src}: grid: expected a mapping of dotted keys to lists of values")
    check_keys(grid_raw, src, "grid")
    grid: dict[str, tuple[Any, ...]] = {}
    for key, values in grid_raw.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(
                f"{src}: grid.{key}: expected a non-empty list of values, got {values!r}"
            )
        grid[key] = tuple(values)

    set_raw = data.get("set") or {}
    if not isinstance(set_raw, Mapping):
        raise ConfigError(f"{src}: set: expected a mapping of dotted keys to values")
    check_keys(set_raw, src, "set")
    overrides = tuple(f"{k}={_yaml_value(v)}" for k, v in set_raw.items())

    num_cpus = data.get("num_cpus")
    if num_cpus is not None and not (_is_int(num_cpus) and num_cpus >= 1):
        raise ConfigError(f"{src}: num_cpus: expected an integer >= 1, got {num_cpus!r}")
    cpt = data.get("cpus_per_trial", 1)
    if not isinstance(cpt, (int, float)) or isinstance(cpt, bool) or cpt <= 0:
        raise ConfigError(f"{src}: cpus_per_trial: expected a number > 0, got {cpt!r}")
    if num_cpus is not None and cpt > num_cpus:
        raise ConfigError(
            f"{src}: cpus_per_trial: {cpt} is more than num_cpus ({num_cpus}): no trial could start"
        )
    max_failures = data.get("max_failures", 2)
    if not (_is_int(max_failures) and max_failures >= 0):
        raise ConfigError(f"{src}: max_failures: expected an integer >= 0, got {max_failures!r}")
    runtime_env = data.get("runtime_env")
    if runtime_env is not None and not isinstance(runtime_env, Mapping):
        raise ConfigError(f"{src}: runtime_env: expected a mapping (Ray's runtime_env)")

    return SweepConfig(
        name=name,
        train_config=base_path,
        seeds=tuple(seeds),
        grid=grid,
        overrides=overrides,
        num_cpus=num_cpus,
        cpus_per_trial=float(cpt),
        max_failures=max_failures,
        measure=_measure(data.get("measure"), src),
        runtime_env=None if runtime_env is None else dict(runtime_env),
        source=src,
    )


def _check_existing(run: RunDir, resolved: dict[str, Any]) -> None:
    """A trial's run folder left by an earlier sweep must hold the same config (it is resumed)."""
    if not run.config_file.is_file():
        return
    saved = run.read_config()
    for key in sorted(set(saved) | set(resolved)):
        if saved.get(key) != resolved.get(key):
            raise ConfigError(
                f"{run.path}: {key}: the run folder holds a run of another config ({key}: "
                f"{saved.get(key)!r}, this sweep: {resolved.get(key)!r}); pick another --out"
            )


def plan_trials(sweep: SweepConfig, out: Path) -> list[Trial]:
    """Every trial of a sweep, its training config built and validated.

    Args:
        sweep: The sweep config.
        out: The sweep's folder; trial run folders are ``out/trials/<trial name>``.

    Returns:
        The trials, configuration by configuration, seeds in order.

    Raises:
        ConfigError: When a trial's training config does not load (the line names the sweep
            file, the trial and the key), or when its run folder exists (an earlier sweep's,
            to be resumed) and holds a different config.
    """
    base = _read_yaml(sweep.train_config)
    trials: list[Trial] = []
    for i, values in enumerate(sweep.configurations()):
        for seed in sweep.seeds:
            name = f"c{i}_seed{seed}"
            sets = (
                *sweep.overrides,
                *(f"{k}={_yaml_value(v)}" for k, v in values.items()),
                f"seed={seed}",
                "threads=1",
            )
            shown = ", ".join(f"{k}={v}" for k, v in values.items()) or "base config"
            source = f"{sweep.source} (trial {name}: {shown}; base {sweep.train_config})"
            data = apply_overrides(base, sets, source)
            run_dir = (out / "trials" / name).resolve()
            _check_existing(RunDir(run_dir), parse_config(data, source).to_dict())
            trials.append(Trial(name, f"c{i}", values, seed, sets, data, run_dir, source))
    return trials
