"""Cubic and quintic polynomial joint trajectories between two configurations.

Each joint follows its own polynomial in time over ``[t[0], t[0] + duration]``, fixed by the
boundary positions and velocities (cubic) or positions, velocities and accelerations (quintic).
The quintic with zero boundary accelerations is Robotics Toolbox's ``jtraj``. Outside the interval
the trajectory holds the boundary position at rest.
"""

from __future__ import annotations

import torch

from ..errors import InputShapeError
from ._common import as_vec, fixed_time
from ._types import Trajectory

__all__ = ["cubic", "quintic"]

Tensor = torch.Tensor


def _boundary(
    q0: object, q1: object, extra: dict[str, object | None], check: bool
) -> tuple[Tensor, Tensor, dict[str, Tensor]]:
    a = as_vec(q0, "q0", check=check)
    b = as_vec(q1, "q1", like=a, check=check)
    vals = {
        k: (torch.zeros_like(a) if v is None else as_vec(v, k, like=a, check=check))
        for k, v in extra.items()
    }
    shapes = [a.shape, b.shape, *(v.shape for v in vals.values())]
    try:
        shape = torch.broadcast_shapes(*shapes)
    except RuntimeError as exc:
        names = ["q0", "q1", *vals]
        got = ", ".join(f"{k} {tuple(s)}" for k, s in zip(names, shapes, strict=True))
        raise InputShapeError(
            f"q0, q1 and the boundary rates: expected shapes that broadcast to (..., n), got {got}"
        ) from exc
    return a.expand(shape), b.expand(shape), {k: v.expand(shape) for k, v in vals.items()}


def _evaluate(
    coeffs: list[Tensor], tt: Tensor, duration: Tensor, q0: Tensor, q1: Tensor
) -> Trajectory:
    """Evaluate ``sum c_k x^k`` (x = normalized time, coefficients (..., n)) on the grid."""
    T = duration.unsqueeze(-1).unsqueeze(-1)  # (..., 1, 1)
    tau = (tt - tt[0]).unsqueeze(-1)  # (T, 1)
    x = torch.clamp(tau / T, 0.0, 1.0)  # (..., T, 1)
    cs = [c.unsqueeze(-2) for c in coeffs]  # (..., 1, n)
    deg = len(cs) - 1
    pos = cs[deg]
    for k in range(deg - 1, -1, -1):
        pos = pos * x + cs[k]
    vel = deg * cs[deg]
    for k in range(deg - 1, 0, -1):
        vel = vel * x + k * cs[k]
    acc = deg * (deg - 1) * cs[deg]
    for k in range(deg - 1, 1, -1):
        acc = acc * x + k * (k - 1) * cs[k]
    inside = (tau >= 0) & (tau <= T)
    before = tau < 0
    pos = torch.where(inside, pos, torch.where(before, q0.unsqueeze(-2), q1.unsqueeze(-2)))
    zero = torch.zeros_like(pos)
    vel = torch.where(inside, vel / T, zero)
    acc = torch.where(inside, acc / (T * T), zero)
    batch = torch.broadcast_shapes(pos.shape[:-2], duration.shape)
    n = pos.shape[-1]
    return Trajectory(
        t=tt,
        q=pos.expand(*batch, tt.shape[0], n),
        qd=vel.expand(*batch, tt.shape[0], n),
        qdd=acc.expand(*batch, tt.shape[0], n),
        duration=duration.expand(batch),
    )


