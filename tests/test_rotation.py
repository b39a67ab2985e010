"""Tests of dhkin.rotation: properties, scipy agreement, special points, gradients, errors."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as SciRot

from dhkin.errors import InputDTypeError, InputShapeError, InputValueError
from dhkin.rotation import (
    EULER_SEQUENCES,
    axis_angle_to_matrix,
    direction_cosines,
    euler_to_matrix,
    euler_to_quat_wxyz,
    geodesic_angle,
    is_rotation,
    matrix_to_axis_angle,
    matrix_to_euler,
    matrix_to_quat_wxyz,
    matrix_to_rotvec,
    orthonormalize,
    quat_wxyz_conjugate,
    quat_wxyz_multiply,
    quat_wxyz_to_euler,
    quat_wxyz_to_matrix,
    quat_wxyz_to_rotvec,
    rot2,
    rotation_angle,
    rotvec_to_matrix,
    rotvec_to_quat_wxyz,
    rotx,
    roty,
    rotz,
    skew,
    vee,
)

F64 = torch.float64
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
BATCH = pytest.mark.parametrize("shape", SHAPES, ids=str)
DTYPE = pytest.mark.parametrize("dtype", DTYPES, ids=str)
PROP = settings(max_examples=30, deadline=None)
SEEDS = st.integers(min_value=0, max_value=2**31 - 1)
PROPER = [s for s in EULER_SEQUENCES if s[0].lower() == s[2].lower()]
CARDAN = [s for s in EULER_SEQUENCES if s[0].lower() != s[2].lower()]


def tol(dtype: torch.dtype) -> float:
    return 1e-5 if dtype == torch.float32 else 1e-11


def gen(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def random_rotvec(
    shape: tuple[int, ...], dtype: torch.dtype, g: torch.Generator, max_angle: float = 3.0
) -> torch.Tensor:
    axis = torch.randn(*shape, 3, generator=g, dtype=F64)
    axis = axis / axis.norm(dim=-1, keepdim=True)
    angle = torch.rand(*shape, 1, generator=g, dtype=F64) * max_angle
    return (axis * angle).to(dtype)


def random_rotation(shape: tuple[int, ...], dtype: torch.dtype, g: torch.Generator) -> torch.Tensor:
    return rotvec_to_matrix(random_rotvec(shape, F64, g)).to(dtype)


def random_euler(
    seq: str, shape: tuple[int, ...], g: torch.Generator, margin: float
) -> torch.Tensor:
    """Angles inside the ranges of matrix_to_euler, at least ``margin`` from gimbal lock."""
    u = torch.rand(*shape, 3, generator=g, dtype=F64)
    outer = (2.0 * u - 1.0) * (math.pi - margin)
    if seq in PROPER:
        mid = margin + u[..., 1] * (math.pi - 2.0 * margin)
    else:
        mid = (2.0 * u[..., 1] - 1.0) * (0.5 * math.pi - margin)
    return torch.stack((outer[..., 0], mid, outer[..., 2]), dim=-1)


def angle_diff(a: torch.Tensor | np.ndarray, b: torch.Tensor | np.ndarray) -> float:
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    return float(np.abs((d + np.pi) % (2 * np.pi) - np.pi).max())


def wxyz(q_xyzw: np.ndarray) -> np.ndarray:
    return q_xyzw[..., [3, 0, 1, 2]]


def finite_grad(fn: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    x = x.clone().requires_grad_(True)
    (g,) = torch.autograd.grad(fn(x).sum(), x)
    return g


def lock_mids(seq: str) -> list[float]:
    return [0.0, math.pi] if seq in PROPER else [0.5 * math.pi, -0.5 * math.pi]


def exact_lock_matrix(seq: str, first: float, mid: float) -> torch.Tensor:
    """A rotation exactly at gimbal lock (round-off of cos(pi/2) etc. replaced by exact 0)."""
    R = euler_to_matrix(torch.tensor([first, mid, 0.0], dtype=F64), seq)
    return torch.where(R.abs() < 1e-12, torch.zeros_like(R), R)


# --------------------------------------------------------------------------------------------
# basic rotations, skew, direction cosines
# --------------------------------------------------------------------------------------------


def test_basic_rotations_reference_values() -> None:
    e = torch.eye(3, dtype=F64)
    half = torch.tensor(math.pi / 2, dtype=F64)
    torch.testing.assert_close(rotz(half) @ e[0], e[1])  # x -> y
    torch.testing.assert_close(rotx(half) @ e[1], e[2])  # y -> z
    torch.testing.assert_close(roty(half) @ e[2], e[0])  # z -> x
    c, s = math.cos(0.3), math.sin(0.3)
    expected = torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=F64)
    torch.testing.assert_close(rotz(torch.tensor(0.3, dtype=F64)), expected)


def test_basic_rotations_accept_floats() -> None:
    R = rotx(0.25)
    assert R.shape == (3, 3)
    assert R.dtype == torch.get_default_dtype()
    assert rot2(0.25).shape == (2, 2)


@pytest.mark.parametrize("fn,axis", [(rotx, 0), (roty, 1), (rotz, 2)])
def test_basic_rotations_match_scipy(fn: Callable[..., torch.Tensor], axis: int) -> None:
    theta = torch.linspace(-4.0, 4.0, 17, dtype=F64)
    rv = np.zeros((17, 3))
    rv[:, axis] = theta.numpy()
    np.testing.assert_allclose(fn(theta).numpy(), SciRot.from_rotvec(rv).as_matrix(), atol=1e-14)


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_basic_rotations_properties(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    theta = (torch.rand(shape, generator=gen(seed), dtype=F64) * 8.0 - 4.0).to(dtype)
    for fn in (rotx, roty, rotz):
        R = fn(theta)
        assert R.shape == (*shape, 3, 3)
        assert R.dtype == dtype
        assert bool(is_rotation(R, atol=10 * tol(dtype)).all())
        torch.testing.assert_close(fn(-theta), R.transpose(-1, -2))
    R2 = rot2(theta)
    assert R2.shape == (*shape, 2, 2)
    torch.testing.assert_close(R2, rotz(theta)[..., :2, :2])
    torch.testing.assert_close(rot2(theta) @ rot2(0.5 * theta), rot2(1.5 * theta))


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_skew_and_vee(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    g = gen(seed)
    v = torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    u = torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    S = skew(v)
    assert S.shape == (*shape, 3, 3)
    torch.testing.assert_close(S, -S.transpose(-1, -2))
    torch.testing.assert_close((S @ u.unsqueeze(-1)).squeeze(-1), torch.linalg.cross(v, u))
    torch.testing.assert_close(vee(S), v)
    # vee projects onto the skew part
    sym = torch.randn(*shape, 3, 3, generator=g, dtype=F64).to(dtype)
    torch.testing.assert_close(vee(S + sym + sym.transpose(-1, -2)), v)


def test_direction_cosines_entries_and_meaning() -> None:
    g = gen(3)
    A = random_rotation((4,), F64, g)
    B = random_rotation((4,), F64, g)
    R_ab = direction_cosines(A, B)
    for i in range(3):
        for j in range(3):
            torch.testing.assert_close(R_ab[:, i, j], (A[:, :, i] * B[:, :, j]).sum(-1))
    # a point with coordinates p_b in frame b has coordinates R_ab p_b in frame a
    p_b = torch.randn(4, 3, generator=g, dtype=F64)
    world = (B @ p_b.unsqueeze(-1)).squeeze(-1)
    p_a = (A.transpose(-1, -2) @ world.unsqueeze(-1)).squeeze(-1)
    torch.testing.assert_close((R_ab @ p_b.unsqueeze(-1)).squeeze(-1), p_a)
    assert bool(is_rotation(R_ab).all())


def test_direction_cosines_reference_frame_turned_about_z() -> None:
    a = torch.eye(3, dtype=F64)
    # frame b: x_b = y_a, y_b = -x_a, z_b = z_a  (b is a turned by +90 deg about z)
    b = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=F64)
    torch.testing.assert_close(direction_cosines(a, b), rotz(torch.tensor(math.pi / 2, dtype=F64)))


def test_is_rotation_negatives() -> None:
    R = rotz(torch.tensor(0.4, dtype=F64))
    assert bool(is_rotation(R))
    assert not bool(is_rotation(-R))  # det = -1
    assert not bool(is_rotation(1.01 * R))
    assert not bool(is_rotation(torch.full((3, 3), float("nan"), dtype=F64)))
    assert is_rotation(torch.eye(3).expand(2, 5, 3, 3)).shape == (2, 5)


# --------------------------------------------------------------------------------------------
# orthonormalize
# --------------------------------------------------------------------------------------------


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_orthonormalize_properties(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    g = gen(seed)
    R = random_rotation(shape, F64, g)
    noisy = R + 1e-3 * torch.randn(*shape, 3, 3, generator=g, dtype=F64)
    Q = orthonormalize(noisy.to(dtype))
    assert Q.shape == (*shape, 3, 3)
    assert Q.dtype == dtype
    assert bool(is_rotation(Q, atol=10 * tol(dtype)).all())
    torch.testing.assert_close(Q.to(F64), R, atol=1e-2, rtol=0)
    # optimality of the nearest rotation: Q^T M is symmetric positive definite
    P = Q.to(F64).transpose(-1, -2) @ noisy
    torch.testing.assert_close(P, P.transpose(-1, -2), atol=10 * tol(dtype), rtol=0)
    assert bool((torch.linalg.eigvalsh(0.5 * (P + P.transpose(-1, -2))) > 0).all())
    # a rotation is its own nearest rotation
    torch.testing.assert_close(orthonormalize(R.to(dtype)), R.to(dtype), atol=tol(dtype), rtol=0)


def test_orthonormalize_reflection_gives_proper_rotation() -> None:
    M = -rotx(torch.tensor(0.3, dtype=F64)) + 0.05 * torch.randn(3, 3, generator=gen(1), dtype=F64)
    assert float(torch.linalg.det(M)) < 0
    Q = orthonormalize(M)
    assert bool(is_rotation(Q))
    # no random rotation is nearer
    others = rotvec_to_matrix(random_rotvec((500,), F64, gen(2), max_angle=math.pi))
    assert float((Q - M).norm()) <= float((others - M).norm(dim=(-2, -1)).min())


@pytest.mark.parametrize(
    "M",
    [
        torch.eye(3, dtype=F64),  # repeated singular values: generic SVD backward breaks here
        rotz(torch.tensor(0.7, dtype=F64)),
        torch.eye(3, dtype=F64) + 0.2 * torch.randn(3, 3, generator=gen(5), dtype=F64),
        -torch.eye(3, dtype=F64) + 0.2 * torch.randn(3, 3, generator=gen(6), dtype=F64),
    ],
)
def test_orthonormalize_gradcheck(M: torch.Tensor) -> None:
    assert torch.autograd.gradcheck(orthonormalize, (M.clone().requires_grad_(True),))


# --------------------------------------------------------------------------------------------
# Euler and Cardan angles
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_euler_to_matrix_matches_scipy(seq: str) -> None:
    angles = np.random.default_rng(0).uniform(-4.0, 4.0, size=(100, 3))
    ours = euler_to_matrix(torch.tensor(angles), seq).numpy()
    np.testing.assert_allclose(ours, SciRot.from_euler(seq, angles).as_matrix(), atol=1e-13)
    quat = euler_to_quat_wxyz(torch.tensor(angles), seq).numpy()
    ref = wxyz(SciRot.from_euler(seq, angles).as_quat(canonical=True))
    np.testing.assert_allclose(quat, ref, atol=1e-13)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_matrix_to_euler_matches_scipy(seq: str) -> None:
    R = random_rotation((200,), F64, gen(11))
    ours = matrix_to_euler(R, seq)
    ref = SciRot.from_matrix(R.numpy()).as_euler(seq)
    assert angle_diff(ours.numpy(), ref) < 1e-12
    # the ranges
    assert bool((ours[..., [0, 2]].abs() <= math.pi).all())
    if seq in PROPER:
        assert bool(((ours[..., 1] >= 0) & (ours[..., 1] <= math.pi)).all())
    else:
        assert bool((ours[..., 1].abs() <= 0.5 * math.pi).all())
    torch.testing.assert_close(euler_to_matrix(ours, seq), R)
    torch.testing.assert_close(quat_wxyz_to_euler(matrix_to_quat_wxyz(R), seq), ours)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
@pytest.mark.parametrize("first", [0.3, -2.5])
def test_matrix_to_euler_gimbal_lock(seq: str, first: float) -> None:
    """At gimbal lock the third angle is 0 and the matrix is reproduced, as in scipy."""
    angles = torch.tensor([[first, mid, 0.9] for mid in lock_mids(seq)], dtype=F64)
    R = euler_to_matrix(angles, seq)
    ours = matrix_to_euler(R, seq)
    assert bool((ours[..., 2] == 0).all())
    torch.testing.assert_close(ours[..., 1], angles[..., 1])
    torch.testing.assert_close(euler_to_matrix(ours, seq), R, atol=1e-14, rtol=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = SciRot.from_matrix(R.numpy()).as_euler(seq)
    assert angle_diff(ours.numpy(), ref) < 1e-12
    # exactly at the lock as well
    for mid in lock_mids(seq):
        R_exact = exact_lock_matrix(seq, first, mid)
        ours_exact = matrix_to_euler(R_exact, seq)
        assert float(ours_exact[2]) == 0.0
        torch.testing.assert_close(euler_to_matrix(ours_exact, seq), R_exact, atol=1e-14, rtol=0)


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
@BATCH
@DTYPE
@settings(max_examples=5, deadline=None)
@given(seed=SEEDS)
def test_euler_round_trip(seq: str, shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    margin = 0.05 if dtype == torch.float32 else 1e-3
    angles = random_euler(seq, shape, gen(seed), margin).to(dtype)
    R = euler_to_matrix(angles, seq)
    assert R.shape == (*shape, 3, 3)
    assert R.dtype == dtype
    back = matrix_to_euler(R, seq)
    assert back.dtype == dtype
    assert angle_diff(back, angles) < (1e-3 if dtype == torch.float32 else 1e-9)
    q = euler_to_quat_wxyz(angles, seq)
    torch.testing.assert_close(quat_wxyz_to_matrix(q), R, atol=10 * tol(dtype), rtol=0)
    assert angle_diff(quat_wxyz_to_euler(q, seq), angles) < (
        1e-3 if dtype == torch.float32 else 1e-9
    )


def test_euler_intrinsic_is_reversed_extrinsic() -> None:
    angles = torch.tensor([0.3, -0.8, 1.9], dtype=F64)
    torch.testing.assert_close(
        euler_to_matrix(angles, "ZYX"), euler_to_matrix(angles.flip(-1), "xyz")
    )
    a, b, c = angles.unbind()
    torch.testing.assert_close(euler_to_matrix(angles, "ZYZ"), rotz(a) @ roty(b) @ rotz(c))
    torch.testing.assert_close(euler_to_matrix(angles, "zyz"), rotz(c) @ roty(b) @ rotz(a))


def test_euler_batched_equals_looped() -> None:
    R = random_rotation((3, 1, 2), F64, gen(4))
    batched = matrix_to_euler(R, "ZYX")
    for idx in np.ndindex(3, 1, 2):
        torch.testing.assert_close(batched[idx], matrix_to_euler(R[idx], "ZYX"))


@pytest.mark.parametrize("seq", ["XXY", "xyZ", "XY", "XYZX", "abc", "XYY", "", 3, None, "X Z"])
def test_invalid_seq_raises_naming_seq(seq: object) -> None:
    with pytest.raises(InputValueError, match="seq"):
        euler_to_matrix(torch.zeros(3), seq)  # type: ignore[arg-type]
    with pytest.raises(InputValueError, match="seq"):
        matrix_to_euler(torch.eye(3), seq)  # type: ignore[arg-type]
    with pytest.raises(InputValueError, match="seq"):
        quat_wxyz_to_euler(torch.tensor([1.0, 0.0, 0.0, 0.0]), seq)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# rotation vectors and axis-angle
# --------------------------------------------------------------------------------------------


def test_rotvec_matches_scipy() -> None:
    rv = random_rotvec((300,), F64, gen(7), max_angle=6.0)
    np.testing.assert_allclose(
        rotvec_to_matrix(rv).numpy(), SciRot.from_rotvec(rv.numpy()).as_matrix(), atol=1e-14
    )
    R = SciRot.from_rotvec(rv.numpy()).as_matrix()
    np.testing.assert_allclose(
        matrix_to_rotvec(torch.tensor(R)).numpy(), SciRot.from_matrix(R).as_rotvec(), atol=1e-12
    )


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_rotvec_round_trip(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    rv = random_rotvec(shape, dtype, gen(seed), max_angle=math.pi - 0.01)
    R = rotvec_to_matrix(rv)
    assert R.shape == (*shape, 3, 3)
    assert R.dtype == dtype
    assert bool(is_rotation(R, atol=10 * tol(dtype)).all())
    back = matrix_to_rotvec(R)
    torch.testing.assert_close(back, rv, atol=100 * tol(dtype), rtol=0)
    axis, angle = matrix_to_axis_angle(R)
    assert axis.shape == (*shape, 3)
    assert angle.shape == shape
    torch.testing.assert_close(axis * angle.unsqueeze(-1), rv, atol=100 * tol(dtype), rtol=0)
    torch.testing.assert_close(axis_angle_to_matrix(axis, angle), R, atol=10 * tol(dtype), rtol=0)
    torch.testing.assert_close(rotation_angle(R), rv.norm(dim=-1), atol=100 * tol(dtype), rtol=0)


@pytest.mark.parametrize(
    "angle", [0.0, 1e-12, 1e-8, 1e-4, 1e-2, math.pi - 1e-6, math.pi - 1e-9, math.pi]
)
def test_log_exp_near_zero_and_pi(angle: float) -> None:
    axes = random_rotvec((64,), F64, gen(8), max_angle=1.0)
    axes = axes / axes.norm(dim=-1, keepdim=True)
    R = axis_angle_to_matrix(axes, torch.full((64,), angle, dtype=F64))
    rv = matrix_to_rotvec(R)
    torch.testing.assert_close(rotvec_to_matrix(rv), R, atol=1e-14, rtol=0)
    torch.testing.assert_close(
        rv.norm(dim=-1), torch.full((64,), angle, dtype=F64), atol=1e-14, rtol=1e-12
    )
    torch.testing.assert_close(
        rotation_angle(R), torch.full((64,), angle, dtype=F64), atol=1e-14, rtol=1e-12
    )
    if 0.0 < angle < 3.0:
        torch.testing.assert_close(rv, angle * axes, atol=1e-14, rtol=1e-10)


def test_log_at_pi_axis_and_sign() -> None:
    R = torch.diag(torch.tensor([-1.0, 1.0, -1.0], dtype=F64))  # pi about y
    torch.testing.assert_close(matrix_to_rotvec(R), torch.tensor([0.0, math.pi, 0.0], dtype=F64))
    axis, angle = matrix_to_axis_angle(R)
    torch.testing.assert_close(axis, torch.tensor([0.0, 1.0, 0.0], dtype=F64))
    assert float(angle) == pytest.approx(math.pi)


def test_axis_angle_edge_cases() -> None:
    axis, angle = matrix_to_axis_angle(torch.eye(3, dtype=F64))
    torch.testing.assert_close(axis, torch.tensor([0.0, 0.0, 1.0], dtype=F64))
    assert float(angle) == 0.0
    # non-unit axes are normalized, a zero axis gives the identity
    R = axis_angle_to_matrix(torch.tensor([0.0, 0.0, 5.0], dtype=F64), 0.4)
    torch.testing.assert_close(R, rotz(torch.tensor(0.4, dtype=F64)))
    torch.testing.assert_close(
        axis_angle_to_matrix(torch.zeros(3, dtype=F64), 1.0), torch.eye(3, dtype=F64)
    )
    # broadcasting of axis (3,) against angles (5,)
    assert axis_angle_to_matrix(torch.tensor([1.0, 0.0, 0.0]), torch.zeros(5)).shape == (5, 3, 3)


# --------------------------------------------------------------------------------------------
# quaternions
# --------------------------------------------------------------------------------------------


def test_quaternions_match_scipy() -> None:
    R = random_rotation((300,), F64, gen(9))
    q = matrix_to_quat_wxyz(R)
    np.testing.assert_allclose(
        q.numpy(), wxyz(SciRot.from_matrix(R.numpy()).as_quat(canonical=True)), atol=1e-14
    )
    q_rand = torch.randn(300, 4, generator=gen(10), dtype=F64)  # not unit
    ref = SciRot.from_quat(q_rand[:, [1, 2, 3, 0]].numpy()).as_matrix()
    np.testing.assert_allclose(quat_wxyz_to_matrix(q_rand).numpy(), ref, atol=1e-14)
    rv = matrix_to_rotvec(R)
    torch.testing.assert_close(rotvec_to_quat_wxyz(rv), q)
    torch.testing.assert_close(quat_wxyz_to_rotvec(q), rv)
    torch.testing.assert_close(quat_wxyz_to_rotvec(-q), rv)


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_quaternion_properties(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    g = gen(seed)
    R1 = random_rotation(shape, dtype, g)
    R2 = random_rotation(shape, dtype, g)
    q1, q2 = matrix_to_quat_wxyz(R1), matrix_to_quat_wxyz(R2)
    assert q1.shape == (*shape, 4)
    assert q1.dtype == dtype
    assert bool((q1[..., 0] >= 0).all())  # canonical sign
    torch.testing.assert_close(q1.norm(dim=-1), torch.ones(shape, dtype=dtype))
    torch.testing.assert_close(quat_wxyz_to_matrix(q1), R1, atol=10 * tol(dtype), rtol=0)
    torch.testing.assert_close(quat_wxyz_to_matrix(-q1), R1, atol=10 * tol(dtype), rtol=0)
    prod = quat_wxyz_multiply(q1, q2)
    torch.testing.assert_close(quat_wxyz_to_matrix(prod), R1 @ R2, atol=10 * tol(dtype), rtol=0)
    conj = quat_wxyz_conjugate(q1)
    torch.testing.assert_close(
        quat_wxyz_to_matrix(conj), R1.transpose(-1, -2), atol=10 * tol(dtype), rtol=0
    )
    ident = quat_wxyz_multiply(q1, conj)
    expected = torch.zeros_like(ident)
    expected[..., 0] = 1.0
    torch.testing.assert_close(ident, expected, atol=10 * tol(dtype), rtol=0)


def test_quaternion_canonical_sign_at_half_turn() -> None:
    """At angle pi (w == 0) the first nonzero of x, y, z is positive."""
    for axis in (
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
        [1.0, -1.0, 0.0],
        [0.0, -1.0, 1.0],
    ):
        a = torch.tensor(axis, dtype=F64)
        a = a / a.norm()
        R = 2.0 * torch.outer(a, a) - torch.eye(3, dtype=F64)  # exact half turn about a
        q = matrix_to_quat_wxyz(R)
        assert float(q[0]) == pytest.approx(0.0, abs=1e-15)
        nonzero = q[1:][q[1:].abs() > 1e-12]
        assert float(nonzero[0]) > 0
        torch.testing.assert_close(quat_wxyz_to_matrix(q), R)
    rv = torch.tensor([0.0, 0.0, 4.0], dtype=F64)  # angle > pi gives w < 0 before canonicalizing
    assert float(rotvec_to_quat_wxyz(rv)[0]) > 0


# --------------------------------------------------------------------------------------------
# angles between rotations
# --------------------------------------------------------------------------------------------


@BATCH
@DTYPE
@PROP
@given(seed=SEEDS)
def test_geodesic_angle_properties(shape: tuple[int, ...], dtype: torch.dtype, seed: int) -> None:
    g = gen(seed)
    R1 = random_rotation(shape, dtype, g)
    rv = random_rotvec(shape, dtype, g, max_angle=math.pi)
    R2 = R1 @ rotvec_to_matrix(rv)
    d = geodesic_angle(R1, R2)
    assert d.shape == shape
    assert d.dtype == dtype
    torch.testing.assert_close(d, rv.norm(dim=-1), atol=100 * tol(dtype), rtol=0)
    torch.testing.assert_close(geodesic_angle(R2, R1), d, atol=100 * tol(dtype), rtol=0)
    assert bool(((d >= 0) & (d <= math.pi)).all())
    torch.testing.assert_close(
        geodesic_angle(R1, R1), torch.zeros(shape, dtype=dtype), atol=100 * tol(dtype), rtol=0
    )


def test_rotation_angle_tiny_angles_are_accurate() -> None:
    for angle in (1e-10, 1e-7, 1e-4):
        R = rotx(torch.tensor(angle, dtype=F64))
        assert float(rotation_angle(R)) == pytest.approx(angle, rel=1e-8)


# --------------------------------------------------------------------------------------------
# gradients
# --------------------------------------------------------------------------------------------


def _generic_rotation() -> torch.Tensor:
    return euler_to_matrix(torch.tensor([0.4, 0.9, -1.1], dtype=F64), "ZYX")


@pytest.mark.parametrize(
    "rv",
    [[0.3, -0.5, 0.8], [1e-5, 2e-5, -1e-5], [1e-9, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 2.5, -1.0]],
)
def test_rotvec_to_matrix_gradcheck(rv: list[float]) -> None:
    x = torch.tensor(rv, dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(rotvec_to_matrix, (x,))
    assert torch.autograd.gradcheck(rotvec_to_quat_wxyz, (x,))
    assert torch.autograd.gradgradcheck(rotvec_to_matrix, (x,))


def test_rotvec_to_matrix_jacobian_at_zero_is_the_generators() -> None:
    J = torch.autograd.functional.jacobian(rotvec_to_matrix, torch.zeros(3, dtype=F64))
    for k in range(3):
        torch.testing.assert_close(J[..., k], skew(torch.eye(3, dtype=F64)[k]))


def test_conversion_gradchecks() -> None:
    R = _generic_rotation().requires_grad_(True)
    assert torch.autograd.gradcheck(matrix_to_rotvec, (R,))
    assert torch.autograd.gradcheck(matrix_to_quat_wxyz, (R,))
    assert torch.autograd.gradcheck(lambda m: matrix_to_axis_angle(m)[0], (R,))
    assert torch.autograd.gradcheck(lambda m: matrix_to_axis_angle(m)[1], (R,))
    assert torch.autograd.gradcheck(rotation_angle, (R,))
    q = torch.tensor([0.8, -0.3, 0.5, 0.2], dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(quat_wxyz_to_matrix, (q,))
    assert torch.autograd.gradcheck(quat_wxyz_to_rotvec, (q,))
    p = torch.tensor([0.1, 0.7, -0.2, 0.4], dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(quat_wxyz_multiply, (p, q))
    axis = torch.tensor([0.2, -0.4, 1.5], dtype=F64, requires_grad=True)
    angle = torch.tensor(0.7, dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(axis_angle_to_matrix, (axis, angle))
    R2 = (_generic_rotation() @ rotx(torch.tensor(0.5, dtype=F64))).requires_grad_(True)
    assert torch.autograd.gradcheck(geodesic_angle, (R, R2))


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_euler_gradcheck(seq: str) -> None:
    angles = torch.tensor([0.4, 1.1 if seq in PROPER else 0.6, -0.9], dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a: euler_to_matrix(a, seq), (angles,))
    R = euler_to_matrix(angles.detach(), seq).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda m: matrix_to_euler(m, seq), (R,))
    q = euler_to_quat_wxyz(angles.detach(), seq).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda x: quat_wxyz_to_euler(x, seq), (q,))


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_matrix_to_euler_finite_gradient_at_gimbal_lock(seq: str) -> None:
    def fn(m: torch.Tensor) -> torch.Tensor:
        return matrix_to_euler(m, seq)

    for first in (0.0, 0.3, -2.5):
        for mid in lock_mids(seq):
            near = euler_to_matrix(torch.tensor([first, mid, 0.0], dtype=F64), seq)
            for R in (exact_lock_matrix(seq, first, mid), near):
                assert bool(torch.isfinite(finite_grad(fn, R)).all())


def _half_turns() -> list[torch.Tensor]:
    out = [
        torch.diag(torch.tensor(d, dtype=F64))
        for d in ([1.0, -1, -1], [-1.0, 1, -1], [-1.0, -1, 1])
    ]
    a = torch.tensor([1.0, 2.0, -2.0], dtype=F64) / 3.0
    out.append(2.0 * torch.outer(a, a) - torch.eye(3, dtype=F64))
    return out


@pytest.mark.parametrize(
    "fn",
    [
        matrix_to_rotvec,
        matrix_to_quat_wxyz,
        rotation_angle,
        lambda m: matrix_to_axis_angle(m)[0],
        lambda m: matrix_to_axis_angle(m)[1],
        orthonormalize,
        lambda m: geodesic_angle(m, m.detach()),
        lambda m: geodesic_angle(m, m),
    ],
    ids=[
        "rotvec",
        "quat",
        "angle",
        "axis",
        "axis_angle",
        "orthonormalize",
        "geodesic",
        "geodesic2",
    ],
)
def test_finite_gradients_at_identity_and_half_turn(
    fn: Callable[[torch.Tensor], torch.Tensor],
) -> None:
    for R in [torch.eye(3, dtype=F64), *_half_turns()]:
        assert bool(torch.isfinite(finite_grad(fn, R)).all())


def test_finite_gradients_at_zero_rotvec() -> None:
    z = torch.zeros(2, 3, dtype=F64)
    for fn in (
        rotvec_to_matrix,
        rotvec_to_quat_wxyz,
        lambda v: rotation_angle(rotvec_to_matrix(v)),
    ):
        assert bool(torch.isfinite(finite_grad(fn, z)).all())
    # a rotation angle's gradient at the identity is 0 (the minimum of the IK rot_err)
    torch.testing.assert_close(
        finite_grad(rotation_angle, torch.eye(3, dtype=F64)), torch.zeros(3, 3, dtype=F64)
    )


def test_float32_gradients_are_finite() -> None:
    R = torch.eye(3, dtype=torch.float32)
    for fn in (
        matrix_to_rotvec,
        rotation_angle,
        lambda m: matrix_to_euler(m, "XYZ"),
        lambda m: matrix_to_euler(m, "ZYZ"),
    ):
        assert bool(torch.isfinite(finite_grad(fn, R)).all())


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda x: rotvec_to_matrix(x), "rotvec"),
        (lambda x: matrix_to_rotvec(x), "R"),
        (lambda x: euler_to_matrix(x, "XYZ"), "angles"),
        (lambda x: quat_wxyz_to_matrix(x), "q"),
        (lambda x: skew(x), "v"),
        (lambda x: geodesic_angle(torch.eye(3), x), "R2"),
        (lambda x: direction_cosines(x, torch.eye(3)), "frame_a"),
    ],
)
def test_bad_shapes_name_the_argument(
    call: Callable[[torch.Tensor], torch.Tensor], name: str
) -> None:
    with pytest.raises(InputShapeError, match=rf"^{name}:"):
        call(torch.zeros(2, 5))


@pytest.mark.parametrize(
    "call,x,name",
    [
        (rotx, torch.tensor([1, 2]), "theta"),
        (rotvec_to_matrix, torch.zeros(3, dtype=torch.int64), "rotvec"),
        (matrix_to_quat_wxyz, torch.eye(3, dtype=torch.int32), "R"),
        (quat_wxyz_to_matrix, torch.tensor([True, False, False, False]), "q"),
    ],
)
def test_integer_dtypes_raise(
    call: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor, name: str
) -> None:
    with pytest.raises(InputDTypeError, match=rf"^{name}:"):
        call(x)


def test_mixed_dtypes_raise() -> None:
    with pytest.raises(InputDTypeError, match="R2"):
        geodesic_angle(torch.eye(3, dtype=F64), torch.eye(3, dtype=torch.float32))


def test_value_checks() -> None:
    bad = torch.tensor([float("nan"), 0.0, 0.0])
    with pytest.raises(InputValueError, match="rotvec"):
        rotvec_to_matrix(bad)
    assert bool(torch.isnan(rotvec_to_matrix(bad, check=False)).any())
    with pytest.raises(InputValueError, match="q"):
        quat_wxyz_to_matrix(torch.zeros(4))
    with pytest.raises(InputValueError, match="theta"):
        rotz(float("inf"))


def test_quaternion_multiply_broadcasts() -> None:
    q = matrix_to_quat_wxyz(rotx(torch.tensor(0.3, dtype=F64)))
    Q = matrix_to_quat_wxyz(random_rotation((5, 1), F64, gen(12)))
    prod = quat_wxyz_multiply(q, Q)
    assert prod.shape == (5, 1, 4)
    torch.testing.assert_close(
        quat_wxyz_to_matrix(prod), rotx(torch.tensor(0.3, dtype=F64)) @ quat_wxyz_to_matrix(Q)
    )


@pytest.mark.parametrize("seq", EULER_SEQUENCES)
def test_matrix_to_euler_gimbal_lock_float32(seq: str) -> None:
    first = torch.linspace(-3.0, 3.0, 25)
    for mid in lock_mids(seq):
        angles = torch.stack((first, torch.full_like(first, mid), torch.full_like(first, 0.7)), -1)
        R = euler_to_matrix(angles, seq)
        ours = matrix_to_euler(R, seq)
        assert bool((ours[..., 2] == 0).all())
        torch.testing.assert_close(euler_to_matrix(ours, seq), R, atol=1e-5, rtol=0)
