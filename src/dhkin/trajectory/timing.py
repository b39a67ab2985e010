"""Time scaling: how fast to move along a path, under speed and acceleration limits.

A path is geometry without time; a time scaling ``s(t)`` of its parameter turns it into a
trajectory. This module holds:

- :func:`constant_speed_scaling`: ``s`` from 0 to a length, accelerating at ``accel``, cruising at
  ``speed`` and decelerating (triangular where the cruise speed is not reached): the constant tool
  speed of a grinding or gluing pass.
- :func:`duration_scaling`: ``s`` from 0 to 1 in a given duration (trapezoidal as Robotics
  Toolbox's ``ctraj``, or quintic).
- :func:`min_time`: the time-optimal rest-to-rest joint motion under per-joint limits, each joint's
  trapezoid synchronised to the slowest (an alias of :func:`~dhkin.trajectory.lspb` with limits).
- :func:`min_time_path`: the fastest constant-speed timing of a sampled geometric joint path under
  per-joint velocity and acceleration limits (cruise at the largest feasible constant path speed,
  with acceleration-limited ramps).
"""

from __future__ import annotations

from typing import Literal

import torch

from .._deprecation import renamed_keyword
from ..errors import InputShapeError, InputValueError
from . import _spline
from . import _trapezoid as trap
from ._common import as_limit, as_vec, fixed_time, grid_from_duration, safe_div
from ._types import TimeScaling, Trajectory
from .lspb import _broadcast, time_optimal

__all__ = ["constant_speed_scaling", "duration_scaling", "min_time", "min_time_path"]

Tensor = torch.Tensor


def constant_speed_scaling(
    length: Tensor | float,
    speed: Tensor | float,
    accel: Tensor | float,
    t: Tensor | int | None = None,
    *,
    dt: float | None = None,
    like: Tensor | None = None,
) -> TimeScaling:
    """Trapezoidal speed profile along a length: accelerate, cruise at ``speed``, decelerate.

    Args:
        length: Distance to travel, (...) (m for an arc length), >= 0.
        speed: Cruise speed, (...) > 0; where the length is too short to reach it the profile is
            triangular and peaks lower.
        accel: Acceleration and deceleration of the ramps, (...) > 0.
        t: Sample times (T,) s from the start (the motion's timing comes from the limits; later
            samples hold the end), an int number of samples over the longest motion, or None
            with ``dt``.
        dt: Sample period in s when ``t`` is None.
        like: Dtype and device when ``length`` is not a tensor (default float64).

    Returns:
        A :class:`~dhkin.trajectory.TimeScaling`, ``s``, ``sd``, ``sdd`` (..., T), ``duration``
        (...) ``= length / speed + speed / accel`` when the cruise is reached.
    """
    ref = (
        like
        if like is not None
        else (length if isinstance(length, torch.Tensor) else torch.zeros((), dtype=torch.float64))
    )
    L = as_limit(length, "length", like=ref, allow_zero=True)
    v = as_limit(speed, "speed", like=ref, allow_inf=False)
    a = as_limit(accel, "accel", like=ref)
    L, v, a = torch.broadcast_tensors(L, v, a)
    T = trap.min_time(L, v, a)
    prof = trap.for_duration(L, T, trap.gentle_speed(L, T, v))
    prof = prof._replace(a=torch.minimum(prof.a, a))
    tt = grid_from_duration(t, dt, T, like=ref)
    tau = tt - tt[0]
    s, sd, sdd = trap.evaluate(trap.Profile(*(x.unsqueeze(-1) for x in prof)), tau)
    return TimeScaling(t=tt, s=s, sd=sd, sdd=sdd, duration=T)


