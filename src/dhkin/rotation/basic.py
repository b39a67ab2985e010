"""Basic rotations, skew matrices, direction cosines, SO(3) checks and angles between rotations."""

from __future__ import annotations

from typing import Any

import torch
from torch.autograd.function import once_differentiable

from ._common import (
    Tensor,
    _axis_rotation,
    _eye3,
    _mat,
    _safe_norm,
    _same_dtype,
    _skew,
    _tensor,
    _vee,
)

__all__ = [
    "direction_cosines",
    "geodesic_angle",
    "is_rotation",
    "orthonormalize",
    "rot2",
    "rotation_angle",
    "rotx",
    "roty",
    "rotz",
    "skew",
    "vee",
]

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

    Both inputs are assumed to be rotations (orthonormal, determinant +1); this is not
    checked. The angle is ``atan2(|vee(M)|, (tr M - 1) / 2)`` of ``M = R1^T R2``, so for other
    matrices it is meaningless: ``1.5 * I`` against ``I`` gives 0.
    Validate poses first (the IK solvers reject goals that are not rigid transforms).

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
