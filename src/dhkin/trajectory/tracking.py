"""From a Cartesian trajectory to joint space: per-point IK, or resolved-rate tracking.

- :func:`ik_path` solves IK at every sample. Numerically (:func:`dhkin.ik.solve`), one batched
  solve of all samples first finds the reachable ones; those are then solved in order, each
  warm-started from the last reached one, which keeps the arm on one IK branch, and the rest
  get one more batched short local attempt (their best effort near the path), so an
  unreachable sample costs no sequential solve. In closed form (:func:`dhkin.ik.analytic`), the
  branch index of the first point is kept along the path.
- Either way, each revolute joint takes, of the 2π-equivalents of its value inside the limits,
  the one nearest the previous sample, so a wrist passing ±π goes on where its limits allow.
- :func:`resolved_rate_path` integrates ``q̇ = J⁺ (v_d + K e)`` (damped least squares) from a
  start configuration: the Jacobian alternative to per-point IK. (:func:`dhkin.resolved_rate`
  is one such rate step; ``dhkin.trajectory.resolved_rate`` is the deprecated name of
  :func:`resolved_rate_path`.)

Both return a :class:`~dhkin.trajectory.JointPathResult` that reports, per sample, where the path
leaves the workspace or the joint limits (``reached`` False), crosses a singularity (``singular``:
the smallest singular value of the task Jacobian below ``singular_tol``) or jumps (``jump``: a
joint step the joint velocity does not explain, such as a branch switch). Nothing is hidden.

Joint velocities are the task part ``J⁺ v_d`` plus, for redundant arms, the null-space part of
the finite-difference velocity of the solved ``q``; accelerations likewise with
``J⁺ (a_d - J̇ q̇)``. The pseudo-inverse is damped only near singularities (the damping rises as
the smallest singular value falls below ``singular_tol``), so it is exact elsewhere.
Joint limits are respected; continuous joints are unwrapped along the path. Target poses must be
rigid transforms (an :class:`~dhkin.errors.InputValueError` otherwise).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Literal

import torch

from .._checks import check_finite, check_last_dims, check_rigid
from .._deprecation import warn_renamed
from ..errors import InputShapeError, InputValueError
from ..rotation import geodesic_angle, matrix_to_rotvec
from ._types import CartesianTrajectory, JointPathResult, Trajectory

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["ik_path", "resolved_rate", "resolved_rate_path"]

Tensor = torch.Tensor


# ------------------------------------------------------------------------------------ helpers


def _dls_solve(
    J: Tensor, b: Tensor, singular_tol: float, damping: float
) -> tuple[Tensor, Tensor, Tensor]:
    """Damped pseudo-inverse solve ``J⁺ b`` with damping only near singularities.

    ``λ² = (1 - (σ_min / ε)²) λ_max²`` where ``σ_min < ε``, else 0 (Nakamura and Hanafusa;
    Chiaverini). Returns ``(x, J⁺ J, singular values)``.
    """
    U, S, Vh = torch.linalg.svd(J, full_matrices=False)
    smin = S[..., -1:]
    ratio = torch.clamp(smin / singular_tol, max=1.0)
    lam2 = (1.0 - ratio * ratio) * damping * damping
    inv = S / (S * S + lam2).clamp_min(torch.finfo(S.dtype).tiny)
    coeff = inv * (U.transpose(-1, -2) @ b.unsqueeze(-1)).squeeze(-1)
    x = (Vh.transpose(-1, -2) @ coeff.unsqueeze(-1)).squeeze(-1)
    proj = Vh.transpose(-1, -2) @ ((inv * S).unsqueeze(-1) * Vh)
    return x, proj, S


def _task_rows(position_only: bool) -> int:
    return 3 if position_only else 6


def _pose_errors(robot: DHRobot, q: Tensor, goal: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Tool poses of ``q`` and their position (m) and rotation (rad) errors to ``goal``."""
    T = robot.fk(q, check=False)
    pos = torch.linalg.vector_norm(T[..., :3, 3] - goal[..., :3, 3], dim=-1)
    rot = geodesic_angle(T[..., :3, :3], goal[..., :3, :3], check=False)
    return T, pos, rot


def _fd(x: Tensor, t: Tensor) -> Tensor:
    """Second-order finite-difference derivative along the time axis (-2) of ``x`` (..., T, n)."""
    if bool((t[1:] <= t[:-1]).any()):
        return torch.zeros_like(x)
    return torch.gradient(x, spacing=(t,), dim=-2)[0]


