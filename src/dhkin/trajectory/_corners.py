"""Timing a polyline through its corners: stop at each corner, or blend it within ``accel``.

At a corner the direction of the tool's velocity changes, so a constant tool speed through it
would need an infinite acceleration. Two timings keep the acceleration finite and report it
exactly (the reported ``accel`` is the time derivative of the reported ``twist``, which is that
of the returned poses):

- **stop** (:func:`stop_at_corners`): the tool comes to rest at every corner: each run of
  segments between corners gets its own rest-to-rest profile (a trapezoid within
  ``speed``/``accel``, or the chosen ``profile`` over a share of the duration proportional to
  its length). The path passes through every vertex.
- **blend** (:func:`blend_corners`): the tool keeps its cruise speed along the segments and
  turns each corner in a parabolic blend: over a blend time ``τ = |v_out - v_in| / accel``
  centred on the time it would reach the vertex, the velocity changes linearly from one
  segment's to the next, so the linear acceleration is exactly ``accel`` there. The
  orientation blends in the same way, ``R = R_k exp(α a) exp(β b)`` with ``a``, ``b`` the two
  segments' body angular velocities and ``α``, ``β`` the blend's weights. The path cuts the
  corner (it passes near the vertex, not through it, as :func:`~dhkin.trajectory.mstraj` does
  in joint space), and the speed dips to ``v cos(θ / 2)`` at a turn of ``θ``. Where segments
  are too short for the blends at ``speed``, the whole pass runs at the fastest speed whose
  blends fit.

A vertex is a corner where the twist per metre (direction of travel, rotation per metre)
changes; vertices between collinear segments of one rotation rate are passed at speed.
"""

from __future__ import annotations

import torch

from ..errors import InputValueError
from ..rotation import rotvec_to_matrix
from . import _trapezoid as trap
from ._common import as_limit, fixed_time, grid_from_duration, safe_div
from ._types import CartesianTrajectory
from .paths import PolylinePath, _gather, _segment_rotations

__all__ = ["blend_corners", "corner_mask", "stop_at_corners"]

Tensor = torch.Tensor


def _unit_twists(path: PolylinePath) -> tuple[Tensor, Tensor]:
    """Per segment: lengths (..., K-1) and world twists per metre (..., K-1, 6)."""
    cum = path.cumulative
    ell = cum[..., 1:] - cum[..., :-1]
    dP = path.points[..., 1:, :] - path.points[..., :-1, :]
    _, rw = _segment_rotations(path.rotations)
    e = safe_div(torch.cat((dP, rw), dim=-1), ell.unsqueeze(-1))
    return ell, e


def corner_mask(path: PolylinePath) -> Tensor:
    """(..., K - 2) bool: the interior vertices where the twist per metre changes."""
    _, e = _unit_twists(path)
    jump = torch.linalg.vector_norm(e[..., 1:, :] - e[..., :-1, :], dim=-1)
    tol = 1e3 * torch.finfo(e.dtype).eps * (1.0 + torch.linalg.vector_norm(e, dim=-1).amax(-1))
    return jump > tol.unsqueeze(-1)


