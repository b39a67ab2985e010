"""Drawing a workpiece: a random profile from A to B that the tool can follow.

Each draw picks a shape (flat, inclined or a convex arc), a length, a tilt, a position and a
direction of travel, and is kept only if

1. every point of the profile lies :data:`MIN_REACH` to :data:`MAX_REACH` from the base
   (checked exactly: the extremes of the distance along a line or an arc are closed-form);
2. the outward normal faces the arm everywhere: the angle between the normal and the direction
   back to the base stays under :data:`MAX_INCIDENCE` (so the base lies outside the workpiece);
3. the tool can follow the whole path: the disc centre's path (the profile offset by the disc
   radius along the normal) is solved by :func:`dhkin.ik.analytic` in the elbow-up branch every
   :data:`PATH_STEP`, each solution is valid (inside the limits), consecutive solutions are
   continuous, the joint rates at the fastest target speed stay under half of ``qdlim``, and
   every link capsule clears the workpiece by :data:`CLEARANCE` and the shank by
   :data:`SHANK_CLEARANCE`, by
   :func:`dhkin.planning.distance` against the :class:`~dhkin.planning.HalfSpace` or
   :class:`~dhkin.planning.Sphere` of the workpiece.

Otherwise it is drawn again from the same generator, keeping the shape (drawn first, uniformly,
so the three shapes are equally frequent). Shapes, in the base frame (x along the
base's x axis, the workpiece below it):

- flat: the profile is parallel to x, its normal +y;
- inclined: tilted by 15 to 45 degrees either way;
- arc: a circle of radius 0.05 to 0.5 m (log-uniform), the normal at its middle tilted by up to
  30 degrees either way.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import torch

import dhkin
from dhkin import DHRobot
from dhkin.errors import DHKinError
from dhkin.planning import distance

from .profile import Profile, frame_at, obstacle
from .tool import DISC_RADIUS, SHANK_RADIUS

__all__ = [
    "CLEARANCE",
    "MAX_INCIDENCE",
    "MAX_REACH",
    "MIN_REACH",
    "PATH_STEP",
    "SHANK_CLEARANCE",
    "SHAPES",
    "Draw",
    "DrawError",
    "distance_range",
    "draw_workpiece",
    "follow_path",
]

SHAPES = ("flat", "inclined", "arc")
"""Workpiece shapes, indexed by :attr:`Draw.shape`."""
MIN_REACH = 0.45
"""Smallest distance of a profile point from the base, m."""
MAX_REACH = 0.85
"""Largest distance of a profile point from the base, m."""
MAX_INCIDENCE = math.radians(80.0)
"""Largest angle between the outward normal and the direction back to the base, rad."""
PATH_STEP = 0.002
"""Spacing of the IK samples along the path, m."""
CLEARANCE = 0.005
"""Clearance the link capsules keep from the workpiece along the path, m."""
SHANK_CLEARANCE = 0.002
"""Clearance the shank keeps, m: its end is the disc centre, so with the disc's edge on the
profile the shank's end clears it by exactly ``DISC_RADIUS - SHANK_RADIUS`` (5 mm)."""
MAX_TRIES = 1000
"""Draws tried before giving up."""


class DrawError(DHKinError):
    """No workpiece the tool can follow was found."""


class Draw(NamedTuple):
    """One drawn workpiece.

    Attributes:
        profile: The profile, batch (1,), NumPy float64.
        shape: Index into :data:`SHAPES`.
        q_path: Elbow-up joints along the disc centre's path, (K, n) rad; row 0 is the start,
            the disc centre one disc radius above A.
        tries: Draws it took.
    """

    profile: Profile
    shape: int
    q_path: np.ndarray
    tries: int


def _candidate(rng: np.random.Generator, shape: int) -> Profile:
    length = rng.uniform(0.10, 0.20)
    if shape == 0:
        tilt, k = 0.0, 0.0
    elif shape == 1:
        tilt, k = rng.choice((-1.0, 1.0)) * math.radians(rng.uniform(15.0, 45.0)), 0.0
    else:
        tilt = math.radians(rng.uniform(-30.0, 30.0))
        k = 1.0 / math.exp(rng.uniform(math.log(0.05), math.log(0.5)))
    rho = rng.uniform(0.5, 0.8)
    phi = math.radians(rng.uniform(-135.0, 0.0))
    forward = rng.choice((-1.0, 1.0))
    mid = np.array([rho * math.cos(phi), rho * math.sin(phi)])
    n_mid = np.array([-math.sin(tilt), math.cos(tilt)])
    t_mid = forward * np.array([math.cos(tilt), math.sin(tilt)])
    # walk back from the middle to A (the profile is symmetric about its middle)
    back = Profile(mid[None], -t_mid[None], n_mid[None], np.array([k]), np.array([length / 2]))
    pa, ta, na = frame_at(back, np.array([[length / 2]]))
    return Profile(pa[:, 0], -ta[:, 0], na[:, 0], np.array([k]), np.array([length]))


