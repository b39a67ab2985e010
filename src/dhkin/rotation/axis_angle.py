"""Axis-angle and rotation vectors: the exponential and logarithm maps of SO(3)."""

from __future__ import annotations

import torch

from ._common import (
    _EXP_SERIES_BELOW,
    _LOG_SERIES_BELOW,
    Tensor,
    _eye3,
    _safe_norm,
    _same_dtype,
    _skew,
    _tensor,
)
from .quaternion import (
    _canonical_quat,
    _check_nonzero_quat,
    _matrix_to_quat,
    _normalize_quat,
)

__all__ = [
    "axis_angle_to_matrix",
    "matrix_to_axis_angle",
    "matrix_to_rotvec",
    "quat_wxyz_to_rotvec",
    "rotvec_to_matrix",
    "rotvec_to_quat_wxyz",
]

# --------------------------------------------------------------------------------------------
# axis-angle and rotation vectors (exp / log maps)
# --------------------------------------------------------------------------------------------


def _exp_coefficients(theta2: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """``sin(t)/t``, ``(1 - cos t)/t^2`` and ``cos t`` of ``t = sqrt(theta2)``, series near 0."""
    small = theta2 < _EXP_SERIES_BELOW
    t2 = torch.where(small, torch.ones_like(theta2), theta2)
    t = torch.sqrt(t2)
    a = torch.where(small, 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0, torch.sin(t) / t)
    half = torch.sin(0.5 * t)
    b = torch.where(small, 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0, 2.0 * half * half / t2)
    c = torch.where(small, 1.0 - b * theta2, torch.cos(t))
    return a, b, c


def rotvec_to_matrix(rotvec: Tensor, *, check: bool = True) -> Tensor:
    """Exponential map: rotation matrix of a rotation vector (Rodrigues' formula).

    ``R = cos(t) I + sin(t)/t [v]x + (1 - cos t)/t^2 v v^T`` with ``t = |v|``; the
    coefficients use their Taylor series for ``t < 1e-2``, so the map and its gradient are
    accurate and finite at ``v = 0``.

    Args:
        rotvec: Rotation vectors ``angle * unit_axis`` (rad), (..., 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices, (..., 3, 3).
    """
    v = _tensor(rotvec, "rotvec", (3,), "rotation vectors", check)
    a, b, c = _exp_coefficients((v * v).sum(dim=-1))
    outer = v.unsqueeze(-1) * v.unsqueeze(-2)
    return (
        c[..., None, None] * _eye3(v) + a[..., None, None] * _skew(v) + b[..., None, None] * outer
    )


def axis_angle_to_matrix(axis: Tensor, angle: Tensor | float, *, check: bool = True) -> Tensor:
    """Rotation matrix of a rotation by ``angle`` about ``axis`` (Rodrigues' formula).

    ``R = I + sin(angle) [n]x + (1 - cos(angle)) (n n^T - I)`` with ``n = axis / |axis|``.
    A zero axis gives the identity.

    Args:
        axis: Rotation axes, (..., 3); need not be unit length.
        angle: Angles in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices, (..., 3, 3), leading dimensions of ``axis`` and ``angle`` broadcast.
    """
    ax = _tensor(axis, "axis", (3,), "rotation axes", check)
    th = _tensor(angle, "angle", (), "", check, like=ax)
    _same_dtype(ax, "axis", th, "angle")
    norm = _safe_norm((ax * ax).sum(dim=-1, keepdim=True))
    n = ax / torch.where(norm > 0, norm, torch.ones_like(norm))
    s = torch.sin(th)[..., None, None]
    half = torch.sin(0.5 * th)
    vers = (2.0 * half * half)[..., None, None]
    n2 = (n * n).sum(dim=-1)[..., None, None]
    outer = n.unsqueeze(-1) * n.unsqueeze(-2)
    return _eye3(ax) + s * _skew(n) + vers * (outer - n2 * _eye3(ax))


def rotvec_to_quat_wxyz(rotvec: Tensor, *, check: bool = True) -> Tensor:
    """Unit quaternion ``(w, x, y, z)`` of a rotation vector, canonical sign ``w >= 0``.

    Args:
        rotvec: Rotation vectors ``angle * unit_axis`` (rad), (..., 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Unit quaternions, (..., 4).
    """
    v = _tensor(rotvec, "rotvec", (3,), "rotation vectors", check)
    theta2 = (v * v).sum(dim=-1)
    small = theta2 < _EXP_SERIES_BELOW
    t = torch.sqrt(torch.where(small, torch.ones_like(theta2), theta2))
    w = torch.where(small, 1.0 - theta2 / 8.0 + theta2 * theta2 / 384.0, torch.cos(0.5 * t))
    k = torch.where(small, 0.5 - theta2 / 48.0 + theta2 * theta2 / 3840.0, torch.sin(0.5 * t) / t)
    return _canonical_quat(torch.cat((w.unsqueeze(-1), k.unsqueeze(-1) * v), dim=-1))


def _quat_to_rotvec(q: Tensor) -> Tensor:
    q = _canonical_quat(_normalize_quat(q))
    w, v = q[..., 0], q[..., 1:]
    s2 = (v * v).sum(dim=-1)
    small = s2 < _LOG_SERIES_BELOW
    s = torch.sqrt(torch.where(small, torch.ones_like(s2), s2))
    # 2 atan2(s, w) / s; near s = 0 (so w ~ 1) its series in t^2 = s^2 / w^2.
    w_safe = torch.where(small, w, torch.ones_like(w))
    t2 = s2 / (w_safe * w_safe)
    series = (2.0 / w_safe) * (1.0 - t2 / 3.0 + t2 * t2 / 5.0)
    k = torch.where(small, series, 2.0 * torch.atan2(s, w) / s)
    return k.unsqueeze(-1) * v


def quat_wxyz_to_rotvec(q: Tensor, *, check: bool = True) -> Tensor:
    """Rotation vector of a quaternion ``(w, x, y, z)`` (logarithm), angle in [0, pi].

    Args:
        q: Nonzero quaternions ``(w, x, y, z)``, (..., 4); normalized internally, ``q`` and
            ``-q`` give the same result.
        check: Whether to check the values for NaN/Inf and zero quaternions.

    Returns:
        Rotation vectors ``angle * unit_axis`` (rad), (..., 3).
    """
    t = _tensor(q, "q", (4,), "quaternions (w, x, y, z)", check)
    _check_nonzero_quat(t, "q", check)
    return _quat_to_rotvec(t)


def matrix_to_rotvec(R: Tensor, *, check: bool = True) -> Tensor:
    """Logarithm map: rotation vector of a rotation matrix, angle in [0, pi].

    Goes through the robust quaternion of :func:`matrix_to_quat_wxyz`: near angle pi the axis
    comes from the symmetric part via the largest diagonal entry, near angle 0 from the skew
    part, and ``angle / sin(angle / 2)`` uses its series, so the result and the gradient are
    accurate and finite at both ends. At exactly pi the sign of the axis is the canonical one
    (first nonzero component positive).

    Args:
        R: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation vectors ``angle * unit_axis`` (rad), (..., 3).
    """
    M = _tensor(R, "R", (3, 3), "rotation matrices", check)
    return _quat_to_rotvec(_matrix_to_quat(M))


def matrix_to_axis_angle(R: Tensor, *, check: bool = True) -> tuple[Tensor, Tensor]:
    """Axis and angle of a rotation matrix, angle in [0, pi].

    At angle 0 the axis is arbitrary; ``(0, 0, 1)`` is returned (with zero gradient). At angle
    pi the axis has the canonical sign (first nonzero component positive).

    Args:
        R: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``(axis, angle)``: unit axes (..., 3) and angles in radians (...).
    """
    M = _tensor(R, "R", (3, 3), "rotation matrices", check)
    q = _canonical_quat(_matrix_to_quat(M))
    w, v = q[..., 0], q[..., 1:]
    s = _safe_norm((v * v).sum(dim=-1))
    angle = 2.0 * torch.atan2(s, w)
    ok = (s > 0).unsqueeze(-1)
    ez = torch.zeros_like(v)
    ez[..., 2] = 1.0
    axis = torch.where(ok, v / torch.where(ok, s.unsqueeze(-1), torch.ones_like(v)), ez)
    return axis, angle
