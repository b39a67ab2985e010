"""The target profile from A to B: a straight line or a convex circular arc in the arm's plane.

A profile is parameterised by its arc length ``u`` in [0, L] from A. With the unit tangent
``t_A`` and the outward unit normal ``n_A`` at A (``n_A`` points out of the workpiece, into free
space, towards the arm) and the curvature ``k >= 0`` (``1 / radius``; 0 for a line),

``p(u) = A + t_A sin(k u) / k - n_A (1 - cos(k u)) / k``,
``t(u) = t_A cos(k u) - n_A sin(k u)``, ``n(u) = n_A cos(k u) + t_A sin(k u)``,

which is ``A + u t_A`` with a constant normal for ``k = 0``, and for ``k > 0`` the circle about
``O = A - n_A / k`` turning away from the normal (convex). The workpiece is the solid under the
profile: the half-space ``(x - A) . n_A <= 0`` for a line, the disc ``|x - O| <= 1 / k`` for an
arc (exactly :class:`dhkin.planning.HalfSpace` and :class:`dhkin.planning.Sphere` in the plane
``z = 0``, see :func:`obstacle`).

Points are planar, ``(..., 2)`` in m, in the x-y plane of the arm's base frame. The functions
take a :class:`Profile` of arrays with batch shape ``(B,)`` and work on NumPy and torch alike
(the torch path is differentiable).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from dhkin.planning import HalfSpace, Obstacle, Sphere

from ._array import Array, dot, namespace, safe_sqrt

__all__ = [
    "Profile",
    "arc_centre",
    "end_point",
    "frame_at",
    "from_ends",
    "locate",
    "obstacle",
    "project",
    "signed_distance",
]


class Profile(NamedTuple):
    """A batch of profiles (see the module docstring).

    Attributes:
        start: A, (B, 2) m.
        tangent: Unit tangent at A, pointing towards B, (B, 2).
        normal: Outward unit normal at A, (B, 2).
        curvature: ``1 / radius``, (B,) 1/m; 0 for a line.
        length: Arc length from A to B, (B,) m.
    """

    start: Array
    tangent: Array
    normal: Array
    curvature: Array
    length: Array


def _trig(k: Array, u: Array) -> tuple[Array, Array, Array, Array]:
    """``sin(k u) / k``, ``(1 - cos(k u)) / k``, ``cos(k u)``, ``sin(k u)`` (limits at k = 0)."""
    xp = namespace(k, u)
    arc = k > 0.0
    ks = xp.where(arc, k, 1.0)
    c, s = xp.cos(k * u), xp.sin(k * u)
    return xp.where(arc, s / ks, u), xp.where(arc, (1.0 - c) / ks, 0.0 * u), c, s


def frame_at(prof: Profile, u: Array) -> tuple[Array, Array, Array]:
    """Points, unit tangents and outward unit normals at arc lengths ``u``.

    Args:
        prof: Profiles, batch (B,).
        u: Arc lengths from A, (B, K) m (values outside [0, L] continue the line or circle).

    Returns:
        ``(p, t, n)``, each (B, K, 2).
    """
    k = prof.curvature[:, None]
    sk, ck, c, s = _trig(k, u)
    a, ta, na = prof.start[:, None, :], prof.tangent[:, None, :], prof.normal[:, None, :]
    p = a + ta * sk[..., None] - na * ck[..., None]
    t = ta * c[..., None] - na * s[..., None]
    n = na * c[..., None] + ta * s[..., None]
    return p, t, n


def end_point(prof: Profile) -> tuple[Array, Array]:
    """B and the outward normal there, each (B, 2)."""
    p, _, n = frame_at(prof, prof.length[:, None])
    return p[:, 0], n[:, 0]


def arc_centre(prof: Profile) -> tuple[Array, Array]:
    """Arc centres (B, 2) and radii (B,); for lines unused placeholders (radius 1 m)."""
    xp = namespace(prof.curvature)
    arc = prof.curvature > 0.0
    radius = 1.0 / xp.where(arc, prof.curvature, 1.0)
    return prof.start - prof.normal * radius[:, None], radius


def locate(prof: Profile, c: Array) -> tuple[Array, Array]:
    """:func:`project` and :func:`signed_distance` of the same points, sharing their work.

    Args:
        prof: Profiles, batch (B,).
        c: Points, (B, 2) m.

    Returns:
        ``(u, d)``: arc length coordinates of the feet (B,) m and signed distances (B,) m.
    """
    xp = namespace(c, prof.start)
    arc = prof.curvature > 0.0
    d = c - prof.start
    o, radius = arc_centre(prof)
    e = c - o
    et, en = dot(e, prof.tangent), dot(e, prof.normal)
    u = xp.where(arc, radius * xp.atan2(et, en), dot(d, prof.tangent))
    dist = xp.where(arc, safe_sqrt(et * et + en * en) - radius, dot(d, prof.normal))
    return u, dist


def project(prof: Profile, c: Array) -> Array:
    """Arc length coordinate of the foot of points on the (continued) profile.

    Args:
        prof: Profiles, batch (B,).
        c: Points, (B, 2) m.

    Returns:
        ``u`` (B,) m: ``(c - A) . t_A`` for a line, ``radius * angle`` of ``c - O`` from ``n_A``
        towards ``t_A`` for an arc (in (-pi, pi] times the radius).
    """
    return locate(prof, c)[0]


def signed_distance(prof: Profile, c: Array) -> Array:
    """Signed distance of points to the workpiece solid, (B,) m: positive outside (above).

    Args:
        prof: Profiles, batch (B,).
        c: Points, (B, 2) m.

    Returns:
        ``(c - A) . n_A`` for a line (half-space), ``|c - O| - radius`` for an arc (disc).
    """
    return locate(prof, c)[1]


def obstacle(prof: Profile, index: int = 0) -> Obstacle:
    """The workpiece of one profile as a :mod:`dhkin.planning` obstacle (NumPy profiles).

    Args:
        prof: Profiles of NumPy arrays, batch (B,).
        index: Which profile.

    Returns:
        A :class:`~dhkin.planning.HalfSpace` (line) or :class:`~dhkin.planning.Sphere` (arc) in
        the base frame, the arm's plane being ``z = 0``.
    """
    a = np.asarray(prof.start[index], dtype=np.float64)
    n = np.asarray(prof.normal[index], dtype=np.float64)
    k = float(prof.curvature[index])

    def f64(x: object) -> torch.Tensor:
        # float64 tensors: dhkin.planning rounds Python floats through float32
        return torch.tensor(x, dtype=torch.float64)

    if k > 0.0:
        o = a - n / k
        return Sphere(center=f64([o[0], o[1], 0.0]), radius=f64(1.0 / k))
    return HalfSpace(normal=f64([n[0], n[1], 0.0]), offset=f64(a @ n))


def from_ends(a: Array, b: Array, normal_a: Array, normal_b: Array, curvature: Array) -> Profile:
    """The profile from what the observation shows: its ends, their normals and the curvature.

    For a line the tangent is ``(B - A) / |B - A|`` and the length ``|B - A|``. For an arc the
    normal turns from ``n_A`` to ``n_B`` by less than pi (the normal faces the arm everywhere),
    so the turning angle ``atan2(|n_A x n_B|, n_A . n_B)`` and its sign give the length
    ``angle / k`` and the direction of travel.

    Args:
        a: A, (B, 2) m.
        b: B, (B, 2) m.
        normal_a: Outward unit normal at A, (B, 2).
        normal_b: Outward unit normal at B, (B, 2).
        curvature: ``1 / radius``, (B,) 1/m, 0 for lines.

    Returns:
        The :class:`Profile`.
    """
    xp = namespace(a, b, normal_a)
    chord = b - a
    chord_len = safe_sqrt(dot(chord, chord))
    line_t = chord / xp.where(chord_len > 0.0, chord_len, 1.0)[:, None]
    cross = normal_a[:, 0] * normal_b[:, 1] - normal_a[:, 1] * normal_b[:, 0]
    cos = dot(normal_a, normal_b)
    sign = xp.where(cross >= 0.0, 1.0 + 0.0 * cross, -1.0 + 0.0 * cross)
    perp = xp.stack((-normal_a[:, 1], normal_a[:, 0]), -1)
    arc = curvature > 0.0
    angle = xp.atan2(xp.abs(cross), cos)
    tangent = xp.where(arc[:, None], sign[:, None] * perp, line_t)
    length = xp.where(arc, angle / xp.where(arc, curvature, 1.0), chord_len)
    return Profile(a, tangent, normal_a, curvature, length)
