"""Collision geometry: obstacle types, segment distances and the robot's capsule model.

References are independent of the kernels under test: dense sampling of the segments with
closed-form point distances (NumPy), textbook cases, and finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import seed_tables
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.errors import DHKinError, InputShapeError, InputValueError
from dhkin.planning import (
    Box,
    CollisionModel,
    HalfSpace,
    Sphere,
    distance,
    in_collision,
    link_capsules,
    point_box_distance,
    segment_box_distance,
    segment_halfspace_distance,
    segment_segment_distance,
    segment_sphere_distance,
    self_collision_pairs,
    self_distance,
)

SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
PI = math.pi


def rotation(rv: np.ndarray) -> np.ndarray:
    """Rodrigues' formula in NumPy (independent of dhkin.rotation)."""
    th = float(np.linalg.norm(rv))
    if th < 1e-12:
        return np.eye(3)
    k = rv / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def np_point_box(p: np.ndarray, c: np.ndarray, h: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Signed distance of points (..., 3) to a box: closest point by clamping, depth by faces."""
    y = (p - c) @ R
    outside = np.linalg.norm(y - np.clip(y, -h, h), axis=-1)
    depth = np.min(h - np.abs(y), axis=-1)
    return np.where(outside > 0, outside, -np.maximum(depth, 0.0))


def samples(p0: np.ndarray, p1: np.ndarray, k: int = 4001) -> np.ndarray:
    t = np.linspace(0.0, 1.0, k)[:, None, None]
    return p0[None] + t * (p1 - p0)[None]  # (k, B, 3)


def planar2r(**kw: object) -> dhkin.DHRobot:
    return dhkin.DHRobot(
        [dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03, **kw) for _ in range(2)]  # type: ignore[arg-type]
    )


def seed_puma(radius: float = 0.05) -> dhkin.DHRobot:
    return seed_tables.seed_puma(radius=radius, name="robot")


# ------------------------------------------------------------------------------ obstacles
def test_obstacles_validate_and_store_tensors() -> None:
    s = Sphere([0.1, 0.2, 0.3], 0.5)
    assert s.center.dtype == torch.float64 and s.radius.shape == ()
    b = Box.from_bounds([0.35, -0.15, -0.1], [0.65, 0.15, 0.1])
    assert torch.allclose(b.center, torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64))
    assert torch.allclose(b.half_extents, torch.tensor([0.15, 0.15, 0.1], dtype=torch.float64))
    assert torch.equal(b.rotation, torch.eye(3, dtype=torch.float64))
    h = HalfSpace([0.0, 0.0, 2.0], 1.0)  # 2 z <= 1  ==  z <= 0.5
    assert torch.allclose(h.normal, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
    assert float(h.offset) == pytest.approx(0.5)
    with pytest.raises(InputShapeError, match="center"):
        Sphere([0.0, 0.0], 1.0)
    with pytest.raises(InputValueError, match="radius"):
        Sphere([0.0, 0.0, 0.0], -1.0)
    with pytest.raises(InputValueError, match="half_extents"):
        Box([0.0, 0.0, 0.0], [0.1, -0.1, 0.1])
    with pytest.raises(InputValueError, match="rotation"):
        Box([0.0, 0.0, 0.0], [0.1, 0.1, 0.1], rotation=2 * torch.eye(3, dtype=torch.float64))
    with pytest.raises(InputValueError, match="normal"):
        HalfSpace([0.0, 0.0, 0.0], 0.0)
    with pytest.raises(DHKinError, match="center"):
        Sphere([0.0, float("nan"), 0.0], 1.0)


def test_obstacles_from_python_numbers_are_exact_float64() -> None:
    s = Sphere([0.5, 0, 0.45], 0.1)  # the values of the issue: no detour through float32
    assert s.center.dtype == s.radius.dtype == torch.float64
    assert s.center.tolist() == [0.5, 0.0, 0.45] and s.radius.item() == 0.1
    c = math.cos(0.3)
    rot = [[c, -math.sin(0.3), 0.0], [math.sin(0.3), c, 0.0], [0.0, 0.0, 1.0]]
    b = Box((0.1, 0.2, 0.3), [0.05, 0.15, 0.35], rotation=rot)
    assert b.center.tolist() == [0.1, 0.2, 0.3] and b.half_extents.tolist() == [0.05, 0.15, 0.35]
    assert b.rotation.dtype == torch.float64 and b.rotation.tolist() == rot
    assert Box([0.1, 0.2, 0.3], [0.1] * 3).rotation.dtype == torch.float64
    lo, hi = [0.35, -0.15, -0.1], [0.65, 0.15, 0.1]
    b = Box.from_bounds(lo, hi)
    assert b.center.tolist() == ((np.array(lo) + np.array(hi)) / 2).tolist()
    assert b.half_extents.tolist() == ((np.array(hi) - np.array(lo)) / 2).tolist()
    h = HalfSpace([0.0, 3.0, 4.0], 0.45)  # normalised in float64: (0, 0.6, 0.8), 0.45 / 5
    assert h.normal.tolist() == (np.array([0.0, 3.0, 4.0]) / 5.0).tolist()
    assert h.offset.item() == 0.45 / 5.0
    assert HalfSpace([0, 0, 1], -0.45).offset.item() == -0.45  # integers too
    assert Sphere([1, 2, 3], 1).center.dtype == torch.float64
    # a NumPy float32 array keeps its (float32) values exactly, as float64
    f32 = np.array([0.5, 0.0, 0.45], dtype=np.float32)
    assert Sphere(f32, 0.1).center.tolist() == f32.astype(np.float64).tolist()
    # tensors keep their dtype
    assert Sphere(torch.zeros(3, dtype=torch.float32), torch.tensor(0.1)).radius.dtype == (
        torch.float32
    )
    # the distance of a float64 query is exact in float64
    d = segment_sphere_distance(
        torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64),
        torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64),
        s.center,
        s.radius,
    )
    assert d.item() == 0.45 - 0.1


def test_textbook_values() -> None:
    p0 = torch.tensor([0.0, 0.0, 0.0], dtype=torch.float64)
    p1 = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
    c = torch.tensor([0.5, 1.0, 0.0], dtype=torch.float64)
    assert float(segment_sphere_distance(p0, p1, c, torch.tensor(0.5))) == pytest.approx(0.5)
    far = torch.tensor([3.0, 4.0, 0.0], dtype=torch.float64)  # closest to the end point (1, 0, 0)
    assert float(segment_sphere_distance(p0, p1, far, torch.tensor(1.0))) == pytest.approx(
        math.hypot(2.0, 4.0) - 1.0
    )
    n = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    q1 = torch.tensor([1.0, 0.0, -0.25], dtype=torch.float64)
    assert float(segment_halfspace_distance(p0, q1, n, torch.tensor(-1.0))) == pytest.approx(0.75)
    b = Box.from_bounds([2.0, -1.0, -1.0], [3.0, 1.0, 1.0])
    assert float(b.segment_distance(p0, p1)) == pytest.approx(1.0)
    inside = torch.tensor([2.5, 0.0, 0.0], dtype=torch.float64)
    assert float(b.segment_distance(p1, inside)) == pytest.approx(-0.5)  # deepest point: centre
    # two skew segments, 1 apart
    q0 = torch.tensor([0.5, -1.0, 1.0], dtype=torch.float64)
    q1_ = torch.tensor([0.5, 1.0, 1.0], dtype=torch.float64)
    assert float(segment_segment_distance(p0, p1, q0, q1_)) == pytest.approx(1.0)


# --------------------------------------------------------------- against dense sampling
def random_segments(rng: np.random.Generator, B: int) -> tuple[np.ndarray, np.ndarray]:
    p0 = rng.normal(size=(B, 3)) * 0.8
    p1 = p0 + rng.normal(size=(B, 3)) * 0.6
    p1[:5] = p0[:5]  # zero-length segments (balls at joints)
    return p0, p1


@pytest.mark.parametrize("seed", range(3))
def test_box_distance_matches_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    B = 400
    p0, p1 = random_segments(rng, B)
    c = rng.normal(size=3) * 0.2
    h = rng.uniform(0.05, 0.5, size=3)
    R = rotation(rng.normal(size=3))
    ref = np_point_box(samples(p0, p1), c, h, R).min(axis=0)
    T = lambda x: torch.from_numpy(np.asarray(x))  # noqa: E731
    d = segment_box_distance(T(p0), T(p1), T(c), T(h), T(R)).numpy()
    # sampling only overestimates the minimum, by at most the sample spacing
    spacing = np.linalg.norm(p1 - p0, axis=1) / 4000
    assert (d <= ref + 1e-12).all()
    assert (ref - d <= spacing + 1e-12).all()
    assert (d < 0).any() and (d > 0).any()  # both regimes covered
    fast = segment_box_distance(T(p0), T(p1), T(c), T(h), T(R), exact_inside=False).numpy()
    assert np.array_equal(fast > 0, d > 0)
    assert np.allclose(fast[d > 0], d[d > 0], atol=1e-12)


def test_point_box_distance_matches_closed_form() -> None:
    rng = np.random.default_rng(5)
    p = rng.normal(size=(500, 3)) * 0.6
    c, h, R = rng.normal(size=3) * 0.1, np.array([0.3, 0.2, 0.1]), rotation(rng.normal(size=3))
    T = torch.from_numpy
    d = point_box_distance(T(p), T(c), T(h), T(R)).numpy()
    assert np.allclose(d, np_point_box(p, c, h, R), atol=1e-12)


@pytest.mark.parametrize("seed", range(2))
def test_sphere_halfspace_segment_distances_match_brute_force(seed: int) -> None:
    rng = np.random.default_rng(10 + seed)
    B = 300
    p0, p1 = random_segments(rng, B)
    pts = samples(p0, p1)
    spacing = np.linalg.norm(p1 - p0, axis=1) / 4000 + 1e-12
    T = torch.from_numpy
    c, r = rng.normal(size=3) * 0.3, 0.4
    ref = (np.linalg.norm(pts - c, axis=-1) - r).min(axis=0)
    d = segment_sphere_distance(T(p0), T(p1), T(c), torch.tensor(r, dtype=torch.float64)).numpy()
    assert (d <= ref + 1e-12).all() and (ref - d <= spacing).all()
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    ref = (pts @ n - 0.1).min(axis=0)
    d = segment_halfspace_distance(
        T(p0), T(p1), T(n), torch.tensor(0.1, dtype=torch.float64)
    ).numpy()
    assert np.allclose(d, ref, atol=1e-12)
    p0, p1 = p0[:80], p1[:80]
    q0, q1 = random_segments(rng, 80)
    q1[5:10] = q0[5:10] + (p1 - p0)[5:10]  # parallel pairs
    qs = samples(q0, q1, 301)
    ps = samples(p0, p1, 301)
    ref = np.linalg.norm(ps[:, None] - qs[None], axis=-1).min(axis=(0, 1))
    d = segment_segment_distance(T(p0), T(p1), T(q0), T(q1)).numpy()
    tol = (np.linalg.norm(p1 - p0, axis=1) + np.linalg.norm(q1 - q0, axis=1)) / 300 + 1e-12
    assert (d <= ref + 1e-12).all() and (ref - d <= tol).all()


# ------------------------------------------------------------------- shapes and dtypes
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dtype", DTYPES)
def test_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    g = torch.Generator().manual_seed(0)
    p0 = torch.randn(*shape, 3, generator=g, dtype=dtype)
    p1 = torch.randn(*shape, 3, generator=g, dtype=dtype)
    box = Box([0.1, 0.0, 0.0], [0.2, 0.3, 0.4])
    sph = Sphere([0.0, 0.5, 0.0], 0.2)
    hs = HalfSpace([0.0, 0.0, 1.0], -0.5)
    for obs in (box, sph, hs):
        d = obs.segment_distance(p0, p1)
        assert d.shape == shape and d.dtype == dtype
    d = segment_segment_distance(p0, p1, p1, p0 + 1.0)
    assert d.shape == shape and d.dtype == dtype
    q = torch.randn(*shape, 2, generator=g, dtype=dtype)
    dist = distance(planar2r(), q, [box, sph, hs])
    assert dist.shape == (*shape, 2, 3) and dist.dtype == dtype
    assert in_collision(planar2r(), q, [box]).shape == shape


def test_batched_equals_looped() -> None:
    robot = seed_puma()
    obs = [
        Sphere([0.35, 0.0, 0.15], 0.2),
        Box([-0.4, 0.2, 0.1], [0.1, 0.2, 0.3]),
        HalfSpace([0, 0, 1.0], -0.3),
    ]
    q = torch.randn(7, 6, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    batched = distance(robot, q, obs)
    looped = torch.stack([distance(robot, qi, obs) for qi in q])
    assert torch.allclose(batched, looped, atol=1e-12)


# ------------------------------------------------------------------------- gradients
def test_gradcheck_sphere_halfspace_segment() -> None:
    g = torch.Generator().manual_seed(2)
    p0 = torch.randn(4, 3, generator=g, dtype=torch.float64, requires_grad=True)
    p1 = torch.randn(4, 3, generator=g, dtype=torch.float64, requires_grad=True)
    c = torch.tensor([0.1, 0.2, 0.3], dtype=torch.float64, requires_grad=True)
    r = torch.tensor(0.2, dtype=torch.float64, requires_grad=True)
    n = torch.tensor([0.6, 0.0, 0.8], dtype=torch.float64)
    off = torch.tensor(-0.2, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(segment_sphere_distance, (p0, p1, c, r))
    assert torch.autograd.gradcheck(
        lambda a, b, o: segment_halfspace_distance(a, b, n, o), (p0, p1, off)
    )
    q0 = torch.randn(4, 3, generator=g, dtype=torch.float64, requires_grad=True)
    q1 = torch.randn(4, 3, generator=g, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(segment_segment_distance, (p0, p1, q0, q1))


def test_box_gradient_matches_finite_differences() -> None:
    # generic segments, away from kinks: the outside (edge/face/vertex) and inside regimes
    p0 = torch.tensor([[0.6, 0.5, 0.3], [0.05, -0.02, 0.01], [0.8, 0.9, 0.7]], dtype=torch.float64)
    p1 = torch.tensor([[0.9, -0.4, 0.35], [0.1, 0.05, 0.0], [1.0, 0.6, 0.9]], dtype=torch.float64)
    c = torch.zeros(3, dtype=torch.float64)
    h = torch.tensor([0.3, 0.2, 0.1], dtype=torch.float64)
    R = torch.from_numpy(rotation(np.array([0.2, -0.1, 0.3])))
    f = lambda a, b: segment_box_distance(a, b, c, h, R)  # noqa: E731
    assert torch.autograd.gradcheck(f, (p0.requires_grad_(), p1.requires_grad_()))


def test_gradients_finite_at_special_points() -> None:
    c = torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64)
    # a segment through the sphere centre, a zero-length segment at the centre
    p0 = torch.tensor([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]], dtype=torch.float64, requires_grad=True)
    p1 = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]], dtype=torch.float64, requires_grad=True)
    segment_sphere_distance(p0, p1, c, torch.tensor(0.1)).sum().backward()
    assert torch.isfinite(p0.grad).all() and torch.isfinite(p1.grad).all()  # type: ignore[arg-type]
    # on a box face, at a corner, inside, and a zero-length segment
    h = torch.tensor([0.5, 0.5, 0.5], dtype=torch.float64)
    a = torch.tensor(
        [[0.5, 0.0, 0.0], [0.5, 0.5, 0.5], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]],
        dtype=torch.float64,
        requires_grad=True,
    )
    b = torch.tensor(
        [[0.5, 0.2, 0.0], [0.9, 0.9, 0.9], [0.1, 0.0, 0.0], [1.0, 1.0, 1.0]],
        dtype=torch.float64,
        requires_grad=True,
    )
    segment_box_distance(a, b, torch.zeros(3, dtype=torch.float64), h).sum().backward()
    assert torch.isfinite(a.grad).all() and torch.isfinite(b.grad).all()  # type: ignore[arg-type]
    # parallel, coincident and point segments
    s0 = torch.tensor(
        [[0.0, 0, 0], [0.0, 0, 0], [0.0, 0, 0]], dtype=torch.float64, requires_grad=True
    )
    s1 = torch.tensor(
        [[1.0, 0, 0], [1.0, 0, 0], [0.0, 0, 0]], dtype=torch.float64, requires_grad=True
    )
    t0 = torch.tensor([[0.0, 1, 0], [0.0, 0, 0], [0.0, 0, 0]], dtype=torch.float64)
    t1 = torch.tensor([[1.0, 1, 0], [1.0, 0, 0], [0.0, 0, 0]], dtype=torch.float64)
    segment_segment_distance(s0, s1, t0, t1).sum().backward()
    assert torch.isfinite(s0.grad).all() and torch.isfinite(s1.grad).all()  # type: ignore[arg-type]


def test_distance_differentiable_in_q_and_obstacles() -> None:
    robot = seed_puma()
    q = torch.tensor([0.3, -0.4, 0.5, 0.2, 0.6, -0.1], dtype=torch.float64, requires_grad=True)
    center = torch.tensor([0.35, 0.05, 0.15], dtype=torch.float64, requires_grad=True)
    obs = [
        Sphere(center, 0.2),
        Box([0.3, -0.3, 0.2], [0.1, 0.1, 0.1]),
        HalfSpace([0, 0, 1.0], -0.4),
    ]
    d = distance(robot, q, obs)
    loss = torch.nn.functional.softplus(0.05 - d, beta=50).sum()  # a penalty as gradient IK uses
    gq, gc = torch.autograd.grad(loss, (q, center))
    assert torch.isfinite(gq).all() and torch.isfinite(gc).all() and gq.abs().sum() > 0
    # d distance / dq by central differences
    eps = 1e-6
    J = torch.autograd.functional.jacobian(lambda x: distance(robot, x, obs), q.detach())
    for i in range(6):
        e = torch.zeros(6, dtype=torch.float64)
        e[i] = eps
        fd = (distance(robot, q.detach() + e, obs) - distance(robot, q.detach() - e, obs)) / (
            2 * eps
        )
        assert torch.allclose(J[..., i], fd, atol=1e-6)


# ------------------------------------------------------------------------ robot model
def test_capsules_span_frame_origins() -> None:
    robot = seed_puma()
    q = torch.tensor([0.1, 0.2, -0.3, 0.4, 0.5, 0.6], dtype=torch.float64)
    p0, p1, r = link_capsules(robot, q)
    o = robot.fk_all(q)[:, :3, 3]
    assert torch.allclose(p0, o[:-1]) and torch.allclose(p1, o[1:])
    assert torch.allclose(r, torch.full((6,), 0.05, dtype=torch.float64))
    tool = torch.eye(4, dtype=torch.float64)
    tool[2, 3] = 0.1
    rt = dhkin.DHRobot(list(robot.links), tool=tool)
    p0, p1, r = link_capsules(rt, q, tool_radius=0.02)
    assert p0.shape == (7, 3) and float(r[-1]) == pytest.approx(0.02)
    assert torch.allclose(p1[-1], rt.fk(q)[:3, 3])
    with pytest.raises(InputValueError, match="tool_radius"):
        link_capsules(robot, q, tool_radius=0.02)


def test_distance_columns_follow_obstacle_order() -> None:
    robot = planar2r()
    q = torch.tensor([0.3, 0.4], dtype=torch.float64)
    obs = [
        HalfSpace([0, 1.0, 0], -0.5),
        Sphere([1.0, 0.0, 0.0], 0.1),
        Box([0.0, 1.0, 0.0], [0.1] * 3),
    ]
    d = distance(robot, q, obs)
    for j, ob in enumerate(obs):
        assert torch.allclose(d[:, j], distance(robot, q, [ob])[:, 0])
    # against dense sampling of the two links
    p0, p1, r = (x.numpy() for x in link_capsules(robot, q))
    pts = samples(p0, p1)
    ref = (np.linalg.norm(pts - np.array([1.0, 0.0, 0.0]), axis=-1) - 0.1).min(axis=0) - r
    assert np.allclose(d[:, 1].numpy(), ref, atol=1e-3)


def test_in_collision_and_margin() -> None:
    robot = planar2r()
    box = Box.from_bounds([0.35, -0.15, -0.15], [0.65, 0.15, 0.15])
    q = torch.tensor([[0.0, 0.0], [PI / 2, 0.0], [0.0, PI / 2]], dtype=torch.float64)
    assert in_collision(robot, q, [box]).tolist() == [True, False, True]
    d = float(distance(robot, q[1], [box]).min())
    assert not bool(in_collision(robot, q[1], [box], margin=d - 1e-6))
    assert bool(in_collision(robot, q[1], [box], margin=d + 1e-6))


def test_self_collision_pairs_and_distance() -> None:
    assert self_collision_pairs(seed_puma()) == [
        (0, 2), (0, 3), (0, 4), (0, 5), (1, 4), (1, 5), (2, 4), (2, 5)
    ]  # fmt: skip
    arm3 = dhkin.DHRobot([dhkin.Revolute(a=0.5, radius=0.02) for _ in range(3)])
    assert self_collision_pairs(arm3) == [(0, 2)]
    # folded: link 3 lies back along link 1 at 60 degrees per fold... an explicit case
    q = torch.tensor([0.0, 2 * PI / 3, 2 * PI / 3], dtype=torch.float64)  # equilateral triangle
    ds = self_distance(arm3, q)
    assert ds.shape == (1,) and float(ds[0]) == pytest.approx(-0.04, abs=1e-9)  # links touch
    q = torch.tensor([0.0, PI / 2, PI / 2], dtype=torch.float64)  # a square: link 3 is 0.5 away
    assert float(self_distance(arm3, q)[0]) == pytest.approx(0.5 - 0.04, abs=1e-9)
    assert bool(in_collision(arm3, torch.tensor([0.0, 2.2, 2.2]), [], self_collision=True))


def brute_self_distance(
    robot: dhkin.DHRobot, q: torch.Tensor, pairs: list[tuple[int, int]], k: int = 41
) -> np.ndarray:
    """(S, P) self distances from k points per link segment (NumPy; >= the exact value and
    within about half a point spacing of it)."""
    o = robot.fk_all(q.reshape(-1, robot.n))[..., :3, 3].numpy()  # (S, n + 1, 3)
    t = np.linspace(0.0, 1.0, k)[:, None]
    pts = o[:, :-1, None] + t * (o[:, 1:, None] - o[:, :-1, None])  # (S, n, k, 3)
    r = robot.radius.numpy()
    cols = []
    for i, j in pairs:
        gap = np.linalg.norm(pts[:, i, :, None] - pts[:, j, None, :], axis=-1)
        cols.append(gap.min(axis=(-1, -2)) - r[i] - r[j])
    return np.stack(cols, axis=-1)


def chain3(middle: float, radius: float = 0.03) -> dhkin.DHRobot:
    """A planar 3R arm whose middle link has length ``middle``."""
    return dhkin.DHRobot(
        [dhkin.Revolute(a=a, qlim=(-PI, PI), radius=radius) for a in (0.5, middle, 0.5)]
    )


def test_adjacency_rule_short_links_and_margin() -> None:
    # capsules 1 and 3 are adjacent exactly when the middle link is no longer than r1 + r3
    assert self_collision_pairs(chain3(0.059)) == []
    assert self_collision_pairs(chain3(0.061)) == [(0, 2)]
    assert self_collision_pairs(chain3(0.061), margin=0.002) == []  # the margin widens both
    # a short middle link: folding link 3 back is the joint itself, not a collision
    folded = torch.tensor([0.0, PI / 2, PI / 2])
    assert not bool(in_collision(chain3(0.05), folded, [], self_collision=True))
    # a long one: link 3 folded back onto link 1 collides
    assert bool(in_collision(chain3(0.2), torch.tensor([0.0, 2.9, 0.2]), [], self_collision=True))
    # a prismatic link counts at its shortest extension (a quill sliding through the link)
    quill = dhkin.DHRobot(
        [
            dhkin.Revolute(a=0.3, qlim=(-1.0, 1.0), radius=0.05),
            dhkin.Prismatic(qlim=(0.0, 0.2), radius=0.02),
            dhkin.Revolute(d=0.1, qlim=(-1.0, 1.0), radius=0.02),
        ]
    )
    assert self_collision_pairs(quill) == []
    assert self_collision_pairs(quill, qlim=[(-1.0, 1.0), (0.1, 0.2), (-1.0, 1.0)]) == [(0, 2)]
    assert self_collision_pairs(dhkin.load_robot("scara")) == [(0, 2), (0, 3)]
    # the tool capsule takes part with its own radius
    tool = torch.eye(4, dtype=torch.float64)
    tool[0, 3] = 0.3
    arm = dhkin.DHRobot([dhkin.Revolute(a=a, radius=0.03) for a in (0.5, 0.05)], tool=tool)
    assert self_collision_pairs(arm, tool_radius=0.03) == []  # 0.05 <= 0.03 + 0.03
    assert self_collision_pairs(arm, tool_radius=0.01) == [(0, 2)]  # 0.05 > 0.03 + 0.01
    # UR5 wrists 1 and 3 are always 0.09465 m apart (radii 0.045 + 0.045): with a margin they
    # would always collide, so the margin makes them adjacent and every margin leaves qr free
    ur5 = dhkin.load_robot("ur5")
    assert (3, 5) in self_collision_pairs(ur5)
    assert (3, 5) not in self_collision_pairs(ur5, margin=0.005)
    for margin in (0.0, 0.004, 0.005, 0.02):
        assert not bool(in_collision(ur5, ur5.config("qr"), [], margin=margin, self_collision=True))


PANDA_PAIRS = [
    (0, 3), (0, 4), (0, 5), (0, 6), (1, 3), (1, 4), (1, 5), (1, 6), (2, 5), (2, 6), (3, 5), (3, 6)
]  # fmt: skip
"""By hand: link lengths 0.333, 0, 0.316, 0.0825, 0.3928, 0, 0.1385 m; radii 0.08 .. 0.05 m. The
elbow offset (0.0825 m, capsule 3) joins capsules 2 and 4 (0.07 + 0.06 m)."""


def test_panda_is_free_in_nominal_and_most_random_configurations() -> None:
    panda = dhkin.load_robot("panda")
    assert self_collision_pairs(panda) == PANDA_PAIRS
    for name in panda.configs:  # qz (joint 4 outside its limits) and qr
        q = panda.config(name)
        assert not bool(in_collision(panda, q, [], self_collision=True)), name
        assert float(self_distance(panda, q).min()) > 0.1
        assert brute_self_distance(panda, q, PANDA_PAIRS).min() > 0.1
    lim = panda.qlim
    u = torch.rand(1000, 7, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    q = lim[:, 0] + u * (lim[:, 1] - lim[:, 0])
    hit = in_collision(panda, q, [], self_collision=True)
    assert float(hit.double().mean()) <= 0.1  # measured: 2.1 % of these collide
    with_hand = in_collision(panda, q, [], self_collision=True, tool_radius=0.04)
    assert float(with_hand.double().mean()) <= 0.1  # 5.8 %: a hand capsule folds back more often
    ref = brute_self_distance(panda, q[:400], PANDA_PAIRS)  # independent of the kernels
    assert float((ref.min(axis=-1) > 0).mean()) >= 0.9
    ds = self_distance(panda, q[:400]).numpy()
    assert (ref >= ds - 1e-9).all() and (ref <= ds + 0.01).all()
    sure = np.abs(ref.min(axis=-1)) > 0.01
    assert np.array_equal(hit[:400].numpy()[sure], (ref.min(axis=-1) <= 0)[sure])


def test_folded_links_still_collide() -> None:
    panda = dhkin.load_robot("panda")
    # leaning forward (q2 = 1.7) with the elbow folded (q4 = -3.0): the forearm comes back into
    # the base column
    folded = torch.tensor([0.0, 1.7, 0.0, -3.0, 0.0, 0.5, 0.0], dtype=torch.float64)
    assert bool(panda.within_limits(folded))
    assert bool(in_collision(panda, folded, [], self_collision=True))
    ref = brute_self_distance(panda, folded, PANDA_PAIRS)[0]
    assert ref[PANDA_PAIRS.index((0, 4))] < -0.1  # links 1 and 5 overlap by over 10 cm
    assert float(self_distance(panda, folded).min()) == pytest.approx(ref.min(), abs=0.01)
    # the same elbow fold, upright and with the wrist bent away as in qr: free
    upright = torch.tensor([0.0, 0.0, 0.0, -3.0, 0.0, 2.5, 0.0], dtype=torch.float64)
    assert not bool(in_collision(panda, upright, [], self_collision=True))
    # the UR5 with its elbow folded shut, and the planar 3R folded onto itself
    ur5 = dhkin.load_robot("ur5")
    q = torch.tensor([0.0, -1.0, 3.0, 0.0, 1.0, 0.0], dtype=torch.float64)
    assert bool(in_collision(ur5, q, [], self_collision=True))
    assert brute_self_distance(ur5, q, self_collision_pairs(ur5)).min() < 0
    arm = dhkin.load_robot("planar3r")
    q = torch.tensor([0.0, 2.6, 2.6], dtype=torch.float64)
    assert bool(in_collision(arm, q, [], self_collision=True))
    assert brute_self_distance(arm, q, [(0, 2)]).min() < 0


@pytest.mark.parametrize("name", dhkin.list_robots())
def test_builtin_nominal_configurations_are_free(name: str) -> None:
    robot = dhkin.load_robot(name)
    pairs = self_collision_pairs(robot)
    for key in robot.configs:
        q = robot.config(key)
        if not bool(robot.within_limits(q)):
            continue  # stanford qz retracts the prismatic joint below its limit, into the wrist
        assert not bool(in_collision(robot, q, [], self_collision=True)), key
        if pairs:
            assert brute_self_distance(robot, q, pairs).min() > 0, key


def test_self_collision_pairs_argument() -> None:
    panda = dhkin.load_robot("panda")
    folded = torch.tensor([0.0, 1.7, 0.0, -3.0, 0.0, 0.5, 0.0], dtype=torch.float64)
    q = torch.stack((folded, panda.config("qr")))
    assert in_collision(panda, q, [], self_collision_pairs=[(0, 4)]).tolist() == [True, False]
    assert in_collision(panda, q, [], self_collision_pairs=[(1, 3)]).tolist() == [False, False]
    assert in_collision(panda, q, [], self_collision=True, self_collision_pairs=[]).tolist() == [
        False,
        False,
    ]
    # the pair the default rule skips is still available explicitly: the elbow always touches
    assert in_collision(panda, q, [], self_collision_pairs=[(4, 2)]).tolist() == [True, True]
    assert torch.equal(
        self_distance(panda, q, pairs=[(0, 4)])[..., 0], self_distance(panda, q)[..., 1]
    )
    model = CollisionModel(panda, [], self_collision_pairs=torch.tensor([[0, 4]]))
    assert model.pairs == [(0, 4)] and model.valid(q).tolist() == [False, True]
    for bad in ([(0, 0)], [(0, 7)], [(0, 1, 2)], [(0.0, 1)], "ab", 3):
        with pytest.raises(InputValueError, match="self_collision_pairs"):
            in_collision(panda, q, [], self_collision_pairs=bad)  # type: ignore[arg-type]
        with pytest.raises(InputValueError, match="pairs"):
            self_distance(panda, q, pairs=bad)  # type: ignore[arg-type]
    # with the tool capsule, index n is the tool
    assert in_collision(panda, q, [], self_collision_pairs=[(0, 7)], tool_radius=0.05).shape == (2,)


def test_closest_names_the_pair_and_its_distance() -> None:
    panda = dhkin.load_robot("panda")
    folded = torch.tensor([0.0, 1.7, 0.0, -3.0, 0.0, 0.5, 0.0], dtype=torch.float64)
    floor = HalfSpace([0.0, 0.0, 1.0], -0.2)
    model = CollisionModel(panda, [Sphere([5.0, 0.0, 0.0], 0.1), floor], self_collision=True)
    d, what = model.closest(folded)
    assert what == "self-collision of links 1 and 5"
    assert d == pytest.approx(float(self_distance(panda, folded).min()), abs=1e-12)
    assert model.clearance(folded).item() == pytest.approx(d / 2, abs=1e-12)  # halved inside
    low = torch.tensor([0.0, 1.7, 0.0, -0.5, 0.0, 1.0, 0.0], dtype=torch.float64)
    d, what = model.closest(low)
    assert what == "link 7 and obstacle 1"
    assert d == pytest.approx(float(distance(panda, low, [floor]).min()), abs=1e-12)


def test_collision_model_agrees_with_distance() -> None:
    robot = seed_puma()
    obs = [
        Sphere([0.35, 0.0, 0.15], 0.2),
        Box(
            [0.2, -0.4, 0.2],
            [0.15, 0.1, 0.2],
            rotation=torch.from_numpy(rotation(np.array([0.3, 0.2, 0.1]))),
        ),
        HalfSpace([0, 0, 1.0], -0.4),
    ]
    q = (
        torch.rand(500, 6, generator=torch.Generator().manual_seed(3), dtype=torch.float64) * 2 - 1
    ) * 2.5
    model = CollisionModel(robot, obs, margin=0.01, self_collision=True)
    assert model.pairs == self_collision_pairs(robot, margin=0.01) == self_collision_pairs(robot)
    d = distance(robot, q, obs).flatten(-2).amin(dim=-1) - 0.01
    ds = (self_distance(robot, q, pairs=model.pairs) - 0.01).amin(dim=-1) / 2
    ref = torch.minimum(d, ds)
    for eb in (math.inf, 0.05):
        c = model.clearance(q, exact_below=eb)
        assert torch.equal(c > 0, ref > 0)
        pos = ref > 0
        near = pos & (ref < 0.05)
        assert torch.allclose(c[near], ref[near], atol=1e-12)
        assert (c[pos] <= ref[pos] + 1e-12).all()  # a lower bound elsewhere


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_motion_bound_bounds_capsule_motion(seed: int) -> None:
    rng = np.random.default_rng(seed)
    robot = seed_puma()
    model = CollisionModel(robot, [])
    q0 = rng.uniform(-3, 3, size=6)
    dq = rng.normal(size=6) * rng.uniform(0.01, 1.0)
    t = np.linspace(0.0, 1.0, 65)[:, None]
    p0, p1, _ = link_capsules(robot, torch.from_numpy(q0 + t * dq))
    s = torch.linspace(0, 1, 11, dtype=torch.float64)[:, None, None]
    pts = (p0[:, None] + s * (p1 - p0)[:, None]).numpy()  # (65, 11, 6, 3)
    moved = np.linalg.norm(np.diff(pts, axis=0), axis=-1).sum(axis=0).max()  # path length
    assert moved <= float(model.motion_bound(dq)) + 1e-9
