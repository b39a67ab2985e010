"""The reference the resolved-rate controller follows: the offset profile at constant speed.

The disc's centre should run along the profile offset by the disc radius along the outward
normal (so the disc's lower edge lies on the profile) at the target speed v*. That path is a
:func:`dhkin.trajectory.line` (flat and inclined workpieces) or a :func:`dhkin.trajectory.arc`
of radius ``1 / k + r`` about the profile's centre (arcs), in the arm's plane, and it is timed
at the constant speed v* by :func:`dhkin.trajectory.follow` with a constant-rate scaling, the
cruise phase of :func:`dhkin.trajectory.cartesian_trajectory` (the tool starts on the path, so
there is no ramp to blend).
"""

from __future__ import annotations

import torch

from dhkin.trajectory import CartesianPath, CartesianTrajectory, TimeScaling, arc, follow, line

from .profile import Profile

__all__ = ["offset_trajectory"]


def _pose(p: torch.Tensor) -> torch.Tensor:
    """Poses (B, 4, 4) at planar points (B, 2), identity orientation."""
    T = torch.eye(4, dtype=p.dtype).repeat(p.shape[0], 1, 1)
    T[:, 0, 3], T[:, 1, 3] = p[:, 0], p[:, 1]
    return T


def offset_trajectory(
    prof: Profile, u: torch.Tensor, speed: torch.Tensor, radius: float
) -> CartesianTrajectory:
    """The constant-speed trajectory of the offset profile, sampled where the tool should be.

    Args:
        prof: Profiles of float64 tensors, batch (B,).
        u: Arc length along the path at which to sample, (B,) m (clipped to [0, L]).
        speed: Target tool speeds v*, (B,) m/s.
        radius: Offset along the outward normal (the disc radius), m.

    Returns:
        A :class:`~dhkin.trajectory.CartesianTrajectory` with one sample per episode:
        ``pose`` (B, 1, 4, 4) (the offset path at ``u``) and ``twist`` (B, 1, 6) (speed v*
        along the path's tangent there).
    """
    k = prof.curvature
    arc_rows = k > 0.0
    B = prof.start.shape[0]
    pose = torch.zeros(B, 1, 4, 4, dtype=prof.start.dtype)
    twist = torch.zeros(B, 1, 6, dtype=prof.start.dtype)
    length = prof.length
    zero = torch.zeros(1, dtype=prof.start.dtype)
    for rows, is_arc in ((arc_rows, True), (~arc_rows, False)):
        if not bool(rows.any()):
            continue
        a, t, n = prof.start[rows], prof.tangent[rows], prof.normal[rows]
        start = a + radius * n
        T0 = _pose(start)
        path: CartesianPath
        if is_arc:
            kr = k[rows]
            centre = torch.cat((a - n / kr[:, None], torch.zeros_like(kr)[:, None]), -1)
            turn = n[:, 0] * t[:, 1] - n[:, 1] * t[:, 0]  # +1: counter-clockwise about +z
            axis = torch.zeros_like(centre)
            axis[:, 2] = 1.0
            path = arc(T0, centre, axis, turn * kr * length[rows], orientation="fixed")
            offset_len = length[rows] * (1.0 + radius * kr)
        else:
            path = line(T0, _pose(start + t * length[rows, None]))
            offset_len = length[rows]
        # the offset arc is longer than the profile: same angle, radius 1/k + r
        s = (u[rows] / length[rows]).clamp(0.0, 1.0)[:, None]
        rate = (speed[rows] / offset_len)[:, None]
        scaling = TimeScaling(
            t=zero, s=s, sd=rate, sdd=torch.zeros_like(s), duration=1 / rate[:, 0]
        )
        traj = follow(path, scaling)
        pose[rows], twist[rows] = traj.pose, traj.twist
    return CartesianTrajectory(
        t=zero,
        pose=pose,
        twist=twist,
        accel=torch.zeros_like(twist),
        s=torch.minimum(u.clamp(min=0.0), length)[:, None],
        duration=length / speed,
    )
