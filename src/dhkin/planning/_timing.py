"""A simple time parameterisation of a waypoint path: rest-to-rest quintics per segment.

Each straight segment ``q_k -> q_{k+1}`` is traversed with the minimum-jerk profile
``q(tau) = q_k + (q_{k+1} - q_k) s(tau)``, ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``, which starts and
stops at rest, so the trajectory follows the (certified free) straight segments exactly. The
segment duration is the smallest that keeps every joint within its velocity and acceleration
limits: ``max s' = 15/8`` and ``max |s''| = 10/sqrt(3)`` per unit duration. The motion pauses
(at zero velocity) at every waypoint. Blended via-point trajectories (``dhkin.trajectory.mstraj``)
or splines through the waypoints (``min_time_path``) would cut the corners of the path, leaving
the segments that the planner certified, so they are not used here. The result is a
:class:`dhkin.trajectory.Trajectory`.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..trajectory import Trajectory

__all__ = ["quintic_segments"]

_VMAX = 15.0 / 8.0
_AMAX = 10.0 / math.sqrt(3.0)


def quintic_segments(
    path: np.ndarray,
    qdlim: np.ndarray,
    qddlim: np.ndarray,
    *,
    dt: float,
    like: torch.Tensor,
) -> Trajectory:
    """Time-parameterise a path with rest-to-rest quintic segments.

    Args:
        path: Waypoints, (K, n) rad or m (K >= 1).
        qdlim: Velocity limits, (n,) > 0 (finite).
        qddlim: Acceleration limits, (n,) > 0 (finite).
        dt: Sample period (s); every waypoint time is also sampled.
        like: Tensor whose dtype and device the result takes.

    Returns:
        The trajectory: ``t`` (T,) s, ``q``, ``qd``, ``qdd`` (T, n), ``duration`` () s and
        ``via_times`` (K,) s, the time each waypoint is reached.
    """
    K, _n = path.shape
    steps = np.diff(path, axis=0)
    absd = np.abs(steps)
    dur = np.maximum(_VMAX * absd / qdlim, np.sqrt(_AMAX * absd / qddlim)).max(axis=1, initial=0.0)
    dur = np.where(dur > 0, dur, 0.0)
    tw = np.concatenate(([0.0], np.cumsum(dur)))
    grid = np.arange(0.0, tw[-1], dt) if tw[-1] > 0 else np.zeros(0)
    t = np.unique(np.concatenate((grid, tw)))
    seg = np.clip(np.searchsorted(tw, t, side="right") - 1, 0, max(K - 2, 0))
    if K == 1:
        q = np.repeat(path, len(t), axis=0)
        qd = qdd = np.zeros_like(q)
    else:
        T = dur[seg]
        safe = np.where(T > 0, T, 1.0)
        tau = np.clip(np.where(T > 0, (t - tw[seg]) / safe, 1.0), 0.0, 1.0)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        sd = 30 * tau**2 * (1 - tau) ** 2 / safe
        sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / safe**2
        sd, sdd = np.where(T > 0, sd, 0.0), np.where(T > 0, sdd, 0.0)
        d = steps[seg]
        q = path[seg] + s[:, None] * d
        qd = sd[:, None] * d
        qdd = sdd[:, None] * d

    def out(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, dtype=like.dtype, device=like.device)

    return Trajectory(
        t=out(t), q=out(q), qd=out(qd), qdd=out(qdd), duration=out(tw[-1]), via_times=out(tw)
    )
