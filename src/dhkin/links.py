"""Denavit-Hartenberg links: the four parameters of one row of a D-H table.

This is the one place that defines the parameters. For link ``i`` in the **standard** convention
(eq. 7.24 of the seed course), frame ``i`` is placed on the axis of joint ``i + 1`` and

``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, where

- ``theta_i`` (joint angle, rad): the rotation about ``z_{i-1}`` that takes ``x_{i-1}`` to ``x_i``;
- ``d_i`` (link offset, m): the distance along ``z_{i-1}`` from origin ``i - 1`` to the common
  normal;
- ``a_i`` (link length, m): the length of the common normal, along ``x_i``, from ``z_{i-1}`` to
  ``z_i``;
- ``alpha_i`` (link twist, rad): the rotation about ``x_i`` that takes ``z_{i-1}`` to ``z_i``.

In the **modified** convention (Craig), frame ``i`` sits on the axis of joint ``i`` and
``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``; link ``i`` of a modified table stores
``a_{i-1}`` and ``alpha_{i-1}`` in its ``a`` and ``alpha`` fields, as Robotics Toolbox's
``RevoluteMDH`` does.

The joint variable ``q_i`` is added to ``theta`` for a :class:`Revolute` joint and to ``d`` for a
:class:`Prismatic` joint, together with the constant ``offset``: a revolute joint uses
``theta + offset + q``, a prismatic joint ``d + offset + q``.

Parameters are Python floats or tensors (scalar or batched, ``requires_grad`` allowed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch

from ._checks import FLOAT_DTYPES, dtype_message
from .errors import RobotTableError

__all__ = ["Link", "Param", "Prismatic", "Revolute"]

Param = float | torch.Tensor
"""A D-H parameter: a float, or a tensor of any batch shape."""


def _check_param(value: object, name: str) -> Param:
    if isinstance(value, torch.Tensor):
        if value.dtype not in FLOAT_DTYPES:  # the dtype rule of dhkin._checks
            raise RobotTableError(dtype_message(name, value.dtype))
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotTableError(f"{name}: expected a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise RobotTableError(f"{name}: expected a finite number, got {value!r}")
    return float(value)


def _check_limit(value: object, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotTableError(f"{name}: expected a positive number or null, got {value!r}")
    if not float(value) > 0.0:
        raise RobotTableError(f"{name}: expected a positive number or null, got {value!r}")
    return float(value)


@dataclass(frozen=True, eq=False)
class Link:
    """One row of a D-H table. Use :class:`Revolute` or :class:`Prismatic`.

    Attributes:
        theta: Joint angle (rad); a revolute joint adds ``offset + q`` to it.
        d: Link offset (m); a prismatic joint adds ``offset + q`` to it.
        a: Link length (m); ``a_{i-1}`` in a modified table.
        alpha: Link twist (rad); ``alpha_{i-1}`` in a modified table.
        offset: Constant added to the joint variable (rad or m).
        qlim: ``(lower, upper)`` limits of ``q`` (rad or m), or ``None`` for a continuous joint.
        qdlim: Velocity limit ``|qd|`` (rad/s or m/s), or ``None``.
        qddlim: Acceleration limit ``|qdd|`` (rad/s² or m/s²), or ``None``.
        radius: Collision radius of the link's capsule (m).
        name: Joint name, or ``None`` for the default ``q<i>``.
    """

    theta: Param = 0.0
    d: Param = 0.0
    a: Param = 0.0
    alpha: Param = 0.0
    offset: Param = 0.0
    qlim: tuple[float, float] | None = None
    qdlim: float | None = None
    qddlim: float | None = None
    radius: float = 0.0
    name: str | None = None
    revolute: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        for f in ("theta", "d", "a", "alpha", "offset"):
            object.__setattr__(self, f, _check_param(getattr(self, f), f))
        if self.qlim is not None:
            try:
                lo, hi = (float(v) for v in self.qlim)
            except (TypeError, ValueError) as exc:
                raise RobotTableError(
                    f"qlim: expected a pair (lower, upper) or None, got {self.qlim!r}"
                ) from exc
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise RobotTableError(f"qlim: expected finite lower < upper, got {self.qlim!r}")
            object.__setattr__(self, "qlim", (lo, hi))
        object.__setattr__(self, "qdlim", _check_limit(self.qdlim, "qdlim"))
        object.__setattr__(self, "qddlim", _check_limit(self.qddlim, "qddlim"))
        r = self.radius
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not float(r) >= 0.0:
            raise RobotTableError(f"radius: expected a number >= 0, got {r!r}")
        object.__setattr__(self, "radius", float(r))

    @property
    def prismatic(self) -> bool:
        """Whether the joint is prismatic."""
        return not self.revolute

    @property
    def continuous(self) -> bool:
        """Whether the joint has no position limits."""
        return self.qlim is None


@dataclass(frozen=True, eq=False)
class Revolute(Link):
    """A revolute joint: ``q`` is added to ``theta`` (rad)."""

    revolute: bool = field(default=True, init=False)


@dataclass(frozen=True, eq=False)
class Prismatic(Link):
    """A prismatic joint: ``q`` is added to ``d`` (m)."""

    revolute: bool = field(default=False, init=False)