def duration_scaling(
    t: Tensor | int,
    duration: Tensor | float | None = None,
    *,
    profile: Literal["trapezoidal", "quintic", "linear"] = "trapezoidal",
    like: Tensor | None = None,
) -> TimeScaling:
    """A scaling ``s`` from 0 to 1 over a fixed duration.

    Args:
        t: Sample times (T,) s (motion from ``t[0]``, duration ``t[-1] - t[0]`` by default), or
            an int number of samples over ``[0, duration]``.
        duration: Duration(s), float or (...) tensor; required when ``t`` is an int.
        profile: ``"trapezoidal"`` (cruise at 1.5 times the average rate, Robotics Toolbox's
            ``ctraj``), ``"quintic"`` (zero rate and acceleration at both ends) or ``"linear"``
            (constant rate; starts and stops abruptly).
        like: Dtype and device when ``t`` is an int (default float64).

    Returns:
        A :class:`~dhkin.trajectory.TimeScaling`, ``s``, ``sd``, ``sdd`` (..., T).
    """
    ref = like if like is not None else (t if isinstance(t, torch.Tensor) else None)
    if ref is None:
        ref = torch.zeros((), dtype=torch.float64)
    tt, dur = fixed_time(t, duration, like=ref)
    tau = tt - tt[0]
    T = dur.unsqueeze(-1)
    one = torch.ones_like(T)
    if profile == "trapezoidal":
        prof = trap.for_duration(one, T, 1.5 / T)
        s, sd, sdd = trap.evaluate(prof, tau)
    elif profile == "quintic":
        x = torch.clamp(tau / T, 0.0, 1.0)
        inside = (tau >= 0) & (tau <= T)
        s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        sd = torch.where(inside, 30.0 * x * x * (1.0 - x) ** 2 / T, torch.zeros_like(x))
        sdd = torch.where(
            inside, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (T * T), torch.zeros_like(x)
        )
    elif profile == "linear":
        x = torch.clamp(tau / T, 0.0, 1.0)
        inside = (tau >= 0) & (tau <= T)
        s = x
        sd = torch.where(inside, 1.0 / T, torch.zeros_like(x))
        sdd = torch.zeros_like(x)
    else:
        raise InputValueError(
            f"profile: expected 'trapezoidal', 'quintic' or 'linear', got {profile!r}"
        )
    return TimeScaling(t=tt, s=s, sd=sd, sdd=sdd, duration=dur)


def min_time(
    q0: Tensor,
    q1: Tensor,
    qdlim: Tensor | float | None = None,
    qddlim: Tensor | float | None = None,
    t: Tensor | int | None = None,
    *,
    dt: float | None = None,
    check: bool = True,
    vmax: Tensor | float | None = None,
    amax: Tensor | float | None = None,
) -> Trajectory:
    """Time-optimal rest-to-rest joint motion, all joints arriving together.

    Each joint's time-optimal trapezoid (triangular when ``qdlim`` is not reached) gives its
    shortest time; the slowest joint sets the duration and the others are re-timed to it with
    their gentlest profile within their limits.

    Args:
        q0: Start configuration, (..., n).
        q1: End configuration, (..., n).
        qdlim: Velocity limits, scalar or (..., n) (inf allowed).
        qddlim: Acceleration limits, scalar or (..., n).
        t: An int number of samples over the motion, sample times (T,) from the start
            (used only to sample: the timing is the optimal one), or None with ``dt``.
        dt: Sample period in s when ``t`` is None.
        check: Check the inputs for NaN and Inf.
        vmax: Deprecated name of ``qdlim``.
        amax: Deprecated name of ``qddlim``.

    Returns:
        A :class:`~dhkin.trajectory.Trajectory` with ``duration`` (...) the minimum time.
    """
    qdlim = renamed_keyword("min_time", "qdlim", qdlim, "vmax", vmax)
    qddlim = renamed_keyword("min_time", "qddlim", qddlim, "amax", amax)
    if qdlim is None or qddlim is None:
        raise InputValueError("qdlim, qddlim: both limits are required")
    a, b = _broadcast(q0, q1, check)
    return time_optimal(a, b, qdlim, qddlim, t, dt, sync=True)


