"""Gradient-based IK: minimise a differentiable loss of FK over q with torch optimisers.

:func:`gradient` optimises a batch of joint vectors ``q`` (..., n) at once. The loss is a sum
of terms, each a callable ``term(q, T) -> (...)`` of the joints and their tool poses
``T = robot.fk(q)`` (..., 4, 4), one value per problem:

- the goal term, built from ``T_goal`` or ``position`` (:func:`losses.pose`,
  :func:`losses.position`);
- a joint-limit barrier (:func:`losses.joint_limits`), and a hard projection into the limits
  after every step, so the returned ``q`` is always inside them;
- a pull towards the seed (:func:`losses.seed_distance`);
- any user terms, such as an obstacle penalty (see ``docs/ik.md``).

With Adam the problems of the batch stay independent (the optimiser is elementwise, and the
gradient of the summed loss with respect to one problem's ``q`` is that problem's gradient).
L-BFGS treats the batch as one problem (one line search), so use it on small batches.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import TYPE_CHECKING, Literal

import torch

from .._checks import as_float_tensor, check_float_dtype, check_last_dims
from ..errors import InputShapeError, InputValueError
from ..rotation import matrix_to_rotvec
from ._errors import reported_errors
from ._result import IKResult

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = [
    "LossTerm",
    "gradient",
    "joint_limits_loss",
    "losses",
    "pose_loss",
    "position_loss",
    "seed_distance_loss",
]

LossTerm = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
"""A loss term ``term(q, T) -> (...)``: joints (..., n) and tool poses (..., 4, 4) to one value
per problem."""

Optimizer = Literal["adam", "lbfgs"]

_TINY = 1e-30  # inside the square root of the objective


# ------------------------------------------------------------------------------ loss terms
def _weights(weights: object, k: int, like: torch.Tensor) -> torch.Tensor:
    if weights is None:
        return torch.ones(k, dtype=like.dtype, device=like.device)
    w = as_float_tensor(weights, "weights", like=like).to(like)
    if w.shape != (k,):
        raise InputShapeError(f"weights: expected shape ({k},), got {tuple(w.shape)}")
    if bool((w < 0).any()):
        raise InputValueError("weights: expected non-negative values")
    return w


def pose_loss(T_goal: torch.Tensor, *, weights: torch.Tensor | None = None) -> LossTerm:
    """Squared pose error to ``T_goal``: ``Σ wᵢ eᵢ²`` with ``e = (p_goal − p, log(R_goal Rᵀ))``.

    The rotation part is the world-frame rotation vector (rad), whose gradient is finite at
    0 and π (:func:`dhkin.matrix_to_rotvec`), so the loss pulls from any orientation.

    Args:
        T_goal: Goal tool poses, (..., 4, 4), broadcast against the batch of q.
        weights: (6,) weights on ``(v, w)``; ones by default.

    Returns:
        The term ``(q, T) -> (...)`` in m² (position) plus rad² (rotation).
    """
    Tg = as_float_tensor(T_goal, "T_goal")
    check_last_dims(Tg, "T_goal", (4, 4), "homogeneous transform")
    w = _weights(weights, 6, Tg)

    def term(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        ep = Tg[..., :3, 3].to(T) - T[..., :3, 3]
        Rg = Tg[..., :3, :3].to(T)
        er = matrix_to_rotvec(Rg @ T[..., :3, :3].transpose(-1, -2), check=False)
        wt = w.to(T)
        return (wt[:3] * ep * ep).sum(dim=-1) + (wt[3:] * er * er).sum(dim=-1)

    return term


def position_loss(p_goal: torch.Tensor, *, weights: torch.Tensor | None = None) -> LossTerm:
    """Squared position error to ``p_goal``: ``Σ wᵢ (p_goal − p)ᵢ²``.

    Args:
        p_goal: Goal tool positions, (..., 3) m.
        weights: (3,) weights on the position axes; ones by default.

    Returns:
        The term ``(q, T) -> (...)`` in m².
    """
    pg = as_float_tensor(p_goal, "position")
    check_last_dims(pg, "position", (3,), "positions")
    w = _weights(weights, 3, pg)

    def term(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        ep = pg.to(T) - T[..., :3, 3]
        return (w.to(T) * ep * ep).sum(dim=-1)

    return term


def joint_limits_loss(robot: DHRobot, *, margin: float = 0.05) -> LossTerm:
    """Barrier that keeps q ``margin`` away from the joint limits.

    ``Σ (max(0, lo + margin − q) / margin)² + (max(0, q − hi + margin) / margin)²`` over the
    limited joints: zero inside the box shrunk by ``margin``, 1 at a limit (continuous joints
    cost nothing).

    Args:
        robot: The robot whose limits apply.
        margin: Width of the band inside each limit where the barrier rises, rad or m (> 0).

    Returns:
        The term ``(q, T) -> (...)`` (dimensionless).
    """
    if not margin > 0:
        raise InputValueError(f"margin: expected > 0, got {margin}")
    lim = robot.qlim
    finite = torch.isfinite(lim)
    lo_all = torch.where(finite[:, 0], lim[:, 0], torch.zeros_like(lim[:, 0]))
    hi_all = torch.where(finite[:, 1], lim[:, 1], torch.zeros_like(lim[:, 1]))

    def term(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        lo, hi = lo_all.to(q), hi_all.to(q)
        below = torch.relu(lo + margin - q) * finite[:, 0].to(q.device)
        above = torch.relu(q - hi + margin) * finite[:, 1].to(q.device)
        return ((below * below + above * above) / (margin * margin)).sum(dim=-1)

    return term


def seed_distance_loss(q_seed: torch.Tensor) -> LossTerm:
    """Squared distance of q to a seed, ``‖q − q_seed‖²`` (rad² or m²).

    Args:
        q_seed: Seed joint values, (..., n), broadcast against q.

    Returns:
        The term ``(q, T) -> (...)``.
    """
    qs = as_float_tensor(q_seed, "q_seed")

    def term(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        d = q - qs.to(q)
        return (d * d).sum(dim=-1)

    return term


losses = SimpleNamespace(
    pose=pose_loss,
    position=position_loss,
    joint_limits=joint_limits_loss,
    seed_distance=seed_distance_loss,
)
"""The built-in loss terms: ``losses.pose``, ``losses.position``, ``losses.joint_limits`` and
``losses.seed_distance`` (the functions ``*_loss`` of this module)."""


# ---------------------------------------------------------------------------------- solver
def _project(q: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor, cont: torch.Tensor) -> None:
    """In place: clamp limited joints into the box, wrap continuous joints into (−π, π]."""
    clamped = torch.minimum(torch.maximum(q, lo), hi)
    if bool(cont.any()):
        w = q - 2.0 * math.pi * torch.floor((q + math.pi) / (2.0 * math.pi))
        w = torch.where(w <= -math.pi, w + 2.0 * math.pi, w)
        clamped = torch.where(cont, w, clamped)
    q.copy_(clamped)


def _terms(loss: LossTerm | Sequence[LossTerm] | None) -> list[LossTerm]:
    if loss is None:
        return []
    if callable(loss):
        return [loss]
    terms = list(loss)
    for i, t in enumerate(terms):
        if not callable(t):
            raise InputValueError(f"loss[{i}]: expected a callable (q, T) -> (...)")
    return terms


def gradient(
    robot: DHRobot,
    T_goal: torch.Tensor | None = None,
    *,
    position: torch.Tensor | None = None,
    loss: LossTerm | Sequence[LossTerm] | None = None,
    q0: torch.Tensor | None = None,
    steps: int = 200,
    lr: float | None = None,
    optimizer: Optimizer = "adam",
    lr_decay: float = 1e-2,
    weights: torch.Tensor | None = None,
    limit_weight: float = 0.0,
    limit_margin: float = 0.05,
    seed_weight: float = 0.0,
    pos_tol: float = 1e-4,
    rot_tol: float = 1e-3,
    stop_when_solved: bool | None = None,
    generator: torch.Generator | None = None,
    dtype: torch.dtype | None = None,
) -> IKResult:
    """IK by gradient descent on a differentiable loss of FK, batched.

    The loss per problem is ``goal + limit_weight · barrier + seed_weight · ‖q − q_seed‖² +
    Σ loss(q, T)``; the optimiser minimises the sum over problems of its square root (the same
    minimiser per problem, with gradients that stay finite-sized near it). After every step q
    is projected into the joint limits. The
    returned q of a problem is its lowest-loss iterate among those within tolerance of the
    goal (or, if none is, its lowest-loss iterate).

    Args:
        robot: The robot (tensor D-H parameters allowed; they are not optimised here).
        T_goal: Goal tool poses, (..., 4, 4).
        position: Instead of ``T_goal``, goal tool positions, (..., 3) m.
        loss: Extra term(s) ``(q, T) -> (...)``, e.g. an obstacle penalty; with no goal, the
            loss is only these (and ``success`` is False: there is no pose to reach).
        q0: Seeds, (..., n); default uniform random inside the limits from ``generator``.
        steps: Optimiser steps at most.
        lr: Learning rate (default 0.05 rad for Adam, 1 for L-BFGS).
        optimizer: ``"adam"`` or ``"lbfgs"``.
        lr_decay: Adam's learning rate decays exponentially to ``lr · lr_decay`` at the last
            step (Adam moves each joint by about lr per step, so a fixed rate never settles).
        weights: Goal weights, (6,) on ``(v, w)`` for poses or (3,) for positions.
        limit_weight: Weight of :func:`losses.joint_limits` (default 0: the projection alone
            keeps q inside the limits; a barrier also pushes it away from them, which biases
            solutions that lie near a limit).
        limit_margin: Its margin, rad or m.
        seed_weight: Weight of :func:`losses.seed_distance` to the seed.
        pos_tol: Position tolerance, m.
        rot_tol: Rotation tolerance, rad (ignored for position targets).
        stop_when_solved: Stop once every problem is within tolerance (default: when there
            are no extra loss terms, which may still improve after the goal is reached).
        generator: Source of the random seeds.
        dtype: Floating dtype when neither the goal nor ``q0`` is a tensor (default float64).

    Returns:
        :class:`~dhkin.ik.IKResult` with the semantics of :func:`dhkin.ik.solve`:
        ``success`` needs both tolerances (position only for position targets) and the limits,
        measured with FK of the returned q; ``iterations`` is the step of that iterate.

    Raises:
        InputValueError: Both ``T_goal`` and ``position``; no goal and no loss; bad options.
    """
    if T_goal is not None and position is not None:
        raise InputValueError("T_goal, position: expected at most one of them")
    terms = _terms(loss)
    if T_goal is None and position is None and not terms:
        raise InputValueError("T_goal, position, loss: expected a goal or a loss")
    if optimizer not in ("adam", "lbfgs"):
        raise InputValueError(f"optimizer: expected 'adam' or 'lbfgs', got {optimizer!r}")
    if steps < 0:
        raise InputValueError(f"steps: expected >= 0, got {steps}")
    n = robot.n
    goal_t: torch.Tensor | None = None
    full = T_goal is not None
    if T_goal is not None:
        goal_t = as_float_tensor(T_goal, "T_goal")
        check_last_dims(goal_t, "T_goal", (4, 4), "homogeneous transform")
        batch = goal_t.shape[:-2]
    elif position is not None:
        goal_t = as_float_tensor(position, "position")
        check_last_dims(goal_t, "position", (3,), "positions")
        batch = goal_t.shape[:-1]
    else:
        batch = torch.Size()
    like = goal_t if goal_t is not None else None
    if q0 is not None:
        q_init = as_float_tensor(q0, "q0", like=like)
        if q_init.dim() == 0 or q_init.shape[-1] != n:
            raise InputShapeError(f"q0: expected shape (..., {n}), got {tuple(q_init.shape)}")
        batch = torch.broadcast_shapes(batch, q_init.shape[:-1])
        fdtype = q_init.dtype if like is None else like.dtype
    else:
        fdtype = like.dtype if like is not None else (dtype or torch.float64)
        check_float_dtype(fdtype, "dtype")
        q_init = None
    device = like.device if like is not None else torch.device("cpu")
    lim = robot.qlim.to(dtype=fdtype, device=device)
    finite = torch.isfinite(lim).all(dim=-1)
    rev = torch.tensor(robot.revolute, device=device)
    cont = ~finite & rev
    lo = torch.where(torch.isfinite(lim[:, 0]), lim[:, 0], torch.full_like(lim[:, 0], -math.inf))
    hi = torch.where(torch.isfinite(lim[:, 1]), lim[:, 1], torch.full_like(lim[:, 1], math.inf))
    if q_init is None:
        slo = torch.where(finite, lim[:, 0], torch.where(rev, -math.pi, -1.0))
        shi = torch.where(finite, lim[:, 1], torch.where(rev, math.pi, 1.0))
        u = torch.rand((*batch, n), generator=generator, dtype=fdtype, device=device)
        q_init = slo + (shi - slo) * u
    q_init = q_init.to(fdtype).expand(*batch, n)

    goal_term: LossTerm | None = None
    if T_goal is not None and goal_t is not None:
        goal_term = pose_loss(goal_t.to(fdtype), weights=weights)
    elif position is not None and goal_t is not None:
        goal_term = position_loss(goal_t.to(fdtype), weights=weights)
    all_terms: list[tuple[float, LossTerm]] = []
    if goal_term is not None:
        all_terms.append((1.0, goal_term))
    if limit_weight > 0.0 and bool(finite.any()):
        all_terms.append((limit_weight, joint_limits_loss(robot, margin=limit_margin)))
    if seed_weight > 0.0:
        all_terms.append((seed_weight, seed_distance_loss(q_init.detach().clone())))
    all_terms += [(1.0, t) for t in terms]
    if stop_when_solved is None:
        stop_when_solved = not terms

    q = q_init.detach().clone().contiguous()
    _project(q, lo, hi, cont)
    q.requires_grad_(True)
    step_lr = lr if lr is not None else (0.05 if optimizer == "adam" else 1.0)
    opt: torch.optim.Optimizer
    if optimizer == "adam":
        opt = torch.optim.Adam([q], lr=step_lr, betas=(0.9, 0.99))
    else:
        opt = torch.optim.LBFGS(
            [q], lr=step_lr, max_iter=1, max_eval=25, line_search_fn="strong_wolfe"
        )
    # Adam's steps are ~lr per joint whatever the gradient: decay lr so that it settles
    gamma = lr_decay ** (1.0 / max(steps, 1)) if optimizer == "adam" else 1.0
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=gamma)

    def total() -> tuple[torch.Tensor, torch.Tensor]:
        T = robot.fk(q)
        per = torch.zeros(batch, dtype=fdtype, device=device)
        for w, term in all_terms:
            per = per + w * term(q, T)
        return per, T

    def closure() -> torch.Tensor:
        # Σ sqrt(loss): the same minimiser per problem, but gradients that do not vanish near
        # it, so that Adam's normalised steps keep moving (with squared errors they shrink
        # with the error while Adam's second moment still remembers the early gradients)
        opt.zero_grad()
        per, _ = total()
        # (for a negative loss the loss itself: the transform stays increasing per problem)
        obj = torch.where(per >= 0.0, per.clamp_min(0.0).add(_TINY).sqrt(), per).sum()
        obj.backward()
        return obj

    best_q = q.detach().clone()
    best_loss = torch.full(batch, math.inf, dtype=fdtype, device=device)
    best_ok = torch.zeros(batch, dtype=torch.bool, device=device)
    best_it = torch.zeros(batch, dtype=torch.long, device=device)
    for it in range(steps + 1):
        # evaluate the current iterate (the step-th evaluation is the last one)
        with torch.no_grad():
            per, T = total()
            ok = _within(T, goal_t, full, pos_tol, rot_tol, batch)
            ok = ok & robot.within_limits(q.detach()) if goal_t is not None else ok
            better = (ok & ~best_ok) | ((ok == best_ok) & (per < best_loss))
            best_q = torch.where(better.unsqueeze(-1), q.detach(), best_q)
            best_loss = torch.where(better, per, best_loss)
            best_it = torch.where(better, torch.full_like(best_it, it), best_it)
            best_ok = best_ok | ok
        if it == steps or (stop_when_solved and goal_t is not None and bool(best_ok.all())):
            break
        opt.step(closure)
        sched.step()
        with torch.no_grad():
            _project(q, lo, hi, cont)

    with torch.no_grad():
        T = robot.fk(best_q)
        if goal_t is None:
            nan = torch.full(batch, math.nan, dtype=fdtype, device=device)
            pos_err, rot_err, success = nan, nan.clone(), torch.zeros_like(best_ok)
        else:
            pg = goal_t[..., :3, 3] if full else goal_t
            Rg = goal_t[..., :3, :3] if full else T[..., :3, :3]
            pos_err, rot_err = reported_errors(T, pg.to(T), Rg.to(T))
            success = pos_err <= pos_tol
            if full:
                success = success & (rot_err <= rot_tol)
            success = success & robot.within_limits(best_q)
    return IKResult(
        q=best_q,
        success=success.expand(batch),
        pos_err=pos_err.expand(batch),
        rot_err=rot_err.expand(batch),
        iterations=best_it,
    )


def _within(
    T: torch.Tensor,
    goal: torch.Tensor | None,
    full: bool,
    pos_tol: float,
    rot_tol: float,
    batch: torch.Size,
) -> torch.Tensor:
    """Whether each pose is within tolerance of its goal, (...); False without a goal."""
    if goal is None:
        return torch.zeros(batch, dtype=torch.bool, device=T.device)
    pg = goal[..., :3, 3] if full else goal
    Rg = goal[..., :3, :3] if full else T[..., :3, :3]
    pos_err, rot_err = reported_errors(T, pg.to(T), Rg.to(T))
    ok = pos_err <= pos_tol
    if full:
        ok = ok & (rot_err <= rot_tol)
    return ok.expand(batch)
