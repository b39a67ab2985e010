"""Euler and Cardan (Tait-Bryan) angles: all 12 axis sequences, intrinsic and extrinsic."""

from __future__ import annotations

import math

import torch

from ..errors import InputValueError
from ._common import _AXIS_INDEX, Tensor, _axis_rotation, _parity, _safe_norm, _tensor, _wrap
from .quaternion import (
    _canonical_quat,
    _check_nonzero_quat,
    _matrix_to_quat,
    _normalize_quat,
    _quat_mul,
)

__all__ = [
    "EULER_SEQUENCES",
    "euler_to_matrix",
    "euler_to_quat_wxyz",
    "matrix_to_euler",
    "quat_wxyz_to_euler",
]

EULER_SEQUENCES: tuple[str, ...] = tuple(
    s
    for base in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
    for s in (base.upper(), base)
)
"""The 24 valid ``seq`` strings: 6 Cardan and 6 proper Euler axis sequences, intrinsic (upper
case) and extrinsic (lower case)."""

# --------------------------------------------------------------------------------------------
# Euler / Cardan angles
# --------------------------------------------------------------------------------------------


def _parse_seq(seq: object) -> tuple[tuple[int, int, int], bool]:
    """Axis indices and whether the sequence is extrinsic, or InputValueError naming ``seq``."""
    if (
        isinstance(seq, str)
        and len(seq) == 3
        and (seq.isupper() or seq.islower())
        and all(ch.lower() in _AXIS_INDEX for ch in seq)
    ):
        i, j, k = (_AXIS_INDEX[ch.lower()] for ch in seq)
        if i != j and j != k:
            return (i, j, k), seq.islower()
    raise InputValueError(
        f"seq: expected 3 axis letters, all upper case 'XYZ' (intrinsic) or all lower case "
        f"'xyz' (extrinsic), no two adjacent equal, such as 'ZYZ' or 'xyz'; got {seq!r}"
    )


def _gimbal_tol(dtype: torch.dtype) -> float:
    """Gimbal-lock tolerance (rad) on the middle angle: scipy's 1e-7, or 32 eps if larger."""
    return max(1e-7, 32.0 * torch.finfo(dtype).eps)


def euler_to_matrix(angles: Tensor, seq: str, *, check: bool = True) -> Tensor:
    """Rotation matrix from Euler or Cardan angles (``scipy`` ``Rotation.from_euler``).

    Intrinsic ``seq="IJK"`` (upper case) gives ``R = R_I(a) @ R_J(b) @ R_K(c)``; extrinsic
    ``seq="ijk"`` (lower case) gives ``R = R_k(c) @ R_j(b) @ R_i(a)``, with
    ``angles = (a, b, c)``.

    Args:
        angles: Angles ``(a, b, c)`` in radians, (..., 3).
        seq: One of :data:`EULER_SEQUENCES`, e.g. ``"ZYZ"``, ``"zyx"``, ``"XYZ"``.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices, (..., 3, 3).

    Raises:
        InputValueError: If ``seq`` is not a valid sequence.
    """
    axes, extrinsic = _parse_seq(seq)
    ang = _tensor(angles, "angles", (3,), "of Euler angles in radians", check)
    m0, m1, m2 = (_axis_rotation(ax, ang[..., n]) for n, ax in enumerate(axes))
    return m2 @ m1 @ m0 if extrinsic else m0 @ m1 @ m2


def euler_to_quat_wxyz(angles: Tensor, seq: str, *, check: bool = True) -> Tensor:
    """Quaternion ``(w, x, y, z)`` from Euler or Cardan angles, canonical sign ``w >= 0``.

    Same convention as :func:`euler_to_matrix`.

    Args:
        angles: Angles ``(a, b, c)`` in radians, (..., 3).
        seq: One of :data:`EULER_SEQUENCES`.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Unit quaternions, (..., 4).

    Raises:
        InputValueError: If ``seq`` is not a valid sequence.
    """
    axes, extrinsic = _parse_seq(seq)
    ang = _tensor(angles, "angles", (3,), "of Euler angles in radians", check)
    quats = []
    for n, ax in enumerate(axes):
        half = 0.5 * ang[..., n]
        z = torch.zeros_like(half)
        parts = [torch.cos(half), z, z, z]
        parts[1 + ax] = torch.sin(half)
        quats.append(torch.stack(parts, dim=-1))
    q0, q1, q2 = quats
    q = _quat_mul(q2, _quat_mul(q1, q0)) if extrinsic else _quat_mul(q0, _quat_mul(q1, q2))
    return _canonical_quat(q)