def _nearest_turns(
    q: Tensor, lo: Tensor, hi: Tensor, revolute: Tensor, start: Tensor | None
) -> Tensor:
    """Keep each revolute joint on the 2π-equivalent nearest the previous sample.

    Of the values equal to a sample modulo 2π inside the limits, the one nearest the previous
    sample is taken (at the first sample: nearest ``start`` if given). Continuous joints
    (infinite limits) are thereby unwrapped; a joint whose range is wider than 2π stays on
    its turn as long as the limits allow. A sample with no equivalent inside the limits (an
    unreached best effort) is kept as it is.

    Args:
        q: Joint samples, (..., T, n).
        lo: Lower limits, (n,).
        hi: Upper limits, (n,).
        revolute: (n,) bool.
        start: Configuration to continue from, (..., n), or None.

    Returns:
        (..., T, n) samples, equal to ``q`` modulo 2π on revolute joints.
    """
    if not bool(revolute.any()) or q.shape[-2] == 0:
        return q
    two_pi = 2.0 * math.pi
    slack = 1e-9
    # turns m with lo <= q + 2π m <= hi (a small slack keeps values sitting on a limit)
    m_lo = torch.ceil((lo - q) / two_pi - slack)
    m_hi = torch.floor((hi - q) / two_pi + slack)
    none = m_lo > m_hi
    m_lo = torch.where(none, torch.zeros_like(m_lo), m_lo)
    m_hi = torch.where(none, torch.zeros_like(m_hi), m_hi)
    out: list[Tensor] = []
    prev = start
    for k in range(q.shape[-2]):
        x = q[..., k, :]
        if prev is None:
            m = torch.zeros_like(x)
        else:
            m = torch.round((prev - x) / two_pi)
            m = torch.minimum(torch.maximum(m, m_lo[..., k, :]), m_hi[..., k, :])
        y = torch.where(revolute, x + two_pi * m, x)
        out.append(y)
        prev = y
    return torch.stack(out, dim=-2)


def _branch_continuity(robot: DHRobot, q: Tensor, start: Tensor | None) -> Tensor:
    """:func:`_nearest_turns` with the robot's limits (dtype and device of ``q``)."""
    lim = robot.qlim.to(dtype=q.dtype, device=q.device)
    rev = torch.tensor(robot.revolute, dtype=torch.bool, device=q.device)
    if start is not None:
        start = start.to(q.dtype).expand(*q.shape[:-2], q.shape[-1])
    return _nearest_turns(q, lim[:, 0], lim[:, 1], rev, start)


def _rates(
    robot: DHRobot,
    q: Tensor,
    target: CartesianTrajectory,
    position_only: bool,
    singular_tol: float,
    damping: float,
) -> tuple[Tensor, Tensor, Tensor]:
    """Joint velocities, accelerations and the task Jacobian's singular values along ``q``."""
    r = _task_rows(position_only)
    J = robot.jacobian(q, check=False)[..., :r, :]
    xi = target.twist[..., :r].to(q.dtype)
    al = target.accel[..., :r].to(q.dtype)
    qd_task, proj, S = _dls_solve(J, xi, singular_tol, damping)
    eye = torch.eye(q.shape[-1], dtype=q.dtype, device=q.device)
    null = eye - proj
    qd_fd = _fd(q, target.t.to(q.dtype))
    qd = qd_task + (null @ qd_fd.unsqueeze(-1)).squeeze(-1)
    # J̇ q̇ as the directional derivative of J along q̇, by central differences
    scale = qd.abs().amax(dim=-1, keepdim=True).clamp_min(1.0)
    h = (torch.finfo(q.dtype).eps ** (1.0 / 3.0)) / scale
    Jp = robot.jacobian(q + h * qd, check=False)[..., :r, :]
    Jm = robot.jacobian(q - h * qd, check=False)[..., :r, :]
    jdot_qd = (((Jp - Jm) @ qd.unsqueeze(-1)).squeeze(-1)) / (2.0 * h)
    qdd_task, _, _ = _dls_solve(J, al - jdot_qd, singular_tol, damping)
    qdd_fd = _fd(qd, target.t.to(q.dtype))
    qdd = qdd_task + (null @ qdd_fd.unsqueeze(-1)).squeeze(-1)
    return qd, qdd, S


