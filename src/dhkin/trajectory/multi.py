"""Multi-segment trajectories through via points, all joints synchronised (like rtb's ``mstraj``).

The motion is a sequence of straight joint-space segments, one per pair of consecutive via points,
joined by parabolic blends (constant acceleration) centred on the interior vias:

- Each segment's time comes from its slowest joint, ``T_k = max_j |Δq_kj| / qdlim_j`` (rounded up
  to a whole number of samples by default), or is given (``tsegment``). All joints therefore
  travel each segment together and reach (the blend around) each via at the same time.
- Around via ``k`` the velocity changes linearly from segment ``k``'s to segment ``k + 1``'s over
  the blend time ``w_k``: ``tacc``, or longer where ``qddlim`` requires it. The path cuts the
  corner: interior vias are passed near, not through (as in Robotics Toolbox). The start and the
  end are blends from and to rest, and are reached exactly.
- Speeds never exceed ``qdlim`` (a blend's velocity lies between its two segments'), and with
  ``qddlim`` accelerations never exceed it; segments are lengthened where blends would overlap.

With ``tacc=0`` the velocity jumps at the vias (reported acceleration 0), as in rtb. The limits
are named as on the robot table; rtb's ``qdmax`` and ``qddmax`` are deprecated aliases.
"""

from __future__ import annotations

import math

import torch

from .._deprecation import renamed_keyword
from ..errors import InputShapeError, InputValueError
from ._common import as_limit, as_vec, grid_from_duration, safe_div
from ._types import Trajectory

__all__ = ["mstraj"]

Tensor = torch.Tensor
_MAX_ITER = 100


def _ceil_to(x: Tensor, dt: float) -> Tensor:
    return torch.ceil(x / dt) * dt


def _velocity_changes(delta: Tensor, tseg: Tensor) -> tuple[Tensor, Tensor]:
    """Segment velocities (..., M, n) and the velocity change at each via (..., M + 1, n)."""
    V = safe_div(delta, tseg.unsqueeze(-1))
    pad = torch.zeros_like(V[..., :1, :])
    Vp = torch.cat((pad, V, pad), dim=-2)
    return V, Vp[..., 1:, :] - Vp[..., :-1, :]


def _blend_need(dV: Tensor, qddlim: Tensor | None) -> Tensor | None:
    if qddlim is None:
        return None
    return (dV.abs() / _per_via(qddlim)).amax(dim=-1)


def _per_via(lim: Tensor) -> Tensor:
    """A per-joint limit (scalar or (..., n)) broadcastable against (..., M, n)."""
    return lim if lim.dim() == 0 else lim.unsqueeze(-2)


