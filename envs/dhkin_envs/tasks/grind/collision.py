"""Clearance of the arm's capsules from the workpiece (exact, differentiable).

The workpiece is a half-space (lines) or a disc (arcs); a capsule is a core segment swept by a
ball. The clearance is ``min over the segment of sdf - radius``: for the half-space the smaller
of the end points' signed distances (the field is linear), for the disc the distance of the
segment's closest point to the centre, minus the disc's radius. These are the formulas of
:func:`dhkin.planning.segment_halfspace_distance` and
:func:`dhkin.planning.segment_sphere_distance` (against which the tests check them), written over
the array namespace so that the NumPy single env does not pay torch's per-call overhead.
A capsule with clearance ``<= 0`` touches the workpiece: a collision.
"""

from __future__ import annotations

from ._array import Array, clip, dot, namespace, safe_div, safe_sqrt
from .profile import Profile, arc_centre

__all__ = ["clearance"]


def clearance(prof: Profile, p0: Array, p1: Array, radius: Array) -> Array:
    """Signed clearance of capsules from the workpiece, (B, m) m.

    Args:
        prof: Profiles, batch (B,).
        p0: Segment start points, (B, m, 2) m.
        p1: Segment end points, (B, m, 2) m.
        radius: Capsule radii, (m,) m.

    Returns:
        ``min_x sdf(x) - radius`` over each segment, (B, m); ``<= 0`` is a collision.
    """
    xp = namespace(p0, p1, prof.start)
    a, n = prof.start[:, None, :], prof.normal[:, None, :]
    half = xp.minimum(dot(p0 - a, n), dot(p1 - a, n))
    o, r_disc = arc_centre(prof)
    d = p1 - p0
    w = o[:, None, :] - p0
    t = clip(safe_div(dot(w, d), dot(d, d)), 0.0, 1.0)
    e = p0 + t[..., None] * d - o[:, None, :]
    disc = safe_sqrt(dot(e, e)) - r_disc[:, None]
    return xp.where(prof.curvature[:, None] > 0.0, disc, half) - radius
