"""Cartesian paths and their timing, and the conversion of Cartesian trajectories to joint space.

References: Robotics Toolbox's ctraj, scipy's Slerp, the geometry of circles, and the closed-form
workspace of a planar 2R arm.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pytest
import torch

import dhkin
from dhkin.rotation import is_rotation, rotvec_to_matrix, rotx, rotz
from dhkin.trajectory import (
    CartesianTrajectory,
    arc,
    arc_through,
    cartesian_trajectory,
    ctraj,
    curve,
    ik_path,
    line,
    polyline,
    resolved_rate_path,
)
from dhkin.transform import is_transform, make_transform

F64 = torch.float64
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb
    from spatialmath import SE3


def pose(R: torch.Tensor, p: list[float]) -> torch.Tensor:
    return make_transform(R.to(F64), torch.tensor(p, dtype=F64))


T0 = pose(rotz(torch.tensor(0.3, dtype=F64)), [0.1, 0.2, 0.3])
T1 = pose(
    rotx(torch.tensor(1.0, dtype=F64)) @ rotz(torch.tensor(-2.5, dtype=F64)), [0.5, -0.2, 0.7]
)


def numeric_twist(tr: CartesianTrajectory) -> torch.Tensor:
    """(v, w) from central differences of the poses: v = dp/dt, [w]x = dR/dt R^T."""
    P = tr.pose
    dP = torch.gradient(P, spacing=(tr.t,), dim=-3)[0]
    W = dP[..., :3, :3] @ P[..., :3, :3].transpose(-1, -2)
    w = torch.stack((W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]), dim=-1)
    return torch.cat((dP[..., :3, 3], w), dim=-1)


# ----------------------------------------------------------------------------------- paths


def test_line_matches_rtb_ctraj() -> None:
    A = SE3(T0.numpy())
    B = SE3(T1.numpy())
    for t in (20, np.linspace(0.0, 3.0, 31)):
        ref = rtb.ctraj(A, B, t)
        tr = ctraj(T0, T1, t if isinstance(t, int) else torch.tensor(t))
        np.testing.assert_allclose(tr.pose.numpy(), np.array([x.A for x in ref]), atol=1e-12)


def test_line_stays_in_se3_and_follows_slerp() -> None:
    from scipy.spatial.transform import Rotation, Slerp

    path = line(T0, T1)
    u = torch.linspace(0.0, 1.0, 21, dtype=F64)
    P = path.evaluate(u).pose
    assert bool(is_transform(P, atol=1e-12).all())
    torch.testing.assert_close(P[0], T0, rtol=0, atol=1e-14)
    torch.testing.assert_close(P[-1], T1, rtol=0, atol=1e-12)
    rots = Rotation.from_matrix(np.stack([T0[:3, :3].numpy(), T1[:3, :3].numpy()]))
    ref = Slerp([0.0, 1.0], rots)(u.numpy()).as_matrix()
    np.testing.assert_allclose(P[:, :3, :3].numpy(), ref, atol=1e-12)
    lerp = T0[:3, 3] + u.unsqueeze(-1) * (T1[:3, 3] - T0[:3, 3])
    torch.testing.assert_close(P[:, :3, 3], lerp, rtol=0, atol=1e-14)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dtype", DTYPES)
def test_paths_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    g = torch.Generator().manual_seed(4)
    R = rotvec_to_matrix(torch.randn(*shape, 3, generator=g, dtype=F64)).to(dtype)
    A = make_transform(R, torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype))
    B = make_transform(
        R.transpose(-1, -2), torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    )
    pts = torch.randn(*shape, 4, 3, generator=g, dtype=F64).to(dtype)
    paths = [
        line(A, B),
        arc(A, torch.zeros(3, dtype=dtype), torch.tensor([0.0, 0.0, 1.0], dtype=dtype), 1.0),
        polyline(pts),
        curve(pts),
    ]
    for p in paths:
        tr = cartesian_trajectory(p, 9, duration=2.0)
        assert tr.pose.shape == (*shape, 9, 4, 4) and tr.twist.shape == (*shape, 9, 6)
        assert tr.accel.shape == (*shape, 9, 6) and tr.s.shape == (*shape, 9)
        assert tr.pose.dtype == dtype and tr.t.shape == (9,)
        atol = 1e-5 if dtype == torch.float32 else 1e-12
        assert bool(is_transform(tr.pose, atol=atol).all())


def test_arc_through_three_points() -> None:
    start = pose(torch.eye(3, dtype=F64), [1.0, 0.0, 0.5])
    via = torch.tensor([0.0, 1.0, 0.5], dtype=F64)
    end = torch.tensor([-1.0, 0.0, 0.5], dtype=F64)
    a = arc_through(start, via, end)
    torch.testing.assert_close(a.center, torch.tensor([0.0, 0.0, 0.5], dtype=F64))
    assert math.isclose(float(a.angle), math.pi, rel_tol=1e-12)
    assert math.isclose(float(a.length), math.pi, rel_tol=1e-12)
    P = a.evaluate(torch.tensor([0.0, 0.5, 1.0], dtype=F64)).pose
    torch.testing.assert_close(P[1, :3, 3], via)
    torch.testing.assert_close(P[2, :3, 3], end)
    # orientation turns with the arc: the tool x axis stays radial
    torch.testing.assert_close(P[2, :3, 0], torch.tensor([-1.0, 0.0, 0.0], dtype=F64))
    fixed = arc_through(start, via, end, orientation="fixed").evaluate(
        torch.tensor([1.0], dtype=F64)
    )
    torch.testing.assert_close(fixed.pose[0, :3, :3], torch.eye(3, dtype=F64))
    # the long way round: 3/4 of the circle
    b = arc_through(
        start, torch.tensor([0.0, -1.0, 0.5], dtype=F64), torch.tensor([0.0, 1.0, 0.5], dtype=F64)
    )
    assert math.isclose(float(b.angle), 1.5 * math.pi, rel_tol=1e-12)
    with pytest.raises(dhkin.DHKinError, match="collinear"):
        arc_through(
            start,
            torch.tensor([2.0, 0.0, 0.5], dtype=F64),
            torch.tensor([3.0, 0.0, 0.5], dtype=F64),
        )


@pytest.mark.parametrize("kind", ["line", "arc", "polyline", "curve"])
def test_twists_are_derivatives_of_poses(kind: str) -> None:
    theta = torch.linspace(0.0, 2.0, 12, dtype=F64)
    helix = torch.stack((torch.cos(theta), torch.sin(theta), 0.2 * theta), dim=-1)
    rots = rotvec_to_matrix(torch.stack((0.1 * theta, 0.2 * theta, theta), -1))
    path = {
        "line": line(T0, T1),
        "arc": arc(
            T0,
            torch.tensor([0.0, 0.0, 0.0], dtype=F64),
            torch.tensor([0.0, 0.3, 1.0], dtype=F64),
            1.2,
        ),
        "polyline": polyline(
            torch.tensor([[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 1.0]], dtype=F64),
            rotz(torch.tensor(0.4, dtype=F64)),
        ),
        "curve": curve(make_transform(rots, helix)),
    }[kind]
    tr = cartesian_trajectory(path, torch.linspace(0.0, 3.0, 3001, dtype=F64))
    inner = torch.ones(tr.t.shape, dtype=torch.bool)
    inner[:2] = False
    inner[-2:] = False
    if kind == "polyline":  # the corners are kinks of the path
        u = tr.s / path.length
        corner = torch.tensor([1.0, 2.0], dtype=F64) / path.length
        inner &= ((u.unsqueeze(-1) - corner).abs() > 2e-3).all(-1)
    # central differences err by dt * (acceleration jump) / 4 at the few samples where the
    # trapezoid switches from ramp to cruise, and are O(dt²) elsewhere
    err_v = (numeric_twist(tr) - tr.twist).abs().amax(-1)[inner]
    assert float(err_v.quantile(0.99)) < 1e-5 and float(err_v.amax()) < 2e-3
    fda = torch.gradient(tr.twist, spacing=(tr.t,), dim=-2)[0]
    err_a = (fda - tr.accel).abs().amax(-1)[inner]
    assert float(err_a.quantile(0.98)) < 1e-3


def assert_true_derivatives(
    tr: CartesianTrajectory, accel: float | None = None, tol_v: float = 1e-6
) -> None:
    """``twist`` and ``accel`` are the time derivatives of the returned poses.

    On a uniform grid: central differences of the poses equal ``twist`` and those of ``twist``
    equal ``accel`` to O(dt²) wherever ``accel`` is continuous over the stencil; where it
    jumps (a ramp starting or ending) they err by at most the jump. A velocity jump (an
    impulse missing from ``accel``) fails both. (``tol_v``: the O(dt² |w|³) error of the
    differenced rotations.) With ``accel``, second differences of the
    positions (averages of the true acceleration) stay within that limit.
    """
    dt = float(tr.t[1] - tr.t[0])
    fd_v = numeric_twist(tr)
    fd_a = torch.gradient(tr.twist, spacing=(tr.t,), dim=-2)[0]
    jump = torch.zeros(tr.t.shape, dtype=F64)
    jump[1:-1] = (tr.accel[2:] - tr.accel[:-2]).abs().amax(-1)
    jump[0] = jump[-1] = math.inf  # one-sided differences at the ends
    smooth = jump < 1e-9
    assert float(smooth.double().mean()) > 0.9
    err_v = (fd_v - tr.twist).abs().amax(-1)
    err_a = (fd_a - tr.accel).abs().amax(-1)
    assert float(err_v[smooth].amax()) < tol_v
    assert float(err_a[smooth].amax()) < 1e-9
    rough = ~smooth
    rough[0] = rough[-1] = False
    assert bool((err_v[rough] <= jump[rough] * dt + 1e-9).all())
    assert bool((err_a[rough] <= jump[rough] + 1e-9).all())
    if accel is not None:
        p = tr.pose[:, :3, 3]
        second = (p[2:] - 2.0 * p[1:-1] + p[:-2]) / (dt * dt)
        assert float(torch.linalg.vector_norm(second, dim=-1).amax()) <= accel * (1 + 1e-6)
        lin = torch.linalg.vector_norm(tr.accel[:, :3], dim=-1)
        assert float(lin.amax()) <= accel * (1 + 1e-12)


# the docstring's example: one 90 degree corner
CORNER = torch.tensor([[0.4, 0.0, 0.2], [0.6, 0.0, 0.2], [0.6, 0.2, 0.2]], dtype=F64)


def test_polyline_stops_at_corners_by_default() -> None:
    speed, accel = 0.05, 0.5
    tr = cartesian_trajectory(polyline(CORNER), speed=speed, accel=accel, dt=0.01)
    # two rest-to-rest trapezoids of 0.2 m: 2 (L / v + v / a)
    assert math.isclose(float(tr.duration), 2 * (0.2 / speed + speed / accel), rel_tol=1e-12)
    k = int(torch.argmin((tr.t - 4.1).abs()))
    assert float(tr.speed[k]) < 1e-12  # at rest on the corner ...
    torch.testing.assert_close(tr.pose[k, :3, 3], CORNER[1], rtol=0, atol=1e-12)  # ... on it
    cruise = (tr.speed > speed * (1 - 1e-12)).sum()
    assert int(cruise) > 600 and float(tr.speed.amax()) <= speed * (1 + 1e-12)
    assert_true_derivatives(tr, accel)
    # the same with a duration (each run gets its share) and every profile
    for profile in ("trapezoidal", "quintic"):
        td = cartesian_trajectory(
            polyline(CORNER), torch.linspace(0.0, 4.0, 4001, dtype=F64), profile=profile
        )
        assert float(td.speed[2000]) < 1e-12
        torch.testing.assert_close(td.pose[2000, :3, 3], CORNER[1], rtol=0, atol=1e-12)
        if profile == "trapezoidal":
            assert_true_derivatives(td)
        else:  # accel continuous (0 at the corner); the jerk turns there: O(dt jerk)
            err = (torch.gradient(td.twist, spacing=(td.t,), dim=0)[0] - td.accel)[1:-1]
            assert float(err.abs().amax()) < 1e-3
            assert float(err.abs().amax(-1).quantile(0.99)) < 1e-6


def test_polyline_blends_corners_within_accel() -> None:
    speed, accel = 0.05, 0.5
    tr = cartesian_trajectory(polyline(CORNER), speed=speed, accel=accel, dt=0.001, corners="blend")
    # cruise all the way: the duration of one trapezoid over the whole length
    assert math.isclose(float(tr.duration), 0.4 / speed + speed / accel, rel_tol=1e-12)
    assert_true_derivatives(tr, accel)
    # the blend turns the velocity in |dv| / a = v sqrt(2) / a; at its centre the speed is
    # v cos(45°) and the tool passes |dv| tau / 8 from the vertex (textbook parabolic blend)
    tau = speed * math.sqrt(2) / accel
    off = torch.linalg.vector_norm(tr.pose[:, :3, 3] - CORNER[1], dim=-1)
    assert float(off.amin()) == pytest.approx(speed * math.sqrt(2) * tau / 8, rel=1e-3)
    assert float(tr.speed.amin(dim=0)) == 0.0
    inner = (tr.t > speed / accel + 1e-9) & (tr.t < tr.duration - speed / accel - 1e-9)
    assert float(tr.speed[inner].amin()) == pytest.approx(speed * math.cos(math.pi / 4), rel=1e-3)
    blending = (tr.t - (0.2 / speed + 0.5 * speed / accel)).abs() < tau / 2  # around the vertex
    cruise = inner & ~blending
    torch.testing.assert_close(
        tr.speed[cruise], torch.full_like(tr.speed[cruise], speed), rtol=0, atol=1e-12
    )
    torch.testing.assert_close(tr.pose[-1, :3, 3], CORNER[-1], rtol=0, atol=1e-12)


def test_blended_corners_turn_the_orientation_too_and_short_segments_slow_the_pass() -> None:
    pts = torch.tensor([[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 1.0], [2, 1, 1.05]], dtype=F64)
    theta = torch.linspace(0.0, 1.5, 5, dtype=F64)
    rots = rotvec_to_matrix(torch.stack((0.3 * theta, -theta, 0.5 * theta), -1))
    speed, accel = 0.5, 1.0
    for corners in ("stop", "blend"):
        tr = cartesian_trajectory(
            polyline(0.2 * pts, rots), speed=speed, accel=accel, dt=0.001, corners=corners
        )
        assert bool(is_transform(tr.pose, atol=1e-12).all())
        assert_true_derivatives(tr, accel, tol_v=1e-4)
        torch.testing.assert_close(tr.pose[-1, :3, :3], rots[-1], rtol=0, atol=1e-12)
    # blend: the last segment (0.01 m) holds half a blend and the stop ramp,
    # 0.01 >= v^2 (g + 1) / (2 a) with g = |u_out - u_in| at the last corner
    u_in = torch.tensor([1.0, 0.0, 1.0], dtype=F64) / math.sqrt(2)
    g = float(torch.linalg.vector_norm(torch.tensor([0.0, 0.0, 1.0], dtype=F64) - u_in))
    assert float(tr.speed.amax()) == pytest.approx(math.sqrt(2 * accel * 0.01 / (g + 1)), rel=1e-6)


def test_corners_batched_equal_looped_and_collinear_vertices_are_not_corners() -> None:
    straight = torch.tensor([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.0, 0.0]], dtype=F64)
    batch = torch.stack((straight, CORNER))
    for corners in ("stop", "blend"):
        kw: dict[str, Any] = {"speed": 0.05, "accel": 0.5, "dt": 0.01, "corners": corners}
        both = cartesian_trajectory(polyline(batch), **kw)
        for i in range(2):
            one = cartesian_trajectory(polyline(batch[i]), **kw)
            n = one.t.shape[0]
            torch.testing.assert_close(both.pose[i, :n], one.pose, rtol=0, atol=1e-12)
            torch.testing.assert_close(both.twist[i, :n], one.twist, rtol=0, atol=1e-12)
            torch.testing.assert_close(both.accel[i, :n], one.accel, rtol=0, atol=1e-12)
            torch.testing.assert_close(both.duration[i], one.duration)
        # the straight polyline is one trapezoid: no stop at its middle vertex
        assert math.isclose(float(both.duration[0]), 0.3 / 0.05 + 0.1, rel_tol=1e-12)


def test_corner_options_errors() -> None:
    with pytest.raises(dhkin.DHKinError, match="corners"):
        cartesian_trajectory(polyline(CORNER), speed=0.1, accel=1.0, dt=0.1, corners="fly")  # type: ignore[arg-type]
    with pytest.raises(dhkin.DHKinError, match="corners"):
        cartesian_trajectory(polyline(CORNER), 11, duration=2.0, corners="blend")
    spin = torch.stack(
        [
            make_transform(rotz(torch.tensor(a, dtype=F64)), p)
            for a, p in ((0.0, CORNER[0]), (0.0, CORNER[1]), (1.0, CORNER[1]), (1.0, CORNER[2]))
        ]
    )
    with pytest.raises(dhkin.DHKinError, match="nonzero length"):
        cartesian_trajectory(polyline(spin), speed=0.1, accel=1.0, dt=0.1, corners="blend")


def test_short_path_gives_a_triangular_speed_profile() -> None:
    A = pose(torch.eye(3, dtype=F64), [0.0, 0.0, 0.0])
    B = pose(torch.eye(3, dtype=F64), [0.01, 0.0, 0.0])
    tr = cartesian_trajectory(line(A, B), speed=1.0, accel=1.0, t=2001)
    assert math.isclose(float(tr.duration), 2 * math.sqrt(0.01), rel_tol=1e-12)
    assert float(tr.speed.amax()) == pytest.approx(math.sqrt(0.01), rel=1e-3)


def test_sampled_curve_is_parameterised_by_arc_length() -> None:
    theta = torch.linspace(0.0, 1.5, 40, dtype=F64)
    R = 0.3
    pts = torch.stack((R * torch.cos(theta), R * torch.sin(theta), torch.zeros_like(theta)), -1)
    c = curve(pts)
    assert float(c.length) == pytest.approx(R * 1.5, rel=1e-4)
    tr = cartesian_trajectory(c, speed=0.1, accel=1.0, dt=0.005)
    cruise = (tr.t > 0.1 + 1e-9) & (tr.t < float(tr.duration) - 0.1 - 1e-9)
    torch.testing.assert_close(
        tr.speed[cruise], torch.full_like(tr.speed[cruise], 0.1), rtol=0, atol=1e-9
    )
    # on the circle (to the spline's accuracy) and through the samples
    r = torch.linalg.vector_norm(tr.pose[:, :3, 3], dim=-1)
    assert float((r - R).abs().amax()) < 1e-4
    V = c.evaluate(c.cumulative / c.length).pose[..., :3, 3]
    torch.testing.assert_close(V, pts, rtol=0, atol=1e-9)
    # the centripetal acceleration on the cruise is v^2 / R toward the centre
    acc = torch.linalg.vector_norm(tr.accel[cruise, :3], dim=-1)
    mid = acc[acc.shape[0] // 4 : 3 * acc.shape[0] // 4]
    torch.testing.assert_close(mid, torch.full_like(mid, 0.01 / R), rtol=2e-3, atol=0)


def test_cartesian_gradients_reach_the_poses() -> None:
    p0 = torch.tensor([0.1, 0.2, 0.3], dtype=F64, requires_grad=True)
    p1 = torch.tensor([0.5, -0.2, 0.7], dtype=F64, requires_grad=True)
    t = torch.linspace(0.0, 1.0, 7, dtype=F64)

    def f(p0: torch.Tensor, p1: torch.Tensor) -> torch.Tensor:
        tr = cartesian_trajectory(
            line(make_transform(T0[:3, :3], p0), make_transform(T1[:3, :3], p1)), t
        )
        return torch.cat((tr.pose.reshape(-1), tr.twist.reshape(-1), tr.accel.reshape(-1)))

    assert torch.autograd.gradcheck(f, (p0, p1))


# ------------------------------------------------------------------------------- to joints


def planar_2r() -> dhkin.DHRobot:
    return dhkin.DHRobot(
        [
            dhkin.Revolute(a=0.5, qlim=(-3.14159, 3.14159)),
            dhkin.Revolute(a=0.5, qlim=(-3.14159, 3.14159)),
        ],
        name="2r",
    )


def line_2r(end: list[float], samples: int = 41) -> CartesianTrajectory:
    A = pose(torch.eye(3, dtype=F64), [0.7, -0.3, 0.0])
    B = pose(torch.eye(3, dtype=F64), end)
    path = line(A, B)
    t = torch.linspace(0.0, 4.0, samples, dtype=F64)
    return cartesian_trajectory(path, t, duration=4.0)


@pytest.mark.parametrize("method", ["analytic", "numeric"])
def test_ik_path_keeps_one_branch_on_a_2r_line(method: Literal["numeric", "analytic"]) -> None:
    arm = planar_2r()
    tr = line_2r([0.2, 0.6, 0.0])
    kw: dict[str, Any] = {"pos_tol": 1e-10} if method == "numeric" else {}
    starts = torch.tensor([[-0.5, 1.2], [0.5, -1.2]], dtype=F64)
    looped: list[torch.Tensor] = []
    for q0, sign in zip(starts, (1.0, -1.0), strict=True):
        res = ik_path(arm, tr, q0=q0, method=method, position_only=True, **kw)
        q = res.trajectory.q
        assert bool(res.ok) and res.unreached_indices == [] and res.jump_indices == []
        assert bool((torch.sign(q[:, 1]) == sign).all())  # one elbow branch all along
        assert float(res.pos_err.amax()) < 1e-8
        step = (q[1:] - q[:-1]).abs().amax()
        assert float(step) < 0.1  # no jumps
        fd = torch.gradient(q, spacing=(tr.t,), dim=0)[0]
        assert torch.allclose(fd[1:-1], res.trajectory.qd[1:-1], atol=1e-2)
        looped.append(q)
    # a batch of start configurations broadcasts against one target: one branch each
    both = ik_path(arm, tr, q0=starts, method=method, position_only=True, **kw)
    assert both.trajectory.q.shape == (2, 41, 2) and bool(both.ok.all())
    torch.testing.assert_close(both.trajectory.q, torch.stack(looped), rtol=0, atol=1e-8)


@pytest.mark.parametrize("method", ["analytic", "numeric"])
def test_ik_path_reports_the_segment_outside_the_workspace(
    method: Literal["numeric", "analytic"],
) -> None:
    arm = planar_2r()
    tr = line_2r([1.3, 0.2, 0.0])
    kw: dict[str, Any] = {"max_iters": 30} if method == "numeric" else {}
    res = ik_path(
        arm, tr, q0=torch.tensor([-0.5, 1.2], dtype=F64), method=method, position_only=True, **kw
    )
    outside = torch.linalg.vector_norm(tr.pose[:, :3, 3], dim=-1) > 1.0 + 1e-6
    assert bool(outside.any()) and not bool(res.ok)
    torch.testing.assert_close(~res.reached, outside)
    assert res.unreached_indices == torch.nonzero(outside).flatten().tolist()
    assert bool(torch.isfinite(res.trajectory.q).all())


def test_singular_samples_are_reported() -> None:
    arm = planar_2r()
    # the line passes through the stretched configuration (|p| = 1) and turns back
    A = pose(torch.eye(3, dtype=F64), [0.6, 0.0, 0.0])
    B = pose(torch.eye(3, dtype=F64), [1.0, 0.0, 0.0])
    tr = cartesian_trajectory(line(A, B), torch.linspace(0.0, 2.0, 41, dtype=F64))
    res = ik_path(
        arm, tr, q0=torch.tensor([-0.5, 1.0], dtype=F64), method="analytic", position_only=True
    )
    assert bool(res.reached.all())
    assert res.singular_indices and res.singular_indices[-1] == 40
    assert not bool(res.singular[0]) and not bool(res.ok)
    # the smallest singular value of the 2R's linear Jacobian is the textbook a1 a2 |sin q2| / ...
    q2 = res.trajectory.q[:, 1]
    manip = 0.25 * q2.sin().abs()
    torch.testing.assert_close(res.manipulability, manip, rtol=1e-9, atol=1e-12)


def test_resolved_rate_path_tracks_the_line_and_reports_leaving_the_workspace() -> None:
    arm = planar_2r()
    tr = line_2r([0.2, 0.6, 0.0], samples=201)
    start = ik_path(
        arm, tr, q0=torch.tensor([-0.5, 1.2], dtype=F64), method="analytic", position_only=True
    )
    res = resolved_rate_path(arm, tr, start.trajectory.q[0], position_only=True)
    assert bool(res.ok)
    assert float(res.pos_err.amax()) < 1e-4
    torch.testing.assert_close(res.trajectory.q, start.trajectory.q, rtol=0, atol=1e-3)
    q, qd, t = res.trajectory.q, res.trajectory.qd, tr.t
    torch.testing.assert_close(q[1:] - q[:-1], qd[:-1] * (t[1:] - t[:-1]).unsqueeze(-1))
    out = resolved_rate_path(
        arm, line_2r([1.3, 0.2, 0.0], samples=201), start.trajectory.q[0], position_only=True
    )
    assert not bool(out.ok) and out.unreached_indices
    assert bool(torch.isfinite(out.trajectory.q).all()) and bool(
        arm.within_limits(out.trajectory.q).all()
    )


def test_full_pose_ik_path_on_a_spatial_arm() -> None:
    # a 6R arm on a short line with a fixed orientation: numeric IK, warm-started, no jumps
    d = [0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625]
    a = [0.0, 0.4318, 0.0, 0.0, 0.0, 0.0]
    alpha = [-math.pi / 2, 0.0, math.pi / 2, -math.pi / 2, math.pi / 2, 0.0]
    arm = dhkin.DHRobot([dhkin.Revolute(d=d[i], a=a[i], alpha=alpha[i]) for i in range(6)])
    q0 = torch.tensor([0.1, -0.6, 0.4, 0.2, 0.7, -0.3], dtype=F64)
    A = arm.fk(q0)
    B = A.clone()
    B[:3, 3] += torch.tensor([0.05, 0.1, -0.05], dtype=F64)
    tr = cartesian_trajectory(line(A, B), speed=0.1, accel=0.5, t=25)
    res = ik_path(arm, tr, q0=q0, pos_tol=1e-9, rot_tol=1e-9)
    assert bool(res.ok), (res.unreached_indices, res.jump_indices, res.singular_indices)
    torch.testing.assert_close(arm.fk(res.trajectory.q), tr.pose, rtol=0, atol=1e-7)
    # joint velocities realise the tool twist
    J = arm.jacobian(res.trajectory.q)
    torch.testing.assert_close(
        (J @ res.trajectory.qd.unsqueeze(-1)).squeeze(-1), tr.twist, rtol=0, atol=1e-8
    )


def test_plot_marks_a_joint_path_result(tmp_path: Path) -> None:
    from PIL import Image

    from dhkin.plot.trajectory import plot_cartesian_trajectory, plot_joint_trajectory

    arm = planar_2r()
    tr = line_2r([1.3, 0.2, 0.0])
    res = ik_path(
        arm, tr, q0=torch.tensor([-0.5, 1.2], dtype=F64), method="analytic", position_only=True
    )
    for out in (
        plot_joint_trajectory(res, tmp_path / "joints.png", labels=["shoulder", "elbow"]),
        plot_cartesian_trajectory(tr, tmp_path / "tool.png"),
    ):
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(out) as im:
            im.verify()


def test_rotations_along_paths_stay_rotations() -> None:
    theta = torch.linspace(0.0, 3.0, 9, dtype=F64)
    rots = rotvec_to_matrix(torch.stack((theta, -theta, 0.5 * theta), -1))
    pts = torch.stack((theta, theta.sin(), theta.cos()), -1)
    for p in (polyline(pts, rots), curve(pts, rots)):
        P = cartesian_trajectory(p, speed=0.5, accel=1.0, t=200).pose
        assert bool(is_rotation(P[..., :3, :3], atol=1e-12).all())
        torch.testing.assert_close(P[0, :3, :3], rots[0])
        torch.testing.assert_close(P[-1, :3, :3], rots[-1])


def test_cartesian_input_errors() -> None:
    from dhkin.rotation import rotz as rz

    spin = line(
        torch.eye(4, dtype=F64),
        make_transform(rz(torch.tensor(1.0, dtype=F64)), torch.zeros(3, dtype=F64)),
    )
    with pytest.raises(dhkin.DHKinError, match="zero length"):
        cartesian_trajectory(spin, speed=0.1, accel=1.0, dt=0.1)
    tr = cartesian_trajectory(spin, 11, duration=2.0)  # a pure rotation is timed by a duration
    torch.testing.assert_close(tr.pose[-1], spin.evaluate(torch.ones(1, dtype=F64)).pose[0])
    with pytest.raises(dhkin.DHKinError, match="accel"):
        cartesian_trajectory(line(T0, T1), speed=0.1, dt=0.1)
    with pytest.raises(dhkin.DHKinError, match="method"):
        ik_path(planar_2r(), tr, method="magic")  # type: ignore[arg-type]
    with pytest.raises(dhkin.DHKinError, match="target"):
        ik_path(planar_2r(), tr.pose)  # type: ignore[arg-type]
    with pytest.raises(dhkin.DHKinError, match="vertices"):
        polyline(torch.zeros(3, 3, dtype=F64))


# ------------------------------------------------------------- branch continuity on the PUMA


def puma_line(dt: float) -> CartesianTrajectory:
    """The newcomer's line: tool pointing down, y from -0.20 to 0.25 m, at 0.1 m/s."""
    down = rotx(torch.tensor(math.pi, dtype=F64))
    A = pose(down, [0.45, -0.20, -0.10])
    B = pose(down, [0.45, 0.25, -0.10])
    return cartesian_trajectory(line(A, B), speed=0.1, accel=0.5, dt=dt)