def _jumps(q: Tensor, qd: Tensor, t: Tensor, jump_tol: float) -> Tensor:
    """Samples entered by a joint step that the trapezoid rule on ``qd`` does not explain."""
    dt = (t[1:] - t[:-1]).unsqueeze(-1)
    step = q[..., 1:, :] - q[..., :-1, :]
    pred = 0.5 * (qd[..., 1:, :] + qd[..., :-1, :]) * dt
    bad = (step - pred).abs().amax(dim=-1) > jump_tol
    return torch.cat((torch.zeros_like(bad[..., :1]), bad), dim=-1)


def _result(
    robot: DHRobot,
    q: Tensor,
    reached: Tensor,
    target: CartesianTrajectory,
    position_only: bool,
    singular_tol: float,
    damping: float,
    jump_tol: float,
    branch: Tensor | None = None,
    qd: Tensor | None = None,
    qdd: Tensor | None = None,
) -> JointPathResult:
    goal = target.pose.to(q.dtype)
    _, pos_err, rot_err = _pose_errors(robot, q, goal)
    qd_j, qdd_j, S = _rates(robot, q, target, position_only, singular_tol, damping)
    qd = qd_j if qd is None else qd
    qdd = qdd_j if qdd is None else qdd
    t = target.t.to(q.dtype)
    traj = Trajectory(
        t=t, q=q, qd=qd, qdd=qdd, duration=target.duration.to(q.dtype).expand(q.shape[:-2])
    )
    return JointPathResult(
        trajectory=traj,
        reached=reached,
        singular=S[..., -1] < singular_tol,
        jump=_jumps(q, qd, t, jump_tol),
        pos_err=pos_err,
        rot_err=rot_err,
        sigma_min=S[..., -1],
        manipulability=S.prod(dim=-1),
        branch=branch,
    )


def _check_target(target: object) -> CartesianTrajectory:
    if not isinstance(target, CartesianTrajectory):
        raise InputValueError(
            "target: expected a dhkin.trajectory.CartesianTrajectory (time a path with "
            f"cartesian_trajectory), got {type(target).__name__}"
        )
    check_last_dims(target.pose, "target.pose", (4, 4), "homogeneous transforms")
    check_finite(target.pose, "target.pose")
    check_rigid(target.pose, "target.pose", error=InputValueError)
    return target


def _check_q0(robot: DHRobot, q0: object, like: Tensor) -> Tensor:
    q = robot._check_q(
        q0 if isinstance(q0, torch.Tensor) else torch.as_tensor(q0, dtype=like.dtype)
    )
    return q.to(like.dtype)


# ------------------------------------------------------------------------------------ IK path


def ik_path(
    robot: DHRobot,
    target: CartesianTrajectory,
    *,
    q0: Tensor | None = None,
    method: Literal["numeric", "analytic"] = "numeric",
    branch: int | None = None,
    position_only: bool = False,
    singular_tol: float = 1e-2,
    damping: float = 0.05,
    jump_tol: float = 0.1,
    **solve_kwargs: Any,
) -> JointPathResult:
    """Convert a Cartesian trajectory to joint space by IK at every sample, on one branch.

    Args:
        robot: The robot.
        target: The tool trajectory, poses (..., T, 4, 4) in the world frame of ``robot.fk``.
        q0: Configuration near the start, (..., n): the numeric warm start of the first point,
            or, in closed form, the choice of branch (the valid branch nearest to it).
        method: ``"numeric"`` (:func:`dhkin.ik.solve`, any robot; each point warm-started from
            the last reached one) or ``"analytic"`` (:func:`dhkin.ik.analytic`, robots with a
            closed form; the branch of the first point is kept).
        branch: Closed form only: the branch index to keep (see ``IKSolutions.branch``);
            default the one nearest ``q0``, or the first valid branch at the first reachable
            point.
        position_only: Track the tool position only (orientation free), e.g. for a planar 2R.
        singular_tol: Threshold on the smallest singular value of the task Jacobian below which
            a sample is ``singular`` (and the pseudo-inverse is damped).
        damping: Largest damping ``λ_max`` of the pseudo-inverse at a singularity.
        jump_tol: Largest unexplained joint step (rad or m) between samples before it is
            reported as a ``jump``.
        **solve_kwargs: Passed to :func:`dhkin.ik.solve` (``pos_tol``, ``rot_tol``,
            ``max_iters``, ``generator``, ...) or :func:`dhkin.ik.analytic` (its tolerances).

    Returns:
        A :class:`~dhkin.trajectory.JointPathResult`: the joint trajectory (..., T, n), and
        per sample ``reached`` (the solver's success, or the kept branch's validity),
        ``singular``, ``jump``, errors and ``branch`` (closed form). ``q`` at an unreached
        sample is the solver's best effort (numeric) or the nearest reached value (closed form).

    Raises:
        InputValueError: ``target`` is not a CartesianTrajectory, or a pose of it is not a rigid
            transform (within 1e-6 per entry in float64, 1e-4 in float32).
    """
    tgt = _check_target(target)
    if method == "numeric":
        return _ik_numeric(
            robot, tgt, q0, position_only, singular_tol, damping, jump_tol, solve_kwargs
        )
    if method == "analytic":
        return _ik_analytic(
            robot, tgt, q0, branch, position_only, singular_tol, damping, jump_tol, solve_kwargs
        )
    raise InputValueError(f"method: expected 'numeric' or 'analytic', got {method!r}")


