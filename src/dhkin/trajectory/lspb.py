"""Linear segment with parabolic blends (LSPB): the trapezoidal velocity profile, per joint.

Each joint accelerates at a constant rate, cruises at a constant velocity and decelerates to rest.
Where the cruise velocity cannot be reached in the distance available, the profile is triangular
(accelerate, then decelerate at once). Two ways to fix the timing:

- **A duration** (a time tensor ``t`` or ``duration=``): every joint takes that long. The cruise
  velocity is ``velocity`` if given, else 1.5 times the average velocity (Robotics Toolbox's
  ``trapezoidal`` default); or, with limits ``qdlim``/``qddlim``, the gentlest profile within
  ``qdlim`` (cruise at ``min(qdlim, 2 |Δq| / T)``), checked against ``qddlim``.
- **Limits only** (``qdlim``, ``qddlim``, and a number of samples or ``dt``): the time-optimal
  trapezoid of each joint; with ``sync=True`` (default) all joints are re-timed to the slowest one
  so they arrive together, each within its own limits.

The limits are named as on the robot table (``qdlim``, ``qddlim``); the old keywords ``vmax``
and ``amax`` are deprecated aliases for one release.
"""

from __future__ import annotations

import torch

from .._deprecation import renamed_keyword
from ..errors import InputShapeError, InputValueError
from . import _trapezoid as trap
from ._common import as_limit, as_vec, fixed_time, grid_from_duration
from ._types import Trajectory

__all__ = ["lspb", "min_time_duration", "trapezoidal"]

Tensor = torch.Tensor


def _broadcast(q0: object, q1: object, check: bool) -> tuple[Tensor, Tensor]:
    a = as_vec(q0, "q0", check=check)
    b = as_vec(q1, "q1", like=a, check=check)
    try:
        shape = torch.broadcast_shapes(a.shape, b.shape)
    except RuntimeError as exc:
        raise InputShapeError(
            f"q0, q1: expected shapes that broadcast to (..., n), got {tuple(a.shape)} and "
            f"{tuple(b.shape)}"
        ) from exc
    return a.expand(shape), b.expand(shape)


def _first_bad(mask: Tensor) -> str:
    idx = torch.nonzero(mask)[0].tolist()
    return f"joint {idx[-1]}" + (f" of problem {tuple(idx[:-1])}" if len(idx) > 1 else "")


def min_time_duration(
    q0: Tensor,
    q1: Tensor,
    qdlim: Tensor | float | None = None,
    qddlim: Tensor | float | None = None,
    *,
    sync: bool = True,
    vmax: Tensor | float | None = None,
    amax: Tensor | float | None = None,
) -> Tensor:
    """Shortest rest-to-rest duration under per-joint velocity and acceleration limits.

    Args:
        q0: Start configuration, (..., n).
        q1: End configuration, (..., n).
        qdlim: Velocity limits, scalar or (..., n), > 0 (inf allowed: no velocity limit).
        qddlim: Acceleration limits, scalar or (..., n), finite and > 0.
        sync: Whether to return the synchronised duration of each problem (the slowest joint),
            (...), or each joint's own, (..., n).
        vmax: Deprecated name of ``qdlim``.
        amax: Deprecated name of ``qddlim``.

    Returns:
        Durations in s: (...) if ``sync`` else (..., n).
    """
    qdlim = renamed_keyword("min_time_duration", "qdlim", qdlim, "vmax", vmax)
    qddlim = renamed_keyword("min_time_duration", "qddlim", qddlim, "amax", amax)
    if qdlim is None or qddlim is None:
        raise InputValueError("qdlim, qddlim: both limits are required")
    a, b = _broadcast(q0, q1, True)
    vm = as_limit(qdlim, "qdlim", like=a, allow_inf=True)
    am = as_limit(qddlim, "qddlim", like=a)
    T = trap.min_time((b - a).abs(), vm, am)
    return T.amax(dim=-1) if sync else T


