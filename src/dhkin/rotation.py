"""Rotations in 3-D (and 2-D): basic rotations, Euler/Cardan angles, axis-angle, quaternions.

Every function is a pure tensor function, batched over arbitrary leading dimensions ``(...)``
that broadcast NumPy-style; outputs follow the dtype and device of the (first) tensor input.
Angles are in radians. A rotation matrix ``R`` (..., 3, 3) maps coordinates in the rotated
(body) frame to coordinates in the reference frame: ``p_ref = R @ p_body``.

Conventions:

- **Euler and Cardan (Tait-Bryan) angles** follow ``scipy.spatial.transform.Rotation``: ``seq``
  is three letters, upper case for intrinsic rotations (about the axes of the moving frame,
  ``"ZYZ"``: ``R = Rz(a) @ Ry(b) @ Rz(c)``) and lower case for extrinsic rotations (about the
  fixed axes, ``"zyz"``: ``R = Rz(c) @ Ry(b) @ Rz(a)``). All 12 axis sequences are accepted in
  both cases (:data:`EULER_SEQUENCES`).
- **Quaternions** are stored scalar first, ``(w, x, y, z)``, which the ``_wxyz`` in the names
  says. Quaternions returned by conversions have the canonical sign ``w >= 0`` (and, when
  ``w == 0``, the first nonzero of ``x, y, z`` positive).
- **Rotation vectors** are ``angle * unit_axis`` with the angle in radians; logarithms return
  angles in ``[0, pi]``.

Special points (angle 0 and pi, gimbal lock, the identity for :func:`geodesic_angle`) have
finite gradients by construction: every branch that is not taken is fed safe values
("safe ``where``"), and series expansions replace ``0 / 0`` forms near angle 0.

Input dtype and shape are always validated. The conversions also take a keyword ``check``
(default True) that adds NaN/Inf value checks (skipped under ``torch.compile``); pass
``check=False`` in hot loops. The predicate :func:`is_rotation` never checks values.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from torch.autograd.function import once_differentiable

from ._checks import as_float_tensor, check_last_dims, is_compiling
from .errors import InputDTypeError, InputValueError

__all__ = [
    "EULER_SEQUENCES",
    "axis_angle_to_matrix",
    "direction_cosines",
    "euler_to_matrix",
    "euler_to_quat_wxyz",
    "geodesic_angle",
    "is_rotation",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_quat_wxyz",
    "matrix_to_rotvec",
    "orthonormalize",
    "quat_wxyz_conjugate",
    "quat_wxyz_multiply",
    "quat_wxyz_to_euler",
    "quat_wxyz_to_matrix",
    "quat_wxyz_to_rotvec",
    "rot2",
    "rotation_angle",
    "rotvec_to_matrix",
    "rotvec_to_quat_wxyz",
    "rotx",
    "roty",
    "rotz",
    "skew",
    "vee",
]

Tensor = torch.Tensor

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}

EULER_SEQUENCES: tuple[str, ...] = tuple(
    s
    for base in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
    for s in (base.upper(), base)
)
"""The 24 valid ``seq`` strings: 6 Cardan and 6 proper Euler axis sequences, intrinsic (upper
case) and extrinsic (lower case)."""

# Below this squared angle (rad^2) the exp/log maps use their Taylor series.
_EXP_SERIES_BELOW = 1e-4
_LOG_SERIES_BELOW = 1e-6


# --------------------------------------------------------------------------------------------
# validation and small helpers
# --------------------------------------------------------------------------------------------


def _tensor(
    x: object,
    name: str,
    dims: tuple[int, ...],
    what: str,
    check: bool,
    like: Tensor | None = None,
) -> Tensor:
    """Floating tensor with trailing dimensions ``dims``, or a named error."""
    t = as_float_tensor(x, name, like=like, check=check)
    if dims:
        check_last_dims(t, name, dims, what)
    return t


def _same_dtype(a: Tensor, a_name: str, b: Tensor, b_name: str) -> None:
    if a.dtype != b.dtype:
        raise InputDTypeError(
            f"{b_name}: expected the dtype of {a_name} ({a.dtype}), got {b.dtype}"
        )


def _mat(rows: tuple[tuple[Tensor, ...], ...]) -> Tensor:
    """Stack equally shaped entries, row-major, into (..., r, c) matrices."""
    n_rows, n_cols = len(rows), len(rows[0])
    flat = torch.stack([e for row in rows for e in row], dim=-1)
    return flat.unflatten(-1, (n_rows, n_cols))


def _safe_norm(sq: Tensor) -> Tensor:
    """``sqrt(sq)`` with zero value and zero gradient where ``sq`` is (numerically) zero."""
    ok = sq > torch.finfo(sq.dtype).tiny
    return torch.where(
        ok, torch.sqrt(torch.where(ok, sq, torch.ones_like(sq))), torch.zeros_like(sq)
    )


def _wrap(angle: Tensor) -> Tensor:
    """Wrap angles into [-pi, pi)."""
    return torch.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


def _parity(i: int, j: int, k: int) -> float:
    """+1 if (i, j, k) is a cyclic permutation of (0, 1, 2), else -1 (i, j, k distinct)."""
    return 1.0 if (j - i) % 3 == 1 else -1.0


def _cross(a: Tensor, b: Tensor) -> Tensor:
    """Cross product over the last dimension, leading dimensions broadcast."""
    a, b = torch.broadcast_tensors(a, b)
    return torch.linalg.cross(a, b, dim=-1)


def _axis_rotation(axis: int, theta: Tensor) -> Tensor:
    c, s = torch.cos(theta), torch.sin(theta)
    o, z = torch.ones_like(theta), torch.zeros_like(theta)
    if axis == 0:
        return _mat(((o, z, z), (z, c, -s), (z, s, c)))
    if axis == 1:
        return _mat(((c, z, s), (z, o, z), (-s, z, c)))
    return _mat(((c, -s, z), (s, c, z), (z, z, o)))


def _eye3(like: Tensor) -> Tensor:
    return torch.eye(3, dtype=like.dtype, device=like.device)


def _skew(v: Tensor) -> Tensor:
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return _mat(((o, -z, y), (z, o, -x), (-y, x, o)))


def _vee(S: Tensor) -> Tensor:
    return 0.5 * torch.stack(
        (
            S[..., 2, 1] - S[..., 1, 2],
            S[..., 0, 2] - S[..., 2, 0],
            S[..., 1, 0] - S[..., 0, 1],
        ),
        dim=-1,
    )


# --------------------------------------------------------------------------------------------
# basic rotations, skew, direction cosines
# --------------------------------------------------------------------------------------------


def rotx(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Basic rotation about the x axis.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices ``[[1, 0, 0], [0, c, -s], [0, s, c]]``, (..., 3, 3).
    """
    return _axis_rotation(0, _tensor(theta, "theta", (), "", check))