def _ik_numeric(
    robot: DHRobot,
    target: CartesianTrajectory,
    q0: object,
    position_only: bool,
    singular_tol: float,
    damping: float,
    jump_tol: float,
    kwargs: dict[str, Any],
) -> JointPathResult:
    from ..ik._solve import solve

    poses = target.pose
    start = None if q0 is None else _check_q0(robot, q0, poses)
    goals = poses[..., :3, 3] if position_only else poses
    tail = goals.shape[-1:] if position_only else goals.shape[-2:]
    T = goals.shape[-len(tail) - 1]
    if start is not None:  # q0 broadcasts against the targets' batch
        batch = torch.broadcast_shapes(goals.shape[: -len(tail) - 1], start.shape[:-1])
        goals = goals.expand(*batch, T, *tail)

    def run(g: Tensor, q_init: Tensor | None, **extra: Any) -> tuple[Tensor, Tensor]:
        kw = {**kwargs, **extra}
        if position_only:
            res = solve(robot, position=g, q0=q_init, **kw)
        else:
            res = solve(robot, g, q0=q_init, **kw)
        return res.q, res.success

    # 1. one batched solve of every sample: which samples are reachable at all
    q_all, reachable = run(goals, None)
    batch = reachable.shape[:-1]
    n = robot.n
    B = math.prod(batch)
    flat_goals = goals.reshape(B, T, *tail)
    flat_q = q_all.reshape(B, T, n)
    flat_ok = reachable.reshape(B, T)

    # 2. track the reachable samples in order, each warm-started from the last reached one
    prev = None if start is None else start.expand(*batch, n).reshape(B, n)
    qs: list[Tensor] = []
    seeds: list[Tensor | None] = []  # the configuration each sample continued from
    for k in range(T):
        q_k = flat_q[:, k].clone()
        seeds.append(prev)
        if prev is not None:
            good = torch.nonzero(flat_ok[:, k]).flatten()
            if good.numel():
                q_r, s_r = run(flat_goals[good, k], prev[good])
                # a warm start that lost its way falls back on the batched solution
                q_k[good] = torch.where(s_r.unsqueeze(-1), q_r, flat_q[good, k])
        qs.append(q_k)
        prev = q_k if prev is None else torch.where(flat_ok[:, k].unsqueeze(-1), q_k, prev)
    q_flat = torch.stack(qs, dim=1)  # (B, T, n)
    ok_flat = flat_ok.clone()

    # 3. the samples the batched solve did not reach: one more batched solve, a short local
    # attempt from the last reached sample without restarts (the best effort near the path,
    # and a second chance for a reachable sample that the first solve missed)
    have = [k for k in range(T) if seeds[k] is not None]
    if have and not bool(flat_ok[:, have].all()):
        from_q = torch.stack([seeds[k] for k in have], dim=1)  # type: ignore[misc]
        cols = torch.tensor(have, device=flat_ok.device)
        bb, kk = torch.nonzero(~flat_ok[:, cols], as_tuple=True)
        short = min(int(kwargs.get("max_iters", 100)), 12 if position_only else 8)
        q_r, s_r = run(
            flat_goals[bb, cols[kk]],
            from_q[bb, kk],
            seeds=1,
            max_iters=short,
            restart_after=short,
        )
        q_flat[bb, cols[kk]] = q_r
        ok_flat[bb, cols[kk]] = s_r
    q = q_flat.reshape(*batch, T, n)
    reached = ok_flat.reshape(*batch, T)
    q = _branch_continuity(robot, q, start)
    return _result(robot, q, reached, target, position_only, singular_tol, damping, jump_tol)


