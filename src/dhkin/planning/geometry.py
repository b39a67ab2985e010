"""Collision geometry: obstacles and batched, differentiable segment distances.

A robot link is a capsule: a core segment ``p0 -> p1`` swept by a ball of radius ``r``. Its
signed distance to an obstacle is defined as

``d = min over points x of the segment of sdf(x) - r``,

where ``sdf`` is the obstacle's signed distance field (positive outside, negative inside, in m).
``d > 0`` means separated by ``d``; ``d <= 0`` means the capsule touches or overlaps the
obstacle (``-d`` is then the depth of the segment's deepest point plus ``r``). The functions
here return the segment part ``min sdf``; :mod:`dhkin.planning.collision` subtracts the radii.

Accuracy. All three obstacle distances are exact up to floating-point rounding:

- sphere: the closest point of the segment to the centre, clamped to the segment;
- half-space: the smaller signed distance of the two end points (the field is linear);
- box: ``t -> sdf(p0 + t (p1 - p0))`` is convex and piecewise smooth. The six face planes cut
  ``[0, 1]`` into seven pieces on each of which the squared outside distance is a single
  quadratic (the distance to one face, edge or vertex), minimised in closed form; inside the
  box the field is the largest of six linear functions, minimised at one of its 15 kinks. The
  smallest of these 22 candidate values is the exact minimum (no iteration, no tolerance).

Gradients. Each distance is evaluated at its minimiser with the minimiser held fixed
(Danskin's theorem: this is the gradient of the minimum wherever it is differentiable, and a
subgradient at ties), and square roots use the safe pattern, so gradients are finite
everywhere, including zero-length segments and segments through a sphere's centre.

Obstacles are frozen dataclasses holding float tensors (floats and sequences are converted to
float64; tensors keep their dtype and may require grad). Distances follow the dtype of the
segment points; obstacle tensors are cast to it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from .._checks import as_float_tensor, check_last_dims
from ..errors import InputShapeError, InputValueError
from . import _kernels as kern

__all__ = [
    "Box",
    "HalfSpace",
    "Obstacle",
    "Sphere",
    "point_box_distance",
    "segment_box_distance",
    "segment_halfspace_distance",
    "segment_segment_distance",
    "segment_sphere_distance",
]

Tensor = torch.Tensor
ArrayLike = Tensor | np.ndarray | Sequence[Any] | float
"""A tensor, an array, a (nested) sequence of floats or a float."""


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


_FLOAT64 = torch.empty((), dtype=torch.float64)


def _param(x: object, name: str, shape: tuple[int, ...]) -> Tensor:
    """An obstacle field as a float tensor of exactly ``shape`` (float64 unless a tensor).

    Python numbers and sequences are converted straight to float64 (never through float32), so
    ``0.45`` is stored as the double ``0.45``; a NumPy float array keeps its values exactly.
    """
    t = as_float_tensor(x, name, like=None if isinstance(x, torch.Tensor) else _FLOAT64)
    if tuple(t.shape) != shape:
        want = "a scalar" if not shape else f"shape {shape}"
        raise InputShapeError(f"{name}: expected {want}, got shape {tuple(t.shape)}")
    return t


def _points(p0: Tensor, p1: Tensor) -> tuple[Tensor, Tensor]:
    a = as_float_tensor(p0, "p0", check=False)
    b = as_float_tensor(p1, "p1", like=a, check=False)
    check_last_dims(a, "p0", (3,), "points")
    check_last_dims(b, "p1", (3,), "points")
    return a, b


def _like(t: Tensor, ref: Tensor) -> Tensor:
    return t.to(dtype=ref.dtype, device=ref.device)


# --------------------------------------------------------------------------------------------
# obstacles
# --------------------------------------------------------------------------------------------


class Obstacle:
    """Base class of the obstacle types (:class:`Sphere`, :class:`Box`, :class:`HalfSpace`)."""

    __slots__ = ()

    def segment_distance(self, p0: Tensor, p1: Tensor) -> Tensor:
        """Signed distance of segments ``p0 -> p1`` (..., 3) to the obstacle, (...) m."""
        raise NotImplementedError


@dataclass(frozen=True, eq=False, init=False)
class Sphere(Obstacle):
    """A solid ball.

    Args:
        center: Centre in the world frame, (3,) m (a tensor, or a sequence of floats).
        radius: Radius, () m, >= 0.

    Attributes:
        center: Centre, (3,) tensor.
        radius: Radius, () tensor.
    """

    center: Tensor
    radius: Tensor

    def __init__(self, center: ArrayLike, radius: ArrayLike) -> None:
        object.__setattr__(self, "center", _param(center, "center", (3,)))
        object.__setattr__(self, "radius", _param(radius, "radius", ()))
        if not bool(self.radius.detach() >= 0):
            raise InputValueError(f"radius: expected a value >= 0, got {float(self.radius)}")

    def segment_distance(self, p0: Tensor, p1: Tensor) -> Tensor:
        """Signed distance of segments (..., 3) to the sphere, (...) m (segment part only)."""
        return segment_sphere_distance(p0, p1, self.center, self.radius)


@dataclass(frozen=True, eq=False, init=False)
class Box(Obstacle):
    """A solid oriented box: ``{center + rotation @ y : |y_k| <= half_extents_k}``.

    Args:
        center: Centre in the world frame, (3,) m.
        half_extents: Half side lengths along the box axes, (3,) m, >= 0.
        rotation: World-from-box rotation, (3, 3), or None for an axis-aligned box.

    Attributes:
        center: (3,) tensor.
        half_extents: (3,) tensor.
        rotation: (3, 3) tensor (the identity for an axis-aligned box).
    """

    center: Tensor
    half_extents: Tensor
    rotation: Tensor

    def __init__(
        self, center: ArrayLike, half_extents: ArrayLike, rotation: ArrayLike | None = None
    ) -> None:
        c = _param(center, "center", (3,))
        h = _param(half_extents, "half_extents", (3,))
        if not bool((h.detach() >= 0).all()):
            raise InputValueError(f"half_extents: expected values >= 0, got {h.tolist()}")
        if rotation is None:
            R = torch.eye(3, dtype=c.dtype, device=c.device)
        else:
            R = _param(rotation, "rotation", (3, 3))
            Rd = R.detach().to(torch.float64)
            err = (Rd.T @ Rd - torch.eye(3, dtype=torch.float64, device=Rd.device)).abs().max()
            if not (float(err) < 1e-5 and float(torch.linalg.det(Rd)) > 0):
                raise InputValueError("rotation: expected a rotation matrix (R^T R = I, det 1)")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "half_extents", h)
        object.__setattr__(self, "rotation", R)

    @classmethod
    def from_bounds(cls, lower: ArrayLike, upper: ArrayLike) -> Box:
        """An axis-aligned box from its corners.

        Args:
            lower: Smallest corner, (3,) m.
            upper: Largest corner, (3,) m, >= lower.

        Returns:
            The box.
        """
        lo = _param(lower, "lower", (3,))
        hi = _param(upper, "upper", (3,))
        return cls(center=(lo + hi) / 2, half_extents=(hi - lo) / 2)

    def segment_distance(self, p0: Tensor, p1: Tensor) -> Tensor:
        """Signed distance of segments (..., 3) to the box, (...) m (segment part only)."""
        return segment_box_distance(p0, p1, self.center, self.half_extents, self.rotation)


@dataclass(frozen=True, eq=False, init=False)
class HalfSpace(Obstacle):
    """A solid half-space ``{x : normal . x <= offset}``, such as a workpiece or a floor.

    The normal points *out of* the solid, into free space (the convention of FCL and Coal): the
    floor ``z <= 0`` is ``HalfSpace(normal=(0, 0, 1), offset=0)``, and points with
    ``normal . x > offset`` are free. A non-unit normal is normalised, and ``offset`` divided by
    its length, so the set is unchanged.

    Args:
        normal: Outward normal, (3,) (normalised on construction).
        offset: Plane offset, () m: the plane is ``normal . x = offset``.

    Attributes:
        normal: Unit outward normal, (3,) tensor.
        offset: Offset along the unit normal, () tensor, m.
    """

    normal: Tensor
    offset: Tensor

    def __init__(self, normal: ArrayLike, offset: ArrayLike) -> None:
        nrm = _param(normal, "normal", (3,))
        off = _param(offset, "offset", ())
        length = nrm.norm()
        if not bool(length.detach() > 1e-12):
            raise InputValueError("normal: expected a non-zero vector")
        object.__setattr__(self, "normal", nrm / length)
        object.__setattr__(self, "offset", off / length.to(off.dtype))

    def segment_distance(self, p0: Tensor, p1: Tensor) -> Tensor:
        """Signed distance of segments (..., 3) to the solid, (...) m (segment part only)."""
        return segment_halfspace_distance(p0, p1, self.normal, self.offset)


# --------------------------------------------------------------------------------------------
# distances (pure tensor functions)
# --------------------------------------------------------------------------------------------


def _front(vecs: list[Tensor], scalars: list[Tensor], mats: list[Tensor]) -> list[Tensor]:
    """Broadcast vectors, scalars and matrices to one batch and move coordinates to the front.

    (..., 3) vectors become (3, ...), (...) scalars stay, (..., 3, 3) matrices become (3, 3, ...).
    """
    batch = torch.broadcast_shapes(
        *(v.shape[:-1] for v in vecs), *(x.shape for x in scalars), *(m.shape[:-2] for m in mats)
    )
    out = [v.expand(*batch, 3).movedim(-1, 0) for v in vecs]
    out += [x.expand(batch) for x in scalars]
    out += [m.expand(*batch, 3, 3).movedim(-2, 0).movedim(-1, 1) for m in mats]
    return out


def segment_sphere_distance(p0: Tensor, p1: Tensor, center: Tensor, radius: Tensor) -> Tensor:
    """Signed distance from segments to spheres (exact).

    Args:
        p0: Segment start points, (..., 3) m.
        p1: Segment end points, (..., 3) m.
        center: Sphere centres, (..., 3) m.
        radius: Sphere radii, (...) m.

    Returns:
        ``min_x |x - center| - radius`` over the segment, (...) m, the batch dims broadcast.
    """
    p0, p1 = _points(p0, p1)
    a, b, c, r = _front([p0, p1, _like(center, p0)], [_like(radius, p0)], [])
    return kern.seg_sphere(a, b, c, r)


def segment_halfspace_distance(p0: Tensor, p1: Tensor, normal: Tensor, offset: Tensor) -> Tensor:
    """Signed distance from segments to solid half-spaces ``{x : normal . x <= offset}`` (exact).

    Args:
        p0: Segment start points, (..., 3) m.
        p1: Segment end points, (..., 3) m.
        normal: Unit outward normals, (..., 3).
        offset: Plane offsets, (...) m.

    Returns:
        ``min(normal . p0, normal . p1) - offset``, (...) m.
    """
    p0, p1 = _points(p0, p1)
    a, b, n, off = _front([p0, p1, _like(normal, p0)], [_like(offset, p0)], [])
    return kern.seg_halfspace(a, b, n, off)


def point_box_distance(
    p: Tensor, center: Tensor, half_extents: Tensor, rotation: Tensor | None = None
) -> Tensor:
    """Signed distance from points to oriented boxes (exact).

    Args:
        p: Points, (..., 3) m.
        center: Box centres, (..., 3) m.
        half_extents: Half side lengths, (..., 3) m.
        rotation: World-from-box rotations, (..., 3, 3), or None for axis-aligned boxes.

    Returns:
        Signed distance, (...) m: positive outside, minus the depth inside.
    """
    pt = as_float_tensor(p, "p", check=False)
    check_last_dims(pt, "p", (3,), "points")
    mats = [] if rotation is None else [_like(rotation, pt)]
    f = _front([pt, _like(center, pt), _like(half_extents, pt)], [], mats)
    return kern.box_sdf(kern.to_frame(f[0], f[1], f[3] if mats else None), f[2])


def segment_box_distance(
    p0: Tensor,
    p1: Tensor,
    center: Tensor,
    half_extents: Tensor,
    rotation: Tensor | None = None,
    *,
    exact_inside: bool = True,
) -> Tensor:
    """Signed distance from segments to oriented boxes (exact, see the module docstring).

    Args:
        p0: Segment start points, (..., 3) m.
        p1: Segment end points, (..., 3) m.
        center: Box centres, (..., 3) m.
        half_extents: Half side lengths, (..., 3) m.
        rotation: World-from-box rotations, (..., 3, 3), or None for axis-aligned boxes.
        exact_inside: If False, a segment that enters the box gets *some* value ``<= 0`` (the
            field at one of its points inside the box) instead of its deepest point's; values
            ``> 0`` are exact either way. Cheaper, for yes/no collision checks.

    Returns:
        ``min_x sdf_box(x)`` over the segment, (...) m.
    """
    p0, p1 = _points(p0, p1)
    mats = [] if rotation is None else [_like(rotation, p0)]
    f = _front([p0, p1, _like(center, p0), _like(half_extents, p0)], [], mats)
    return kern.seg_box(f[0], f[1], f[2], f[4] if mats else None, f[3], inside=exact_inside)


def segment_segment_distance(p0: Tensor, p1: Tensor, q0: Tensor, q1: Tensor) -> Tensor:
    """Distance between segments ``p0 -> p1`` and ``q0 -> q1`` (exact, >= 0).

    The closest parameters follow Ericson, *Real-Time Collision Detection* (5.1.9), with the
    degenerate (zero-length, parallel) cases handled by safe divisions.

    Args:
        p0: First segments' start points, (..., 3) m.
        p1: First segments' end points, (..., 3) m.
        q0: Second segments' start points, (..., 3) m.
        q1: Second segments' end points, (..., 3) m.

    Returns:
        Distance, (...) m.
    """
    p0, p1 = _points(p0, p1)
    q0, q1 = _points(_like(q0, p0), _like(q1, p0))
    return kern.seg_seg(*_front([p0, p1, q0, q1], [], []))