def _profile(profile: str, dist: Tensor, T: Tensor, tau: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Distance, speed and acceleration of a rest-to-rest ``profile`` over ``dist`` in ``T``.

    Broadcasts; held at 0 before and at ``dist`` after; a run with ``T == 0`` is at rest.
    """
    if profile == "trapezoidal":
        return trap.evaluate(trap.for_duration(dist, T, 1.5 * safe_div(dist, T)), tau)
    has = T > 0
    Ts = torch.where(has, T, torch.ones_like(T))
    x = torch.where(has, torch.clamp(tau / Ts, 0.0, 1.0), (tau > 0).to(tau.dtype))
    inside = has & (tau >= 0) & (tau <= T)
    zero = torch.zeros_like(x)
    if profile == "quintic":
        g = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        g1 = torch.where(inside, 30.0 * x * x * (1.0 - x) ** 2 / Ts, zero)
        g2 = torch.where(inside, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (Ts * Ts), zero)
    elif profile == "linear":
        g = x
        g1 = torch.where(inside, 1.0 / Ts, zero)
        g2 = zero
    else:
        raise InputValueError(
            f"profile: expected 'trapezoidal', 'quintic' or 'linear', got {profile!r}"
        )
    return dist * g, dist * g1, dist * g2


def stop_at_corners(
    path: PolylinePath,
    t: Tensor | int | None,
    *,
    speed: Tensor | float | None,
    accel: Tensor | float | None,
    duration: Tensor | float | None,
    profile: str,
    dt: float | None,
) -> CartesianTrajectory:
    """Time a polyline so that the tool is at rest at every corner (see the module docstring).

    With ``speed``/``accel``: each run between corners is the trapezoid of
    :func:`~dhkin.trajectory.constant_speed_scaling`. Otherwise the duration (default
    ``t[-1] - t[0]``) is shared among the runs in proportion to their lengths, each run
    following ``profile``.
    """
    L = path.length
    cum = path.cumulative
    K = cum.shape[-1]
    corner = corner_mask(path)
    edge = torch.ones_like(corner[..., :1])
    boundary = torch.cat((edge, corner, edge), dim=-1)  # (..., K): run starts and ends
    vid = torch.arange(K, device=cum.device).expand_as(boundary)
    bi = torch.where(boundary, vid, torch.full_like(vid, K - 1)).sort(dim=-1).values
    b = torch.take_along_dim(cum.expand(*boundary.shape), bi, dim=-1)  # (..., K) arc lengths
    run = b[..., 1:] - b[..., :-1]  # (..., K-1); padding runs are empty
    if speed is not None:
        if accel is None:
            raise InputValueError("accel: required with speed (the ramp acceleration, m/s²)")
        v = as_limit(speed, "speed", like=L).unsqueeze(-1)
        a = as_limit(accel, "accel", like=L).unsqueeze(-1)
        run, v, a = torch.broadcast_tensors(run, v, a)
        Tr = trap.min_time(run, v, a)
        prof = trap.for_duration(run, Tr, trap.gentle_speed(run, Tr, v))
        prof = prof._replace(a=torch.minimum(prof.a, a))
        total = Tr.sum(dim=-1)
        tt = grid_from_duration(t, dt, total, like=L)
    else:
        if t is None:
            raise InputValueError(
                "t: sample times or a number of samples, with a duration or speed"
            )
        tt, dur = fixed_time(t, duration, like=L)
        Tr = dur.unsqueeze(-1) * safe_div(run, L.unsqueeze(-1))
        run, Tr = torch.broadcast_tensors(run, Tr)
        total = dur
    starts = torch.cat((torch.zeros_like(Tr[..., :1]), torch.cumsum(Tr, dim=-1)), dim=-1)
    tau = tt - tt[0]
    batch = starts.shape[:-1]
    tau_e = tau.expand(*batch, tau.shape[0]).contiguous()
    r = torch.searchsorted(starts[..., 1:-1].contiguous(), tau_e, right=True)  # (..., T)
    local = tau_e - _gather(starts, r, 0)
    dist_r, T_r = _gather(run, r, 0), _gather(Tr, r, 0)
    if speed is not None:
        fields = trap.Profile(*(_gather(x, r, 0) for x in prof))
        pos, vel, acc = trap.evaluate(fields, local)
    else:
        pos, vel, acc = _profile(profile, dist_r, T_r, local)
    s = _gather(b, r, 0) + pos
    # the segment of each sample, inside its run (a sample at rest on a corner belongs to the
    # run it starts or ends, so its acceleration has that run's direction)
    first = _gather(bi, r, 0)
    last = torch.maximum(_gather(bi, r + 1, 0) - 1, first).clamp(max=K - 2)
    first = first.clamp(max=K - 2)
    cum_e = cum.expand(*batch, K)
    seg = torch.searchsorted(cum_e[..., 1:-1].contiguous(), s.contiguous(), right=True)
    seg = torch.minimum(torch.maximum(seg, first), last)
    sample = path.at_length(s, seg)
    Lx = L.unsqueeze(-1).expand(*batch, 1)
    ud = (vel / Lx).unsqueeze(-1)
    udd = (acc / Lx).unsqueeze(-1)
    return CartesianTrajectory(
        t=tt,
        pose=sample.pose,
        twist=sample.d1 * ud,
        accel=sample.d1 * udd,
        s=s,
        duration=torch.broadcast_to(total, batch),
    )


def blend_corners(
    path: PolylinePath,
    t: Tensor | int | None,
    *,
    speed: Tensor | float,
    accel: Tensor | float,
    dt: float | None,
) -> CartesianTrajectory:
    """Time a polyline at constant speed with parabolic corner blends (module docstring).

    Raises:
        InputValueError: A segment has zero length (a pure rotation cannot be blended).
    """
    L = path.length
    cum = path.cumulative
    K = cum.shape[-1]
    ell, e = _unit_twists(path)
    if bool((ell <= 0).any()):
        raise InputValueError(
            "vertices: corners='blend' needs segments of nonzero length (a pure rotation "
            "cannot be blended); use corners='stop'"
        )
    corner = corner_mask(path)
    u = e[..., :3]  # unit directions of travel, (..., K-1, 3)
    c = torch.linalg.vector_norm(u[..., 1:, :] - u[..., :-1, :], dim=-1)  # (..., K-2)
    # blend time τ = g v / a: g = |Δ direction|; 1 where only the rotation rate changes
    g = torch.where(corner, torch.where(c > 0, c, torch.ones_like(c)), torch.zeros_like(c))
    one = torch.ones_like(g[..., :1])
    ge = torch.cat((one, g, one), dim=-1)  # the start and stop ramps take v / a
    v = as_limit(speed, "speed", like=L)
    a = as_limit(accel, "accel", like=L)
    # each segment holds half of the blends (or ramps) at its two ends:
    # ell >= v² (g_j + g_{j+1}) / (2 a)
    need = ge[..., :-1] + ge[..., 1:]
    v_fit = torch.sqrt(2.0 * a.unsqueeze(-1) * ell / need).amin(dim=-1)
    v = torch.minimum(v, v_fit)  # (...)
    T = L / v + v / a
    batch = T.shape
    tt = grid_from_duration(t, dt, T, like=L)
    tau = (tt - tt[0]).expand(*batch, tt.shape[0])
    ve, ae = v.unsqueeze(-1), a.expand(batch).unsqueeze(-1)
    # the schedule without blends: one trapezoid over the whole length, cruising at v
    prof = trap.Profile(*(x.unsqueeze(-1) for x in trap.for_duration(L.expand(batch), T, v)))
    prof = prof._replace(a=torch.minimum(prof.a, ae))
    s, sd, sdd = trap.evaluate(prof, tau)
    cum_e = cum.expand(*batch, K)
    seg = torch.searchsorted(cum_e[..., 1:-1].contiguous(), s.contiguous(), right=True)
    plain = path.at_length(s, seg)
    Lx = L.expand(batch).unsqueeze(-1)
    ud, udd = (sd / Lx).unsqueeze(-1), (sdd / Lx).unsqueeze(-1)
    pose, twist, acc = plain.pose, plain.d1 * ud, plain.d1 * udd
    if K > 2:
        # corner k (vertex k + 1) is reached at tc during the cruise; its blend spans tc ± h
        tc = cum_e[..., 1:-1] / ve + 0.5 * ve / ae  # (..., K-2)
        h = 0.5 * g * ve / ae
        x = tau.unsqueeze(-1) - tc.unsqueeze(-2)  # (..., T, K-2)
        inwin = (x.abs() < h.unsqueeze(-2)) & (h.unsqueeze(-2) > 0)
        hit = inwin.any(dim=-1)
        if bool(hit.any()):
            k = torch.argmax(inwin.to(torch.int8), dim=-1)  # (..., T)
            hk = _gather(h, k, 0)
            hs = torch.where(hk > 0, hk, torch.ones_like(hk)).unsqueeze(-1)
            xk = torch.take_along_dim(x, k.unsqueeze(-1), dim=-1)  # (..., T, 1)
            alpha = -((hs - xk) ** 2) / (4.0 * hs)
            alpha_d = (hs - xk) / (2.0 * hs)
            beta = (xk + hs) ** 2 / (4.0 * hs)
            beta_d = (xk + hs) / (2.0 * hs)
            inv = 1.0 / (2.0 * hs)
            ve3 = ve.unsqueeze(-1)
            v_in = ve3 * _gather(u[..., :-1, :], k, 1)
            v_out = ve3 * _gather(u[..., 1:, :], k, 1)
            Pk = _gather(path.points[..., 1:-1, :], k, 1)
            p = Pk + alpha * v_in + beta * v_out
            lin_v = alpha_d * v_in + beta_d * v_out
            lin_a = inv * (v_out - v_in)
            rb, _ = _segment_rotations(path.rotations)
            rate = safe_div(rb, ell.unsqueeze(-1))  # body rotation per metre, (..., K-1, 3)
            wa = ve3 * _gather(rate[..., :-1, :], k, 1)
            wb = ve3 * _gather(rate[..., 1:, :], k, 1)
            Rk = _gather(path.rotations[..., 1:-1, :, :], k, 2)
            Ea = rotvec_to_matrix(alpha * wa, check=False)
            Eb = rotvec_to_matrix(beta * wb, check=False)
            R = Rk @ Ea @ Eb
            Ea_wb = (Ea @ wb.unsqueeze(-1)).squeeze(-1)
            ang_v = (Rk @ (alpha_d * wa + beta_d * Ea_wb).unsqueeze(-1)).squeeze(-1)
            cross = torch.linalg.cross(wa, wb, dim=-1)
            inner = inv * wb + alpha_d * beta_d * cross
            ang_a = -inv * wa + (Ea @ inner.unsqueeze(-1)).squeeze(-1)
            ang_a = (Rk @ ang_a.unsqueeze(-1)).squeeze(-1)
            top = torch.cat((R, p.unsqueeze(-1)), dim=-1)
            blended = torch.cat((top, pose[..., 3:, :]), dim=-2)
            m = hit.unsqueeze(-1)
            pose = torch.where(m.unsqueeze(-1), blended, pose)
            twist = torch.where(m, torch.cat((lin_v, ang_v), dim=-1), twist)
            acc = torch.where(m, torch.cat((lin_a, ang_a), dim=-1), acc)
    return CartesianTrajectory(t=tt, pose=pose, twist=twist, accel=acc, s=s, duration=T)