def test_analytic_ik_path_takes_the_2pi_equivalent_nearest_the_previous_sample() -> None:
    puma = dhkin.load_robot("puma560")
    tr = puma_line(0.01)
    res = ik_path(puma, tr, method="analytic")
    q = res.trajectory.q
    # q6 passes pi near sample 360 (where it used to jump to -pi): it continues to 3.355,
    # inside its +-4.643 limit
    assert bool(res.ok), (res.jump_indices, res.unreached_indices, res.singular_indices)
    assert float(q[:, 5].amax()) == pytest.approx(3.3549, abs=1e-3)
    assert float(q[:, 5].amax()) > math.pi
    assert float((q[1:] - q[:-1]).abs().amax()) < 0.02
    assert bool(puma.within_limits(q).all())
    torch.testing.assert_close(puma.fk(q), tr.pose, rtol=0, atol=1e-9)
    # the numeric ik_path, warm-started on the same branch, finds the same joint path
    coarse = puma_line(0.1)
    a = ik_path(puma, coarse, method="analytic")
    n = ik_path(puma, coarse, q0=a.trajectory.q[0], pos_tol=1e-9, rot_tol=1e-9)
    assert bool(a.ok) and bool(n.ok)
    torch.testing.assert_close(n.trajectory.q, a.trajectory.q, rtol=0, atol=1e-6)


