"""Cartesian paths: geometry of the tool pose without time.

Every path is a pose ``X(u)`` of one parameter ``u`` in [0, 1] that is proportional to the arc
length travelled by the pose's origin, ``s = u * length``, so a constant ``u̇`` is a constant tool
speed. :meth:`CartesianPath.evaluate` returns the poses and their first and second derivatives
with respect to ``u`` as twists in the world frame, rows ``(v, w)``:

- :func:`line`: straight line between two poses, position interpolated linearly and orientation
  by SLERP, ``R(u) = R0 exp(u log(R0ᵀ R1))`` (the shortest rotation, constant angular velocity).
- :func:`arc`, :func:`arc_through`: a circular arc about an axis (centre, axis and angle, or three
  points); the orientation turns with the arc (``"rotate"``, so a tool normal to a cylinder stays
  normal) or stays fixed.
- :func:`polyline`: straight segments through vertices (poses, or points with one orientation);
  the direction changes abruptly at the corners, so
  :func:`~dhkin.trajectory.cartesian_trajectory` stops there (default) or blends them.
- :func:`curve`: a smooth (C2) curve through sampled points, a natural cubic spline
  re-parameterised by its arc length, e.g. a measured surface profile.

Orientation along polylines and curves is interpolated by SLERP between the vertices' rotations,
proportionally to arc length.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal, NamedTuple

import torch

from .._checks import as_float_tensor, check_last_dims, check_rigid
from ..errors import InputShapeError, InputValueError
from ..rotation import axis_angle_to_matrix, matrix_to_rotvec, rotvec_to_matrix
from . import _spline
from ._common import as_like, safe_div

__all__ = [
    "ArcPath",
    "CartesianPath",
    "CurvePath",
    "LinePath",
    "PathSample",
    "PolylinePath",
    "arc",
    "arc_through",
    "curve",
    "line",
    "polyline",
]

Tensor = torch.Tensor
Orientation = Literal["rotate", "fixed"]


class PathSample(NamedTuple):
    """Poses along a path and their derivatives with respect to the parameter ``u``.

    Attributes:
        pose: (..., S, 4, 4).
        d1: ``(dp/du, w_u)`` (..., S, 6): the world-frame twist per unit ``u``.
        d2: Its derivative with respect to ``u``, (..., S, 6).
    """

    pose: Tensor
    d1: Tensor
    d2: Tensor


class CartesianPath(ABC):
    """A path of tool poses, parameterised by ``u`` in [0, 1] proportional to arc length."""

    @property
    @abstractmethod
    def length(self) -> Tensor:
        """Arc length travelled by the origin, (...) m."""

    @abstractmethod
    def evaluate(self, u: Tensor) -> PathSample:
        """Poses and derivatives at parameters ``u``, (S,) or (..., S), in [0, 1]."""

    def sample(self, samples: int) -> Tensor:
        """Poses at ``samples`` equally spaced arc lengths, (..., samples, 4, 4)."""
        u = torch.linspace(0.0, 1.0, samples, dtype=self.length.dtype, device=self.length.device)
        return self.evaluate(u).pose


# ------------------------------------------------------------------------------------ helpers


def _pose(x: object, name: str, check: bool = True) -> Tensor:
    """Poses (..., 4, 4), checked to be rigid transforms unless ``check`` is False."""
    t = as_float_tensor(x, name, check=check)
    check_last_dims(t, name, (4, 4), "homogeneous transforms")
    if check:
        check_rigid(t, name, error=InputValueError)
    return t


def _check_rotation(R: Tensor, name: str) -> None:
    """Raise :class:`InputValueError` unless every (3, 3) matrix of ``R`` is a rotation."""
    T = torch.zeros(*R.shape[:-2], 4, 4, dtype=R.dtype, device=R.device)
    T[..., :3, :3] = R.detach()
    T[..., 3, 3] = 1.0
    check_rigid(T, name, error=InputValueError)


def _point(x: object, name: str, like: Tensor) -> Tensor:
    t = as_like(x, name, like=like)
    check_last_dims(t, name, (3,), "points (m)")
    return t


def _make(R: Tensor, p: Tensor) -> Tensor:
    batch = torch.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    top = torch.cat((R.expand(*batch, 3, 3), p.expand(*batch, 3).unsqueeze(-1)), dim=-1)
    bottom = torch.zeros(4, dtype=R.dtype, device=R.device)
    bottom[3] = 1.0
    return torch.cat((top, bottom.expand(*batch, 1, 4)), dim=-2)


def _u(u: object, like: Tensor) -> Tensor:
    t = as_like(u, "u", like=like, check=False)
    if t.dim() == 0:
        t = t.unsqueeze(0)
    return t


def _cross(a: Tensor, b: Tensor) -> Tensor:
    a, b = torch.broadcast_tensors(a, b)
    return torch.linalg.cross(a, b, dim=-1)


def _relative_rotvec(Ra: Tensor, Rb: Tensor) -> Tensor:
    """Body-frame rotation vector ``log(Raᵀ Rb)``."""
    return matrix_to_rotvec(Ra.transpose(-1, -2) @ Rb, check=False)


def _gather(x: Tensor, idx: Tensor, trailing: int) -> Tensor:
    """``x[..., idx, *trailing]`` for batched ``idx`` (..., S); x (..., K, *trailing)."""
    shape = x.shape[-trailing:] if trailing else torch.Size()
    batch = torch.broadcast_shapes(x.shape[: x.dim() - trailing - 1], idx.shape[:-1])
    xe = x.expand(*batch, x.shape[x.dim() - trailing - 1], *shape)
    ie = idx.expand(*batch, idx.shape[-1])
    ie = ie.reshape(*ie.shape, *([1] * trailing)).expand(*ie.shape, *shape)
    return torch.take_along_dim(xe, ie, dim=-1 - trailing)


# ------------------------------------------------------------------------------------- line


@dataclass(frozen=True, eq=False)
class LinePath(CartesianPath):
    """Straight line between two poses (use :func:`line`).

    Attributes:
        p0: Start position, (..., 3) m.
        dp: Displacement, (..., 3) m.
        R0: Start rotation, (..., 3, 3).
        rot: Body-frame rotation vector ``log(R0ᵀ R1)``, (..., 3) rad.
    """

    p0: Tensor
    dp: Tensor
    R0: Tensor
    rot: Tensor

    @property
    def length(self) -> Tensor:
        """Distance between the two origins, (...) m."""
        return torch.linalg.vector_norm(self.dp, dim=-1)

    def evaluate(self, u: Tensor) -> PathSample:
        """Poses and derivatives at ``u`` (S,) or (..., S)."""
        uu = _u(u, self.p0).unsqueeze(-1)  # (..., S, 1)
        p = self.p0.unsqueeze(-2) + uu * self.dp.unsqueeze(-2)
        R = self.R0.unsqueeze(-3) @ rotvec_to_matrix(uu * self.rot.unsqueeze(-2), check=False)
        w = (self.R0 @ self.rot.unsqueeze(-1)).squeeze(-1)
        d1 = torch.cat((self.dp, w), dim=-1).unsqueeze(-2)
        batch = torch.broadcast_shapes(p.shape[:-1], R.shape[:-2])
        d1 = d1.expand(*batch, 6)
        return PathSample(_make(R, p), d1, torch.zeros_like(d1))


def line(start: Tensor, end: Tensor, *, check: bool = True) -> LinePath:
    """Straight-line path between two poses: position lerp, orientation SLERP.

    Args:
        start: Start pose, (..., 4, 4).
        end: End pose, (..., 4, 4).
        check: Check the inputs for NaN and Inf, and that poses (and rotations) are rigid
            (within 1e-6 per entry of ``R^T R = I`` and the last row in float64, 1e-4 in
            float32; else :class:`~dhkin.errors.InputValueError`).

    Returns:
        A :class:`LinePath`; ``u`` runs from ``start`` (0) to ``end`` (1), proportional to the
        distance travelled (and to the rotation angle).
    """
    T0 = _pose(start, "start", check)
    T1 = _pose(end, "end", check).to(T0.dtype)
    R0, R1 = T0[..., :3, :3], T1[..., :3, :3]
    return LinePath(
        p0=T0[..., :3, 3],
        dp=T1[..., :3, 3] - T0[..., :3, 3],
        R0=R0,
        rot=_relative_rotvec(R0, R1),
    )


# -------------------------------------------------------------------------------------- arc


@dataclass(frozen=True, eq=False)
class ArcPath(CartesianPath):
    """Circular arc about an axis (use :func:`arc` or :func:`arc_through`).

    Attributes:
        center: A point on the axis, (..., 3) m.
        axis: Unit axis, (..., 3); the arc turns by ``angle`` about it (right hand).
        angle: Turning angle, (...) rad (negative turns the other way).
        start: Start pose, (..., 4, 4).
        rotate: Whether the orientation turns with the arc.
    """

    center: Tensor
    axis: Tensor
    angle: Tensor
    start: Tensor
    rotate: bool = True

    @property
    def radius(self) -> Tensor:
        """Distance of the start point from the axis, (...) m."""
        rho = self.start[..., :3, 3] - self.center
        perp = rho - (rho * self.axis).sum(-1, keepdim=True) * self.axis
        return torch.linalg.vector_norm(perp, dim=-1)

    @property
    def length(self) -> Tensor:
        """Arc length ``|angle| * radius``, (...) m."""
        return self.angle.abs() * self.radius

    def evaluate(self, u: Tensor) -> PathSample:
        """Poses and derivatives at ``u`` (S,) or (..., S)."""
        uu = _u(u, self.center)
        phi = self.angle.unsqueeze(-1)
        n = self.axis.unsqueeze(-2)  # (..., 1, 3)
        Rot = axis_angle_to_matrix(n, uu * phi, check=False)  # (..., S, 3, 3)
        c = self.center.unsqueeze(-2)
        rho = (self.start[..., :3, 3] - self.center).unsqueeze(-2)
        arm = (Rot @ rho.unsqueeze(-1)).squeeze(-1)  # p - c
        p = c + arm
        R0 = self.start[..., :3, :3].unsqueeze(-3)
        R = Rot @ R0 if self.rotate else R0.expand_as(Rot)
        ph = phi.unsqueeze(-1)
        v = ph * _cross(n, arm)
        dv = ph * ph * _cross(n, _cross(n, arm))
        w = (ph * n).expand_as(v) if self.rotate else torch.zeros_like(v)
        d1 = torch.cat((v, w), dim=-1)
        d2 = torch.cat((dv, torch.zeros_like(dv)), dim=-1)
        return PathSample(_make(R, p), d1, d2)


def _unit_axis(axis: Tensor) -> Tensor:
    norm = torch.linalg.vector_norm(axis, dim=-1, keepdim=True)
    if bool((norm <= 0).any()):
        raise InputValueError("axis: expected nonzero axes")
    return axis / norm


def _orientation_flag(orientation: str) -> bool:
    if orientation not in ("rotate", "fixed"):
        raise InputValueError(f"orientation: expected 'rotate' or 'fixed', got {orientation!r}")
    return orientation == "rotate"


def arc(
    start: Tensor,
    center: Tensor,
    axis: Tensor,
    angle: Tensor | float,
    *,
    orientation: Orientation = "rotate",
    check: bool = True,
) -> ArcPath:
    """Circular arc from a start pose about an axis through ``center``.

    The origin moves on the circle through the start point about the axis (in the plane through
    the start point normal to the axis).

    Args:
        start: Start pose, (..., 4, 4).
        center: A point on the rotation axis, (..., 3) m.
        axis: Axis direction, (..., 3) (normalized here).
        angle: Turning angle, float or (...) rad, right-handed about ``axis``.
        orientation: ``"rotate"``: the orientation turns with the arc; ``"fixed"``: it stays.
        check: Check the inputs for NaN and Inf, and that poses (and rotations) are rigid
            (within 1e-6 per entry of ``R^T R = I`` and the last row in float64, 1e-4 in
            float32; else :class:`~dhkin.errors.InputValueError`).

    Returns:
        An :class:`ArcPath`.
    """
    T0 = _pose(start, "start", check)
    c = _point(center, "center", T0)
    n = _unit_axis(_point(axis, "axis", T0))
    phi = as_like(angle, "angle", like=T0)
    return ArcPath(center=c, axis=n, angle=phi, start=T0, rotate=_orientation_flag(orientation))


def arc_through(
    start: Tensor,
    via: Tensor,
    end: Tensor,
    *,
    orientation: Orientation = "rotate",
    check: bool = True,
) -> ArcPath:
    """Circular arc from a start pose through a via point to an end point.

    Args:
        start: Start pose, (..., 4, 4); its origin is the first point of the arc.
        via: A point the arc passes between start and end, (..., 3) m.
        end: The last point, (..., 3) m.
        orientation: ``"rotate"`` (turns with the arc) or ``"fixed"``.
        check: Check the inputs for NaN and Inf, and that poses (and rotations) are rigid
            (within 1e-6 per entry of ``R^T R = I`` and the last row in float64, 1e-4 in
            float32; else :class:`~dhkin.errors.InputValueError`).

    Returns:
        An :class:`ArcPath` with angle in (0, 2π).

    Raises:
        InputValueError: The three points are collinear (or coincide).
    """
    T0 = _pose(start, "start", check)
    a = T0[..., :3, 3]
    b = _point(via, "via", T0)
    c = _point(end, "end", T0)
    u1, u2 = b - a, c - a
    w = _cross(u1, u2)
    w2 = (w * w).sum(-1, keepdim=True)
    scale = ((u1 * u1).sum(-1) + (u2 * u2).sum(-1)).unsqueeze(-1)
    if bool((w2 <= 1e-24 * scale * scale).any()):
        raise InputValueError("via, end: the three points are collinear; no circle through them")
    l1 = (u1 * u1).sum(-1, keepdim=True)
    l2 = (u2 * u2).sum(-1, keepdim=True)
    center = a + _cross(l1 * u2 - l2 * u1, w) / (2.0 * w2)
    n = w / torch.sqrt(w2)
    ra, rc = a - center, c - center
    sin = (_cross(ra, rc) * n).sum(-1)
    cos = (ra * rc).sum(-1)
    phi = torch.remainder(torch.atan2(sin, cos), 2.0 * math.pi)
    return ArcPath(
        center=center, axis=n, angle=phi, start=T0, rotate=_orientation_flag(orientation)
    )


# ------------------------------------------------------------------------ polyline and curve


def _vertices(vertices: Tensor, orientation: Tensor | None, check: bool) -> tuple[Tensor, Tensor]:
    V = as_float_tensor(vertices, "vertices", check=check)
    if V.dim() >= 3 and tuple(V.shape[-2:]) == (4, 4):
        if orientation is not None:
            raise InputValueError("orientation: give it only with (..., K, 3) points, not poses")
        if check:
            check_rigid(V, "vertices", error=InputValueError)
        P, R = V[..., :3, 3], V[..., :3, :3]
    elif V.dim() >= 2 and V.shape[-1] == 3:
        P = V
        if orientation is None:
            R = torch.eye(3, dtype=V.dtype, device=V.device)
        else:
            R = as_like(orientation, "orientation", like=V, check=check)
            check_last_dims(R, "orientation", (3, 3), "a rotation matrix")
            if check:
                _check_rotation(R, "orientation")
        if R.dim() != P.dim() + 1:  # one rotation for the whole path
            R = R.unsqueeze(-3)
        elif R.shape[-3] != P.shape[-2]:
            raise InputShapeError(
                f"orientation: expected (..., 3, 3) or (..., {P.shape[-2]}, 3, 3) rotations, "
                f"got {tuple(R.shape)}"
            )
    else:
        raise InputShapeError(
            f"vertices: expected poses (..., K, 4, 4) or points (..., K, 3), got {tuple(V.shape)}"
        )
    if P.shape[-2] < 2:
        raise InputShapeError(f"vertices: expected at least 2 vertices, got {P.shape[-2]}")
    batch = torch.broadcast_shapes(P.shape[:-2], R.shape[:-3])
    K = P.shape[-2]
    return P.expand(*batch, K, 3), R.expand(*batch, K, 3, 3)


def _segment_rotations(R: Tensor) -> tuple[Tensor, Tensor]:
    """Per segment: body rotation vectors (..., K-1, 3) and their world-frame form."""
    rb = _relative_rotvec(R[..., :-1, :, :], R[..., 1:, :, :])
    rw = (R[..., :-1, :, :] @ rb.unsqueeze(-1)).squeeze(-1)
    return rb, rw


@dataclass(frozen=True, eq=False)
class PolylinePath(CartesianPath):
    """Straight segments through vertices (use :func:`polyline`).

    Attributes:
        points: Vertex positions, (..., K, 3) m.
        rotations: Vertex rotations, (..., K, 3, 3).
        cumulative: Arc length at each vertex, (..., K) m.
    """

    points: Tensor
    rotations: Tensor
    cumulative: Tensor

    @property
    def length(self) -> Tensor:
        """Total length, (...) m."""
        return self.cumulative[..., -1]

    def evaluate(self, u: Tensor) -> PathSample:
        """Poses and derivatives at ``u`` (S,) or (..., S)."""
        L = self.length.unsqueeze(-1)
        s = _u(u, self.points) * L  # (..., S)
        cum = self.cumulative
        batch = torch.broadcast_shapes(cum.shape[:-1], s.shape[:-1])
        cum_e = cum.expand(*batch, cum.shape[-1])
        s = s.expand(*batch, s.shape[-1])
        idx = torch.searchsorted(cum_e[..., 1:-1].contiguous(), s.contiguous(), right=True)
        return self.at_length(s, idx)

    def at_length(self, s: Tensor, idx: Tensor) -> PathSample:
        """Poses and derivatives (per unit ``u``) at arc lengths ``s`` on given segments.

        Args:
            s: Arc lengths from the start, (..., S) m.
            idx: Segment of each sample, (..., S) int64 in [0, K - 1): where ``s`` sits on a
                vertex, the caller says which of its two segments the derivatives belong to.

        Returns:
            A :class:`PathSample` (``d2`` is zero: the segments are straight).
        """
        L = self.length.unsqueeze(-1)
        cum = self.cumulative
        seg = cum[..., 1:] - cum[..., :-1]
        ell = _gather(seg, idx, 0)
        s0 = _gather(cum, idx, 0)
        f = torch.clamp(safe_div(s - s0, ell), 0.0, 1.0).unsqueeze(-1)
        P0 = _gather(self.points, idx, 1)
        dP = _gather(self.points[..., 1:, :] - self.points[..., :-1, :], idx, 1)
        R0 = _gather(self.rotations, idx, 2)
        rb, rw = _segment_rotations(self.rotations)
        rb_i, rw_i = _gather(rb, idx, 1), _gather(rw, idx, 1)
        p = P0 + f * dP
        R = R0 @ rotvec_to_matrix(f * rb_i, check=False)
        k = safe_div(L, ell).unsqueeze(-1)
        d1 = torch.cat((k * dP, k * rw_i), dim=-1)
        return PathSample(_make(R, p), d1, torch.zeros_like(d1))


def polyline(
    vertices: Tensor, orientation: Tensor | None = None, *, check: bool = True
) -> PolylinePath:
    """Polyline path through vertices, parameterised by arc length.

    Args:
        vertices: Poses (..., K, 4, 4), or points (..., K, 3) m; K >= 2.
        orientation: For points: one rotation (..., 3, 3) held along the path, or one per
            vertex (..., K, 3, 3); default the identity.
        check: Check the inputs for NaN and Inf, and that poses (and rotations) are rigid
            (within 1e-6 per entry of ``R^T R = I`` and the last row in float64, 1e-4 in
            float32; else :class:`~dhkin.errors.InputValueError`).

    Returns:
        A :class:`PolylinePath`. Zero-length segments are skipped.

    Raises:
        InputValueError: The polyline has zero length.
    """
    P, R = _vertices(vertices, orientation, check)
    seg = torch.linalg.vector_norm(P[..., 1:, :] - P[..., :-1, :], dim=-1)
    cum = torch.cat((torch.zeros_like(seg[..., :1]), torch.cumsum(seg, dim=-1)), dim=-1)
    if bool((cum[..., -1] <= 0).any()):
        raise InputValueError("vertices: the polyline has zero length")
    return PolylinePath(points=P, rotations=R, cumulative=cum)


# Gauss-Legendre nodes and weights on [-1, 1], 8 points (exact for degree 15 polynomials).
_GL_X = (
    -0.9602898564975363,
    -0.7966664774136267,
    -0.5255324099163290,
    -0.1834346424956498,
    0.1834346424956498,
    0.5255324099163290,
    0.7966664774136267,
    0.9602898564975363,
)
_GL_W = (
    0.1012285362903763,
    0.2223810344533745,
    0.3137066458778873,
    0.3626837833783620,
    0.3626837833783620,
    0.3137066458778873,
    0.2223810344533745,
    0.1012285362903763,
)
_NEWTON_STEPS = 8


def _arc_integral(sp: _spline.Spline, x0: Tensor, tau: Tensor) -> Tensor:
    """``∫_0^tau |y'(x0 + x)| dx`` by 8-point Gauss-Legendre, for x0, tau (..., S)."""
    gx = torch.tensor(_GL_X, dtype=tau.dtype, device=tau.device)
    gw = torch.tensor(_GL_W, dtype=tau.dtype, device=tau.device)
    xs = x0.unsqueeze(-1) + 0.5 * tau.unsqueeze(-1) * (gx + 1.0)  # (..., S, 8)
    shape = xs.shape
    _, der, _ = _spline.evaluate(sp, xs.reshape(*shape[:-2], -1))
    speed = torch.linalg.vector_norm(der, dim=-1).reshape(shape)
    return 0.5 * tau * (speed * gw).sum(-1)


