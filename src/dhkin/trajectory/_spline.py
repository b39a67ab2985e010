"""Natural cubic splines through sampled points, batched, with derivative bounds.

Used for sampled geometric paths: joint-space paths re-timed under joint limits, and Cartesian
curves re-parameterised by arc length. The spline is C2 (continuous second derivative, piecewise
linear), so its velocity and acceleration along a path are continuous.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

__all__ = ["Spline", "bounds", "evaluate", "natural_spline"]

Tensor = torch.Tensor


class Spline(NamedTuple):
    """Knots ``x`` (..., K), values ``y`` (..., K, d), second derivatives ``m`` (..., K, d)."""

    x: Tensor
    y: Tensor
    m: Tensor


def natural_spline(x: Tensor, y: Tensor) -> Spline:
    """The natural cubic spline (zero second derivative at both ends) through ``(x_i, y_i)``.

    Args:
        x: Strictly increasing knots, (..., K), K >= 2.
        y: Values, (..., K, d).

    Returns:
        The spline, batch broadcast.
    """
    batch = torch.broadcast_shapes(x.shape[:-1], y.shape[:-2])
    K, d = y.shape[-2], y.shape[-1]
    x = x.expand(*batch, K)
    y = y.expand(*batch, K, d)
    h = (x[..., 1:] - x[..., :-1]).unsqueeze(-1)  # (..., K-1, 1)
    slope = (y[..., 1:, :] - y[..., :-1, :]) / h
    if K <= 2:
        return Spline(x, y, torch.zeros_like(y))
    r = 6.0 * (slope[..., 1:, :] - slope[..., :-1, :])  # (..., K-2, d) for interior knots
    # Thomas algorithm on the symmetric tridiagonal system of the interior second derivatives.
    cp: list[Tensor] = []
    dp: list[Tensor] = []
    for i in range(K - 2):
        lo, hi = h[..., i, :], h[..., i + 1, :]
        diag = 2.0 * (lo + hi)
        if i == 0:
            den = diag
            dp.append(r[..., 0, :] / den)
        else:
            den = diag - lo * cp[-1]
            dp.append((r[..., i, :] - lo * dp[-1]) / den)
        cp.append(hi / den)
    sol = [dp[-1]]
    for i in range(K - 4, -1, -1):
        sol.append(dp[i] - cp[i] * sol[-1])
    sol.reverse()
    zero = torch.zeros_like(y[..., 0, :])
    m = torch.stack([zero, *sol, zero], dim=-2)
    return Spline(x, y, m)


def _segment(sp: Spline, xq: Tensor) -> tuple[Tensor, ...]:
    """Per query: segment start, width and the end values of ``y`` and ``m`` (gathered)."""
    K = sp.x.shape[-1]
    batch = torch.broadcast_shapes(sp.x.shape[:-1], xq.shape[:-1])
    S = xq.shape[-1]
    x = sp.x.expand(*batch, K)
    q = xq.expand(*batch, S)
    if K > 2:
        idx = torch.searchsorted(x[..., 1:-1].contiguous(), q.contiguous(), right=True)
    else:
        idx = torch.zeros(q.shape, dtype=torch.long, device=q.device)
    d = sp.y.shape[-1]
    x0 = torch.take_along_dim(x, idx, dim=-1)
    x1 = torch.take_along_dim(x, idx + 1, dim=-1)
    i2 = idx.unsqueeze(-1).expand(*batch, S, d)
    y = sp.y.expand(*batch, K, d)
    m = sp.m.expand(*batch, K, d)
    y0 = torch.take_along_dim(y, i2, dim=-2)
    y1 = torch.take_along_dim(y, i2 + 1, dim=-2)
    m0 = torch.take_along_dim(m, i2, dim=-2)
    m1 = torch.take_along_dim(m, i2 + 1, dim=-2)
    return x0, x1 - x0, y0, y1, m0, m1


def evaluate(sp: Spline, xq: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Values and first and second derivatives at ``xq`` (..., S) -> each (..., S, d).

    Queries outside the knots extrapolate the end segments' cubics.
    """
    x0, h, y0, y1, m0, m1 = _segment(sp, xq)
    h = h.unsqueeze(-1)
    a = (xq.unsqueeze(-1) - x0.unsqueeze(-1)) / h  # local coordinate in [0, 1]
    b = 1.0 - a
    h2 = h * h
    val = b * y0 + a * y1 + h2 / 6.0 * ((b * b * b - b) * m0 + (a * a * a - a) * m1)
    der = (y1 - y0) / h + h / 6.0 * (-(3.0 * b * b - 1.0) * m0 + (3.0 * a * a - 1.0) * m1)
    sec = b * m0 + a * m1
    return val, der, sec


def bounds(sp: Spline) -> tuple[Tensor, Tensor]:
    """Exact maxima over the whole spline of ``|y'|`` and ``|y''|``, each (..., d)."""
    h = (sp.x[..., 1:] - sp.x[..., :-1]).unsqueeze(-1)
    y0, y1 = sp.y[..., :-1, :], sp.y[..., 1:, :]
    m0, m1 = sp.m[..., :-1, :], sp.m[..., 1:, :]
    slope = (y1 - y0) / h

    def der(a: Tensor) -> Tensor:
        b = 1.0 - a
        return slope + h / 6.0 * (-(3.0 * b * b - 1.0) * m0 + (3.0 * a * a - 1.0) * m1)

    dm = m0 - m1
    inner = (m0 * m1 < 0) & (dm != 0)
    theta = torch.where(
        inner, m0 / torch.where(dm != 0, dm, torch.ones_like(dm)), torch.zeros_like(dm)
    )
    cand = torch.stack((der(torch.zeros_like(m0)), der(torch.ones_like(m0)), der(theta)), dim=0)
    d1 = cand.abs().amax(dim=0).amax(dim=-2)
    d2 = sp.m.abs().amax(dim=-2)
    return d1, d2
