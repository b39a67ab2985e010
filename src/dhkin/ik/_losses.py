"""Loss terms of :func:`dhkin.ik.gradient`: scalar terms and residual terms.

A *loss term* is any callable ``term(q, T) -> (...)`` of the joints q (..., n) and their tool
poses ``T = robot.fk(q)`` (..., 4, 4), one value per problem; the value of problem ``b`` may
depend only on ``q[b]`` (and ``T[b]``). A *residual term* (:class:`ResidualTerm`, made with
:func:`residual_loss`) is also such a callable, whose value is ``Σ rᵢ²`` of residual rows
``r(q, T) -> (..., k)``; :func:`dhkin.ik.gradient` uses its rows directly in the Gauss-Newton
model, which is better conditioned than the single row ``√loss`` of a scalar term. The
built-in terms (``pose``, ``position``, ``joint_limits``, ``seed_distance``) are residual
terms.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import TYPE_CHECKING

import torch

from .._checks import as_float_tensor, check_last_dims
from ..errors import InputShapeError, InputValueError
from ..rotation import matrix_to_rotvec

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = [
    "LossTerm",
    "ResidualTerm",
    "joint_limits_loss",
    "losses",
    "pose_loss",
    "position_loss",
    "residual_loss",
    "seed_distance_loss",
]

LossTerm = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
"""A loss term ``term(q, T) -> (...)``: joints (..., n) and tool poses (..., 4, 4) to one value
per problem."""

Residual = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
"""Residual rows ``r(q, T) -> (..., k)`` of one problem each."""


class ResidualTerm:
    """A loss term given by residual rows: ``loss = Σᵢ rᵢ(q, T)²``.

    Calling it gives that loss, (...), so it is a :data:`LossTerm` too; :meth:`rows` gives the
    rows, (..., k), which :func:`dhkin.ik.gradient` stacks under the pose error.

    Args:
        rows: The residual ``r(q, T) -> (..., k)``.
    """

    __slots__ = ("_rows",)

    def __init__(self, rows: Residual) -> None:
        if not callable(rows):
            raise InputValueError("rows: expected a callable (q, T) -> (..., k)")
        self._rows = rows

    def rows(self, q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        """Residual rows, (..., k), of joints q (..., n) and tool poses T (..., 4, 4)."""
        return self._rows(q, T)

    def __call__(self, q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        r = self._rows(q, T)
        return (r * r).sum(dim=-1)


def residual_loss(rows: Residual, *, weight: float = 1.0) -> ResidualTerm:
    """A loss term from residual rows: ``weight · Σᵢ rᵢ(q, T)²``.

    Args:
        rows: Residual ``r(q, T) -> (..., k)``, e.g. one penetration depth per link point.
        weight: Non-negative weight of the loss (the rows are scaled by ``√weight``).

    Returns:
        A :class:`ResidualTerm`.
    """
    if not weight >= 0.0:
        raise InputValueError(f"weight: expected >= 0, got {weight}")
    if weight == 1.0:
        return ResidualTerm(rows)
    s = weight**0.5

    def scaled(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return s * rows(q, T)

    return ResidualTerm(scaled)


def _weights(weights: object, k: int, like: torch.Tensor) -> torch.Tensor:
    if weights is None:
        return torch.ones(k, dtype=like.dtype, device=like.device)
    w = as_float_tensor(weights, "weights", like=like).to(like)
    if w.shape != (k,):
        raise InputShapeError(f"weights: expected shape ({k},), got {tuple(w.shape)}")
    if bool((w < 0).any()):
        raise InputValueError("weights: expected non-negative values")
    return w


def pose_loss(T_goal: torch.Tensor, *, weights: torch.Tensor | None = None) -> ResidualTerm:
    """Squared pose error to ``T_goal``: ``Σ wᵢ eᵢ²`` with ``e = (p_goal − p, log(R_goal Rᵀ))``.

    The rotation part is the world-frame rotation vector (rad), whose gradient is finite at
    0 and π (:func:`dhkin.matrix_to_rotvec`), so the loss pulls from any orientation.

    Args:
        T_goal: Goal tool poses, (..., 4, 4), broadcast against the batch of q.
        weights: (6,) weights on ``(v, w)``; ones by default.

    Returns:
        The residual term with rows ``√w · e`` (..., 6); its loss is in m² (position) plus
        rad² (rotation).
    """
    Tg = as_float_tensor(T_goal, "T_goal")
    check_last_dims(Tg, "T_goal", (4, 4), "homogeneous transform")
    sw = _weights(weights, 6, Tg).sqrt()

    def rows(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        ep = Tg[..., :3, 3].to(T) - T[..., :3, 3]
        Rg = Tg[..., :3, :3].to(T)
        er = matrix_to_rotvec(Rg @ T[..., :3, :3].transpose(-1, -2), check=False)
        ep, er = torch.broadcast_tensors(ep, er)
        return sw.to(T) * torch.cat((ep, er), dim=-1)

    return ResidualTerm(rows)


def position_loss(p_goal: torch.Tensor, *, weights: torch.Tensor | None = None) -> ResidualTerm:
    """Squared position error to ``p_goal``: ``Σ wᵢ (p_goal − p)ᵢ²``.

    Args:
        p_goal: Goal tool positions, (..., 3) m.
        weights: (3,) weights on the position axes; ones by default.

    Returns:
        The residual term with rows ``√w · (p_goal − p)`` (..., 3); its loss is in m².
    """
    pg = as_float_tensor(p_goal, "position")
    check_last_dims(pg, "position", (3,), "positions")
    sw = _weights(weights, 3, pg).sqrt()

    def rows(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return sw.to(T) * (pg.to(T) - T[..., :3, 3])

    return ResidualTerm(rows)


def joint_limits_loss(robot: DHRobot, *, margin: float = 0.05) -> ResidualTerm:
    """Barrier that keeps q ``margin`` away from the joint limits.

    ``Σ (max(0, lo + margin − q) / margin)² + (max(0, q − hi + margin) / margin)²`` over the
    limited joints: zero inside the box shrunk by ``margin``, 1 at a limit (continuous joints
    cost nothing).

    Args:
        robot: The robot whose limits apply.
        margin: Width of the band inside each limit where the barrier rises, rad or m (> 0).

    Returns:
        The residual term with rows (..., 2n), below then above (dimensionless).
    """
    if not margin > 0:
        raise InputValueError(f"margin: expected > 0, got {margin}")
    lim = robot.qlim
    finite = torch.isfinite(lim)
    lo_all = torch.where(finite[:, 0], lim[:, 0], torch.zeros_like(lim[:, 0]))
    hi_all = torch.where(finite[:, 1], lim[:, 1], torch.zeros_like(lim[:, 1]))

    def rows(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        lo, hi = lo_all.to(q), hi_all.to(q)
        below = torch.relu(lo + margin - q) * finite[:, 0].to(q.device)
        above = torch.relu(q - hi + margin) * finite[:, 1].to(q.device)
        return torch.cat((below, above), dim=-1) / margin

    return ResidualTerm(rows)


def seed_distance_loss(q_seed: torch.Tensor) -> ResidualTerm:
    """Squared distance of q to a seed, ``‖q − q_seed‖²`` (rad² or m²).

    Args:
        q_seed: Seed joint values, (..., n), broadcast against q.

    Returns:
        The residual term with rows ``q − q_seed`` (..., n).
    """
    qs = as_float_tensor(q_seed, "q_seed")

    def rows(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return q - qs.to(q)

    return ResidualTerm(rows)


losses = SimpleNamespace(
    pose=pose_loss,
    position=position_loss,
    joint_limits=joint_limits_loss,
    seed_distance=seed_distance_loss,
    residual=residual_loss,
)
"""The built-in loss terms: ``losses.pose``, ``losses.position``, ``losses.joint_limits``,
``losses.seed_distance``, and ``losses.residual`` to make a residual term of any rows (the
functions ``*_loss`` of this module)."""
