"""Homogeneous transforms and the rigid-body motion of a point.

A homogeneous transform ``T = [[R, p], [0, 0, 0, 1]]`` (..., 4, 4) holds a rotation ``R``
(..., 3, 3) and a translation ``p`` (..., 3) in metres; it maps coordinates in its own frame to
coordinates in the reference frame: ``x_ref = R @ x + p``. Points are homogeneous with
``w = 1`` (they are rotated and translated), directions (free vectors) with ``w = 0`` (they are
only rotated). Inverses use the closed form ``[R^T, -R^T p]``, never a general 4x4 inverse.

All functions are pure tensor functions batched over leading dimensions ``(...)`` that
broadcast NumPy-style, and follow the dtype and device of their first tensor argument. Dtypes
and shapes are always validated; every function but :func:`is_transform` takes a keyword
``check`` (default True) that adds NaN/Inf value checks (skipped under ``torch.compile``).

Units: positions in m, linear velocities in m/s, accelerations in m/s^2, angles in rad, angular
velocities in rad/s, angular accelerations in rad/s^2.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from ._checks import as_float_tensor, check_last_dims, is_compiling
from .errors import InputDTypeError, InputValueError
from .rotation import rotx, roty, rotz

__all__ = [
    "PointAcceleration",
    "compose",
    "from_homogeneous",
    "is_transform",
    "make_transform",
    "point_acceleration",
    "point_velocity",
    "rotation_transform",
    "to_homogeneous",
    "transform_directions",
    "transform_inverse",
    "transform_points",
    "transform_rotation",
    "transform_translation",
    "translation",
    "trotx",
    "troty",
    "trotz",
]

Tensor = torch.Tensor


def _tensor(
    x: object,
    name: str,
    dims: tuple[int, ...],
    what: str,
    check: bool,
    like: Tensor | None = None,
) -> Tensor:
    t = as_float_tensor(x, name, like=like, check=check)
    check_last_dims(t, name, dims, what)
    if like is not None and t.dtype != like.dtype:
        raise InputDTypeError(
            f"{name}: expected dtype {like.dtype} like the other inputs, got {t.dtype}"
        )
    return t


def _cross(a: Tensor, b: Tensor) -> Tensor:
    """Cross product over the last dimension, leading dimensions broadcast."""
    a, b = torch.broadcast_tensors(a, b)
    return torch.linalg.cross(a, b, dim=-1)


def _make(R: Tensor, p: Tensor) -> Tensor:
    batch = torch.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    top = torch.cat((R.expand(*batch, 3, 3), p.expand(*batch, 3).unsqueeze(-1)), dim=-1)
    bottom = torch.zeros(4, dtype=R.dtype, device=R.device)
    bottom[3] = 1.0
    return torch.cat((top, bottom.expand(*batch, 1, 4)), dim=-2)


def make_transform(R: Tensor, p: Tensor, *, check: bool = True) -> Tensor:
    """Homogeneous transform ``[[R, p], [0, 0, 0, 1]]``.

    Args:
        R: Rotation matrices, (..., 3, 3) (not checked for orthonormality).
        p: Translations in m, (..., 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4), with the leading dimensions of ``R`` and ``p`` broadcast.
    """
    Rt = _tensor(R, "R", (3, 3), "rotation matrices", check)
    pt = _tensor(p, "p", (3,), "translations", check, like=Rt)
    return _make(Rt, pt)


def translation(p: Tensor, *, check: bool = True) -> Tensor:
    """Pure translation ``[[I, p], [0, 1]]``.

    Args:
        p: Translations in m, (..., 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4).
    """
    pt = _tensor(p, "p", (3,), "translations", check)
    return _make(torch.eye(3, dtype=pt.dtype, device=pt.device), pt)


def rotation_transform(R: Tensor, *, check: bool = True) -> Tensor:
    """Pure rotation ``[[R, 0], [0, 1]]``.

    Args:
        R: Rotation matrices, (..., 3, 3).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4).
    """
    Rt = _tensor(R, "R", (3, 3), "rotation matrices", check)
    return _make(Rt, Rt.new_zeros(3))


def trotx(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Pure rotation about x as a homogeneous transform.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4).
    """
    R = rotx(theta, check=check)
    return _make(R, R.new_zeros(3))


