"""Tests of dhkin.transform: homogeneous transforms and the rigid-body motion of a point."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from random_poses import random_transform

from dhkin.errors import InputDTypeError, InputShapeError, InputValueError
from dhkin.rotation import rotx, roty, rotz
from dhkin.transform import (
    PointAcceleration,
    compose,
    from_homogeneous,
    is_transform,
    make_transform,
    point_acceleration,
    point_velocity,
    rotation_transform,
    to_homogeneous,
    transform_directions,
    transform_inverse,
    transform_points,
    transform_rotation,
    transform_translation,
    translation,
    trotx,
    troty,
    trotz,
)

F64 = torch.float64
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
BATCH = pytest.mark.parametrize("shape", SHAPES, ids=str)
DTYPE = pytest.mark.parametrize("dtype", DTYPES, ids=str)
PROP = settings(max_examples=30, deadline=None)
SEEDS = st.integers(min_value=0, max_value=2**31 - 1)


def tol(dtype: torch.dtype) -> float:
    return 1e-5 if dtype == torch.float32 else 1e-12


def homogeneous_apply(T: torch.Tensor, x: torch.Tensor, w: float) -> torch.Tensor:
    h = torch.cat((x, torch.full_like(x[..., :1], w)), dim=-1)
    return (T @ h.unsqueeze(-1)).squeeze(-1)[..., :3]


# --------------------------------------------------------------------------------------------
# reference values from the course's worked examples
# --------------------------------------------------------------------------------------------


def test_translation_of_a_point() -> None:
    # point (4, 3, 2) translated by (5, 0, -3) is (9, 3, -1)
    T = translation(torch.tensor([5.0, 0.0, -3.0], dtype=F64))
    p = torch.tensor([4.0, 3.0, 2.0], dtype=F64)
    torch.testing.assert_close(transform_points(T, p), torch.tensor([9.0, 3.0, -1.0], dtype=F64))
    torch.testing.assert_close(
        T @ to_homogeneous(p), torch.tensor([9.0, 3.0, -1.0, 1.0], dtype=F64)
    )


def test_h12_applied_to_a_point() -> None:
    # H12 p = R p + d = (-3, 1, 4) + (2, 6, 5) = (-1, 7, 9)
    H12 = torch.tensor(
        [[0.0, -1.0, 0.0, 2.0], [1.0, 0.0, 0.0, 6.0], [0.0, 0.0, 1.0, 5.0], [0.0, 0.0, 0.0, 1.0]],
        dtype=F64,
    )
    p = torch.tensor([1.0, 3.0, 4.0], dtype=F64)
    expected = torch.tensor([-1.0, 7.0, 9.0], dtype=F64)
    torch.testing.assert_close(transform_points(H12, p), expected)
    torch.testing.assert_close(from_homogeneous(H12 @ to_homogeneous(p)), expected)
    # H12 is a rotation of +90 deg about z followed by the translation (2, 6, 5)
    built = make_transform(
        rotz(torch.tensor(math.pi / 2, dtype=F64)), torch.tensor([2.0, 6.0, 5.0], dtype=F64)
    )
    torch.testing.assert_close(built, H12)
    torch.testing.assert_close(transform_points(transform_inverse(H12), expected), p)


# --------------------------------------------------------------------------------------------
# construction, accessors, inverse, composition
# --------------------------------------------------------------------------------------------


def test_make_transform_blocks_and_broadcasting() -> None:
    R = rotx(torch.tensor(0.3, dtype=F64))
    p = torch.arange(15, dtype=F64).reshape(5, 3)
    T = make_transform(R, p)
    assert T.shape == (5, 4, 4)
    torch.testing.assert_close(transform_rotation(T), R.expand(5, 3, 3))
    torch.testing.assert_close(transform_translation(T), p)
    torch.testing.assert_close(
        T[..., 3, :], torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=F64).expand(5, 4)
    )
    assert make_transform(torch.eye(3).expand(2, 1, 3, 3), torch.zeros(4, 3)).shape == (2, 4, 4, 4)
    # a list p follows R's dtype
    assert make_transform(R, [1.0, 2.0, 3.0]).dtype == F64  # type: ignore[arg-type]


def test_pure_transforms() -> None:
    theta = torch.tensor([0.2, -1.3], dtype=F64)
    zero = torch.zeros(2, 3, dtype=F64)
    for tfn, rfn in ((trotx, rotx), (troty, roty), (trotz, rotz)):
        torch.testing.assert_close(tfn(theta), make_transform(rfn(theta), zero))
    R = rotz(theta)
    torch.testing.assert_close(rotation_transform(R), make_transform(R, zero))
    p = torch.tensor([1.0, -2.0, 0.5], dtype=F64)
    torch.testing.assert_close(compose(translation(p), rotation_transform(R)), make_transform(R, p))
    assert trotz(0.5).shape == (4, 4)


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_se3_properties(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    g = torch.Generator().manual_seed(seed)
    A = random_transform(g, shape, dtype=dtype, angle=3.0)
    B = random_transform(g, shape, dtype=dtype, angle=3.0)
    C = random_transform(g, shape, dtype=dtype, angle=3.0)
    eye = torch.eye(4, dtype=dtype).expand(*shape, 4, 4)
    atol = 10 * tol(dtype)
    Ai = transform_inverse(A)
    assert Ai.shape == (*shape, 4, 4)
    assert Ai.dtype == dtype
    torch.testing.assert_close(A @ Ai, eye, atol=atol, rtol=0)
    torch.testing.assert_close(Ai @ A, eye, atol=atol, rtol=0)
    torch.testing.assert_close(Ai, torch.linalg.inv(A.to(F64)).to(dtype), atol=atol, rtol=0)
    ABC = compose(A, B, C)
    torch.testing.assert_close(ABC, A @ B @ C)
    torch.testing.assert_close(
        compose(compose(A, B), C), compose(A, compose(B, C)), atol=atol, rtol=0
    )
    torch.testing.assert_close(
        transform_inverse(ABC),
        compose(transform_inverse(C), transform_inverse(B), Ai),
        atol=atol,
        rtol=0,
    )
    for T in (Ai, ABC, transform_inverse(ABC)):
        assert bool(is_transform(T, atol=atol).all())
    # points and directions agree with the homogeneous product, w = 1 and w = 0
    x = torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    torch.testing.assert_close(
        transform_points(A, x), homogeneous_apply(A, x, 1.0), atol=atol, rtol=0
    )
    torch.testing.assert_close(
        transform_directions(A, x), homogeneous_apply(A, x, 0.0), atol=atol, rtol=0
    )
    torch.testing.assert_close(transform_points(Ai, transform_points(A, x)), x, atol=atol, rtol=0)
    # directions ignore translation and keep their length
    torch.testing.assert_close(
        transform_directions(A, x).norm(dim=-1), x.norm(dim=-1), atol=atol, rtol=atol
    )


def test_compose_single_and_broadcast() -> None:
    g = torch.Generator().manual_seed(0)
    A = random_transform(g, (), dtype=F64, angle=3.0)
    torch.testing.assert_close(compose(A), A)
    B = random_transform(g, (5,), dtype=F64, angle=3.0)
    assert compose(A, B).shape == (5, 4, 4)
    with pytest.raises(InputValueError, match="Ts"):
        compose()
    with pytest.raises(InputShapeError, match=r"Ts\[1\]"):
        compose(A, torch.eye(3, dtype=F64))


def test_transform_many_points_by_one_transform() -> None:
    g = torch.Generator().manual_seed(1)
    T = random_transform(g, (), dtype=F64, angle=3.0)
    pts = torch.randn(7, 3, generator=g, dtype=F64)
    out = transform_points(T, pts)
    assert out.shape == (7, 3)
    for i in range(7):
        torch.testing.assert_close(out[i], transform_points(T, pts[i]))


def test_is_transform_negatives() -> None:
    T = trotx(torch.tensor(0.4, dtype=F64))
    assert bool(is_transform(T))
    bad_row = T.clone()
    bad_row[3, 0] = 0.1
    assert not bool(is_transform(bad_row))
    reflect = T.clone()
    reflect[:3, :3] *= -1
    assert not bool(is_transform(reflect))
    assert not bool(is_transform(torch.full((4, 4), float("nan"), dtype=F64)))


# --------------------------------------------------------------------------------------------
# homogeneous coordinates
# --------------------------------------------------------------------------------------------


def test_homogeneous_round_trip_and_scale() -> None:
    p = torch.tensor([[1.0, 2.0, 3.0], [-4.0, 0.5, 0.0]], dtype=F64)
    h = to_homogeneous(p)
    torch.testing.assert_close(h[..., 3], torch.ones(2, dtype=F64))
    torch.testing.assert_close(from_homogeneous(h), p)
    torch.testing.assert_close(to_homogeneous(p, 0.0)[..., 3], torch.zeros(2, dtype=F64))
    # a scale w != 1 is brought back to Cartesian coordinates
    torch.testing.assert_close(
        from_homogeneous(torch.tensor([2.0, 4.0, 6.0, 2.0], dtype=F64)),
        torch.tensor([1.0, 2.0, 3.0], dtype=F64),
    )
    torch.testing.assert_close(
        from_homogeneous(torch.tensor([1.0, 1.0, -1.0, -0.5], dtype=F64)),
        torch.tensor([-2.0, -2.0, 2.0], dtype=F64),
    )


def test_from_homogeneous_rejects_directions() -> None:
    h = torch.tensor([[1.0, 2.0, 3.0, 1.0], [1.0, 0.0, 0.0, 0.0]], dtype=F64)
    with pytest.raises(InputValueError, match=r"^h:.*w"):
        from_homogeneous(h)
    with pytest.raises(InputValueError, match=r"^h:"):
        from_homogeneous(torch.tensor([1.0, 0.0, 0.0, 1e-3]), atol=1e-2)
    out = from_homogeneous(h, check=False)
    assert bool(torch.isinf(out[1, 0]))


# --------------------------------------------------------------------------------------------
# rigid-body motion of a point
# --------------------------------------------------------------------------------------------


def test_turntable_velocity_and_centripetal_acceleration() -> None:
    # turntable about z at w = 2 rad/s, point at r = (0.5, 0.3, 0) m:
    # v = w x r = (-2 * 0.3, 2 * 0.5, 0) = (-0.6, 1.0, 0) m/s,
    # centripetal = -w^2 r = (-2.0, -1.2, 0) m/s^2, nothing else.
    omega = torch.tensor([0.0, 0.0, 2.0], dtype=F64)
    r = torch.tensor([0.5, 0.3, 0.0], dtype=F64)
    torch.testing.assert_close(point_velocity(omega, r), torch.tensor([-0.6, 1.0, 0.0], dtype=F64))
    acc = point_acceleration(omega, torch.zeros(3, dtype=F64), r)
    assert isinstance(acc, PointAcceleration)
    torch.testing.assert_close(acc.centripetal, -4.0 * r)
    torch.testing.assert_close(acc.total, torch.tensor([-2.0, -1.2, 0.0], dtype=F64))
    for term in (acc.origin, acc.tangential, acc.coriolis, acc.relative):
        torch.testing.assert_close(term, torch.zeros(3, dtype=F64))


def test_bug_walking_radially_on_a_turntable() -> None:
    # turntable about z at w = 3 rad/s, spinning up at alpha = 0.5 rad/s^2;
    # a bug at r = (0.4, 0, 0) m walks outwards at v_rel = (0.1, 0, 0) m/s, speeding up at
    # a_rel = (0.02, 0, 0) m/s^2. By hand:
    #   velocity    = v_rel + w x r      = (0.1, 0, 0) + (0, 3 * 0.4, 0) = (0.1, 1.2, 0)
    #   tangential  = alpha x r          = (0, 0.5 * 0.4, 0)             = (0, 0.2, 0)
    #   centripetal = w x (w x r)        = -9 * (0.4, 0, 0)              = (-3.6, 0, 0)
    #   coriolis    = 2 w x v_rel        = 2 * (0, 3 * 0.1, 0)           = (0, 0.6, 0)
    #   total       = (0.02 - 3.6, 0.2 + 0.6, 0)                         = (-3.58, 0.8, 0)
    omega = torch.tensor([0.0, 0.0, 3.0], dtype=F64)
    alpha = torch.tensor([0.0, 0.0, 0.5], dtype=F64)
    r = torch.tensor([0.4, 0.0, 0.0], dtype=F64)
    v_rel = torch.tensor([0.1, 0.0, 0.0], dtype=F64)
    a_rel = torch.tensor([0.02, 0.0, 0.0], dtype=F64)
    torch.testing.assert_close(
        point_velocity(omega, r, v_rel=v_rel), torch.tensor([0.1, 1.2, 0.0], dtype=F64)
    )
    acc = point_acceleration(omega, alpha, r, v_rel=v_rel, a_rel=a_rel)
    torch.testing.assert_close(acc.tangential, torch.tensor([0.0, 0.2, 0.0], dtype=F64))
    torch.testing.assert_close(acc.centripetal, torch.tensor([-3.6, 0.0, 0.0], dtype=F64))
    torch.testing.assert_close(acc.coriolis, torch.tensor([0.0, 0.6, 0.0], dtype=F64))
    torch.testing.assert_close(acc.relative, a_rel)
    torch.testing.assert_close(acc.total, torch.tensor([-3.58, 0.8, 0.0], dtype=F64))


def _moving_frame(t: torch.Tensor) -> dict[str, torch.Tensor]:
    """A frame R(t) = Rz(a(t)) Rx(b(t)) with origin o(t), and a point moving in it, r_rel(t).

    Returns the position p = o + R r_rel and the analytic omega, alpha, o', o'', r, v_rel, a_rel.
    """
    a, da, dda = 0.7 * t + 0.2 * t**2, 0.7 + 0.4 * t, 0.4 + 0.0 * t
    b, db, ddb = -0.4 * t + 0.3 * t**3, -0.4 + 0.9 * t**2, 1.8 * t
    Rz, Rx = rotz(a), rotx(b)
    R = Rz @ Rx
    ez = torch.tensor([0.0, 0.0, 1.0], dtype=F64)
    ex_a = Rz[..., :, 0]  # the rotated x axis, about which b turns
    omega = da * ez + db * ex_a
    dex_a = torch.linalg.cross(da * ez, ex_a)
    alpha = dda * ez + ddb * ex_a + db * dex_a
    o = torch.stack((torch.sin(t), 0.5 * t**2, 0.1 * t))
    do = torch.stack((torch.cos(t), t, 0.1 + 0.0 * t))
    ddo = torch.stack((-torch.sin(t), 1.0 + 0.0 * t, 0.0 * t))
    rr = torch.stack((0.3 + 0.1 * t, -0.2 * t**2, 0.5 + 0.0 * t))
    drr = torch.stack((0.1 + 0.0 * t, -0.4 * t, 0.0 * t))
    ddrr = torch.stack((0.0 * t, -0.4 + 0.0 * t, 0.0 * t))
    return {
        "p": o + R @ rr,
        "R": R,
        "omega": omega,
        "alpha": alpha,
        "v_o": do,
        "a_o": ddo,
        "r": R @ rr,
        "v_rel": R @ drr,
        "a_rel": R @ ddrr,
    }


@pytest.mark.parametrize("t0", [0.0, 0.8, -1.3])
def test_transport_theorem_against_finite_differences(t0: float) -> None:
    h = 1e-4
    t = torch.tensor(t0, dtype=F64)
    s, sp, sm = _moving_frame(t), _moving_frame(t + h), _moving_frame(t - h)
    # the analytic omega is the one of the trajectory: skew(omega) = R' R^T
    dR = (sp["R"] - sm["R"]) / (2 * h)
    W = dR @ s["R"].T
    torch.testing.assert_close(
        torch.stack((W[2, 1], W[0, 2], W[1, 0])), s["omega"], atol=1e-7, rtol=0
    )
    v_fd = (sp["p"] - sm["p"]) / (2 * h)
    a_fd = (sp["p"] - 2 * s["p"] + sm["p"]) / h**2
    v = point_velocity(s["omega"], s["r"], v_origin=s["v_o"], v_rel=s["v_rel"])
    torch.testing.assert_close(v, v_fd, atol=1e-7, rtol=0)
    acc = point_acceleration(
        s["omega"], s["alpha"], s["r"], a_origin=s["a_o"], v_rel=s["v_rel"], a_rel=s["a_rel"]
    )
    torch.testing.assert_close(acc.total, a_fd, atol=1e-5, rtol=0)
    terms = acc.origin + acc.tangential + acc.centripetal + acc.coriolis + acc.relative
    torch.testing.assert_close(acc.total, terms)


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_point_motion_shapes_and_identities(
    shape: tuple[int, ...], dtype: torch.dtype, seed: int
) -> None:
    g = torch.Generator().manual_seed(seed)

    def vec() -> torch.Tensor:
        return torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)

    omega, alpha, r = vec(), vec(), vec()
    v = point_velocity(omega, r)
    assert v.shape == (*shape, 3)
    assert v.dtype == dtype
    atol = 10 * tol(dtype)
    # a point fixed in the frame moves perpendicular to omega and to r
    torch.testing.assert_close(
        (v * omega).sum(-1), torch.zeros(shape, dtype=dtype), atol=atol, rtol=0
    )
    torch.testing.assert_close((v * r).sum(-1), torch.zeros(shape, dtype=dtype), atol=atol, rtol=0)
    acc = point_acceleration(omega, alpha, r)
    for term in acc:
        assert term.shape == (*shape, 3)
        assert term.dtype == dtype
    # centripetal = (omega . r) omega - |omega|^2 r
    expected = (omega * r).sum(-1, keepdim=True) * omega - (omega * omega).sum(-1, keepdim=True) * r
    torch.testing.assert_close(acc.centripetal, expected, atol=atol, rtol=atol)


def test_point_motion_broadcasts() -> None:
    omega = torch.tensor([0.0, 0.0, 1.0], dtype=F64)
    r = torch.randn(4, 1, 3, dtype=F64)
    v_rel = torch.randn(5, 3, dtype=F64)
    assert point_velocity(omega, r, v_rel=v_rel).shape == (4, 5, 3)
    acc = point_acceleration(omega, torch.zeros(3, dtype=F64), r, v_rel=v_rel)
    assert all(term.shape == (4, 5, 3) for term in acc)


def test_gradchecks() -> None:
    g = torch.Generator().manual_seed(3)
    T = random_transform(g, (2,), dtype=F64, angle=3.0).requires_grad_(True)
    x = torch.randn(2, 3, generator=g, dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(transform_inverse, (T,))
    assert torch.autograd.gradcheck(transform_points, (T, x))
    assert torch.autograd.gradcheck(
        lambda a, b: compose(a, b), (T, T.detach().flip(0).requires_grad_(True))
    )
    w, al, r, vr = (torch.randn(3, generator=g, dtype=F64, requires_grad=True) for _ in range(4))
    assert torch.autograd.gradcheck(lambda *a: point_acceleration(*a).total, (w, al, r, None, vr))


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda x: make_transform(x, torch.zeros(3)), "R"),
        (lambda x: make_transform(torch.eye(3), x), "p"),
        (lambda x: transform_inverse(x), "T"),
        (lambda x: transform_points(torch.eye(4), x), "p"),
        (lambda x: transform_directions(torch.eye(4), x), "v"),
        (lambda x: from_homogeneous(x), "h"),
        (lambda x: point_velocity(torch.zeros(3), x), "r"),
        (lambda x: point_acceleration(torch.zeros(3), x, torch.zeros(3)), "alpha"),
    ],
)
def test_bad_shapes_name_the_argument(call: Callable[[torch.Tensor], object], name: str) -> None:
    with pytest.raises(InputShapeError, match=rf"^{name}:"):
        call(torch.zeros(2, 5))


def test_bad_dtypes_and_values() -> None:
    with pytest.raises(InputDTypeError, match=r"^p:"):
        translation(torch.tensor([1, 2, 3]))
    with pytest.raises(InputDTypeError, match=r"^p:"):
        transform_points(torch.eye(4, dtype=F64), torch.zeros(3, dtype=torch.float32))
    with pytest.raises(InputDTypeError, match=r"^v_rel:"):
        point_velocity(torch.zeros(3), torch.zeros(3), v_rel=torch.zeros(3, dtype=F64))
    with pytest.raises(InputValueError, match=r"^T:"):
        transform_inverse(torch.full((4, 4), float("nan")))
    out = transform_inverse(torch.full((4, 4), float("nan")), check=False)
    assert bool(torch.isnan(out).any())
