"""Tests of dhkin.velocity: tool twists, resolved rate and the measures of singularity.

The PUMA 560 of the seed course (standard D-H, a3 = 0, shoulder offset d2 = 0.14909 m on link 2)
has a closed-form Jacobian determinant, derived here and used as the reference.

Wrist centre. Links 4-6 intersect at the origin of frames 4 and 5 (a4 = a5 = d5 = 0), at
``p_wc = p3 + d4 z3``. In frame 1 coordinates (frame 1 = Rz(q1) Rx(-90°), so x1 = (c1, s1, 0),
y1 = (0, 0, -1), z1 = (-s1, c1, 0) in the world) the wrist centre is ``(X, Y, d2)`` with

    X = a2 c2 + d4 s23,    Y = a2 s2 - d4 c23,

because z3 = (s3, -c3, 0) in frame 2 and frame 2 sits at (a2 c2, a2 s2, d2) rotated by q2.

Arm determinant. Differentiating p_wc (expressed in the frame rotated by -q1) by q1, q2, q3 gives
the columns (-d2, X, 0), (-a2 s2 + d4 c23, 0, -X), (d4 c23, 0, -d4 s23); expanding along the
second row, ``det J_arm = -X d4 (X c23 - (d4 c23 - a2 s2) s23) = -a2 d4 c3 X``.

Wrist determinant. z3 = (0, -1, 0) and z5 = (s5, -c5, 0) in frame 4, with z4 = (0, 0, 1): the
three rotation axes are independent unless s5 = 0, and ``det [z3 z4 z5] = ±s5``.

Full Jacobian. The Jacobian of the tool point and that of the wrist centre differ by the
unimodular factor [[I, -[p_tool - p_wc]×], [0, I]], and the wrist-centre Jacobian is block
triangular (joints 4-6 do not move the wrist centre), so

    |det J| = |a2 d4 c3 (a2 c2 + d4 s23) s5|,

which is also Yoshikawa's manipulability of a square J. Its zeros are the three singularities:

- **elbow**: c3 = 0, q3 = ±90°: z3 = ±x2, the forearm (along z3, length d4) is collinear with the
  upper arm (along x2, length a2), stretched out (+90°) or folded back (-90°);
- **shoulder**: X = 0: the wrist centre projects onto the plane through the axis of joint 1 that is
  perpendicular to the arm plane. With the offset d2 it cannot reach the axis itself (its distance
  from it is sqrt(X² + d2²) >= d2); it lies on the line parallel to z0 through d2 z1, which is the
  axis of joint 1 when d2 = 0 (tested as well);
- **wrist**: s5 = 0, q5 = 0 (or π): joints 4 and 6 aligned.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import seed_tables
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.jacobian import Frame
from dhkin.velocity import (
    condition_number,
    damped_least_squares,
    is_singular,
    manipulability,
    resolved_rate,
    select_rows,
    singular_values,
    tool_twist,
)

F64 = torch.float64
PI = math.pi
A2, D2, D4 = 0.4318, 0.14909, 0.43307
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
PROP = settings(max_examples=30, deadline=None)
SEEDS = st.integers(min_value=0, max_value=2**31 - 1)

SHOULDER_Q2 = math.atan2(-A2, D4)  # with q3 = 0: X = a2 c2 + d4 s2 = 0
SINGULAR = {
    "wrist": [0.3, -0.5, 0.7, 0.2, 0.0, 0.1],
    "wrist_pi": [0.3, -0.5, 0.7, 0.2, PI, 0.1],
    "elbow_stretched": [0.3, -0.5, PI / 2, 0.2, 0.4, 0.1],
    "elbow_folded": [0.3, -0.5, -PI / 2, 0.2, 0.4, 0.1],
    "shoulder": [0.3, SHOULDER_Q2, 0.0, 0.2, 0.4, 0.1],
}


def puma(d2: float = D2, **kw: Any) -> dhkin.DHRobot:
    """The seed course's PUMA 560 table (standard D-H, SI units)."""
    return seed_tables.seed_puma(d=[0, d2, 0, D4, 0, 0.05625], a=[0, A2, 0, 0, 0, 0], **kw)