def cubic(
    q0: Tensor,
    q1: Tensor,
    t: Tensor | int,
    qd0: Tensor | None = None,
    qd1: Tensor | None = None,
    *,
    duration: Tensor | float | None = None,
    check: bool = True,
) -> Trajectory:
    """Cubic polynomial trajectory with given boundary positions and velocities.

    Args:
        q0: Start configuration, (..., n) rad or m.
        q1: End configuration, (..., n).
        t: Sample times (T,) s, with the motion from ``t[0]`` to ``t[0] + duration``; or an int
            number of samples spread over ``[0, duration]``.
        qd0: Start velocity, (..., n) rad/s or m/s; zero if None.
        qd1: End velocity, (..., n); zero if None.
        duration: Duration in s, float or (...) tensor; defaults to ``t[-1] - t[0]``, required
            when ``t`` is an int.
        check: Check the inputs for NaN and Inf.

    Returns:
        A :class:`~dhkin.trajectory.Trajectory` with ``q``, ``qd``, ``qdd`` (..., T, n) in the
        dtype of ``q0``. Differentiable in the boundary values and the duration.

    Example:
        >>> import torch
        >>> from dhkin.trajectory import cubic
        >>> tr = cubic(torch.zeros(2), torch.ones(2), torch.linspace(0.0, 2.0, 5))
        >>> tr.q[2]
        tensor([0.5000, 0.5000])
    """
    a, b, rates = _boundary(q0, q1, {"qd0": qd0, "qd1": qd1}, check)
    tt, dur = fixed_time(t, duration, like=a)
    T = dur.unsqueeze(-1)
    v0, v1 = rates["qd0"] * T, rates["qd1"] * T
    delta = b - a
    coeffs = [a, v0, 3.0 * delta - 2.0 * v0 - v1, -2.0 * delta + v0 + v1]
    return _evaluate(coeffs, tt, dur, a, b)


def quintic(
    q0: Tensor,
    q1: Tensor,
    t: Tensor | int,
    qd0: Tensor | None = None,
    qd1: Tensor | None = None,
    qdd0: Tensor | None = None,
    qdd1: Tensor | None = None,
    *,
    duration: Tensor | float | None = None,
    check: bool = True,
) -> Trajectory:
    """Quintic polynomial trajectory with given boundary positions, velocities, accelerations.

    With zero boundary accelerations this is Robotics Toolbox's ``jtraj(q0, q1, t, qd0, qd1)``.

    Args:
        q0: Start configuration, (..., n) rad or m.
        q1: End configuration, (..., n).
        t: Sample times (T,) s, with the motion from ``t[0]`` to ``t[0] + duration``; or an int
            number of samples spread over ``[0, duration]``.
        qd0: Start velocity, (..., n) rad/s or m/s; zero if None.
        qd1: End velocity, (..., n); zero if None.
        qdd0: Start acceleration, (..., n) rad/s² or m/s²; zero if None.
        qdd1: End acceleration, (..., n); zero if None.
        duration: Duration in s, float or (...) tensor; defaults to ``t[-1] - t[0]``, required
            when ``t`` is an int.
        check: Check the inputs for NaN and Inf.

    Returns:
        A :class:`~dhkin.trajectory.Trajectory` with ``q``, ``qd``, ``qdd`` (..., T, n) in the
        dtype of ``q0``. Differentiable in the boundary values and the duration.
    """
    a, b, rates = _boundary(q0, q1, {"qd0": qd0, "qd1": qd1, "qdd0": qdd0, "qdd1": qdd1}, check)
    tt, dur = fixed_time(t, duration, like=a)
    T = dur.unsqueeze(-1)
    v0, v1 = rates["qd0"] * T, rates["qd1"] * T
    a0, a1 = rates["qdd0"] * T * T, rates["qdd1"] * T * T
    d = b - a
    coeffs = [
        a,
        v0,
        0.5 * a0,
        10.0 * d - 6.0 * v0 - 4.0 * v1 - 0.5 * (3.0 * a0 - a1),
        -15.0 * d + 8.0 * v0 + 7.0 * v1 + 0.5 * (3.0 * a0 - 2.0 * a1),
        6.0 * d - 3.0 * v0 - 3.0 * v1 - 0.5 * (a0 - a1),
    ]
    return _evaluate(coeffs, tt, dur, a, b)