@dataclass(frozen=True, eq=False)
class CurvePath(CartesianPath):
    """Smooth curve through sampled points, by arc length (use :func:`curve`).

    Attributes:
        spline: Natural cubic spline of the positions over chord-length knots.
        rotations: Vertex rotations, (..., K, 3, 3).
        cumulative: Arc length at each vertex along the spline, (..., K) m.
    """

    spline: _spline.Spline
    rotations: Tensor
    cumulative: Tensor

    @property
    def length(self) -> Tensor:
        """Total arc length, (...) m."""
        return self.cumulative[..., -1]

    def evaluate(self, u: Tensor) -> PathSample:
        """Poses and derivatives at ``u`` (S,) or (..., S)."""
        sp, cum = self.spline, self.cumulative
        L = self.length.unsqueeze(-1)
        s = _u(u, cum) * L
        batch = torch.broadcast_shapes(cum.shape[:-1], s.shape[:-1])
        cum_e = cum.expand(*batch, cum.shape[-1])
        s = s.expand(*batch, s.shape[-1])
        idx = torch.searchsorted(cum_e[..., 1:-1].contiguous(), s.contiguous(), right=True)
        s0 = _gather(cum, idx, 0)
        ell = _gather(cum[..., 1:] - cum[..., :-1], idx, 0)
        x0 = _gather(sp.x, idx, 0)
        h = _gather(sp.x[..., 1:] - sp.x[..., :-1], idx, 0)
        target = torch.clamp(s - s0, min=0.0)
        tau = h * torch.clamp(safe_div(target, ell), 0.0, 1.0)
        for _ in range(_NEWTON_STEPS):
            g = _arc_integral(sp, x0, tau) - target
            _, der, _ = _spline.evaluate(sp, x0 + tau)
            speed = torch.linalg.vector_norm(der, dim=-1)
            tau = torch.minimum(torch.clamp(tau - safe_div(g, speed), min=0.0), h)
        val, der, sec = _spline.evaluate(sp, x0 + tau)
        speed = torch.linalg.vector_norm(der, dim=-1, keepdim=True)
        tan = safe_div(der, speed)
        curv = safe_div(sec - (sec * tan).sum(-1, keepdim=True) * tan, speed * speed)
        f = torch.clamp(safe_div(s - s0, ell), 0.0, 1.0).unsqueeze(-1)
        rb, rw = _segment_rotations(self.rotations)
        R = _gather(self.rotations, idx, 2) @ rotvec_to_matrix(f * _gather(rb, idx, 1), check=False)
        k = safe_div(L, ell).unsqueeze(-1)
        Le = L.unsqueeze(-1)
        d1 = torch.cat((Le * tan, k * _gather(rw, idx, 1)), dim=-1)
        d2 = torch.cat((Le * Le * curv, torch.zeros_like(curv)), dim=-1)
        return PathSample(_make(R, val), d1, d2)


