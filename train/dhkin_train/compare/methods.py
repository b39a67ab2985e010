"""The methods of a comparison as predictors: trained runs and IK controllers.

Every method ends up as an object with SB3's ``predict`` that takes the env's raw
observations: a run's policy through :func:`~dhkin_train.load_policy` (its ``VecNormalize`` in
evaluation mode), a controller built on the model the config gives it (the env's nominal
table, ``model_robot``, or that table calibrated on the env's robot).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from dhkin import DHRobot

from ..config import ConfigError
from ..policy import load_policy
from ..run import RunDir
from .calibration import calibrate_table
from .config import CompareConfig, MethodSpec

__all__ = ["Method", "build_method"]


@dataclass
class Method:
    """A method ready to act.

    Attributes:
        spec: Its spec in the config.
        predictor: SB3's ``predict`` over raw observations.
        kind: ``"policy"`` or ``"controller"``.
        train_env_steps: Env steps its training used (None for a controller).
        train_wall_time_s: Its training's wall time, s (None for a controller).
        metrics_csv: The run's ``metrics.csv`` (learning curves), or None.
        model_note: For a controller, the table it models.
        eval_tolerance: The threshold (m) of the run's periodic evaluation (its learning
            curve), or None.
    """

    spec: MethodSpec
    predictor: Any
    kind: str
    train_env_steps: int | None = None
    train_wall_time_s: float | None = None
    metrics_csv: Any = None
    model_note: str = ""
    eval_tolerance: float | None = None

    @property
    def name(self) -> str:
        """The method's name."""
        return self.spec.name


def _controller_class(name: str) -> Any:
    import dhkin_envs

    return {
        "analytic": dhkin_envs.AnalyticIKController,
        "numeric": dhkin_envs.NumericIKController,
        "resolved-rate": dhkin_envs.ResolvedRateController,
    }[name]


def _model_env(cfg: CompareConfig, robot: DHRobot | str | None) -> gym.Env[Any, Any]:
    """A single env whose task holds the controller's model (no randomisation)."""
    kwargs = {k: v for k, v in cfg.env_kwargs.items() if k != "robot_randomization"}
    if robot is not None:
        kwargs["robot"] = robot
    return gym.make(cfg.env_id, **kwargs)


def _env_robot(cfg: CompareConfig) -> DHRobot:
    env = gym.make(cfg.env_id, **cfg.env_kwargs)
    try:
        robot: DHRobot = env.unwrapped.task.robot  # type: ignore[attr-defined]
    finally:
        env.close()
    return robot


def build_method(spec: MethodSpec, cfg: CompareConfig) -> Method:
    """Load or build one method of ``cfg``.

    Raises:
        ConfigError: A run folder that holds no model, a controller that does not fit the
            env, or a calibration asked of an env whose robot is randomised per episode.
    """
    where = f"{cfg.source}: methods.{spec.name}"
    if spec.run is not None:
        if not (spec.run / "config.yaml").is_file():
            raise ConfigError(f"{where}.run: {spec.run} is not a run folder (no config.yaml)")
        run = RunDir(spec.run)
        trained_on = run.read_config().get("env_id")
        if trained_on != cfg.env_id:
            raise ConfigError(
                f"{where}.run: the run trained on {trained_on}, the comparison runs {cfg.env_id}"
            )
        policy = load_policy(spec.run, spec.which)  # type: ignore[arg-type]
        ck = run.latest_checkpoint()
        tol = (run.read_config().get("evaluation") or {}).get("tolerance")
        return Method(
            spec,
            policy,
            "policy",
            train_env_steps=None if ck is None else ck.step,
            train_wall_time_s=None if ck is None else float(ck.state["wall_time_s"]),
            metrics_csv=run.metrics_file if run.metrics_file.is_file() else None,
            eval_tolerance=None if tol is None else float(tol),
        )
    if spec.learned_ik is not None:
        return _learned(spec, cfg, where)
    assert spec.controller is not None
    model: DHRobot | str | None = cfg.model_robot
    note = cfg.model_robot or "the env's nominal table"
    if spec.calibrate_poses:
        if "robot_randomization" in cfg.env_kwargs:
            raise ConfigError(
                f"{where}.calibrate: the env's robot is randomised per episode; calibration "
                "needs one fixed robot"
            )
        base = _model_env(cfg, model)
        try:
            nominal: DHRobot = base.unwrapped.task.robot  # type: ignore[attr-defined]
        finally:
            base.close()
        model = calibrate_table(nominal, _env_robot(cfg), spec.calibrate_poses, spec.calibrate_seed)
        note = f"{note}, a and d calibrated on {spec.calibrate_poses} measured poses"
    env = _model_env(cfg, model)
    try:
        controller = _controller_class(spec.controller)(env)
    except Exception as err:
        raise ConfigError(
            f"{where}.controller: {spec.controller} cannot act in {cfg.env_id} ({err})"
        ) from None
    finally:
        env.close()
    return Method(spec, controller, "controller", model_note=note)


def _learned(spec: MethodSpec, cfg: CompareConfig, where: str) -> Method:
    """A learned-IK model as a reach controller (on the controllers' model table)."""
    from ..learned_ik import LearnedIKController, load_learned_ik

    assert spec.learned_ik is not None
    if not (spec.learned_ik / "model.json").is_file():
        raise ConfigError(f"{where}.learned_ik: {spec.learned_ik} holds no model (model.json)")
    model = load_learned_ik(spec.learned_ik)
    env = _model_env(cfg, cfg.model_robot)
    try:
        controller = LearnedIKController(env, model, refine=spec.refine)
    except Exception as err:
        msg = f"{spec.learned_ik} cannot act in {cfg.env_id} ({err})"
        raise ConfigError(f"{where}.learned_ik: {msg}") from None
    finally:
        env.close()
    info = getattr(model, "info", None) or {}
    seconds = info.get("train_seconds") if isinstance(info, dict) else None
    note = f"learned IK {spec.learned_ik}" + (
        f" + {spec.refine} ik.solve iterations" if spec.refine else ""
    )
    return Method(
        spec,
        controller,
        "learned-ik",
        train_wall_time_s=None if seconds is None else float(seconds),
        model_note=note,
    )