def test_ik_path_reports_exactly_the_unreachable_samples_of_a_puma_line() -> None:
    # lines running out of the PUMA's reach; the closed form says which samples it can reach
    puma = dhkin.load_robot("puma560")
    down = rotx(torch.tensor(math.pi, dtype=F64))
    A = pose(down, [0.45, -0.20, -0.10])
    ends = torch.stack((pose(down, [1.41, -0.20, -0.10]), pose(down, [0.30, 0.60, 0.60])))
    tr = cartesian_trajectory(line(A.expand(2, 4, 4), ends), 40, duration=2.0, profile="linear")
    reachable = dhkin.ik.analytic(puma, tr.pose).valid.any(dim=-1)
    assert 5 < int((~reachable).sum()) < 70
    res = ik_path(puma, tr, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(res.reached, reachable, rtol=0, atol=0)
    assert bool(torch.isfinite(res.trajectory.q).all())
    # reached samples are solved to tolerance, one branch: no jumps among them
    assert float(res.pos_err[res.reached].amax()) < 1e-4
    assert not bool((res.jump & res.reached & torch.roll(res.reached, 1, -1)).any())


def test_ik_path_gives_up_on_unreachable_samples_at_the_cost_of_one_batched_solve(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the slow case was per-sample retries; count what each solve call is given
    import dhkin.ik._solve as solve_module

    puma = dhkin.load_robot("puma560")
    down = rotx(torch.tensor(math.pi, dtype=F64))
    A = pose(down, [0.45, -0.20, -0.10])
    tr = cartesian_trajectory(line(A, pose(down, [1.41, -0.20, -0.10])), 60, duration=2.0)
    reachable = dhkin.ik.analytic(puma, tr.pose).valid.any(dim=-1)
    unreachable = int((~reachable).sum())
    assert unreachable > 20
    calls: list[int] = []
    real = solve_module.solve

    def counting(robot: Any, T_goal: Any = None, **kw: Any) -> Any:
        calls.append(int(T_goal.reshape(-1, 4, 4).shape[0]))
        return real(robot, T_goal, **kw)

    monkeypatch.setattr(solve_module, "solve", counting)
    res = ik_path(puma, tr, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(res.reached, reachable, rtol=0, atol=0)
    # one batched solve of all 60, one per reachable sample (warm-started), one batched retry
    assert calls[0] == 60
    assert len(calls) <= 1 + int(reachable.sum()) + 1
    assert sum(calls) <= 60 + int(reachable.sum()) + unreachable


# --------------------------------------------------------------------- goals must be rigid


def bad_poses() -> dict[str, torch.Tensor]:
    scaled = T1.clone()
    scaled[:3, :3] *= 1.5  # geodesic_angle(1.5 R, R) is 0: only a rigidity check sees it
    last = T1.clone()
    last[3, 0] = 0.2
    mirror = T1.clone()
    mirror[:3, 2] *= -1.0  # orthonormal, det -1
    return {"scaled": scaled, "last row": last, "mirror": mirror}


@pytest.mark.parametrize("kind", ["scaled", "last row", "mirror"])
def test_paths_reject_poses_that_are_not_rigid(kind: str) -> None:
    bad = bad_poses()[kind]
    axis = torch.tensor([0.0, 0.0, 1.0], dtype=F64)
    calls = {
        "end": lambda: line(T0, bad),
        "start": lambda: arc(bad, torch.zeros(3, dtype=F64), axis, 1.0),
        "vertices": lambda: polyline(torch.stack((T0, bad))),
        "orientation": lambda: curve(torch.eye(3, dtype=F64), bad[:3, :3]),
    }
    for name, call in calls.items():
        if name == "orientation" and kind == "last row":
            continue  # a rotation has no last row
        with pytest.raises(dhkin.errors.InputValueError, match=name):
            call()
    with pytest.raises(dhkin.errors.InputValueError, match="start"):
        ctraj(bad, T1, 5)
    line(T0, bad, check=False)  # check=False skips the value checks, as documented


def test_joint_path_conversions_reject_targets_that_are_not_rigid() -> None:
    arm = planar_2r()
    tr = line_2r([0.2, 0.6, 0.0], samples=5)
    pose_ = tr.pose.clone()
    pose_[2, :3, :3] *= 1.5
    bad = CartesianTrajectory(
        t=tr.t, pose=pose_, twist=tr.twist, accel=tr.accel, s=tr.s, duration=tr.duration
    )
    q0 = torch.tensor([-0.5, 1.2], dtype=F64)
    for call in (
        lambda: ik_path(arm, bad, q0=q0, position_only=True),
        lambda: ik_path(arm, bad, q0=q0, method="analytic", position_only=True),
        lambda: resolved_rate_path(arm, bad, q0, position_only=True),
    ):
        with pytest.raises(dhkin.errors.InputValueError, match=r"target\.pose"):
            call()
    # float32 poses are rigid to 1e-4
    A32 = tr.pose[0].float()
    assert bool(is_transform(line(A32, tr.pose[-1].float()).sample(3), atol=1e-5).all())


def test_resolved_rate_is_a_deprecated_alias_of_resolved_rate_path() -> None:
    from dhkin.trajectory import resolved_rate

    arm = planar_2r()
    tr = line_2r([0.2, 0.6, 0.0], samples=21)
    q0 = ik_path(
        arm, tr, q0=torch.tensor([-0.5, 1.2], dtype=F64), method="analytic", position_only=True
    ).trajectory.q[0]
    new = resolved_rate_path(arm, tr, q0, position_only=True, gain=5.0)
    with pytest.warns(DeprecationWarning, match="resolved_rate_path"):
        old = resolved_rate(arm, tr, q0, position_only=True, gain=5.0)
    for a, b in (
        (new.trajectory.q, old.trajectory.q),
        (new.trajectory.qd, old.trajectory.qd),
        (new.reached, old.reached),
        (new.pos_err, old.pos_err),
    ):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert dhkin.resolved_rate is not resolved_rate  # dhkin.velocity's rate step keeps its name