def distance_range(prof: Profile) -> tuple[float, float]:
    """Smallest and largest distance of the profile's points from the base (exact).

    Args:
        prof: One NumPy profile, batch (1,).

    Returns:
        ``(min, max)`` in m over every point from A to B.
    """
    a, t, n = prof.start[0], prof.tangent[0], prof.normal[0]
    k, length = float(prof.curvature[0]), float(prof.length[0])
    u = [0.0, length]
    if k == 0.0:
        u.append(min(max(-float(a @ t), 0.0), length))  # foot of the base on the line
    else:
        o = a - n / k  # |p|² = |o|² + r² + 2 r o . n(theta): extremes where n(theta) || o
        theta0 = math.atan2(float(o @ t), float(o @ n))
        for th in (theta0, theta0 + math.pi, theta0 - math.pi):
            if 0.0 <= th * (1.0 / k) <= length:
                u.append(th / k)
    p, _, _ = frame_at(prof, np.array([u]))
    d = np.linalg.norm(p[0], axis=-1)
    return float(d.min()), float(d.max())


def _faces_arm(prof: Profile) -> bool:
    u = np.linspace(0.0, float(prof.length[0]), 65)[None]
    p, _, n = frame_at(prof, u)
    cos = -(p * n).sum(-1) / np.linalg.norm(p, axis=-1)
    return bool((cos > math.cos(MAX_INCIDENCE)).all())


def follow_path(robot: DHRobot, prof: Profile, max_speed: float) -> np.ndarray | None:
    """Elbow-up joints along the disc centre's path, or None if the tool cannot follow it.

    Args:
        robot: The arm with the shank as its tool (:func:`~.tool.with_tool`), unbatched.
        prof: One NumPy profile, batch (1,).
        max_speed: The fastest target tool speed, m/s (for the joint-rate check).

    Returns:
        Joints (K, n) rad at every :data:`PATH_STEP` from A to B (both included), or None where
        a sample has no valid elbow-up solution, the joint rates exceed half of ``qdlim``
        (this also catches a jump between branches or across the limits), or a link comes within
        :data:`CLEARANCE` (the shank within :data:`SHANK_CLEARANCE`) of the workpiece.
    """
    length = float(prof.length[0])
    count = math.ceil(length / PATH_STEP) + 1
    u = np.linspace(0.0, length, count)[None]
    p, _, n = frame_at(prof, u)
    c = torch.from_numpy(p[0] + DISC_RADIUS * n[0])
    sols = dhkin.ik.analytic(robot, position=c)
    up = sols.branch.index("up")
    if not bool(sols.valid[:, up].all()):
        return None
    q = sols.q[:, up]
    rates = (q[1:] - q[:-1]).abs() * (max_speed / (length / (count - 1)))
    qdlim = robot.qdlim.to(q.dtype)
    if bool((rates > 0.5 * qdlim).any()):
        return None
    clear = distance(robot, q, obstacle(prof), tool_radius=SHANK_RADIUS)[..., 0]
    if bool((clear[:, :-1] <= CLEARANCE).any()) or bool((clear[:, -1] <= SHANK_CLEARANCE).any()):
        return None
    return q.numpy()


def draw_workpiece(rng: np.random.Generator, robot: DHRobot, *, max_speed: float = 0.10) -> Draw:
    """Draw a workpiece the tool can follow (see the module docstring).

    Args:
        rng: The episode's generator (the only source of randomness).
        robot: The arm with the shank as its tool, unbatched.
        max_speed: The fastest target tool speed, m/s.

    Returns:
        The :class:`Draw`.

    Raises:
        DrawError: No acceptable workpiece in :data:`MAX_TRIES` draws (a robot that cannot
            reach the workspace).
    """
    shape = int(rng.integers(len(SHAPES)))
    for tries in range(1, MAX_TRIES + 1):
        prof = _candidate(rng, shape)
        lo, hi = distance_range(prof)
        if lo < MIN_REACH or hi > MAX_REACH or not _faces_arm(prof):
            continue
        q = follow_path(robot, prof, max_speed)
        if q is not None:
            return Draw(prof, shape, q, tries)
    raise DrawError(
        f"robot: no workpiece the tool of {robot.name!r} can follow in {MAX_TRIES} draws"
    )