def mstraj(
    via: Tensor,
    dt: float,
    tacc: Tensor | float = 0.0,
    *,
    qdlim: Tensor | float | None = None,
    qddlim: Tensor | float | None = None,
    tsegment: Tensor | None = None,
    round_to_dt: bool = True,
    check: bool = True,
    qdmax: Tensor | float | None = None,
    qddmax: Tensor | float | None = None,
) -> Trajectory:
    """Trajectory through via points with parabolic blends, all joints synchronised.

    Args:
        via: Via points, (..., M + 1, n): the start, M - 1 interior vias and the goal.
        dt: Sample period in s.
        tacc: Blend time in s at each via (the start and the end included), float or
            (..., M + 1); the least blend time where ``qddlim`` is given.
        qdlim: Velocity limits, scalar or (..., n) rad/s or m/s; segment times follow from the
            slowest joint. Exactly one of ``qdlim`` and ``tsegment``.
        qddlim: Acceleration limits, scalar or (..., n) rad/s² or m/s²; blends are lengthened
            to respect them.
        tsegment: Segment times, (..., M) s (each at least the mean of its two blend times).
        round_to_dt: Round the segment times computed from ``qdlim`` up to multiples of ``dt``.
        check: Check the inputs for NaN and Inf.
        qdmax: Deprecated name of ``qdlim`` (rtb's; warns, giving both is an error).
        qddmax: Deprecated name of ``qddlim`` (rtb's; warns, giving both is an error).

    Returns:
        A :class:`~dhkin.trajectory.Trajectory` sampled every ``dt`` from 0 to the end of the
        longest problem, ``q``, ``qd``, ``qdd`` (..., T, n), with ``duration`` (...) and
        ``via_times`` (..., M + 1): 0, the blend centres of the interior vias, the arrival time.

    Example:
        >>> import torch
        >>> from dhkin.trajectory import mstraj
        >>> via = torch.tensor([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
        >>> tr = mstraj(via, 0.01, 0.2, qdlim=torch.tensor([1.0, 2.0]))
        >>> tr.via_times
        tensor([0.0000, 1.1000, 2.2000])
    """
    qdlim = renamed_keyword("mstraj", "qdlim", qdlim, "qdmax", qdmax)
    qddlim = renamed_keyword("mstraj", "qddlim", qddlim, "qddmax", qddmax)
    P = as_vec(via, "via", check=check)
    if P.dim() < 2 or P.shape[-2] < 2:
        raise InputShapeError(
            f"via: expected shape (..., M + 1, n) with M >= 1, got {tuple(P.shape)}"
        )
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputValueError(f"dt: expected a sample period > 0 s, got {dt!r}")
    if (qdlim is None) == (tsegment is None):
        raise InputValueError("qdlim, tsegment: give exactly one of them")
    M = P.shape[-2] - 1
    delta = P[..., 1:, :] - P[..., :-1, :]
    qdd_lim = None if qddlim is None else as_limit(qddlim, "qddlim", like=P)
    w = as_limit(tacc, "tacc", like=P, allow_zero=True)
    if w.dim() > 0 and w.shape[-1] not in (1, M + 1):
        raise InputShapeError(
            f"tacc: expected a float or shape (..., {M + 1}), got {tuple(w.shape)}"
        )
    batch = torch.broadcast_shapes(P.shape[:-2], w.shape[:-1] if w.dim() else ())
    if tsegment is not None:
        tseg = as_limit(tsegment, "tsegment", like=P, allow_zero=True)
        if tseg.dim() == 0 or tseg.shape[-1] != M:
            raise InputShapeError(f"tsegment: expected shape (..., {M}), got {tuple(tseg.shape)}")
        fixed = True
    else:
        qd_lim = as_limit(qdlim, "qdlim", like=P)
        tseg = (delta.abs() / _per_via(qd_lim)).amax(dim=-1)
        if round_to_dt:
            tseg = _ceil_to(tseg, dt)
        fixed = False
    batch = torch.broadcast_shapes(batch, tseg.shape[:-1])
    w = w.expand(*batch, M + 1)
    tseg = tseg.expand(*batch, M)

    converged = False
    for _ in range(_MAX_ITER):
        _, dV = _velocity_changes(delta, tseg)
        need = _blend_need(dV, qdd_lim)
        if need is not None:
            w = torch.maximum(w, need)
        fit = 0.5 * (w[..., :-1] + w[..., 1:])
        if fixed:
            short = tseg < fit * (1.0 - 1e-9)
            if bool(short.any()):
                idx = tuple(torch.nonzero(short)[0].tolist())
                raise InputValueError(
                    f"tsegment: segment {idx[-1]} is shorter than its blends "
                    f"({float(fit[idx]):.6g} s needed); lengthen it or shorten tacc"
                )
            converged = True
            break
        new = torch.maximum(tseg, fit)
        if round_to_dt:
            new = torch.where(new > tseg, _ceil_to(new, dt), tseg)
        if bool((new == tseg).all()):
            converged = True
            break
        tseg = new
    if not converged:  # pragma: no cover - a safe blend time that always fits
        assert qdd_lim is not None
        wsafe = (2.0 * qd_lim / qdd_lim).expand(*batch, P.shape[-1]).amax(dim=-1, keepdim=True)
        w = torch.maximum(w, wsafe)
        tseg = torch.maximum(tseg, wsafe)
        if round_to_dt:
            tseg = _ceil_to(tseg, dt)

    _, dV = _velocity_changes(delta, tseg)
    c0 = 0.5 * w[..., :1]
    centres = torch.cat((c0, c0 + torch.cumsum(tseg, dim=-1)), dim=-1)  # (..., M + 1)
    total = centres[..., -1] + 0.5 * w[..., -1]
    tt = grid_from_duration(None, float(dt), total, like=P)

    start = (centres - 0.5 * w).unsqueeze(-2).unsqueeze(-1)  # (..., 1, M + 1, 1)
    width = w.unsqueeze(-2).unsqueeze(-1)
    x = tt.view(-1, 1, 1) - start  # (..., T, M + 1, 1)
    has = width > 0
    ws = torch.where(has, width, torch.ones_like(width))
    xc = torch.minimum(torch.clamp(x, min=0.0), ws)
    r1 = torch.where(has, xc / ws, (x > 0).to(P.dtype))
    r0 = torch.where(
        has,
        torch.where(x <= ws, 0.5 * xc * xc / ws, x - 0.5 * ws),
        torch.clamp(x, min=0.0),
    )
    r2 = torch.where(has & (x >= 0) & (x < ws), 1.0 / ws, torch.zeros_like(x))
    dVe = dV.unsqueeze(-3)  # (..., 1, M + 1, n)
    q = P[..., :1, :] + (dVe * r0).sum(dim=-2)
    qd = (dVe * r1).sum(dim=-2)
    qdd = (dVe * r2).sum(dim=-2)
    via_times = torch.cat((torch.zeros_like(c0), centres[..., 1:-1], total.unsqueeze(-1)), dim=-1)
    return Trajectory(t=tt, q=q, qd=qd, qdd=qdd, duration=total, via_times=via_times)
