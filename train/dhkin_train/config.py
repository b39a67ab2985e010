"""Training configs: one flat YAML file, validated into a typed :class:`TrainConfig`.

A config is one experiment: one env, one algorithm. Its keys are SB3 keyword arguments of the
algorithm (``n_steps``, ``learning_rate``, ``policy_kwargs`` ...) plus the reserved keys:

Reserved keys (everything else is an SB3 keyword argument of the algorithm):

- ``algo``: ``ppo``, ``sac``, ``td3``, ``tqc`` or ``apg`` (required; ``apg`` takes its own
  keys, :mod:`dhkin_train._apg_config`, and ``vectorization: torch`` only).
- ``env_id``: a registered id, ``dhkin/...`` (required); ``env_kwargs``: its keyword arguments.
- ``n_envs``: env copies (default 8; with ``vectorization: torch`` 256, or 16 off-policy).
- ``vectorization``: ``dummy`` (default), ``subproc`` or ``torch``.
- ``normalize``: ``VecNormalize``, true/false or a mapping (``norm_obs``, ``norm_reward``,
  ``clip_obs``, ``clip_reward``); its gamma is the algorithm's.
- ``n_timesteps``: env steps, all copies together (required).
- ``seed`` (default 0) and ``threads`` (``torch.set_num_threads``, default 1).
- ``evaluation``: ``episodes``, ``frequency`` (env steps), ``tolerance`` (m), ``seed``.
- ``checkpoint_freq``: env steps between checkpoints (0: only the final one).

Classes are named and looked up (:mod:`dhkin_train._lookup`); schedules and action noise are
mappings. Every error is a :class:`ConfigError` whose message starts ``FILE: KEY:``.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from dhkin.errors import DHKinError

from ._lookup import (
    ACTIVATIONS,
    ALGORITHMS,
    NOISES,
    OFF_POLICY,
    OPTIMIZERS,
    REPLAY_BUFFERS,
    SCHEDULES,
    algorithm_class,
)

__all__ = [
    "RESERVED_KEYS",
    "ConfigError",
    "EvaluationConfig",
    "NormalizeConfig",
    "TrainConfig",
    "apply_overrides",
    "load_config",
    "parse_config",
]

RESERVED_KEYS: tuple[str, ...] = (
    "algo",
    "env_id",
    "env_kwargs",
    "n_envs",
    "vectorization",
    "normalize",
    "n_timesteps",
    "seed",
    "threads",
    "evaluation",
    "checkpoint_freq",
)
"""Config keys that are not SB3 keyword arguments."""

VECTORIZATIONS: tuple[str, ...] = ("dummy", "subproc", "torch")


class ConfigError(DHKinError):
    """A config that cannot load; the message is one line, ``FILE: KEY: what was expected``."""


@dataclass(frozen=True)
class NormalizeConfig:
    """``VecNormalize`` settings (its ``gamma`` is the algorithm's).

    Attributes:
        norm_obs: Normalise observations.
        norm_reward: Normalise rewards (by the discounted return's running std).
        clip_obs: Clip normalised observations to ± this.
        clip_reward: Clip normalised rewards to ± this.
    """

    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0


@dataclass(frozen=True)
class EvaluationConfig:
    """Periodic evaluation during training.

    Attributes:
        episodes: Episodes per evaluation (deterministic actions).
        frequency: Env steps (all copies together) between evaluations; 0 disables them.
        tolerance: Success threshold in metres (the env's ``success_tolerance``), or None for
            the env's own.
        seed: Episode j of every evaluation is reset with ``seed + j``; far from the training
            seeds, so evaluation episodes are ones training never saw.
    """

    episodes: int = 50
    frequency: int = 10_000
    tolerance: float | None = None
    seed: int = 1_000_000_000


@dataclass(frozen=True)
class TrainConfig:
    """A validated training config.

    Attributes:
        algo: ``ppo``, ``sac``, ``td3``, ``tqc`` or ``apg``.
        env_id: Registered env id.
        env_kwargs: Env keyword arguments.
        n_envs: Env copies.
        vectorization: ``dummy``, ``subproc`` or ``torch``.
        normalize: ``VecNormalize`` settings, or None for none.
        n_timesteps: Env steps to train, all copies together.
        seed: Seed of the algorithm and the training envs (copy i gets ``seed + i``).
        threads: Torch intra-op threads.
        evaluation: Evaluation settings.
        checkpoint_freq: Env steps between checkpoints (0: only the final one).
        hyperparams: The SB3 keyword arguments as written (validated; schedules, classes and
            noise still as mappings and names; see :meth:`algo_kwargs`).
        source: The file the config came from (for messages).
    """

    algo: str
    env_id: str
    n_timesteps: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    n_envs: int = 8
    vectorization: str = "dummy"
    normalize: NormalizeConfig | None = None
    seed: int = 0
    threads: int = 1
    evaluation: EvaluationConfig = field(default_factory=EvaluationConfig)
    checkpoint_freq: int = 0
    hyperparams: dict[str, Any] = field(default_factory=dict)
    source: str = "<config>"

    @property
    def off_policy(self) -> bool:
        """Whether the algorithm has a replay buffer."""
        return self.algo in OFF_POLICY

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as one flat mapping (what ``config.yaml`` of a run holds)."""
        out: dict[str, Any] = {
            "algo": self.algo,
            "env_id": self.env_id,
            "env_kwargs": copy.deepcopy(self.env_kwargs),
            "n_envs": self.n_envs,
            "vectorization": self.vectorization,
            "normalize": False if self.normalize is None else dataclasses.asdict(self.normalize),
            "n_timesteps": self.n_timesteps,
            "seed": self.seed,
            "threads": self.threads,
            "evaluation": dataclasses.asdict(self.evaluation),
            "checkpoint_freq": self.checkpoint_freq,
        }
        out.update(copy.deepcopy(self.hyperparams))
        return out

    def algo_kwargs(self, n_actions: int) -> dict[str, Any]:
        """SB3 keyword arguments: schedules, classes and action noise built from their names.

        Args:
            n_actions: The action dimension (for action noise).

        Returns:
            Keyword arguments for the algorithm's constructor (``policy`` included; not ``env``).
        """
        from ._lookup import make_action_noise, make_schedule, replay_buffer_class

        kw = copy.deepcopy(self.hyperparams)
        for key in ("learning_rate", "clip_range"):
            if isinstance(kw.get(key), Mapping):
                kw[key] = make_schedule(kw[key])
        pk = kw.get("policy_kwargs")
        if pk is not None:
            if "activation_fn" in pk:
                pk["activation_fn"] = ACTIVATIONS[pk["activation_fn"]]
            if "optimizer_class" in pk:
                pk["optimizer_class"] = OPTIMIZERS[pk["optimizer_class"]]
        if "replay_buffer_class" in kw:
            kw["replay_buffer_class"] = replay_buffer_class(kw["replay_buffer_class"])
        if "action_noise" in kw:
            kw["action_noise"] = make_action_noise(kw["action_noise"], n_actions)
        if isinstance(kw.get("train_freq"), list):
            kw["train_freq"] = tuple(kw["train_freq"])
        return kw


# --- value checks: each returns None when the value fits, else what was expected ----------------

Check = Callable[[Any], "str | None"]


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _num_hint(v: Any) -> str:
    return " (PyYAML reads 1e-4 as a string: write 1.0e-4)" if isinstance(v, str) else ""


def _int(lo: int = 0) -> Check:
    def check(v: Any) -> str | None:
        return None if _is_int(v) and v >= lo else f"expected an integer >= {lo}"

    return check


def _float(lo: float | None = None) -> Check:
    def check(v: Any) -> str | None:
        if _is_num(v) and (lo is None or v >= lo):
            return None
        return ("expected a number" + ("" if lo is None else f" >= {lo}")) + _num_hint(v)

    return check


def _bool(v: Any) -> str | None:
    return None if isinstance(v, bool) else "expected true or false"


def _str(v: Any) -> str | None:
    return None if isinstance(v, str) else "expected a string"


def _optional(check: Check) -> Check:
    def opt(v: Any) -> str | None:
        return None if v is None else check(v)

    return opt


def _choice(options: Sequence[str]) -> Check:
    def check(v: Any) -> str | None:
        return None if v in options else f"expected one of {', '.join(options)}"

    return check


def _schedule_or_float(v: Any) -> str | None:
    if _is_num(v):
        return None
    if not isinstance(v, Mapping):
        return "expected a number or {schedule: linear, initial: ..., final: ...}" + _num_hint(v)
    kind = v.get("schedule")
    if kind not in SCHEDULES:
        return f"schedule: expected one of {', '.join(SCHEDULES)}"
    need = set(SCHEDULES[kind])
    extra = set(v) - need - {"schedule"}
    if extra:
        return f"unknown field {sorted(extra)[0]!r} of a {kind} schedule"
    for name in sorted(need):
        if not _is_num(v.get(name)):
            return f"{name}: expected a number" + _num_hint(v.get(name))
    return None


def _ent_coef(v: Any) -> str | None:
    if _is_num(v) or (isinstance(v, str) and (v == "auto" or v.startswith("auto_"))):
        return None
    return "expected a number, 'auto' or 'auto_<initial>'"


def _target_entropy(v: Any) -> str | None:
    return None if _is_num(v) or v == "auto" else "expected a number or 'auto'"


def _train_freq(v: Any) -> str | None:
    if _is_int(v) and v >= 1:
        return None
    if (
        isinstance(v, list)
        and len(v) == 2
        and _is_int(v[0])
        and v[0] >= 1
        and v[1] in ("step", "episode")
    ):
        return None
    return "expected an integer >= 1 or [n, step|episode]"


def _int_list(v: Any) -> bool:
    return isinstance(v, list) and all(_is_int(x) and x >= 1 for x in v)


def _net_arch(v: Any) -> str | None:
    if _int_list(v):
        return None
    if (
        isinstance(v, Mapping)
        and v
        and set(v) <= {"pi", "vf", "qf"}
        and all(_int_list(x) for x in v.values())
    ):
        return None
    return "expected a list of layer widths or {pi: [...], vf: [...]} / {pi: [...], qf: [...]}"


def _mapping_of(schema: Mapping[str, Check], what: str) -> Check:
    def check(v: Any) -> str | None:
        if not isinstance(v, Mapping):
            return f"expected a mapping of {what}"
        for k, val in v.items():
            if k not in schema:
                return f"{k}: unknown key (expected one of {', '.join(schema)})"
            msg = schema[k](val)
            if msg is not None:
                return f"{k}: {msg}"
        return None

    return check


_POLICY_KWARGS: dict[str, Check] = {
    "net_arch": _net_arch,
    "activation_fn": _choice(tuple(ACTIVATIONS)),
    "optimizer_class": _choice(tuple(OPTIMIZERS)),
    "optimizer_kwargs": _mapping_of(
        {"eps": _float(0.0), "weight_decay": _float(0.0), "alpha": _float(0.0)}, "numbers"
    ),
    "log_std_init": _float(),
    "ortho_init": _bool,
    "share_features_extractor": _bool,
    "normalize_images": _bool,
    "full_std": _bool,
    "use_expln": _bool,
    "n_critics": _int(1),
    "n_quantiles": _int(1),
}

_REPLAY_BUFFER_KWARGS: dict[str, Check] = {
    "n_sampled_goal": _int(1),
    "goal_selection_strategy": _choice(("future", "final", "episode")),
    "copy_info_dict": _bool,
}


def _action_noise(v: Any) -> str | None:
    if not isinstance(v, Mapping):
        return "expected {type: normal, sigma: 0.1} or {type: ornstein_uhlenbeck, sigma: ...}"
    kind = v.get("type")
    if kind not in NOISES:
        return f"type: expected one of {', '.join(NOISES)}"
    allowed = {"type", *NOISES[kind], *(("theta",) if kind == "ornstein_uhlenbeck" else ())}
    extra = set(v) - allowed
    if extra:
        return f"unknown field {sorted(extra)[0]!r} of {kind} noise"
    for name in set(allowed) - {"type"}:
        if name in v and not (_is_num(v[name]) and v[name] >= 0):
            return f"{name}: expected a number >= 0" + _num_hint(v[name])
    return None if "sigma" in v else "sigma: required"


# SB3 keyword arguments a config may set, with their checks; which algorithm takes each is
# read from the algorithm's signature.
HYPERPARAMS: dict[str, Check] = {
    "policy": _choice(("MlpPolicy", "MultiInputPolicy")),
    "learning_rate": _schedule_or_float,
    "clip_range": _schedule_or_float,
    "clip_range_vf": _optional(_float(0.0)),
    "n_steps": _int(1),
    "batch_size": _int(1),
    "n_epochs": _int(1),
    "gamma": _float(0.0),
    "gae_lambda": _float(0.0),
    "ent_coef": _ent_coef,
    "vf_coef": _float(0.0),
    "max_grad_norm": _float(0.0),
    "normalize_advantage": _bool,
    "target_kl": _optional(_float(0.0)),
    "use_sde": _bool,
    "sde_sample_freq": _int(-1),
    "buffer_size": _int(1),
    "learning_starts": _int(0),
    "tau": _float(0.0),
    "train_freq": _train_freq,
    "gradient_steps": _int(-1),
    "optimize_memory_usage": _bool,
    "target_update_interval": _int(1),
    "target_entropy": _target_entropy,
    "use_sde_at_warmup": _bool,
    "policy_delay": _int(1),
    "target_policy_noise": _float(0.0),
    "target_noise_clip": _float(0.0),
    "top_quantiles_to_drop_per_net": _int(0),
    "stats_window_size": _int(1),
    "device": _choice(("cpu", "cuda", "auto")),
    "policy_kwargs": _mapping_of(_POLICY_KWARGS, "policy settings"),
    "replay_buffer_class": _choice(REPLAY_BUFFERS),
    "replay_buffer_kwargs": _mapping_of(_REPLAY_BUFFER_KWARGS, "HER settings"),
    "action_noise": _action_noise,
}


def _algo_params(algo: str) -> set[str]:
    return set(inspect.signature(algorithm_class(algo).__init__).parameters)


# --- loading ---------------------------------------------------------------------------------


def _read_yaml(path: Path) -> dict[str, Any]:
    src = str(path)
    if not path.is_file():
        raise ConfigError(f"{src}: cannot read the file (not found)")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "?"
        problem = getattr(err, "problem", None) or type(err).__name__
        raise ConfigError(f"{src}: {where}: invalid YAML ({problem})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{src}: <top level>: expected a mapping of config keys")
    return data


def apply_overrides(data: Mapping[str, Any], sets: Sequence[str], source: str) -> dict[str, Any]:
    """Apply ``--set key=value`` overrides (dotted keys, YAML values) to a raw config mapping.

    Args:
        data: The config as read.
        sets: ``"key=value"`` strings; ``"evaluation.episodes=20"`` sets a nested key, and the
            value is read as YAML (``[64, 64]``, ``3.0e-4``, ``true``).
        source: The file name, for messages.

    Returns:
        A new mapping.

    Raises:
        ConfigError: On a malformed override.
    """
    out = copy.deepcopy(dict(data))
    for item in sets:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"{source}: --set {item}: expected key=value")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"{source}: {key}: --set value {text!r} is not YAML") from None
        parts = key.split(".")
        node: dict[str, Any] = out
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None or child is False or child is True:
                child = {}
            if not isinstance(child, dict):
                raise ConfigError(f"{source}: {'.'.join(parts[: i + 1])}: is not a mapping")
            node[part] = child
            node = child
        node[parts[-1]] = value
    return out


def _need(data: dict[str, Any], key: str, check: Check, src: str) -> Any:
    if key not in data:
        raise ConfigError(f"{src}: {key}: required key is missing")
    return _get(data, key, check, src, None)


def _get(data: dict[str, Any], key: str, check: Check, src: str, default: Any) -> Any:
    if key not in data:
        return default
    value = data[key]
    msg = check(value)
    if msg is not None:
        raise ConfigError(f"{src}: {key}: {msg}, got {value!r}")
    return value


def _sub(
    data: dict[str, Any], key: str, cls: type[Any], checks: Mapping[str, Check], src: str
) -> Any:
    raw = data.get(key)
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{src}: {key}: expected a mapping, got {raw!r}")
    kwargs = {}
    for k, v in raw.items():
        if k not in checks:
            raise ConfigError(
                f"{src}: {key}.{k}: unknown key (expected one of {', '.join(checks)})"
            )
        msg = checks[k](v)
        if msg is not None:
            raise ConfigError(f"{src}: {key}.{k}: {msg}, got {v!r}")
        kwargs[k] = v
    return cls(**kwargs)


def parse_config(data: Mapping[str, Any], source: str = "<config>") -> TrainConfig:
    """Validate a raw config mapping into a :class:`TrainConfig`.

    This also imports :mod:`dhkin_envs` and makes the env once, so an unknown env id or a bad
    ``env_kwargs`` fails here, before any run folder exists.

    Args:
        data: The mapping (as read from YAML, overrides applied).
        source: The file name, for messages.

    Returns:
        The validated config.

    Raises:
        ConfigError: Naming the file and the key, on anything that cannot load.
    """
    src = source
    data = dict(data)
    algo = _need(data, "algo", _choice(ALGORITHMS), src)
    env_id = _need(data, "env_id", _str, src)
    n_timesteps = _need(data, "n_timesteps", _int(1), src)
    apg = algo == "apg"  # first-order: the differentiable torch vector env, its own keys
    vectorization = _get(
        data,
        "vectorization",
        _choice(("torch",) if apg else VECTORIZATIONS),
        src,
        "torch" if apg else "dummy",
    )
    # off-policy: SAC's update-to-data ratio falls with thousands of copies
    default_envs = (16 if algo in OFF_POLICY else 256) if vectorization == "torch" else 8
    n_envs = _get(data, "n_envs", _int(1), src, default_envs)
    seed = _get(data, "seed", _int(0), src, 0)
    threads = _get(data, "threads", _int(1), src, 1)
    checkpoint_freq = _get(data, "checkpoint_freq", _int(0), src, 0)
    env_kwargs = _get(
        data,
        "env_kwargs",
        lambda v: None if isinstance(v, dict) else "expected a mapping",
        src,
        {},
    )
    env_kwargs = dict(env_kwargs or {})

    norm_raw = data.get("normalize", False)
    normalize: NormalizeConfig | None
    if norm_raw is False or norm_raw is None:
        normalize = None
    elif norm_raw is True:
        normalize = NormalizeConfig()
    else:
        normalize = _sub(
            data,
            "normalize",
            NormalizeConfig,
            {
                "norm_obs": _bool,
                "norm_reward": _bool,
                "clip_obs": _float(0.0),
                "clip_reward": _float(0.0),
            },
            src,
        )
    evaluation = _sub(
        data,
        "evaluation",
        EvaluationConfig,
        {
            "episodes": _int(1),
            "frequency": _int(0),
            "tolerance": _optional(_float(0.0)),
            "seed": _int(0),
        },
        src,
    )

    params = set() if apg else _algo_params(algo)
    hyper: dict[str, Any] = {}
    for key, value in data.items():
        if key in RESERVED_KEYS:
            continue
        if apg:
            hyper[key] = _apg_value(key, value, src)
            continue
        if key not in HYPERPARAMS:
            raise ConfigError(
                f"{src}: {key}: unknown key (not a reserved key nor a supported "
                f"SB3 keyword argument)"
            )
        if key not in params:
            raise ConfigError(f"{src}: {key}: not a keyword argument of {algo.upper()}")
        msg = HYPERPARAMS[key](value)
        if msg is not None:
            raise ConfigError(f"{src}: {key}: {msg}, got {value!r}")
        hyper[key] = copy.deepcopy(value)

    if apg:  # every default written out, as for the reserved keys
        from ._apg_config import APGParams

        hyper = dataclasses.asdict(APGParams.of(hyper))
    if "replay_buffer_kwargs" in hyper and hyper.get("replay_buffer_class") != "HerReplayBuffer":
        raise ConfigError(
            f"{src}: replay_buffer_kwargs: only with replay_buffer_class: HerReplayBuffer"
        )
    cfg = TrainConfig(
        algo=algo,
        env_id=env_id,
        n_timesteps=n_timesteps,
        env_kwargs=env_kwargs,
        n_envs=n_envs,
        vectorization=vectorization,
        normalize=normalize,
        seed=seed,
        threads=threads,
        evaluation=evaluation,
        checkpoint_freq=checkpoint_freq,
        hyperparams=hyper,
        source=src,
    )
    _check_env(cfg)
    return cfg


def _apg_value(key: str, value: Any, src: str) -> Any:
    from ._apg_config import APG_KEYS

    if key not in APG_KEYS:
        raise ConfigError(
            f"{src}: {key}: unknown key (not a reserved key nor an apg key: {', '.join(APG_KEYS)})"
        )
    msg = APG_KEYS[key](value)
    if msg is not None:
        raise ConfigError(f"{src}: {key}: {msg}, got {value!r}")
    return copy.deepcopy(value)


def _check_env(cfg: TrainConfig) -> None:
    """Make the env once: the id, its kwargs, HER's needs, the tolerance, the vector path."""
    import gymnasium as gym

    import dhkin_envs  # noqa: F401  (registers the ids)

    src = cfg.source
    if cfg.env_id not in gym.registry:
        raise ConfigError(
            f"{src}: env_id: unknown env id {cfg.env_id!r} (registered: "
            f"{', '.join(i for i in gym.registry if i.startswith('dhkin/'))})"
        )
    try:
        env = gym.make(cfg.env_id, **cfg.env_kwargs)
    except Exception as err:  # any constructor error is a config error here
        msg = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"{src}: env_kwargs: {cfg.env_id} rejects them ({msg})") from None
    try:
        is_goal = isinstance(env.observation_space, gym.spaces.Dict) and hasattr(
            env.unwrapped, "compute_reward"
        )
        if cfg.hyperparams.get("replay_buffer_class") == "HerReplayBuffer":
            if not cfg.off_policy:
                raise ConfigError(
                    f"{src}: replay_buffer_class: HerReplayBuffer needs an "
                    f"off-policy algo (sac, td3, tqc), not {cfg.algo}"
                )
            if not is_goal:
                raise ConfigError(
                    f"{src}: replay_buffer_class: HerReplayBuffer needs a goal env "
                    f"(dict observations, compute_reward); {cfg.env_id} is not one"
                )
            steps = env.spec.max_episode_steps if env.spec is not None else None
            first_episode = cfg.n_envs * (steps or 0)
            starts = cfg.hyperparams.get("learning_starts", 100)
            if starts < first_episode:
                raise ConfigError(
                    f"{src}: learning_starts: HerReplayBuffer samples only after the first "
                    f"episodes end: expected >= n_envs x max_episode_steps = {first_episode}, "
                    f"got {starts}"
                )
        if cfg.algo == "apg" and not isinstance(env.observation_space, gym.spaces.Box):
            raise ConfigError(
                f"{src}: env_id: apg needs flat Box observations; {cfg.env_id} has dict ones"
            )
        policy = cfg.hyperparams.get("policy")
        if isinstance(env.observation_space, gym.spaces.Dict) and policy == "MlpPolicy":
            raise ConfigError(
                f"{src}: policy: {cfg.env_id} has dict observations; use MultiInputPolicy"
            )
        if cfg.evaluation.tolerance is not None and not hasattr(env.unwrapped, "success_tolerance"):
            raise ConfigError(
                f"{src}: evaluation.tolerance: {cfg.env_id} has no success_tolerance to set"
            )
    finally:
        env.close()
    if cfg.vectorization == "torch":
        from ._vec import torch_vector_missing

        missing = torch_vector_missing(cfg.env_id)
        if missing:
            raise ConfigError(f"{src}: vectorization: torch needs {missing}")


def load_config(path: str | Path, overrides: Sequence[str] = ()) -> TrainConfig:
    """Read, override and validate a config file.

    Args:
        path: The YAML file.
        overrides: ``--set`` strings (see :func:`apply_overrides`).

    Returns:
        The validated config.

    Raises:
        ConfigError: One line naming the file and the key.
    """
    p = Path(path)
    src = str(path)
    data = _read_yaml(p)
    if overrides:
        data = apply_overrides(data, overrides, src)
    return parse_config(data, src)