def puma_det(q: torch.Tensor) -> torch.Tensor:
    """|det J| of the PUMA from the derivation in the module docstring."""
    c2, s23 = q[..., 1].cos(), (q[..., 1] + q[..., 2]).sin()
    c3, s5 = q[..., 2].cos(), q[..., 4].sin()
    return (A2 * D4 * c3 * (A2 * c2 + D4 * s23) * s5).abs()


def well_conditioned(robot: dhkin.DHRobot, g: torch.Generator, k: int = 8) -> torch.Tensor:
    """k configurations whose smallest singular value is above 0.1."""
    q = torch.rand(200, robot.n, generator=g, dtype=F64) * 4 - 2
    s = singular_values(robot, q)[..., -1]
    return q[s > 0.1][:k]


# ------------------------------------------------------------------------------ tool twist
@pytest.mark.parametrize("shape", SHAPES, ids=str)
@pytest.mark.parametrize("dtype", DTYPES, ids=str)
def test_tool_twist_is_the_derivative_of_fk(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    robot = puma(tool=dhkin.translation(torch.tensor([0.05, -0.02, 0.1], dtype=F64)))
    g = torch.Generator().manual_seed(0)
    q = torch.rand(*shape, 6, generator=g, dtype=F64) * 4 - 2
    qd = torch.randn(*shape, 6, generator=g, dtype=F64)
    tw = tool_twist(robot, q.to(dtype), qd.to(dtype))
    assert tw.shape == (*shape, 6) and tw.dtype == dtype
    # central difference of the pose along qd, from fk_all (no Jacobian inside)
    h = 1e-6

    def pose(x: torch.Tensor) -> torch.Tensor:
        assert robot.tool is not None
        return robot.fk_all(x)[..., -1, :, :] @ robot.tool

    Tp, Tm, T = pose(q + h * qd), pose(q - h * qd), pose(q)
    v = (Tp[..., :3, 3] - Tm[..., :3, 3]) / (2 * h)
    S = (Tp[..., :3, :3] - Tm[..., :3, :3]) / (2 * h) @ T[..., :3, :3].mT
    w = 0.5 * torch.stack(
        (S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]), -1
    )
    atol = 1e-5 if dtype == torch.float32 else 1e-8
    torch.testing.assert_close(tw.double(), torch.cat((v, w), -1), rtol=0, atol=atol)
    # in the tool frame: the same twist rotated by R_toolᵀ
    twt = tool_twist(robot, q, qd, frame="tool")
    Rt = T[..., :3, :3].mT
    expect = torch.cat(((Rt @ v[..., None])[..., 0], (Rt @ w[..., None])[..., 0]), -1)
    torch.testing.assert_close(twt, expect, rtol=0, atol=1e-8)


def test_tool_twist_broadcasts_and_checks_shapes() -> None:
    robot = puma()
    q = torch.rand(4, 1, 6, dtype=F64)
    qd = torch.rand(3, 6, dtype=F64)
    assert tool_twist(robot, q, qd).shape == (4, 3, 6)
    with pytest.raises(InputShapeError, match="qd"):
        tool_twist(robot, q, torch.zeros(5))
    with pytest.raises(InputValueError, match="qd"):
        tool_twist(robot, q, torch.full((6,), math.inf))


# ----------------------------------------------------------------------- singularity measures
@PROP
@given(seed=SEEDS)
def test_manipulability_equals_the_closed_form_determinant(seed: int) -> None:
    g = torch.Generator().manual_seed(seed)
    q = torch.rand(16, 6, generator=g, dtype=F64) * 2 * PI - PI
    robot = puma()
    torch.testing.assert_close(manipulability(robot, q), puma_det(q), rtol=1e-9, atol=1e-14)
    # sqrt(det(J Jᵀ)) where it is well defined
    J = robot.jacobian(q)
    direct = torch.linalg.det(J @ J.mT).clamp(min=0).sqrt()
    torch.testing.assert_close(manipulability(robot, q), direct, rtol=1e-6, atol=1e-12)
    # the singular values do not depend on the frame of the Jacobian
    st = torch.linalg.svdvals(robot.jacobian(q, frame="tool"))
    torch.testing.assert_close(singular_values(robot, q), st, rtol=0, atol=1e-12)