def min_time_path(
    path: Tensor,
    qdlim: Tensor | float | None = None,
    qddlim: Tensor | float | None = None,
    t: Tensor | int | None = None,
    *,
    dt: float | None = None,
    s: Tensor | None = None,
    curvature_share: float = 0.5,
    check: bool = True,
    vmax: Tensor | float | None = None,
    amax: Tensor | float | None = None,
) -> Trajectory:
    """Fastest constant-speed timing of a sampled joint-space path under per-joint limits.

    The samples are joined by a natural cubic spline ``q(u)`` (C2). With ``|q'_j| <= D1_j`` and
    ``|q''_j| <= D2_j`` its exact bounds over the whole path, joint ``j`` moves at
    ``|q'_j| u̇ <= qdlim_j`` and accelerates at ``|q'_j ü + q''_j u̇²| <= qddlim_j`` whenever
    ``u̇ <= min_j qdlim_j / D1_j`` and ``u̇² <= share * qddlim_j / D2_j`` (the cruise speed,
    the largest that satisfies both) and ``|ü| <= min_j (qddlim_j - D2_j u̇²) / D1_j`` (the
    ramps).
    So no joint limit is ever exceeded, and the path parameter runs at one constant speed
    between an acceleration and a deceleration ramp.

    Args:
        path: Joint configurations along the path, (..., S, n), S >= 2, e.g. the ``q`` of a
            Cartesian path converted to joint space.
        qdlim: Velocity limits, scalar or (..., n) (inf allowed).
        qddlim: Acceleration limits, scalar or (..., n).
        t: An int number of samples over the motion, sample times (T,) s from the start, or None
            with ``dt``.
        dt: Sample period in s when ``t`` is None.
        s: Path parameter of the samples, (S,) or (..., S), strictly increasing; default the
            cumulative joint-space chord length (rad or m).
        curvature_share: Share of each acceleration limit reserved for the centripetal term
            ``q'' u̇²`` at cruise speed, in (0, 1).
        check: Check the inputs for NaN and Inf.
        vmax: Deprecated name of ``qdlim``.
        amax: Deprecated name of ``qddlim``.

    Returns:
        A :class:`~dhkin.trajectory.Trajectory` with ``q``, ``qd``, ``qdd`` (..., T, n) and
        ``duration`` (...); ``q`` passes through the samples.
    """
    qdlim = renamed_keyword("min_time_path", "qdlim", qdlim, "vmax", vmax)
    qddlim = renamed_keyword("min_time_path", "qddlim", qddlim, "amax", amax)
    if qdlim is None or qddlim is None:
        raise InputValueError("qdlim, qddlim: both limits are required")
    Q = as_vec(path, "path", check=check)
    if Q.dim() < 2 or Q.shape[-2] < 2:
        raise InputShapeError(f"path: expected shape (..., S, n) with S >= 2, got {tuple(Q.shape)}")
    if not 0.0 < curvature_share < 1.0:
        raise InputValueError(
            f"curvature_share: expected a value in (0, 1), got {curvature_share!r}"
        )
    vm = as_limit(qdlim, "qdlim", like=Q, allow_inf=True)
    am = as_limit(qddlim, "qddlim", like=Q)
    if s is None:
        chord = torch.linalg.vector_norm(Q[..., 1:, :] - Q[..., :-1, :], dim=-1)
        total = chord.sum(dim=-1, keepdim=True)
        floor = 1e-9 * (total + 1.0)
        knots = torch.cat(
            (torch.zeros_like(chord[..., :1]), torch.cumsum(torch.maximum(chord, floor), dim=-1)),
            dim=-1,
        )
    else:
        knots = as_vec(s, "s", like=Q, check=check)
        if knots.shape[-1] != Q.shape[-2]:
            raise InputShapeError(
                f"s: expected shape (..., {Q.shape[-2]}), got {tuple(knots.shape)}"
            )
        if bool((knots[..., 1:] <= knots[..., :-1]).any()):
            raise InputValueError("s: expected strictly increasing path parameters")
    sp = _spline.natural_spline(knots, Q)
    d1, d2 = _spline.bounds(sp)  # (..., n)
    d1, d2, vm, am = torch.broadcast_tensors(d1, d2, vm, am)
    inf = torch.full_like(d1, float("inf"))
    v_by_vel = torch.where(d1 > 0, safe_div(vm, d1), inf)
    v_by_acc = torch.where(d2 > 0, torch.sqrt(curvature_share * safe_div(am, d2)), inf)
    cruise = torch.minimum(v_by_vel, v_by_acc).amin(dim=-1)  # (...)
    c2 = cruise.unsqueeze(-1) ** 2
    ramp_j = torch.where(
        d1 > 0, safe_div(am - d2 * torch.where(torch.isfinite(c2), c2, 0), d1), inf
    )
    ramp = ramp_j.amin(dim=-1)
    length = sp.x[..., -1] - sp.x[..., 0]
    moving = length > 0
    cruise = torch.where(moving & torch.isfinite(cruise), cruise, torch.ones_like(cruise))
    ramp = torch.where(moving & torch.isfinite(ramp), ramp, torch.ones_like(ramp))
    T = trap.min_time(length, cruise, ramp)
    prof = trap.for_duration(length, T, trap.gentle_speed(length, T, cruise))
    prof = prof._replace(a=torch.minimum(prof.a, ramp))
    tt = grid_from_duration(t, dt, T, like=Q)
    tau = tt - tt[0]
    u, ud, udd = trap.evaluate(trap.Profile(*(x.unsqueeze(-1) for x in prof)), tau)
    val, der, sec = _spline.evaluate(sp, sp.x[..., :1] + u)
    ud_, udd_ = ud.unsqueeze(-1), udd.unsqueeze(-1)
    return Trajectory(t=tt, q=val, qd=der * ud_, qdd=sec * ud_ * ud_ + der * udd_, duration=T)
