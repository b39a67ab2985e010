"""Comparison configs: one env, its episodes, and the methods run on them.

A config is one YAML file in ``configs/compare/``::

    env_id: dhkin/PlanarReach-v0
    env_kwargs: {}            # the env the methods act in (its robot may be miscalibrated)
    episodes: 500             # episode k is reset with seed + k
    seed: 3000000000
    thresholds: [0.01, 0.001] # position thresholds (m) judged besides the env's own
    model_robot: null         # the table the IK controllers use (default: the env's nominal)
    gif: true                 # one GIF per method of episode 0
    methods:
      ppo: {run: runs/planar_reach_ppo}
      analytic-ik: {controller: analytic}
      numeric-ik: {controller: numeric}

Paths (run folders, robot YAML files, models) are relative to the current directory. A method
is a trained run (``run``, optionally ``which: best|last``), a controller
(``controller: analytic|numeric|resolved-rate``, optionally ``calibrate: {poses: 50}``: the
controller's table fitted to that many tool poses measured on the env's robot), or a learned-IK
model (``learned_ik: MODEL_DIR`` from ``dhkin train-ik``, optionally ``refine: N`` iterations of
``dhkin.ik.solve`` after the network).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import ConfigError, _is_int, _read_yaml, apply_overrides

__all__ = [
    "COMPARE_SEED",
    "CONTROLLERS",
    "CompareConfig",
    "MethodSpec",
    "load_compare_config",
    "parse_compare_config",
]

CONTROLLERS: tuple[str, ...] = ("analytic", "numeric", "resolved-rate")
"""Controller names a method may take."""

COMPARE_SEED = 3_000_000_000
"""Default first seed of the comparison's episodes (training, its periodic evaluation and
``measure`` use other ranges: seed + i, 10⁹ + j and 2·10⁹ + j)."""

_TOP = ("env_id", "env_kwargs", "episodes", "seed", "thresholds", "model_robot", "gif", "methods")
_METHOD = ("run", "which", "controller", "calibrate", "learned_ik", "refine")
_CALIBRATE = ("poses", "seed")


@dataclass(frozen=True)
class MethodSpec:
    """One method of a comparison.

    Attributes:
        name: Its name in the report.
        run: A run folder (trained policy), or None for a controller.
        which: ``"best"`` or ``"last"`` model of the run.
        controller: ``"analytic"``, ``"numeric"`` or ``"resolved-rate"``, or None for a run.
        calibrate_poses: Tool poses measured on the env's robot to fit the controller's table
            to (0: the nominal table as it is).
        calibrate_seed: Seed of the calibration's joint draws.
        learned_ik: A learned-IK model folder (``dhkin train-ik``), or None.
        refine: Iterations of ``dhkin.ik.solve`` after the learned-IK network.
    """

    name: str
    run: Path | None = None
    which: str = "best"
    controller: str | None = None
    calibrate_poses: int = 0
    calibrate_seed: int = 0
    learned_ik: Path | None = None
    refine: int = 0


@dataclass(frozen=True)
class CompareConfig:
    """A validated comparison config (see the module docstring for the file).

    Attributes:
        env_id: Registered env id.
        env_kwargs: The env's keyword arguments.
        episodes: Episodes per method, E.
        seed: Episode k is reset with ``seed + k``.
        thresholds: Position thresholds (m) judged besides the env's success.
        model_robot: The robot (name or YAML path) the controllers model, or None for the
            env's nominal table.
        gif: Write one GIF per method.
        methods: The methods, in report order.
        source: The file it came from (for messages).
    """

    env_id: str
    methods: tuple[MethodSpec, ...]
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    episodes: int = 500
    seed: int = COMPARE_SEED
    thresholds: tuple[float, ...] = (0.01, 0.001)
    model_robot: str | None = None
    gif: bool = True
    source: str = "<config>"

    def to_dict(self) -> dict[str, Any]:
        """The config as plain YAML-able data."""
        methods: dict[str, Any] = {}
        for m in self.methods:
            spec: dict[str, Any]
            if m.run is not None:
                spec = {"run": str(m.run), "which": m.which}
            elif m.learned_ik is not None:
                spec = {"learned_ik": str(m.learned_ik), "refine": m.refine}
            else:
                spec = {"controller": m.controller}
            if m.calibrate_poses:
                spec["calibrate"] = {"poses": m.calibrate_poses, "seed": m.calibrate_seed}
            methods[m.name] = spec
        return {
            "env_id": self.env_id,
            "env_kwargs": dict(self.env_kwargs),
            "episodes": self.episodes,
            "seed": self.seed,
            "thresholds": list(self.thresholds),
            "model_robot": self.model_robot,
            "gif": self.gif,
            "methods": methods,
        }


def _int(v: Any, lo: int) -> bool:
    return _is_int(v) and v >= lo


def _method(name: Any, raw: Any, src: str) -> MethodSpec:
    where = f"{src}: methods.{name}"
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{src}: methods: method names must be strings, got {name!r}")
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping with run or controller, got {raw!r}")
    for k in raw:
        if k not in _METHOD:
            raise ConfigError(f"{where}.{k}: unknown key (expected one of {', '.join(_METHOD)})")
    if sum(k in raw for k in ("run", "controller", "learned_ik")) != 1:
        raise ConfigError(f"{where}: expected exactly one of run, controller or learned_ik")
    if "refine" in raw and "learned_ik" not in raw:
        raise ConfigError(f"{where}.refine: only learned_ik methods are refined")
    which = raw.get("which", "best")
    if which not in ("best", "last"):
        raise ConfigError(f"{where}.which: expected 'best' or 'last', got {which!r}")
    poses, cal_seed = 0, 0
    cal = raw.get("calibrate")
    if cal is not None:
        if "controller" not in raw:
            raise ConfigError(f"{where}.calibrate: only controllers are calibrated")
        if not isinstance(cal, dict):
            raise ConfigError(f"{where}.calibrate: expected a mapping {{poses: N}}, got {cal!r}")
        for k in cal:
            if k not in _CALIBRATE:
                raise ConfigError(
                    f"{where}.calibrate.{k}: unknown key (expected one of {', '.join(_CALIBRATE)})"
                )
        poses, cal_seed = cal.get("poses", 50), cal.get("seed", 0)
        if not _int(poses, 1):
            raise ConfigError(f"{where}.calibrate.poses: expected an integer >= 1, got {poses!r}")
        if not _int(cal_seed, 0):
            raise ConfigError(f"{where}.calibrate.seed: expected an integer >= 0, got {cal_seed!r}")
    if "learned_ik" in raw:
        folder, refine = raw["learned_ik"], raw.get("refine", 0)
        if not isinstance(folder, str) or not folder:
            raise ConfigError(f"{where}.learned_ik: expected a model folder, got {folder!r}")
        if not _int(refine, 0):
            raise ConfigError(f"{where}.refine: expected an integer >= 0, got {refine!r}")
        return MethodSpec(name, learned_ik=Path(folder), refine=refine)
    if "run" in raw:
        run = raw["run"]
        if not isinstance(run, str) or not run:
            raise ConfigError(f"{where}.run: expected a run folder path, got {run!r}")
        return MethodSpec(name, run=Path(run), which=which)
    ctrl = raw["controller"]
    if ctrl not in CONTROLLERS:
        raise ConfigError(
            f"{where}.controller: expected one of {', '.join(CONTROLLERS)}, got {ctrl!r}"
        )
    return MethodSpec(name, controller=ctrl, calibrate_poses=poses, calibrate_seed=cal_seed)


def parse_compare_config(data: Mapping[str, Any], source: str = "<config>") -> CompareConfig:
    """Validate a raw mapping into a :class:`CompareConfig` (the env id is checked too).

    Raises:
        ConfigError: One line naming the file and the key.
    """
    src = source
    for k in data:
        if k not in _TOP:
            raise ConfigError(f"{src}: {k}: unknown key (expected one of {', '.join(_TOP)})")
    env_id = data.get("env_id")
    if not isinstance(env_id, str):
        raise ConfigError(f"{src}: env_id: required, a registered env id, got {env_id!r}")
    import gymnasium as gym

    import dhkin_envs  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        raise ConfigError(f"{src}: env_id: unknown env id {env_id!r}")
    env_kwargs = data.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"{src}: env_kwargs: expected a mapping, got {env_kwargs!r}")
    episodes = data.get("episodes", 500)
    if not _int(episodes, 1):
        raise ConfigError(f"{src}: episodes: expected an integer >= 1, got {episodes!r}")
    seed = data.get("seed", COMPARE_SEED)
    if not _int(seed, 0):
        raise ConfigError(f"{src}: seed: expected an integer >= 0, got {seed!r}")
    thr = data.get("thresholds", [0.01, 0.001])
    ok = isinstance(thr, list) and all(
        isinstance(t, int | float) and not isinstance(t, bool) and t > 0 for t in thr
    )
    if not ok:
        raise ConfigError(f"{src}: thresholds: expected a list of positive metres, got {thr!r}")
    model_robot = data.get("model_robot")
    if model_robot is not None and not isinstance(model_robot, str):
        raise ConfigError(
            f"{src}: model_robot: expected a robot name or YAML path, got {model_robot!r}"
        )
    gif = data.get("gif", True)
    if not isinstance(gif, bool):
        raise ConfigError(f"{src}: gif: expected true or false, got {gif!r}")
    raw_methods = data.get("methods")
    if not isinstance(raw_methods, dict) or not raw_methods:
        raise ConfigError(f"{src}: methods: expected a non-empty mapping of name: spec")
    methods = tuple(_method(name, spec, src) for name, spec in raw_methods.items())
    return CompareConfig(
        env_id=env_id,
        methods=methods,
        env_kwargs=dict(env_kwargs),
        episodes=episodes,
        seed=seed,
        thresholds=tuple(float(t) for t in thr),
        model_robot=model_robot,
        gif=gif,
        source=src,
    )


def load_compare_config(path: str | Path, overrides: Sequence[str] = ()) -> CompareConfig:
    """Read, override (``--set`` dotted keys) and validate a comparison config file.

    Raises:
        ConfigError: One line naming the file and the key.
    """
    data = _read_yaml(Path(path))
    if overrides:
        data = apply_overrides(data, overrides, str(path))
    return parse_compare_config(data, str(path))
