"""Gradient-based IK: minimise a differentiable loss of FK over q, each problem on its own.

:func:`gradient` solves a batch of problems. The loss of a problem is a sum of terms, each a
callable ``term(q, T) -> (...)`` of the joints and their tool poses ``T = robot.fk(q)``
(..., 4, 4), one value per problem (:mod:`dhkin.ik._losses`):

- the goal, ``T_goal`` or ``position`` (the pose error rows, as in :func:`dhkin.ik.solve`);
- a joint-limit barrier (:func:`losses.joint_limits`), and a projection into the limits after
  every step, so the returned ``q`` is always inside them;
- a pull towards the seed (:func:`losses.seed_distance`);
- any user terms, such as an obstacle penalty (see ``docs/ik.md``), scalar or residual
  (:func:`losses.residual`).

The default step rule is a per-problem Levenberg-Marquardt with restarts from a seed table
(:mod:`dhkin.ik._gradient_lm`); ``optimizer="adam"`` is first-order
(:mod:`dhkin.ik._gradient_adam`). Either way the result of a problem does not depend on the
other problems of the batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

import torch

from .._checks import as_float_tensor, check_float_dtype, check_last_dims, check_rigid
from .._deprecation import warn_renamed
from ..errors import InputShapeError, InputValueError
from ..threads import torch_threads
from ._errors import judged, within_tolerance
from ._gradient_adam import adam
from ._gradient_lm import TABLE, LMProblem, SeedTable, lm
from ._losses import (
    LossTerm,
    joint_limits_loss,
    pose_loss,
    position_loss,
    seed_distance_loss,
)
from ._result import IKResult
from ._solve import _Box

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["gradient"]

Optimizer = Literal["lm", "adam", "lbfgs"]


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
    optimizer: Optimizer = "lm",
    lr: float | None = None,
    lr_decay: float = 1e-2,
    weights: torch.Tensor | None = None,
    limit_weight: float = 0.0,
    limit_margin: float = 0.05,
    seed_weight: float = 0.0,
    pos_tol: float = 1e-4,
    rot_tol: float = 1e-3,
    restart_after: int | None = None,
    damping: float = 0.01,
    min_damping: float | None = None,
    stop_when_solved: bool | None = None,
    generator: torch.Generator | None = None,
    dtype: torch.dtype | None = None,
    threads: int | None = 1,
    check: bool = True,
) -> IKResult:
    """IK by minimising a differentiable loss of FK, every problem of the batch on its own.

    The loss of a problem is ``goal + limit_weight · barrier + seed_weight · ‖q − q_ref‖² +
    Σ loss(q, T)``, where ``goal`` is the squared weighted pose error (``‖p_goal − p‖²`` plus
    ``‖log(R_goal Rᵀ)‖²``) and ``q_ref`` is ``q0`` (or the first seed).

    With ``optimizer="lm"`` (default) each problem runs a Levenberg-Marquardt iteration on the
    residual rows of its loss: the pose error rows with the analytic Jacobian, the rows of
    residual terms (:func:`losses.residual`, and the built-in terms) and ``√L`` for a scalar
    term ``L`` (Jacobians by autograd), a step accepted only where it lowers the loss. Its
    seeds are ``q0`` (if given), then the entries of a table of 2,048 random configurations
    (drawn from ``generator``) nearest in pose to the target; a seed that stalls or exceeds
    ``restart_after`` iterations is replaced by the next one. A problem stops at the first
    iterate within tolerance when there are no extra terms; with extra terms, at the first
    iterate within tolerance where every extra term is ≤ 0 (an obstacle penalty that is off),
    or else when an attempt converges after reaching the pose. With ``optimizer="adam"``,
    Adam runs from the first seed on ``Σ √loss`` with a decaying rate, without restarts.
    ``optimizer="lbfgs"`` is deprecated: it coupled the problems of a batch through one line
    search, and now runs ``"lm"`` with a :class:`DeprecationWarning`.

    The returned q of a problem is its lowest-loss iterate among those within tolerance of the
    goal (or, if none is, its lowest-loss iterate). The result of a problem does not depend on
    the other problems of the batch (nor, for ``"lm"``, on its position in it).

    Args:
        robot: The robot, with D-H parameters that are not batched (tensors that require
            grad are allowed; they are not optimised here).
        T_goal: Goal tool poses, (..., 4, 4), rigid transforms.
        position: Instead of ``T_goal``, goal tool positions, (..., 3) m.
        loss: Extra term(s) ``(q, T) -> (...)``, e.g. an obstacle penalty; with no goal, the
            loss is only these (and ``success`` is False: there is no pose to reach). Each
            term sees the whole batch, q (..., n) and T (..., 4, 4); the value of a problem
            must depend only on that problem's q.
        q0: First seeds, (..., n), broadcast against the goals.
        steps: Iterations (``"lm"``) or optimiser steps (``"adam"``) at most per problem.
        optimizer: ``"lm"`` or ``"adam"`` (``"lbfgs"``: deprecated alias of ``"lm"``).
        lr: Adam's learning rate (default 0.05 rad).
        lr_decay: Adam's learning rate decays exponentially to ``lr · lr_decay`` at the last
            step.
        weights: Goal weights, (6,) on ``(v, w)`` for poses or (3,) for positions.
        limit_weight: Weight of :func:`losses.joint_limits` (default 0: the projection alone
            keeps q inside the limits; a barrier also pushes it away from them).
        limit_margin: Its margin, rad or m.
        seed_weight: Weight of :func:`losses.seed_distance` to ``q_ref``.
        pos_tol: Position tolerance, m.
        rot_tol: Rotation tolerance, rad (ignored for position targets).
        restart_after: ``"lm"``: iterations of one seed at most (default 12 for pose and 16
            for position targets without extra terms, 50 with them).
        damping: ``"lm"``: smallest ``μ`` of the damping ``λ = μ (F / 2 + λ₀)``.
        min_damping: ``"lm"``: ``λ₀`` (default 1e-6 in float64, 1e-4 in float32).
        stop_when_solved: ``"adam"``: freeze a problem once it is within tolerance (default:
            when there are no extra loss terms, which may still improve after that).
        generator: Source of the seed table (``"lm"``) or the first seeds; the result is
            reproducible with it.
        dtype: Floating dtype when neither the goal nor ``q0`` is a tensor (default float64).
        threads: Intra-op threads of torch during the solve (restored afterwards); None keeps
            the current setting. The default 1 is fastest for the small kernels of a batch of
            IK problems (as in :func:`dhkin.ik.solve`).
        check: Check the goal (finite, and a rigid transform: a rotation block orthonormal
            with det +1 and the last row [0, 0, 0, 1], to :func:`dhkin._checks.rigid_tolerance`
            per entry: 1e-6 in float64, 1e-4 in float32).

    Returns:
        :class:`~dhkin.ik.IKResult` with the semantics of :func:`dhkin.ik.solve`:
        ``success`` needs both tolerances (position only for position targets) and the limits,
        measured with FK of the returned q; ``iterations`` is the iteration of that iterate.

    Raises:
        InputValueError: Both ``T_goal`` and ``position``; no goal and no loss; a goal that is
            not a rigid transform; bad options; a robot with batched parameters.
        InputShapeError: Bad shapes of the goal, ``q0`` or ``weights``.
    """
    if T_goal is not None and position is not None:
        raise InputValueError("T_goal, position: expected at most one of them")
    terms = _terms(loss)
    if T_goal is None and position is None and not terms:
        raise InputValueError("T_goal, position, loss: expected a goal or a loss")
    if optimizer == "lbfgs":
        warn_renamed(
            "dhkin.ik.gradient",
            "optimizer='lbfgs' (one line search over the whole batch)",
            "optimizer='lm', which it now runs (per-problem Levenberg-Marquardt)",
        )
        optimizer = "lm"
    if optimizer not in ("lm", "adam"):
        raise InputValueError(f"optimizer: expected 'lm' or 'adam', got {optimizer!r}")
    if steps < 0:
        raise InputValueError(f"steps: expected >= 0, got {steps}")
    if restart_after is not None and restart_after < 1:
        raise InputValueError(f"restart_after: expected >= 1, got {restart_after}")
    if not damping > 0.0:
        raise InputValueError(f"damping: expected > 0, got {damping}")
    if robot._chain.param_batch_shape() != torch.Size():
        raise InputValueError("robot: expected D-H parameters without batch dimensions")
    n = robot.n
    goal_t: torch.Tensor | None = None
    full = T_goal is not None
    if T_goal is not None:
        goal_t = as_float_tensor(T_goal, "T_goal", check=check)
        check_last_dims(goal_t, "T_goal", (4, 4), "homogeneous transform")
        if check:
            check_rigid(goal_t, "T_goal")
        batch = goal_t.shape[:-2]
    elif position is not None:
        goal_t = as_float_tensor(position, "position", check=check)
        check_last_dims(goal_t, "position", (3,), "positions")
        batch = goal_t.shape[:-1]
    else:
        batch = torch.Size()
    if q0 is not None:
        q_in = as_float_tensor(q0, "q0", like=goal_t, check=check)
        if q_in.dim() == 0 or q_in.shape[-1] != n:
            raise InputShapeError(f"q0: expected shape (..., {n}), got {tuple(q_in.shape)}")
        batch = torch.broadcast_shapes(batch, q_in.shape[:-1])
        fdtype = q_in.dtype if goal_t is None else goal_t.dtype
    else:
        fdtype = goal_t.dtype if goal_t is not None else (dtype or torch.float64)
        check_float_dtype(fdtype, "dtype")
        q_in = None
    device = goal_t.device if goal_t is not None else torch.device("cpu")
    with torch_threads(threads):
        return _run(
            robot,
            goal_t,
            full,
            batch,
            q_in,
            fdtype,
            device,
            terms,
            steps,
            optimizer,
            lr,
            lr_decay,
            weights,
            limit_weight,
            limit_margin,
            seed_weight,
            pos_tol,
            rot_tol,
            restart_after,
            damping,
            min_damping,
            stop_when_solved,
            generator,
        )


def _run(
    robot: DHRobot,
    goal_t: torch.Tensor | None,
    full: bool,
    batch: torch.Size,
    q_in: torch.Tensor | None,
    fdtype: torch.dtype,
    device: torch.device,
    terms: list[LossTerm],
    steps: int,
    optimizer: str,
    lr: float | None,
    lr_decay: float,
    weights: torch.Tensor | None,
    limit_weight: float,
    limit_margin: float,
    seed_weight: float,
    pos_tol: float,
    rot_tol: float,
    restart_after: int | None,
    damping: float,
    min_damping: float | None,
    stop_when_solved: bool | None,
    generator: torch.Generator | None,
) -> IKResult:
    """The body of :func:`gradient` after the input checks."""
    n = robot.n
    M = math.prod(batch)
    box = _Box.of(robot, fdtype, device)

    with torch.no_grad():
        goal_cols: torch.Tensor | None = None  # (3 or 12, M)
        if goal_t is not None:
            g = goal_t.to(fdtype)
            if full:
                p = g[..., :3, 3].expand(*batch, 3).reshape(M, 3).t()
                R = g[..., :3, :3].expand(*batch, 3, 3).reshape(M, 9).t()
                goal_cols = torch.cat((p, R)).contiguous()
            else:
                goal_cols = g.expand(*batch, 3).reshape(M, 3).t().contiguous()
        q0_rows = None
        if q_in is not None:
            q0_rows = box.project(q_in.to(fdtype).expand(*batch, n).reshape(M, n).t()).t()
        table = SeedTable(robot, box, TABLE, full, generator)
        if q0_rows is not None:
            q_ref = q0_rows
        elif goal_cols is not None:
            q_ref = table.q[table.nearest(goal_cols, 1)[:, 0]]
        else:
            q_ref = table.q[:1].expand(M, n)

    extra: list[tuple[float, LossTerm]] = []
    if limit_weight > 0.0 and bool(torch.isfinite(robot.qlim).any()):
        extra.append((limit_weight, joint_limits_loss(robot, margin=limit_margin)))
    if seed_weight > 0.0:
        extra.append((seed_weight, seed_distance_loss(q_ref.reshape(*batch, n).clone())))
    extra += [(1.0, t) for t in terms]

    if optimizer == "lm":
        sw = None
        if weights is not None and goal_t is not None:
            sw = _goal_weights(weights, 6 if full else 3, goal_t).to(fdtype).sqrt()[:, None]
        if restart_after is None:
            restart_after = 50 if extra else (12 if full else 16)
        if min_damping is None:
            min_damping = 1e-6 if fdtype == torch.float64 else 1e-4
        prob = LMProblem(
            robot=robot,
            batch=batch,
            goal=goal_cols,
            sw=sw,
            terms=extra,
            q0=q0_rows,
            box=box,
            table=table,
            pos_tol=pos_tol,
            rot_tol=rot_tol,
            damping=damping,
            min_damping=min_damping,
            restart_after=restart_after,
        )
        with torch.no_grad():
            best_q, best_it = lm(prob, steps)
    else:
        goal_term: LossTerm | None = None
        if goal_t is not None:
            gt = goal_t.to(fdtype)
            goal_term = (
                pose_loss(gt, weights=weights) if full else position_loss(gt, weights=weights)
            )
        all_terms = ([(1.0, goal_term)] if goal_term is not None else []) + extra
        if stop_when_solved is None:
            stop_when_solved = not terms

        def within(T: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
            if goal_cols is None:
                return torch.zeros(M, dtype=torch.bool, device=device)
            ok = _errors_ok(T, goal_cols, full, pos_tol, rot_tol)
            return ok & robot.within_limits(q)

        best_q, best_it = adam(
            robot,
            batch,
            q_ref.contiguous(),
            all_terms,
            within,
            box,
            steps,
            lr if lr is not None else 0.05,
            lr_decay,
            bool(stop_when_solved),
        )

    with torch.no_grad():
        T = robot.fk(best_q, check=False)
        if goal_cols is None:
            nan = torch.full((M,), math.nan, dtype=fdtype, device=device)
            pos_err, rot_err = nan, nan.clone()
            success = torch.zeros(M, dtype=torch.bool, device=device)
        else:
            Rg = goal_cols[3:].t().reshape(M, 3, 3) if full else None
            return judged(
                robot, best_q, T, goal_cols[:3].t(), Rg,
                pos_tol=pos_tol, rot_tol=rot_tol, iterations=best_it, batch=batch,
            )  # fmt: skip
    return IKResult(
        q=best_q.reshape(*batch, n),
        success=success.reshape(batch),
        pos_err=pos_err.reshape(batch),
        rot_err=rot_err.reshape(batch),
        iterations=best_it.reshape(batch),
    )


def _goal_weights(weights: object, k: int, like: torch.Tensor) -> torch.Tensor:
    """Goal weights (k,), non-negative and not all zero."""
    w = as_float_tensor(weights, "weights", like=like).to(like)
    if w.shape != (k,):
        raise InputShapeError(f"weights: expected shape ({k},), got {tuple(w.shape)}")
    if bool((w < 0).any()) or not bool((w > 0).any()):
        raise InputValueError("weights: expected non-negative values, not all zero")
    return w


def _errors_ok(
    T: torch.Tensor, goal: torch.Tensor, full: bool, pos_tol: float, rot_tol: float
) -> torch.Tensor:
    """Whether poses T (M, 4, 4) are within tolerance of goal columns (3 or 12, M), (M,)."""
    M = goal.shape[1]
    Rg = goal[3:].t().reshape(M, 3, 3).to(T) if full else None
    return within_tolerance(T, goal[:3].t().to(T), Rg, pos_tol=pos_tol, rot_tol=rot_tol)[0]