def test_planar_2r_position_manipulability() -> None:
    # textbook: w = |a1 a2 sin q2| for the planar 2R (the n = 2 < m = 3 case)
    a1, a2 = 0.7, 0.4
    arm = dhkin.DHRobot([dhkin.Revolute(a=a1), dhkin.Revolute(a=a2)])
    q = torch.tensor([[0.3, -1.1], [1.0, 0.0], [0.2, PI]], dtype=F64)
    expect = (a1 * a2 * q[:, 1].sin()).abs()
    torch.testing.assert_close(manipulability(arm, q, which="position"), expect, rtol=0, atol=1e-15)
    assert singular_values(arm, q, which="rotation").shape == (3, 2)
    assert is_singular(arm, q, which="position").tolist() == [False, True, True]
    # the rotation rows of a planar arm (two identical z columns) always have rank 1
    assert bool(is_singular(arm, q, which="rotation").all())


@pytest.mark.parametrize("dtype", DTYPES, ids=str)
@pytest.mark.parametrize("name", sorted(SINGULAR))
def test_puma_singularities(name: str, dtype: torch.dtype) -> None:
    robot = puma()
    q = torch.tensor(SINGULAR[name], dtype=dtype)
    small = 1e-6 if dtype == torch.float32 else 1e-14
    assert float(puma_det(q.double())) < small  # singular by the formula (up to rounding of q)
    s = singular_values(robot, q)
    assert s.shape == (6,) and bool(torch.isfinite(s).all())
    assert float(s[-1]) < small
    assert float(s[-2]) > 1e-3  # a simple singularity: one direction lost
    assert bool(is_singular(robot, q))
    assert float(manipulability(robot, q)) < small
    assert float(condition_number(robot, q)) > 1e5
    # a little away it is regular again
    off = q.clone()
    off[{"w": 4, "e": 2, "s": 1}[name[0]]] += 0.05
    assert not bool(is_singular(robot, off))


def test_puma_without_shoulder_offset_wrist_centre_on_axis_1() -> None:
    # d2 = 0: X = 0 puts the wrist centre on the axis of joint 1 (the world z axis)
    robot = puma(d2=0.0)
    q = torch.tensor(SINGULAR["shoulder"], dtype=F64)
    wc = robot.fk_all(q)[4, :3, 3]
    torch.testing.assert_close(wc[:2], torch.zeros(2, dtype=F64), rtol=0, atol=1e-15)
    assert bool(is_singular(robot, q))
    assert not bool(is_singular(puma(d2=0.0), q + 0.05))


@pytest.mark.parametrize(
    "q",
    [
        [0.0] * 6,  # theta = 0 everywhere (q5 = 0: wrist singularity)
        [PI] * 6,  # theta = pi (q5 = pi: wrist singularity)
        SINGULAR["elbow_stretched"],
        SINGULAR["wrist"],
        SINGULAR["shoulder"],
        [0.3, -0.5, 0.7, 0.2, 0.4, 0.1],
    ],
    ids=["zero", "pi", "stretched", "wrist", "shoulder", "regular"],
)
def test_finite_gradients(q: list[float]) -> None:
    robot = puma()
    qt = torch.tensor(q, dtype=F64, requires_grad=True)
    tw = torch.tensor([0.1, -0.2, 0.3, 0.5, -0.1, 0.2], dtype=F64)
    for value in (
        manipulability(robot, qt),
        manipulability(robot, qt, which="position"),
        singular_values(robot, qt).sum(),
        resolved_rate(robot, qt, tw).sum(),
        resolved_rate(robot, qt, tw, damping=0.05).sum(),
    ):
        (grad,) = torch.autograd.grad(value, qt)
        assert bool(torch.isfinite(value)) and bool(torch.isfinite(grad).all())