def troty(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Pure rotation about y as a homogeneous transform.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4).
    """
    R = roty(theta, check=check)
    return _make(R, R.new_zeros(3))


def trotz(theta: Tensor | float, *, check: bool = True) -> Tensor:
    """Pure rotation about z as a homogeneous transform.

    Args:
        theta: Angle in radians, (...) tensor or float.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transforms, (..., 4, 4).
    """
    R = rotz(theta, check=check)
    return _make(R, R.new_zeros(3))


def transform_rotation(T: Tensor, *, check: bool = True) -> Tensor:
    """Rotation block of a transform.

    Args:
        T: Transforms, (..., 4, 4).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``T[..., :3, :3]``, (..., 3, 3) (a view).
    """
    return _tensor(T, "T", (4, 4), "homogeneous transforms", check)[..., :3, :3]


def transform_translation(T: Tensor, *, check: bool = True) -> Tensor:
    """Translation column of a transform, in m.

    Args:
        T: Transforms, (..., 4, 4).
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``T[..., :3, 3]``, (..., 3) (a view).
    """
    return _tensor(T, "T", (4, 4), "homogeneous transforms", check)[..., :3, 3]


def is_transform(T: Tensor, atol: float = 1e-6) -> Tensor:
    """Whether each matrix is in SE(3): rotation block in SO(3), bottom row ``[0, 0, 0, 1]``.

    NaN entries give False; values are not checked.

    Args:
        T: Matrices, (..., 4, 4).
        atol: Absolute tolerance on every entry of ``R^T R - I`` and of the bottom row.

    Returns:
        Boolean tensor, (...).
    """
    M = _tensor(T, "T", (4, 4), "homogeneous transforms", False)
    R = M[..., :3, :3]
    eye = torch.eye(3, dtype=M.dtype, device=M.device)
    orth = (R.transpose(-1, -2) @ R - eye).abs().amax(dim=(-2, -1)) <= atol
    bottom = torch.zeros(4, dtype=M.dtype, device=M.device)
    bottom[3] = 1.0
    last = (M[..., 3, :] - bottom).abs().amax(dim=-1) <= atol
    return orth & last & (torch.linalg.det(R) > 0) & torch.isfinite(M[..., :3, 3]).all(dim=-1)


def transform_inverse(T: Tensor, *, check: bool = True) -> Tensor:
    """Inverse of a rigid transform in closed form, ``[[R^T, -R^T p], [0, 1]]``.

    The rotation block is assumed orthonormal and the bottom row ``[0, 0, 0, 1]``; neither is
    checked, and the result's bottom row is exactly ``[0, 0, 0, 1]``.

    Args:
        T: Transforms, (..., 4, 4).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Inverse transforms, (..., 4, 4).
    """
    M = _tensor(T, "T", (4, 4), "homogeneous transforms", check)
    Rt = M[..., :3, :3].transpose(-1, -2)
    return _make(Rt, -(Rt @ M[..., :3, 3:4]).squeeze(-1))


def compose(*Ts: Tensor, check: bool = True) -> Tensor:
    """Product ``Ts[0] @ Ts[1] @ ... @ Ts[-1]`` of homogeneous transforms.

    Args:
        *Ts: One or more transforms, each (..., 4, 4); leading dimensions broadcast.
        check: Whether to check the values for NaN/Inf.

    Returns:
        The composed transform, (..., 4, 4).

    Raises:
        InputValueError: If no transform is given.
    """
    if not Ts:
        raise InputValueError("Ts: expected at least one transform to compose")
    first = _tensor(Ts[0], "Ts[0]", (4, 4), "homogeneous transforms", check)
    out = first
    for n, T in enumerate(Ts[1:], start=1):
        out = out @ _tensor(T, f"Ts[{n}]", (4, 4), "homogeneous transforms", check, like=first)
    return out


def transform_points(T: Tensor, p: Tensor, *, check: bool = True) -> Tensor:
    """Apply transforms to points (homogeneous ``w = 1``): ``R @ p + t``.

    Args:
        T: Transforms, (..., 4, 4).
        p: Points in m, (..., 3); leading dimensions broadcast with those of ``T`` (one
            transform (4, 4) and points (N, 3) give (N, 3)).
        check: Whether to check the values for NaN/Inf.

    Returns:
        Transformed points in m, (..., 3).
    """
    M = _tensor(T, "T", (4, 4), "homogeneous transforms", check)
    x = _tensor(p, "p", (3,), "points", check, like=M)
    return (M[..., :3, :3] @ x.unsqueeze(-1)).squeeze(-1) + M[..., :3, 3]


def transform_directions(T: Tensor, v: Tensor, *, check: bool = True) -> Tensor:
    """Apply transforms to directions (homogeneous ``w = 0``): ``R @ v``, no translation.

    Args:
        T: Transforms, (..., 4, 4).
        v: Direction (free) vectors, (..., 3); leading dimensions broadcast with ``T``.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Rotated vectors, (..., 3).
    """
    M = _tensor(T, "T", (4, 4), "homogeneous transforms", check)
    x = _tensor(v, "v", (3,), "direction vectors", check, like=M)
    return (M[..., :3, :3] @ x.unsqueeze(-1)).squeeze(-1)


def to_homogeneous(p: Tensor, w: float = 1.0, *, check: bool = True) -> Tensor:
    """Append the homogeneous coordinate ``w`` (1 for points, 0 for directions).

    Args:
        p: Points or vectors, (..., 3).
        w: Homogeneous coordinate to append.
        check: Whether to check the values for NaN/Inf.

    Returns:
        ``(x, y, z, w)``, (..., 4).
    """
    x = _tensor(p, "p", (3,), "points", check)
    return torch.cat((x, torch.full_like(x[..., :1], w)), dim=-1)


def from_homogeneous(h: Tensor, *, check: bool = True, atol: float | None = None) -> Tensor:
    """Cartesian point of homogeneous coordinates: ``(x, y, z) / w``.

    A scale ``w != 1`` is divided out, so ``(2, 4, 6, 2)`` is the point ``(1, 2, 3)``.

    Args:
        h: Homogeneous points ``(x, y, z, w)``, (..., 4), with ``w != 0``.
        check: Whether to check the values for NaN/Inf and ``w`` near 0.
        atol: ``|w| <= atol`` counts as 0 (a direction, which has no Cartesian point);
            default: the machine epsilon of the dtype.

    Returns:
        Points, (..., 3).

    Raises:
        InputValueError: If ``check`` and some ``|w| <= atol``.
    """
    x = _tensor(h, "h", (4,), "homogeneous points (x, y, z, w)", check)
    w = x[..., 3:4]
    if check and not is_compiling():
        tol = torch.finfo(x.dtype).eps if atol is None else atol
        if bool((w.abs() <= tol).any()):
            raise InputValueError(
                f"h: expected homogeneous points with w != 0, found |w| <= {tol:g} "
                "(a direction has no Cartesian point)"
            )
    return x[..., :3] / w


# --------------------------------------------------------------------------------------------
# rigid-body motion of a point (transport theorem)
# --------------------------------------------------------------------------------------------


class PointAcceleration(NamedTuple):
    """Terms of the acceleration of a point of (or moving in) a moving frame, all (..., 3) m/s^2.

    ``total = origin + tangential + centripetal + coriolis + relative``.

    Attributes:
        origin: Acceleration of the moving frame's origin, ``a_o``.
        tangential: Euler (tangential) term ``alpha x r``.
        centripetal: Centripetal term ``omega x (omega x r)`` (points towards the axis).
        coriolis: Coriolis term ``2 omega x v_rel``.
        relative: Acceleration relative to the moving frame, ``a_rel``.
        total: The sum of the five terms.
    """

    origin: Tensor
    tangential: Tensor
    centripetal: Tensor
    coriolis: Tensor
    relative: Tensor
    total: Tensor


def _vectors(
    named: list[tuple[str, object | None]], check: bool
) -> tuple[list[Tensor | None], torch.Size]:
    """Validate (..., 3) vectors (None allowed after the first) and broadcast their batch."""
    out: list[Tensor | None] = []
    first: Tensor | None = None
    for name, x in named:
        if x is None:
            out.append(None)
            continue
        t = _tensor(x, name, (3,), "vectors", check, like=first)
        first = t if first is None else first
        out.append(t)
    shape = torch.broadcast_shapes(*(t.shape for t in out if t is not None))
    return out, shape


def point_velocity(
    omega: Tensor,
    r: Tensor,
    v_origin: Tensor | None = None,
    v_rel: Tensor | None = None,
    *,
    check: bool = True,
) -> Tensor:
    """Velocity of a point of a moving frame (transport theorem): ``v_o + omega x r + v_rel``.

    All vectors are expressed in the fixed (reference) frame.

    Args:
        omega: Angular velocity of the moving frame in rad/s, (..., 3).
        r: Position of the point relative to the moving frame's origin in m, (..., 3).
        v_origin: Velocity of the moving frame's origin in m/s, (..., 3); None for 0.
        v_rel: Velocity of the point relative to the moving frame (the derivative of its
            coordinates in that frame, rotated into the fixed frame) in m/s, (..., 3);
            None for a point fixed in the moving frame.
        check: Whether to check the values for NaN/Inf.

    Returns:
        Velocity of the point in m/s, (..., 3), leading dimensions broadcast.
    """
    (w, x, vo, vr), _ = _vectors(
        [("omega", omega), ("r", r), ("v_origin", v_origin), ("v_rel", v_rel)], check
    )
    assert w is not None and x is not None
    v = _cross(w, x)
    if vo is not None:
        v = v + vo
    if vr is not None:
        v = v + vr
    return v


def point_acceleration(
    omega: Tensor,
    alpha: Tensor,
    r: Tensor,
    a_origin: Tensor | None = None,
    v_rel: Tensor | None = None,
    a_rel: Tensor | None = None,
    *,
    check: bool = True,
) -> PointAcceleration:
    """Acceleration of a point of a moving frame, term by term (transport theorem).

    ``a = a_o + alpha x r + omega x (omega x r) + 2 omega x v_rel + a_rel``, all vectors
    expressed in the fixed (reference) frame.

    Args:
        omega: Angular velocity of the moving frame in rad/s, (..., 3).
        alpha: Angular acceleration of the moving frame in rad/s^2, (..., 3).
        r: Position of the point relative to the moving frame's origin in m, (..., 3).
        a_origin: Acceleration of the moving frame's origin in m/s^2, (..., 3); None for 0.
        v_rel: Velocity of the point relative to the moving frame in m/s, (..., 3); None
            for 0.
        a_rel: Acceleration of the point relative to the moving frame in m/s^2, (..., 3);
            None for 0.
        check: Whether to check the values for NaN/Inf.

    Returns:
        A :class:`PointAcceleration` of (..., 3) tensors in m/s^2, leading dimensions
        broadcast over all inputs.
    """
    (w, al, x, ao, vr, ar), shape = _vectors(
        [
            ("omega", omega),
            ("alpha", alpha),
            ("r", r),
            ("a_origin", a_origin),
            ("v_rel", v_rel),
            ("a_rel", a_rel),
        ],
        check,
    )
    assert w is not None and al is not None and x is not None
    tangential = _cross(al, x).expand(shape)
    centripetal = _cross(w, _cross(w, x)).expand(shape)
    coriolis = w.new_zeros(shape) if vr is None else 2.0 * _cross(w, vr).expand(shape)
    origin = w.new_zeros(shape) if ao is None else ao.expand(shape)
    relative = w.new_zeros(shape) if ar is None else ar.expand(shape)
    total = origin + tangential + centripetal + coriolis + relative
    return PointAcceleration(origin, tangential, centripetal, coriolis, relative, total)