def _quat_to_euler(q: Tensor, seq: str) -> Tensor:
    """Euler angles of (any-norm, nonzero) quaternions, see :func:`quat_wxyz_to_euler`.

    The angles are solved for the extrinsic sequence (an intrinsic one is the reversed
    extrinsic sequence with reversed angles). For a proper Euler sequence ``i, j, i`` with the
    third axis ``m`` and parity ``e = e(i, j, m)``, the quaternion is
    ``w = cos(b/2) cos(s)``, ``q_i = cos(b/2) sin(s)``, ``q_j = sin(b/2) cos(d)``,
    ``e q_m = sin(b/2) sin(d)`` with ``s = (a + c) / 2`` and ``d = (c - a) / 2``. A Cardan
    sequence ``i, j, k`` is reduced to the proper sequence ``i, j, i`` by the constant rotation
    of pi/2 about ``j``, which shifts ``b`` by pi/2 and maps ``c`` to ``e(i, j, k) c``
    (Bernardes and Viollet, PLoS ONE 17(11), 2022).
    """
    axes, extrinsic = _parse_seq(seq)
    i, j, k = axes if extrinsic else axes[::-1]
    q = _normalize_quat(q)
    qs = q.unbind(-1)
    w, v = qs[0], qs[1:]
    if i == k:  # proper Euler
        m = 3 - i - j
        e = _parity(i, j, m)
        a, b, c, d = w, v[i], v[j], e * v[m]
    else:  # Cardan / Tait-Bryan: quaternion of Ry(pi/2) * q, up to a factor sqrt(2)
        e = _parity(i, j, k)
        a, b, c, d = w - v[j], v[i] + e * v[k], v[j] + w, e * v[k] - v[i]

    tiny = torch.finfo(q.dtype).eps ** 2
    ab2, cd2 = a * a + b * b, c * c + d * d
    ab_ok, cd_ok = ab2 > tiny, cd2 > tiny
    zero, one = torch.zeros_like(a), torch.ones_like(a)
    half_sum = torch.atan2(torch.where(ab_ok, b, zero), torch.where(ab_ok, a, one))
    half_diff = torch.atan2(torch.where(cd_ok, d, zero), torch.where(cd_ok, c, one))
    mid = 2.0 * torch.atan2(_safe_norm(cd2), _safe_norm(ab2))  # in [0, pi]

    tol = _gimbal_tol(q.dtype)
    lock0 = mid <= tol
    lock_pi = mid >= math.pi - tol
    lock = lock0 | lock_pi
    first = half_sum - half_diff
    third = half_sum + half_diff
    # Gimbal lock: the angle that comes third in the *returned* order is set to 0.
    if extrinsic:
        first = torch.where(lock0, 2.0 * half_sum, torch.where(lock_pi, -2.0 * half_diff, first))
        third = torch.where(lock, zero, third)
    else:
        third = torch.where(lock0, 2.0 * half_sum, torch.where(lock_pi, 2.0 * half_diff, third))
        first = torch.where(lock, zero, first)
    if i != k:
        mid = mid - 0.5 * math.pi
        third = e * third
    out = (_wrap(first), mid, _wrap(third))
    return torch.stack(out if extrinsic else out[::-1], dim=-1)


def quat_wxyz_to_euler(q: Tensor, seq: str, *, check: bool = True) -> Tensor:
    """Euler or Cardan angles of a quaternion ``(w, x, y, z)``; see :func:`matrix_to_euler`.

    Args:
        q: Nonzero quaternions ``(w, x, y, z)``, (..., 4); normalized internally.
        seq: One of :data:`EULER_SEQUENCES`.
        check: Whether to check the values for NaN/Inf and zero quaternions.

    Returns:
        Angles in radians, (..., 3).

    Raises:
        InputValueError: If ``seq`` is not a valid sequence.
    """
    _parse_seq(seq)
    t = _tensor(q, "q", (4,), "quaternions (w, x, y, z)", check)
    _check_nonzero_quat(t, "q", check)
    return _quat_to_euler(t, seq)


def matrix_to_euler(R: Tensor, seq: str, *, check: bool = True) -> Tensor:
    """Euler or Cardan angles of a rotation matrix (``scipy`` ``Rotation.as_euler``).

    Inverse of :func:`euler_to_matrix` with the same ``seq`` convention. Ranges: first and
    third angles in [-pi, pi]; middle angle in [0, pi] for proper Euler sequences (``"ZYZ"``)
    and in [-pi/2, pi/2] for Cardan sequences (``"XYZ"``).

    Gimbal lock (middle angle within ``tol`` of 0 or pi for proper Euler, of +-pi/2 for Cardan;
    ``tol = 1e-7`` rad in float64 as in scipy, ``32 eps`` = 3.8e-6 rad in float32): only the
    sum or difference of the outer angles is defined, and the *third* returned angle is set to
    0 (as scipy does, without a warning). The first angle then carries the whole rotation, so
    the matrix is reproduced exactly at the lock and to within about ``tol`` inside the band.

    Computed from the quaternion with atan2 only, so it is accurate near the singularity and the
    gradient is finite everywhere (at gimbal lock it is that of the chosen branch).

    Args:
        R: Rotation matrices, (..., 3, 3).
        seq: One of :data:`EULER_SEQUENCES`.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Angles in radians, (..., 3).

    Raises:
        InputValueError: If ``seq`` is not a valid sequence.
    """
    _parse_seq(seq)
    M = _tensor(R, "R", (3, 3), "rotation matrices", check)
    return _quat_to_euler(_matrix_to_quat(M), seq)