def test_gradcheck_away_from_singularities() -> None:
    robot = puma()
    q = torch.tensor([[0.3, -0.5, 0.7, 0.2, 0.4, 0.1], [1.0, 0.2, -0.4, 0.3, -1.1, 0.6]], dtype=F64)
    q.requires_grad_()
    assert torch.autograd.gradcheck(lambda x: manipulability(robot, x), (q,))
    assert torch.autograd.gradcheck(lambda x: condition_number(robot, x), (q,))
    tw = torch.tensor([0.1, -0.2, 0.3, 0.5, -0.1, 0.2], dtype=F64)
    assert torch.autograd.gradcheck(lambda x: resolved_rate(robot, x, tw), (q,))


def test_condition_number_is_inf_at_exact_rank_loss() -> None:
    # the rotation rows of a prismatic joint are exactly zero: sigma = 0, condition number inf
    slide = dhkin.DHRobot([dhkin.Prismatic(alpha=0.3), dhkin.Revolute(a=0.5)])
    q = torch.tensor([0.3, 0.2], dtype=F64, requires_grad=True)
    c = condition_number(slide, q, which="rotation")
    assert math.isinf(float(c.detach()))
    (grad,) = torch.autograd.grad(c, q)
    assert bool(torch.isfinite(grad).all())
    assert float(manipulability(slide, q.detach(), which="rotation")) == 0.0
    # a2 = 0: joint 2's axis passes through the tool point, its position column is exactly 0
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.5), dhkin.Revolute(a=0.0)])
    assert float(condition_number(arm, q.detach(), which="position")) > 1e12
    assert float(manipulability(arm, q.detach(), which="position")) < 1e-15


# ------------------------------------------------------------------------------- resolved rate
@pytest.mark.parametrize("frame", ["base", "tool"])
def test_resolved_rate_recovers_joint_rates(frame: Frame) -> None:
    robot = puma()
    g = torch.Generator().manual_seed(1)
    q = well_conditioned(robot, g)
    assert q.shape[0] >= 4
    qd = torch.randn(q.shape, generator=g, dtype=F64)
    tw = tool_twist(robot, q, qd, frame=frame)
    torch.testing.assert_close(resolved_rate(robot, q, tw, frame=frame), qd)
    torch.testing.assert_close(
        resolved_rate(robot, q, tw, frame=frame, damping=0.0),
        qd,
    )


def test_resolved_rate_position_only_is_minimum_norm() -> None:
    robot = puma()
    g = torch.Generator().manual_seed(2)
    q = well_conditioned(robot, g)
    v = torch.randn(q.shape[0], 3, generator=g, dtype=F64)
    qd = resolved_rate(robot, q, v, which="position")
    Jp = select_rows(robot.jacobian(q), "position")
    torch.testing.assert_close((Jp @ qd[..., None])[..., 0], v)
    torch.testing.assert_close(qd, (torch.linalg.pinv(Jp) @ v[..., None])[..., 0])


def test_resolved_rate_of_a_planar_arm_is_least_squares() -> None:
    # n = 2 < m = 6: the (Jᵀ J) form; a reachable twist is reproduced exactly
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.7), dhkin.Revolute(a=0.4)])
    q = torch.tensor([[0.3, 1.2], [-0.4, -2.0]], dtype=F64)
    qd = torch.tensor([[0.5, -1.0], [2.0, 0.1]], dtype=F64)
    tw = tool_twist(arm, q, qd)
    torch.testing.assert_close(resolved_rate(arm, q, tw), qd)


@pytest.mark.parametrize("name", sorted(SINGULAR))
def test_resolved_rate_stays_bounded_near_singularities(name: str) -> None:
    robot = puma()
    g = torch.Generator().manual_seed(3)
    tw = torch.randn(20, 6, generator=g, dtype=F64)
    q0 = torch.tensor(SINGULAR[name], dtype=F64)
    for eps in (0.0, 1e-9, 1e-6, 1e-3):
        q = q0 + eps
        qd = resolved_rate(robot, q, tw)
        assert bool(torch.isfinite(qd).all())
        # the documented bound of the adaptive damping: |qd| <= |twist| / threshold
        assert bool((qd.norm(dim=-1) <= tw.norm(dim=-1) / 0.05 * (1 + 1e-9)).all())
    # the undamped pseudo-inverse, by contrast, blows up next to the singularity
    qp = resolved_rate(robot, q0 + 1e-9, tw, damping=0.0)
    assert float(qp.norm(dim=-1).max()) > 1e6 * float(tw.norm(dim=-1).max())


