"""Cartesian trajectories: a path of tool poses (:mod:`~dhkin.trajectory.paths`) with a timing.

:func:`cartesian_trajectory` times a path either at a constant tool speed (a trapezoidal speed
profile along the arc length: accelerate, cruise at the chosen speed, decelerate) or over a fixed
duration; :func:`ctraj` is Robotics Toolbox's straight-line ``ctraj``.
"""

from __future__ import annotations

from typing import Literal

import torch

from ..errors import InputValueError
from ._corners import blend_corners, stop_at_corners
from ._types import CartesianTrajectory, TimeScaling
from .paths import CartesianPath, PolylinePath, line
from .timing import constant_speed_scaling, duration_scaling

__all__ = ["cartesian_trajectory", "ctraj", "follow"]

Tensor = torch.Tensor


def follow(path: CartesianPath, scaling: TimeScaling) -> CartesianTrajectory:
    """A path timed by a scaling of its normalized parameter ``u`` (0 to 1).

    Args:
        path: The path.
        scaling: ``s`` (..., T) from 0 to 1, with its rates.

    Returns:
        The :class:`~dhkin.trajectory.CartesianTrajectory`; twists
        ``d1 u̇`` and accelerations ``d2 u̇² + d1 ü``, world frame, rows (v, w).
    """
    L = path.length
    u = torch.clamp(scaling.s.to(L.dtype), 0.0, 1.0)
    sample = path.evaluate(u)
    ud = scaling.sd.to(L.dtype).unsqueeze(-1)
    udd = scaling.sdd.to(L.dtype).unsqueeze(-1)
    twist = sample.d1 * ud
    accel = sample.d2 * ud * ud + sample.d1 * udd
    batch = twist.shape[:-2]
    return CartesianTrajectory(
        t=scaling.t.to(L.dtype),
        pose=sample.pose,
        twist=twist,
        accel=accel,
        s=(u * L.unsqueeze(-1)).expand(*batch, u.shape[-1]),
        duration=torch.broadcast_to(scaling.duration.to(L.dtype), batch),
    )