def _fill(q: Tensor, ok: Tensor) -> Tensor:
    """Replace samples where ``ok`` is False by the last reached one (the first reached before)."""
    T = q.shape[-2]
    ar = torch.arange(T, device=q.device).expand_as(ok)
    last = torch.where(ok, ar, torch.full_like(ar, -1)).cummax(dim=-1).values
    first = torch.where(ok, ar, torch.full_like(ar, T)).flip(-1).cummin(dim=-1).values.flip(-1)
    idx = torch.where(last >= 0, last, first).clamp(0, T - 1)
    filled = torch.take_along_dim(q, idx.unsqueeze(-1).expand_as(q), dim=-2)
    return torch.nan_to_num(filled, nan=0.0)


def _ik_analytic(
    robot: DHRobot,
    target: CartesianTrajectory,
    q0: object,
    branch: int | None,
    position_only: bool,
    singular_tol: float,
    damping: float,
    jump_tol: float,
    kwargs: dict[str, Any],
) -> JointPathResult:
    from ..ik._analytic import analytic

    poses = target.pose
    if position_only:
        sols = analytic(robot, position=poses[..., :3, 3], **kwargs)
    else:
        sols = analytic(robot, poses, **kwargs)
    qa, valid = sols.q, sols.valid  # (..., T, k, n), (..., T, k)
    k = valid.shape[-1]
    if branch is not None:
        if not 0 <= branch < k:
            raise InputValueError(f"branch: expected an index in [0, {k}), got {branch}")
        b = torch.full(valid.shape[:-2], branch, dtype=torch.long, device=valid.device)
    else:
        any_valid = valid.any(dim=-1)  # (..., T)
        first = torch.argmax(any_valid.to(torch.int8), dim=-1)  # first reachable sample
        v0 = torch.take_along_dim(valid, first[..., None, None].expand(*first.shape, 1, k), dim=-2)
        v0 = v0.squeeze(-2)  # (..., k)
        if q0 is None:
            b = torch.argmax(v0.to(torch.int8), dim=-1)
        else:
            qq = _check_q0(robot, q0, qa)
            n = qa.shape[-1]
            idx = first[..., None, None, None].expand(*first.shape, 1, k, n)
            q_first = torch.take_along_dim(qa, idx, dim=-3).squeeze(-3)  # (..., k, n)
            dist = torch.linalg.vector_norm(q_first - qq.unsqueeze(-2), dim=-1)
            dist = torch.where(v0, torch.nan_to_num(dist, nan=math.inf), math.inf)
            b = torch.argmin(dist, dim=-1)
    T = qa.shape[-3]
    n = qa.shape[-1]
    qa = qa.expand(*b.shape, T, k, n)  # q0 may broadcast the batch
    valid = valid.expand(*b.shape, T, k)
    bi = b[..., None, None, None].expand(*b.shape, T, 1, n)
    q = torch.take_along_dim(qa, bi, dim=-2).squeeze(-2)  # (..., T, n)
    reached = torch.take_along_dim(valid, b[..., None, None].expand(*b.shape, T, 1), dim=-1)
    reached = reached.squeeze(-1)
    start = None if q0 is None else _check_q0(robot, q0, qa)
    q = _branch_continuity(robot, _fill(q, reached), start)
    return _result(robot, q, reached, target, position_only, singular_tol, damping, jump_tol, b)


# ------------------------------------------------------------------------------ resolved rate


