"""The trapezoidal velocity profile (linear segment with parabolic blends), as tensor math.

A profile moves a distance ``dist >= 0`` in time ``T``: it accelerates at ``a`` for ``tb``,
cruises at ``V = a tb`` and decelerates at ``a`` for the last ``tb``, so that
``dist = V (T - tb)``. ``tb = T / 2`` is the triangular profile (no cruise). Every function
broadcasts over its arguments; signs are applied by the callers.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from ._common import safe_div

__all__ = ["Profile", "evaluate", "for_duration", "gentle_speed", "min_time"]

Tensor = torch.Tensor


class Profile(NamedTuple):
    """Magnitudes of a trapezoidal profile (all broadcastable tensors)."""

    dist: Tensor
    T: Tensor
    V: Tensor
    tb: Tensor
    a: Tensor


def _safe_sqrt(x: Tensor) -> Tensor:
    ok = x > 0
    return torch.where(ok, torch.sqrt(torch.where(ok, x, torch.ones_like(x))), torch.zeros_like(x))


def for_duration(dist: Tensor, T: Tensor, V: Tensor) -> Profile:
    """The profile that moves ``dist`` in ``T`` cruising at ``V``, ``dist / T < V <= 2 dist / T``.

    Where ``dist == 0`` the profile is at rest.
    """
    moving = dist > 0
    Vs = torch.where(moving, V, torch.ones_like(V))
    tb = torch.where(moving, T - safe_div(dist, Vs), 0.5 * T)
    a = torch.where(moving, safe_div(Vs, tb), torch.zeros_like(tb))
    return Profile(dist, T, torch.where(moving, V, torch.zeros_like(V)), tb, a)


def gentle_speed(dist: Tensor, T: Tensor, vmax: Tensor) -> Tensor:
    """Cruise speed of the least-acceleration profile of duration ``T`` within ``vmax``.

    The blend acceleration ``V² / (V T - dist)`` falls as ``V`` grows to ``2 dist / T`` (the
    triangular profile), so the gentlest profile cruises at ``min(vmax, 2 dist / T)``.
    """
    return torch.minimum(vmax, 2.0 * safe_div(dist, T))


def min_time(dist: Tensor, vmax: Tensor, amax: Tensor) -> Tensor:
    """Shortest rest-to-rest duration over ``dist`` under ``vmax`` (inf allowed) and ``amax``."""
    finite = torch.isfinite(vmax)
    vs = torch.where(finite, vmax, torch.ones_like(vmax))
    trapezoid = finite & (dist * amax >= vs * vs)
    t_trap = safe_div(dist, vs) + vs / amax
    t_tri = 2.0 * _safe_sqrt(dist / amax)
    return torch.where(trapezoid, t_trap, t_tri)


def evaluate(p: Profile, tau: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Distance, speed and acceleration at times ``tau`` from the start (held outside [0, T])."""
    x = torch.minimum(torch.clamp(tau, min=0.0), p.T)
    r = p.T - x
    in1 = x <= p.tb
    in3 = (x > p.T - p.tb) & ~in1
    pos = torch.where(
        in1, 0.5 * p.a * x * x, torch.where(in3, p.dist - 0.5 * p.a * r * r, p.V * (x - 0.5 * p.tb))
    )
    vel = torch.minimum(torch.where(in1, p.a * x, torch.where(in3, p.a * r, p.V)), p.V)
    acc = torch.where(in1, p.a, torch.where(in3, -p.a, torch.zeros_like(p.a)))
    before = tau < 0
    after = tau > p.T
    zero = torch.zeros_like(pos)
    pos = torch.where(before, zero, torch.where(after, p.dist + zero, pos))
    vel = torch.where(before | after, zero, vel)
    acc = torch.where(before | after, zero, acc)
    return pos, vel, acc