def cartesian_trajectory(
    path: CartesianPath,
    t: Tensor | int | None = None,
    *,
    speed: Tensor | float | None = None,
    accel: Tensor | float | None = None,
    duration: Tensor | float | None = None,
    profile: str = "trapezoidal",
    dt: float | None = None,
    corners: Literal["stop", "blend"] = "stop",
) -> CartesianTrajectory:
    """Time a Cartesian path: constant tool speed with blended start and stop, or a duration.

    A :func:`~dhkin.trajectory.polyline`'s corners (vertices where the direction of travel or
    the rotation rate changes) cannot be taken at speed. By default (``corners="stop"``) the
    tool comes to rest at each corner: every run between corners is timed on its own (a
    trapezoid within ``speed``/``accel``, or ``profile`` over a share of ``duration``
    proportional to its length) and the path passes through every vertex. With
    ``corners="blend"`` (``speed``/``accel`` only) the tool cruises and turns each corner in a
    parabolic blend of duration ``|Δv| / accel``: the linear acceleration stays within
    ``accel``, the path cuts the corner and the speed dips to ``v cos(θ / 2)`` at a turn of
    ``θ``; where segments are too short for the blends, the whole pass runs at the fastest
    speed whose blends fit. Either way ``accel`` is the true acceleration of the returned
    poses.

    Args:
        path: The path (:func:`~dhkin.trajectory.line`, :func:`~dhkin.trajectory.arc`,
            :func:`~dhkin.trajectory.polyline`, :func:`~dhkin.trajectory.curve`, ...).
        t: Sample times (T,) s from the start, an int number of samples, or None with ``dt``.
        speed: Tool speed in m/s to cruise at along the arc length. With ``accel`` (m/s²) the
            speed ramps up and down at that rate (a triangular profile, peaking lower, where the
            path is too short to reach ``speed``). The motion's timing then comes from
            ``speed``/``accel``; ``t`` only samples it.
        accel: Ramp acceleration in m/s², required with ``speed``.
        duration: Without ``speed``: the duration in s (default ``t[-1] - t[0]``), with the
            parameter following ``profile``.
        profile: Without ``speed``: ``"trapezoidal"`` (rtb's ``ctraj``), ``"quintic"`` or
            ``"linear"``.
        dt: Sample period in s when ``t`` is None.
        corners: Polylines only: ``"stop"`` at each corner (default) or ``"blend"`` it.

    Returns:
        A :class:`~dhkin.trajectory.CartesianTrajectory`: ``pose`` (..., T, 4, 4), ``twist`` and
        ``accel`` (..., T, 6) in the world frame, ``s`` (..., T) the arc length travelled
        (with blends: along the polyline, whose corners the tool cuts).

    Example:
        >>> import torch
        >>> from dhkin.trajectory import cartesian_trajectory, polyline
        >>> pts = torch.tensor([[0.4, 0.0, 0.2], [0.6, 0.0, 0.2], [0.6, 0.2, 0.2]])
        >>> tr = cartesian_trajectory(polyline(pts), speed=0.05, accel=0.5, dt=0.01)
        >>> round(float(tr.duration), 3), round(float(tr.speed.amax()), 3)  # stops at the corner
        (8.2, 0.05)
        >>> path = polyline(pts)
        >>> tr = cartesian_trajectory(path, speed=0.05, accel=0.5, dt=0.01, corners="blend")
        >>> round(float(tr.duration), 3), round(float(tr.accel[:, :3].norm(dim=-1).amax()), 3)
        (8.1, 0.5)
    """
    if corners not in ("stop", "blend"):
        raise InputValueError(f"corners: expected 'stop' or 'blend', got {corners!r}")
    L = path.length
    if isinstance(path, PolylinePath) and path.points.shape[-2] > 2:
        if corners == "blend":
            if speed is None or accel is None:
                raise InputValueError(
                    "corners: 'blend' needs speed and accel (a duration stops at the corners)"
                )
            if duration is not None:
                raise InputValueError("duration: give either speed/accel or a duration")
            return blend_corners(path, t, speed=speed, accel=accel, dt=dt)
        if speed is not None and duration is not None:
            raise InputValueError("duration: give either speed/accel or a duration")
        return stop_at_corners(
            path, t, speed=speed, accel=accel, duration=duration, profile=profile, dt=dt
        )
    if speed is not None:
        if accel is None:
            raise InputValueError("accel: required with speed (the ramp acceleration, m/s²)")
        if duration is not None:
            raise InputValueError("duration: give either speed/accel or a duration")
        if bool((L <= 0).any()):
            raise InputValueError(
                "path: has zero length (a pure rotation), so a tool speed cannot time it; give a "
                "duration instead"
            )
        arc = constant_speed_scaling(L, speed, accel, t, dt=dt, like=L)
        Ls = L.unsqueeze(-1)
        scaling = TimeScaling(
            t=arc.t, s=arc.s / Ls, sd=arc.sd / Ls, sdd=arc.sdd / Ls, duration=arc.duration
        )
        return follow(path, scaling)
    if t is None:
        raise InputValueError("t: sample times or a number of samples, with a duration or speed")
    if profile not in ("trapezoidal", "quintic", "linear"):
        raise InputValueError(
            f"profile: expected 'trapezoidal', 'quintic' or 'linear', got {profile!r}"
        )
    scaling = duration_scaling(t, duration, profile=profile, like=L)  # type: ignore[arg-type]
    return follow(path, scaling)


def ctraj(
    T0: Tensor, T1: Tensor, t: Tensor | int, *, duration: Tensor | float | None = None
) -> CartesianTrajectory:
    """Straight-line Cartesian trajectory with a trapezoidal timing (Robotics Toolbox ``ctraj``).

    Args:
        T0: Start pose, (..., 4, 4).
        T1: End pose, (..., 4, 4).
        t: Sample times (T,) s, or an int number of samples.
        duration: Duration in s; default ``t[-1] - t[0]``, or 1 s when ``t`` is an int (the
            poses do not depend on it).

    Returns:
        A :class:`~dhkin.trajectory.CartesianTrajectory` along :func:`~dhkin.trajectory.line`.
    """
    path = line(T0, T1)
    if isinstance(t, int) and duration is None:
        duration = 1.0
    return cartesian_trajectory(path, t, duration=duration)