def resolved_rate_path(
    robot: DHRobot,
    target: CartesianTrajectory,
    q0: Tensor,
    *,
    gain: float | None = None,
    position_only: bool = False,
    singular_tol: float = 1e-2,
    damping: float = 0.05,
    pos_tol: float = 1e-3,
    rot_tol: float = 1e-2,
    jump_tol: float = 0.1,
) -> JointPathResult:
    """Convert a Cartesian trajectory to joint space by resolved-rate tracking.

    The tracking law is ``q̇ = J⁺ (v_d + K e)``: the rate step of :func:`dhkin.resolved_rate`
    with a pose-error feedback, integrated along the trajectory.

    From ``q0``, each step integrates (explicit Euler over the trajectory's own time steps) the
    joint rate that realises the desired twist ``v_d`` plus a correction ``K e`` of the pose
    error ``e = (p_d - p, log(R_d Rᵀ))`` in the world frame, through the damped pseudo-inverse
    of the Jacobian; joints are clamped at their limits (never wrapped).

    Args:
        robot: The robot.
        target: The tool trajectory.
        q0: Start configuration, (..., n); ideally on the path's first pose.
        gain: Error gain ``K`` in 1/s; default ``1 / Δt`` per step (the error left after a step
            is then of second order).
        position_only: Track the position only (the linear rows of the Jacobian).
        singular_tol: Threshold on the smallest singular value for ``singular`` (and damping).
        damping: Largest damping ``λ_max`` at a singularity.
        pos_tol: Position tolerance in m for ``reached``.
        rot_tol: Rotation tolerance in rad for ``reached`` (ignored for ``position_only``).
        jump_tol: Largest unexplained joint step before a ``jump`` is reported.

    Returns:
        A :class:`~dhkin.trajectory.JointPathResult`; ``qd`` is the commanded rate of each step
        (so ``q[k + 1] = q[k] + Δt qd[k]`` inside the limits) and ``qdd`` its finite-difference
        derivative; ``reached`` holds where the tracking error is within the tolerances and
        ``q`` inside the limits.
    """
    tgt = _check_target(target)
    poses = tgt.pose
    q = _check_q0(robot, q0, poses)
    if gain is not None and not (math.isfinite(gain) and gain >= 0):
        raise InputValueError(f"gain: expected a finite gain >= 0 in 1/s, got {gain!r}")
    r = _task_rows(position_only)
    t = tgt.t.to(q.dtype)
    T = poses.shape[-3]
    if T < 2:
        raise InputShapeError("target: expected at least 2 samples")
    lim = robot.qlim.to(dtype=q.dtype, device=q.device)
    batch = torch.broadcast_shapes(q.shape[:-1], poses.shape[:-3])
    q = q.expand(*batch, q.shape[-1])
    qs: list[Tensor] = []
    qds: list[Tensor] = []
    with torch.no_grad():
        for k in range(T):
            goal = poses[..., k, :, :].to(q.dtype)
            Tq = robot.fk(q, check=False)
            e_p = goal[..., :3, 3] - Tq[..., :3, 3]
            e_w = matrix_to_rotvec(
                goal[..., :3, :3] @ Tq[..., :3, :3].transpose(-1, -2), check=False
            )
            e = torch.cat((e_p, e_w), dim=-1)[..., :r]
            dt = float(t[k + 1] - t[k]) if k + 1 < T else float(t[k] - t[k - 1])
            kdt = 1.0 if gain is None else min(gain * dt, 1.0)
            J = robot.jacobian(q, check=False)[..., :r, :]
            # feed-forward: the mean of this and the next desired twist (trapezoid rule)
            nxt = min(k + 1, T - 1)
            xi = 0.5 * (tgt.twist[..., k, :r] + tgt.twist[..., nxt, :r]).to(q.dtype)
            if dt > 0:
                step, _, _ = _dls_solve(J, xi * dt + kdt * e, singular_tol, damping)
                qd = step / dt
            else:
                qd = torch.zeros_like(q)
            qs.append(q)
            qds.append(qd)
            if k + 1 < T:
                q = torch.clamp(q + dt * qd, lim[:, 0], lim[:, 1])
    Q = torch.stack(qs, dim=-2)
    QD = torch.stack(qds, dim=-2)
    _, pos_err, rot_err = _pose_errors(robot, Q, poses.to(Q.dtype))
    ok = pos_err <= pos_tol
    if not position_only:
        ok = ok & (rot_err <= rot_tol)
    ok = ok & robot.within_limits(Q)
    return _result(
        robot,
        Q,
        ok,
        tgt,
        position_only,
        singular_tol,
        damping,
        jump_tol,
        qd=QD,
        qdd=_fd(QD, t),
    )


def resolved_rate(
    robot: DHRobot, target: CartesianTrajectory, q0: Tensor, **kwargs: Any
) -> JointPathResult:
    """Deprecated name of :func:`resolved_rate_path` (removed in the next release).

    Emits a :class:`DeprecationWarning` and returns ``resolved_rate_path(robot, target, q0,
    **kwargs)``. (:func:`dhkin.resolved_rate`, one damped-least-squares rate step, keeps its
    name.)
    """
    warn_renamed("dhkin.trajectory", "resolved_rate", "resolved_rate_path")
    return resolved_rate_path(robot, target, q0, **kwargs)
