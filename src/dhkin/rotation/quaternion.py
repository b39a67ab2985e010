"""Unit quaternions, stored scalar first ``(w, x, y, z)`` (the ``_wxyz`` in the names)."""

from __future__ import annotations

import torch

from .._checks import is_compiling
from ..errors import InputValueError
from ._common import Tensor, _cross, _mat, _same_dtype, _tensor

__all__ = [
    "matrix_to_quat_wxyz",
    "quat_wxyz_conjugate",
    "quat_wxyz_multiply",
    "quat_wxyz_to_matrix",
]

# --------------------------------------------------------------------------------------------
# quaternions (w, x, y, z)
# --------------------------------------------------------------------------------------------


def _canonical_quat(q: Tensor) -> Tensor:
    """Flip the sign so that w >= 0 (and the first nonzero of x, y, z > 0 when w == 0)."""
    w, x, y, z = q.unbind(-1)
    flip = (w < 0) | ((w == 0) & ((x < 0) | ((x == 0) & ((y < 0) | ((y == 0) & (z < 0))))))
    return torch.where(flip.unsqueeze(-1), -q, q)


def _normalize_quat(q: Tensor) -> Tensor:
    n = torch.linalg.vector_norm(q, dim=-1, keepdim=True)
    return q / n.clamp_min(torch.finfo(q.dtype).tiny)


def _matrix_to_quat(R: Tensor) -> Tensor:
    """Unit quaternion (either sign) of a rotation matrix, by the largest-component method.

    Each of the four candidates below equals ``4 q_k * q``; the one with the largest
    ``4 q_k^2`` (at least 1 for a rotation) is normalized, so no square root of a small or
    negative number is ever taken and the branch not taken does not touch the gradient.
    """
    m00, m01, m02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    m10, m11, m12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    m20, m21, m22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    one = torch.ones_like(m00)
    cand = _mat(
        (
            (one + m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01),
            (m21 - m12, one + m00 - m11 - m22, m01 + m10, m02 + m20),
            (m02 - m20, m01 + m10, one - m00 + m11 - m22, m12 + m21),
            (m10 - m01, m02 + m20, m12 + m21, one - m00 - m11 + m22),
        )
    )
    best = torch.diagonal(cand, dim1=-2, dim2=-1).argmax(dim=-1)
    idx = best[..., None, None].expand(*best.shape, 1, 4)
    q = torch.take_along_dim(cand, idx, dim=-2).squeeze(-2)
    return _normalize_quat(q)


def matrix_to_quat_wxyz(R: Tensor, *, check: bool = True) -> Tensor:
    """Unit quaternion of a rotation matrix, with the canonical sign ``w >= 0``.

    Robust for every rotation (Shepperd's idea: the largest of ``|w|, |x|, |y|, |z|`` is
    computed from the diagonal and the others from sums/differences of off-diagonal entries).
    A matrix that is not exactly orthonormal gives the normalized quaternion of the formula.

    Args:
        R: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Quaternions ``(w, x, y, z)``, (..., 4).
    """
    M = _tensor(R, "R", (3, 3), "rotation matrices", check)
    return _canonical_quat(_matrix_to_quat(M))


def _quat_to_matrix(q: Tensor) -> Tensor:
    w, x, y, z = q.unbind(-1)
    s = 2.0 / (q * q).sum(dim=-1)
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    one = torch.ones_like(w)
    return _mat(
        (
            (one - yy - zz, xy - wz, xz + wy),
            (xy + wz, one - xx - zz, yz - wx),
            (xz - wy, yz + wx, one - xx - yy),
        )
    )


def _check_nonzero_quat(q: Tensor, name: str, check: bool) -> None:
    if check and not is_compiling() and not bool(((q * q).sum(dim=-1) > 0).all()):
        raise InputValueError(f"{name}: expected nonzero quaternions (w, x, y, z)")


def quat_wxyz_to_matrix(q: Tensor, *, check: bool = True) -> Tensor:
    """Rotation matrix of a quaternion ``(w, x, y, z)``.

    ``q`` need not be unit length: the matrix of ``q / |q|`` is returned. ``q`` and ``-q`` give
    the same matrix.

    Args:
        q: Nonzero quaternions ``(w, x, y, z)``, (..., 4).
        check: Whether to check the values for NaN/Inf and zero quaternions.

    Returns:
        Rotation matrices, (..., 3, 3).
    """
    t = _tensor(q, "q", (4,), "quaternions (w, x, y, z)", check)
    _check_nonzero_quat(t, "q", check)
    return _quat_to_matrix(t)


def _quat_mul(p: Tensor, q: Tensor) -> Tensor:
    pw, pv = p[..., 0], p[..., 1:]
    qw, qv = q[..., 0], q[..., 1:]
    w = pw * qw - (pv * qv).sum(dim=-1)
    v = pw.unsqueeze(-1) * qv + qw.unsqueeze(-1) * pv + _cross(pv, qv)
    return torch.cat((w.unsqueeze(-1), v), dim=-1)


def quat_wxyz_multiply(p: Tensor, q: Tensor, *, check: bool = True) -> Tensor:
    """Hamilton product ``p * q``: the rotation ``q`` followed by ``p`` (``R(p) @ R(q)``).

    The result is not re-normalized or sign-canonicalized.

    Args:
        p: Quaternions ``(w, x, y, z)``, (..., 4).
        q: Quaternions ``(w, x, y, z)``, (..., 4).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Quaternions ``(w, x, y, z)``, (..., 4), leading dimensions broadcast.
    """
    a = _tensor(p, "p", (4,), "quaternions (w, x, y, z)", check)
    b = _tensor(q, "q", (4,), "quaternions (w, x, y, z)", check, like=a)
    _same_dtype(a, "p", b, "q")
    return _quat_mul(a, b)


def quat_wxyz_conjugate(q: Tensor, *, check: bool = True) -> Tensor:
    """Quaternion conjugate ``(w, -x, -y, -z)``, the inverse rotation of a unit quaternion.

    Args:
        q: Quaternions ``(w, x, y, z)``, (..., 4).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Conjugate quaternions, (..., 4).
    """
    t = _tensor(q, "q", (4,), "quaternions (w, x, y, z)", check)
    return torch.cat((t[..., :1], -t[..., 1:]), dim=-1)
