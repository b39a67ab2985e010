"""The keys of an ``algo: apg`` config (first-order policy optimisation), validated and typed.

An APG config is a :mod:`dhkin_train.config` file: the same reserved keys (``env_id``,
``n_envs``, ``normalize``, ``n_timesteps``, ``seed``, ``threads``, ``evaluation``,
``checkpoint_freq``), with APG's own keys in place of SB3's keyword arguments:

| key | default | meaning |
| --- | --- | --- |
| ``window`` | 10 | steps backpropagated per update (truncated windows) |
| ``gamma`` | 0.99 | discount of the window's rewards and of the critic's bootstrap |
| ``learning_rate`` | 1.0e-3 | the actor's Adam step: a number or ``{schedule: ...}`` |
| ``max_grad_norm`` | 1.0 | clip of the actor's gradient norm (null: no clip) |
| ``clip_gradient`` | ``straight_through`` | gradient of the joint-limit clip (the vector env's) |
| ``policy_kwargs`` | ``{net_arch: [64, 64], activation_fn: elu, layer_norm: true}`` | the actor |
| ``critic`` | false | a learned value for the tail of the horizon (SHAC) |
| ``critic_kwargs`` | as ``policy_kwargs`` | the critic's network |
| ``critic_start`` | 0 | env steps before the critic closes the windows (it trains from the start) |
| ``critic_learning_rate`` | 1.0e-3 | the critic's Adam step |
| ``critic_iterations`` | 4 | critic passes over each window's data (4 minibatches each) |
| ``critic_tau`` | 0.2 | Polyak rate of the target critic (1: no target network) |
| ``td_lambda`` | 0.95 | lambda of the critic's TD(lambda) targets |
| ``device`` | ``cpu`` | torch device of the envs and the networks |
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ._lookup import ACTIVATIONS, make_schedule

__all__ = ["APG_KEYS", "APGParams", "check_apg_key"]

Check = Callable[[Any], "str | None"]


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _hint(v: Any) -> str:
    return " (PyYAML reads 1e-4 as a string: write 1.0e-4)" if isinstance(v, str) else ""


def _int(lo: int) -> Check:
    return lambda v: None if _is_int(v) and v >= lo else f"expected an integer >= {lo}"


def _unit(lo_open: bool) -> Check:
    def check(v: Any) -> str | None:
        if _is_num(v) and (v > 0 if lo_open else v >= 0) and v <= 1:
            return None
        return ("expected a number in (0, 1]" if lo_open else "expected a number in [0, 1]") + (
            _hint(v)
        )

    return check


def _positive(v: Any) -> str | None:
    return None if _is_num(v) and v > 0 else "expected a number > 0" + _hint(v)


def _bool(v: Any) -> str | None:
    return None if isinstance(v, bool) else "expected true or false"


def _grad_norm(v: Any) -> str | None:
    return None if v is None else _positive(v)


def _clip_gradient(v: Any) -> str | None:
    return None if v in ("clamp", "straight_through") else "expected clamp or straight_through"


def _device(v: Any) -> str | None:
    return None if v in ("cpu", "cuda") else "expected cpu or cuda"


def _learning_rate(v: Any) -> str | None:
    from .config import _schedule_or_float

    msg = _schedule_or_float(v)
    if msg is None and _is_num(v) and v <= 0:
        return "expected a number > 0"
    return msg


def _network(v: Any) -> str | None:
    if not isinstance(v, Mapping):
        return "expected a mapping of net_arch, activation_fn, layer_norm"
    for k, x in v.items():
        if k == "net_arch":
            if not (isinstance(x, list) and x and all(_is_int(w) and w >= 1 for w in x)):
                return "net_arch: expected a non-empty list of layer widths"
        elif k == "activation_fn":
            if x not in ACTIVATIONS:
                return f"activation_fn: expected one of {', '.join(ACTIVATIONS)}"
        elif k == "layer_norm":
            if not isinstance(x, bool):
                return "layer_norm: expected true or false"
        else:
            return f"{k}: unknown key (expected one of net_arch, activation_fn, layer_norm)"
    return None


APG_KEYS: dict[str, Check] = {
    "window": _int(1),
    "gamma": _unit(False),
    "learning_rate": _learning_rate,
    "max_grad_norm": _grad_norm,
    "clip_gradient": _clip_gradient,
    "policy_kwargs": _network,
    "critic": _bool,
    "critic_kwargs": _network,
    "critic_start": _int(0),
    "critic_learning_rate": _positive,
    "critic_iterations": _int(1),
    "critic_tau": _unit(True),
    "td_lambda": _unit(False),
    "device": _device,
}
"""The keys an ``algo: apg`` config may set beside the reserved ones, with their checks."""


def check_apg_key(key: str, value: Any) -> str | None:
    """What is wrong with an APG key's value (None when it fits; the key must be known)."""
    return APG_KEYS[key](value)


def _net(spec: Mapping[str, Any] | None) -> dict[str, Any]:
    out = {"net_arch": [64, 64], "activation_fn": "elu", "layer_norm": True}
    out.update(copy.deepcopy(dict(spec or {})))
    return out


@dataclass(frozen=True)
class APGParams:
    """APG's settings with their defaults (see the module docstring for each key).

    Attributes:
        window: Steps backpropagated per update.
        gamma: Discount.
        learning_rate: The actor's learning rate (a number or a schedule mapping).
        max_grad_norm: Clip of the actor's gradient norm, or None.
        clip_gradient: ``"clamp"`` or ``"straight_through"``.
        policy_kwargs: The actor's ``net_arch``, ``activation_fn``, ``layer_norm``.
        critic: Whether to learn a critic for the tail of the horizon.
        critic_kwargs: The critic's network.
        critic_start: Env steps before the critic's value closes the windows.
        critic_learning_rate: The critic's learning rate.
        critic_iterations: Critic passes per window.
        critic_tau: Polyak rate of the target critic.
        td_lambda: Lambda of the TD(lambda) targets.
        device: Torch device.
    """

    window: int = 10
    gamma: float = 0.99
    learning_rate: Any = 1.0e-3
    max_grad_norm: float | None = 1.0
    clip_gradient: str = "straight_through"
    policy_kwargs: dict[str, Any] = field(default_factory=lambda: _net(None))
    critic: bool = False
    critic_kwargs: dict[str, Any] = field(default_factory=lambda: _net(None))
    critic_start: int = 0
    critic_learning_rate: float = 1.0e-3
    critic_iterations: int = 4
    critic_tau: float = 0.2
    td_lambda: float = 0.95
    device: str = "cpu"

    @classmethod
    def of(cls, hyperparams: Mapping[str, Any]) -> APGParams:
        """The settings of a validated config's ``hyperparams``."""
        kw = copy.deepcopy(dict(hyperparams))
        kw["policy_kwargs"] = _net(kw.get("policy_kwargs"))
        kw["critic_kwargs"] = _net(kw.get("critic_kwargs", kw["policy_kwargs"]))
        for key in ("gamma", "critic_learning_rate", "critic_tau", "td_lambda"):
            if key in kw:
                kw[key] = float(kw[key])
        return cls(**kw)

    def lr_schedule(self) -> Callable[[float], float]:
        """The actor's learning rate as a function of the remaining progress (1 to 0)."""
        if isinstance(self.learning_rate, Mapping):
            return make_schedule(self.learning_rate)
        return make_schedule({"schedule": "constant", "value": float(self.learning_rate)})