def lspb(
    q0: Tensor,
    q1: Tensor,
    t: Tensor | int | None = None,
    *,
    duration: Tensor | float | None = None,
    velocity: Tensor | float | None = None,
    qdlim: Tensor | float | None = None,
    qddlim: Tensor | float | None = None,
    dt: float | None = None,
    sync: bool = True,
    check: bool = True,
    vmax: Tensor | float | None = None,
    amax: Tensor | float | None = None,
) -> Trajectory:
    """Trapezoidal velocity (LSPB) trajectory from ``q0`` to ``q1``, per joint.

    Args:
        q0: Start configuration, (..., n) rad or m.
        q1: End configuration, (..., n).
        t: Sample times (T,) s (a fixed duration ``t[-1] - t[0]`` unless ``duration`` is
            given), or an int number of samples, or None with ``dt``.
        duration: Fixed duration in s, float or (...) tensor.
        velocity: With a fixed duration and no limits, the cruise speed per joint, scalar or
            (..., n), ``> |Δq| / T``; a speed above ``2 |Δq| / T`` cannot be reached and gives the
            triangular profile. Default ``1.5 |Δq| / T``.
        qdlim: Velocity limits, scalar or (..., n) rad/s or m/s (inf allowed).
        qddlim: Acceleration limits, scalar or (..., n) rad/s² or m/s²; required without a
            fixed duration.
        dt: Sample period in s when ``t`` is None (limits only).
        sync: Limits only: re-time all joints of a problem to its slowest joint (True), or let
            each joint run its own time-optimal profile and then hold (False).
        check: Check the inputs for NaN and Inf.
        vmax: Deprecated name of ``qdlim`` (warns; giving both is an error).
        amax: Deprecated name of ``qddlim`` (warns; giving both is an error).

    Returns:
        A :class:`~dhkin.trajectory.Trajectory`, ``q``, ``qd``, ``qdd`` (..., T, n), with
        ``duration`` (...) the time each problem takes. Differentiable in ``q0``, ``q1`` and a
        fixed duration.

    Raises:
        InputValueError: A fixed duration is too short for ``qdlim``/``qddlim`` (the message
            gives the shortest feasible one), or ``velocity`` is too low to cover the distance.

    Example:
        >>> import torch
        >>> from dhkin.trajectory import lspb
        >>> tr = lspb(torch.zeros(2), torch.tensor([1.0, -2.0]), 101, qdlim=1.0, qddlim=2.0)
        >>> float(tr.duration), tr.qd.abs().amax().item() <= 1.0
        (2.5, True)
    """
    qdlim = renamed_keyword("lspb", "qdlim", qdlim, "vmax", vmax)
    qddlim = renamed_keyword("lspb", "qddlim", qddlim, "amax", amax)
    a, b = _broadcast(q0, q1, check)
    delta = b - a
    dist, sign = delta.abs(), torch.sign(delta)
    fixed = duration is not None or (t is not None and not isinstance(t, int))
    limits = qdlim is not None or qddlim is not None
    if velocity is not None and limits:
        raise InputValueError("velocity: give either a cruise velocity or limits qdlim/qddlim")
    if fixed:
        tt, dur = fixed_time(t, duration, like=a)
        T = dur.unsqueeze(-1)
        if limits:
            prof = _fixed_with_limits(dist, T, qdlim, qddlim, a)
        else:
            if velocity is None:
                V = 1.5 * dist / T
            else:
                V = as_limit(velocity, "velocity", like=a, allow_zero=True).abs()
                low = (dist > 0) & (dist >= V * T)
                if bool(low.any()):
                    raise InputValueError(
                        f"velocity: too low for {_first_bad(low)} to cover its distance in the "
                        "duration (need > |q1 - q0| / T)"
                    )
                V = torch.minimum(V, 2.0 * dist / T)
            prof = trap.for_duration(dist, T, V)
        total = dur
    else:
        if qddlim is None:
            raise InputValueError(
                "qddlim: required for a time-optimal profile (or give a duration or time tensor)"
            )
        return time_optimal(a, b, qdlim, qddlim, t, dt, sync=sync)
    return _trajectory(a, sign, prof, tt, total)


def time_optimal(
    a: Tensor,
    b: Tensor,
    qdlim: object,
    qddlim: object,
    t: object,
    dt: float | None,
    *,
    sync: bool,
) -> Trajectory:
    """Time-optimal trapezoids from ``a`` to ``b`` (..., n), sampled at ``t`` or every ``dt``."""
    delta = b - a
    dist, sign = delta.abs(), torch.sign(delta)
    vm = as_limit(_inf(a) if qdlim is None else qdlim, "qdlim", like=a, allow_inf=True)
    am = as_limit(qddlim, "qddlim", like=a)
    Tj = trap.min_time(dist, vm, am)
    T = Tj.amax(dim=-1, keepdim=True) if sync else Tj
    prof = trap.for_duration(dist, T, trap.gentle_speed(dist, T, vm))
    # rounding may put the slowest joint's blend an ulp above qddlim: clip it there
    prof = prof._replace(a=torch.minimum(prof.a, am))
    total = T.amax(dim=-1)
    tt = grid_from_duration(t, dt, total, like=a)
    return _trajectory(a, sign, prof, tt, total)


def _trajectory(
    a: Tensor, sign: Tensor, prof: trap.Profile, tt: Tensor, total: Tensor
) -> Trajectory:
    tau = (tt - tt[0]).unsqueeze(-1)  # (T, 1)
    expand = trap.Profile(*(x.unsqueeze(-2) for x in prof))
    pos, vel, acc = trap.evaluate(expand, tau)
    sg = sign.unsqueeze(-2)
    q = a.unsqueeze(-2) + sg * pos
    batch = q.shape[:-2]
    return Trajectory(
        t=tt,
        q=q,
        qd=(sg * vel).expand_as(q),
        qdd=(sg * acc).expand_as(q),
        duration=total.expand(batch),
    )


def _inf(like: Tensor) -> Tensor:
    """A 0-d +inf tensor in the dtype of ``like``."""
    return torch.full((), float("inf"), dtype=like.dtype, device=like.device)


def _fixed_with_limits(
    dist: Tensor, T: Tensor, qdlim: object, qddlim: object, like: Tensor
) -> trap.Profile:
    vm = as_limit(_inf(like) if qdlim is None else qdlim, "qdlim", like=like, allow_inf=True)
    am = as_limit(_inf(like) if qddlim is None else qddlim, "qddlim", like=like, allow_inf=True)
    dist, T, vm, am = torch.broadcast_tensors(dist, T, vm, am)
    moving = dist > 0
    tol = 1.0 + 64.0 * torch.finfo(like.dtype).eps
    slow = moving & (vm * T <= dist)
    V = trap.gentle_speed(dist, T, vm)
    prof = trap.for_duration(dist, T, torch.where(slow, 2.0 * dist / T, V))
    fast = moving & ~slow & (prof.a > am * tol)
    bad = slow | fast
    if bool(bad.any()):
        need = trap.min_time(dist, vm, am)
        shortest = float(need.detach().amax())
        raise InputValueError(
            f"duration: too short for the limits qdlim/qddlim ({_first_bad(bad)}); the shortest "
            f"feasible duration is {shortest:.6g} s"
        )
    return prof


trapezoidal = lspb
"""Alias of :func:`lspb` (Robotics Toolbox's name)."""