@PROP
@given(seed=SEEDS, lam=st.floats(1e-3, 1.0))
def test_damped_least_squares_matches_svd_formula(seed: int, lam: float) -> None:
    # qd = sum_k v_k sigma_k / (sigma_k² + λ²) u_kᵀ x, computed with numpy
    rng = np.random.default_rng(seed)
    for m, n in ((6, 6), (3, 6), (6, 2), (6, 7)):
        J = rng.normal(size=(m, n))
        x = rng.normal(size=m)
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        expect = Vt.T @ (s / (s**2 + lam**2) * (U.T @ x))
        got = damped_least_squares(torch.tensor(J), torch.tensor(x), damping=lam)
        np.testing.assert_allclose(got.numpy(), expect, rtol=1e-9, atol=1e-12)


def test_adaptive_damping_rule() -> None:
    # λ² = λmax² (1 - (σmin/ε)²) below the threshold ε, 0 above: a diagonal J shows it directly
    sig = torch.tensor([1.0, 0.5, 0.02], dtype=F64)
    J = torch.diag(sig)
    x = torch.ones(3, dtype=F64)
    eps, lam_max = 0.05, 0.08
    lam2 = lam_max**2 * (1 - (0.02 / eps) ** 2)
    got = damped_least_squares(J, x, threshold=eps, max_damping=lam_max)
    torch.testing.assert_close(got, sig / (sig**2 + lam2))
    well = torch.diag(torch.tensor([1.0, 0.5, 0.2], dtype=F64))
    torch.testing.assert_close(damped_least_squares(well, x), 1 / torch.diag(well))


@pytest.mark.parametrize("shape", SHAPES, ids=str)
@pytest.mark.parametrize("dtype", DTYPES, ids=str)
def test_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    robot = puma()
    q = torch.rand(*shape, 6, dtype=dtype)
    tw = torch.rand(*shape, 6, dtype=dtype)
    assert resolved_rate(robot, q, tw).shape == (*shape, 6)
    assert resolved_rate(robot, q, tw[..., :3], which="position").dtype == dtype
    for fn in (manipulability, condition_number, is_singular):
        out = fn(robot, q)
        assert out.shape == shape
    assert singular_values(robot, q).shape == (*shape, 6)
    assert is_singular(robot, q).dtype == torch.bool
    # batched equals looped (in float64: random q may be ill-conditioned)
    q, tw = q.double(), tw.double()
    flat_q, flat_t = q.reshape(-1, 6), tw.reshape(-1, 6)
    looped = torch.stack([resolved_rate(robot, a, b) for a, b in zip(flat_q, flat_t, strict=True)])
    torch.testing.assert_close(resolved_rate(robot, q, tw).reshape(-1, 6), looped)


def test_errors() -> None:
    robot = puma()
    q = torch.zeros(6)
    with pytest.raises(InputShapeError, match="twist"):
        resolved_rate(robot, q, torch.zeros(3))
    with pytest.raises(InputValueError, match="damping"):
        resolved_rate(robot, q, torch.zeros(6), damping=-1.0)
    with pytest.raises(InputValueError, match="threshold"):
        resolved_rate(robot, q, torch.zeros(6), threshold=0.0)
    with pytest.raises(InputValueError, match="which"):
        manipulability(robot, q, which="orientation")  # type: ignore[arg-type]
    with pytest.raises(InputValueError, match="tol"):
        is_singular(robot, q, tol=-1.0)
    with pytest.raises(InputValueError, match="frame"):
        resolved_rate(robot, q, torch.zeros(6), frame="world")  # type: ignore[arg-type]