def roty(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Basic rotation about the y axis.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices ``[[c, 0, s], [0, 1, 0], [-s, 0, c]]``, (..., 3, 3).
    """
    return _axis_rotation(1, _tensor(theta, "theta", (), "", check))


def rotz(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Basic rotation about the z axis.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices ``[[c, -s, 0], [s, c, 0], [0, 0, 1]]``, (..., 3, 3).
    """
    return _axis_rotation(2, _tensor(theta, "theta", (), "", check))


def rot2(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Planar rotation by ``theta`` (counter-clockwise).

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices ``[[c, -s], [s, c]]``, (..., 2, 2).
    """
    t = _tensor(theta, "theta", (), "", check)
    c, s = torch.cos(t), torch.sin(t)
    return _mat(((c, -s), (s, c)))


def skew(v: Tensor, *, check: bool = True) -> Tensor:
    """Skew-symmetric (cross-product) matrix: ``skew(v) @ u == cross(v, u)``.

    Args:
        v: Vectors, (..., 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``[[0, -z, y], [z, 0, -x], [-y, x, 0]]``, (..., 3, 3).
    """
    return _skew(_tensor(v, "v", (3,), "of 3-vectors", check))


def vee(S: Tensor, *, check: bool = True) -> Tensor:
    """Inverse of :func:`skew`: the vector of the skew-symmetric part of ``S``.

    Returns ``vee((S - S^T) / 2)``, which equals ``v`` for ``S = skew(v)`` and is the natural
    projection for a matrix that is skew-symmetric only up to round-off.

    Args:
        S: Matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``((S21 - S12) / 2, (S02 - S20) / 2, (S10 - S01) / 2)``, (..., 3).
    """
    return _vee(_tensor(S, "S", (3, 3), "matrices", check))


def direction_cosines(frame_a: Tensor, frame_b: Tensor, *, check: bool = True) -> Tensor:
    """Rotation matrix ``R_ab`` from the unit axis vectors of two frames (direction cosines).

    Both frames are given by their unit axis vectors ``x, y, z`` as the *columns* of a matrix,
    all expressed in one common frame. The entries are the cosines of the angles between the
    axes, ``R_ab[i, j] = a_i . b_j``, that is ``R_ab = frame_a^T @ frame_b``. Column ``j`` of
    ``R_ab`` is axis ``b_j`` expressed in frame ``a``, so ``R_ab`` maps coordinates in ``b`` to
    coordinates in ``a``: ``p_a = R_ab @ p_b`` (the rotation of frame ``b`` relative to ``a``).

    Args:
        frame_a: Axes ``[a_x | a_y | a_z]`` of frame a as columns, (..., 3, 3).
        frame_b: Axes ``[b_x | b_y | b_z]`` of frame b as columns, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``R_ab``, (..., 3, 3), leading dimensions broadcast.
    """
    A = _tensor(frame_a, "frame_a", (3, 3), "of axis columns", check)
    B = _tensor(frame_b, "frame_b", (3, 3), "of axis columns", check, like=A)
    _same_dtype(A, "frame_a", B, "frame_b")
    return A.transpose(-1, -2) @ B


def is_rotation(R: Tensor, atol: float = 1e-6) -> Tensor:
    """Whether each matrix is a rotation: ``R^T R = I`` within ``atol`` and ``det R > 0``.

    NaN entries give False; values are not checked.

    Args:
        R: Matrices, (..., 3, 3).
        atol: Absolute tolerance on every entry of ``R^T R - I``.

    Returns:
        Boolean tensor, (...).
    """
    M = _tensor(R, "R", (3, 3), "rotation matrices", False)
    err = (M.transpose(-1, -2) @ M - _eye3(M)).abs().amax(dim=(-2, -1))
    return (err <= atol) & (torch.linalg.det(M) > 0)


class _NearestRotation(torch.autograd.Function):
    """Nearest rotation in the Frobenius norm, with a backward that is finite at rotations.

    The forward pass is an SVD with the determinant fixed. The backward pass differentiates
    the optimality condition ``Q^T M`` symmetric: with ``P = Q^T M`` and ``dQ = Q [w]x``,
    ``vee(Q^T dM - dM^T Q) = (tr(P) I - P) w``, whose matrix has the eigenvalues
    ``s_j + s_k`` (sums of the sign-fixed singular values) and stays invertible when singular
    values repeat -- unlike the generic SVD backward, which divides by their differences.
    """

    @staticmethod
    def forward(ctx: Any, M: Tensor) -> Tensor:
        U, S, Vh = torch.linalg.svd(M)
        d = torch.sign(torch.linalg.det(U) * torch.linalg.det(Vh))
        d = torch.where(d == 0, torch.ones_like(d), d)
        fix = torch.stack((torch.ones_like(d), torch.ones_like(d), d), dim=-1)
        Q = (U * fix.unsqueeze(-2)) @ Vh
        sig = S * fix
        kappa = sig.sum(dim=-1, keepdim=True) - sig
        ctx.save_for_backward(Q, Vh, kappa)
        return Q

    @staticmethod
    @once_differentiable
    def backward(ctx: Any, G: Tensor) -> Tensor:
        Q, Vh, kappa = ctx.saved_tensors
        N = Q.transpose(-1, -2) @ G
        g = 2.0 * _vee(N)  # vee(N - N^T)
        ok = kappa.abs() > torch.finfo(kappa.dtype).eps
        inv = torch.where(ok, 1.0 / torch.where(ok, kappa, torch.ones_like(kappa)), 0.0)
        h = (Vh.transpose(-1, -2) @ ((Vh @ g.unsqueeze(-1)) * inv.unsqueeze(-1))).squeeze(-1)
        return Q @ _skew(h)


def orthonormalize(R: Tensor, *, check: bool = True) -> Tensor:
    """Nearest rotation matrix (in the Frobenius norm), for example to remove numerical drift.

    Computed from the SVD ``R = U S V^T`` as ``U diag(1, 1, det(U V^T)) V^T``, so the result
    is a proper rotation (det = +1) even for a reflection. Gradients are exact and finite also
    at exact rotations (a custom backward; no second derivatives).

    Args:
        R: Matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotation matrices, (..., 3, 3).
    """
    M = _tensor(R, "R", (3, 3), "matrices", check)
    out: Tensor = _NearestRotation.apply(M)
    return out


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


# --------------------------------------------------------------------------------------------
# angles between rotations
# --------------------------------------------------------------------------------------------


def _rotation_angle(R: Tensor) -> Tensor:
    cos = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    w = _vee(R)
    sin = _safe_norm((w * w).sum(dim=-1))
    return torch.atan2(sin, cos)


def rotation_angle(R: Tensor, *, check: bool = True) -> Tensor:
    """Rotation angle of a rotation matrix, in [0, pi].

    ``atan2(|vee(R)|, (tr R - 1) / 2)``: accurate over the whole range (unlike ``acos``) with a
    finite gradient everywhere; at the identity the gradient is 0.

    Args:
        R: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Angles in radians, (...).
    """
    return _rotation_angle(_tensor(R, "R", (3, 3), "rotation matrices", check))


def geodesic_angle(R1: Tensor, R2: Tensor, *, check: bool = True) -> Tensor:
    """Geodesic distance on SO(3): the rotation angle of ``R1^T @ R2``, in [0, pi].

    This is the ``rot_err`` of IK. Finite gradient everywhere, 0 at ``R1 == R2``.

    Args:
        R1: Rotation matrices, (..., 3, 3).
        R2: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Angles in radians, (...), leading dimensions broadcast.
    """
    A = _tensor(R1, "R1", (3, 3), "rotation matrices", check)
    B = _tensor(R2, "R2", (3, 3), "rotation matrices", check, like=A)
    _same_dtype(A, "R1", B, "R2")
    return _rotation_angle(A.transpose(-1, -2) @ B)