def curve(vertices: Tensor, orientation: Tensor | None = None, *, check: bool = True) -> CurvePath:
    """Smooth path through sampled points (a natural cubic spline), by arc length.

    Suited to a measured surface profile: the curve passes through every sample, its tangent and
    curvature are continuous, and ``u`` is proportional to the arc length along the curve (not
    along the chords), so a constant ``u̇`` is a constant tool speed.

    Args:
        vertices: Poses (..., K, 4, 4), or points (..., K, 3) m; K >= 2, consecutive points
            distinct.
        orientation: For points: one rotation (..., 3, 3), or one per vertex (..., K, 3, 3);
            default the identity. Interpolated by SLERP between vertices, by arc length.
        check: Check the inputs for NaN and Inf, and that poses (and rotations) are rigid
            (within 1e-6 per entry of ``R^T R = I`` and the last row in float64, 1e-4 in
            float32; else :class:`~dhkin.errors.InputValueError`).

    Returns:
        A :class:`CurvePath`.

    Raises:
        InputValueError: Two consecutive points coincide.
    """
    P, R = _vertices(vertices, orientation, check)
    chord = torch.linalg.vector_norm(P[..., 1:, :] - P[..., :-1, :], dim=-1)
    if bool((chord <= 0).any()):
        raise InputValueError("vertices: consecutive points must be distinct for a curve")
    knots = torch.cat((torch.zeros_like(chord[..., :1]), torch.cumsum(chord, dim=-1)), dim=-1)
    sp = _spline.natural_spline(knots, P)
    ell = _arc_integral(sp, knots[..., :-1], chord)
    cum = torch.cat((torch.zeros_like(ell[..., :1]), torch.cumsum(ell, dim=-1)), dim=-1)
    return CurvePath(spline=sp, rotations=R, cumulative=cum)
