"""Closed-form IK (:func:`dhkin.ik.analytic`): planar 2R and 3R, and the PUMA family.

Properties: every valid branch reaches the target (FK residual), one branch returns the
configuration the target came from, invalid branches are NaN, singular and unreachable targets
give finite results with an honest validity mask. References: textbook 2R solutions, Robotics
Toolbox's ``Puma560.ikine_a`` (an independent implementation), and the branch definitions
checked geometrically on the frames of ``fk_all``.
"""

from __future__ import annotations

import importlib
import math
import warnings
from typing import Any

import numpy as np
import pytest
import seed_tables
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.errors import InputDTypeError, InputShapeError, InputValueError, NoClosedFormError
from dhkin.ik._analytic import _wrap, analytic, closed_form_family
from dhkin.ik._puma import PUMA_BRANCHES

PI = math.pi
DEG = PI / 180.0
TOL64 = 1e-9

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


# --------------------------------------------------------------------------- robots
def puma560(limits: bool = False) -> dhkin.DHRobot:
    """The seed course's PUMA 560 table (Craig's signs, shoulder offset d2)."""
    return seed_tables.seed_puma(qlim=seed_tables.SEED_QLIM if limits else None)


CORKE_LIM = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]


def puma560_corke(limits: bool = True) -> dhkin.DHRobot:
    """Robotics Toolbox's Puma560 table (Paul's signs, pedestal d1, lateral offset d3)."""
    alpha = [90, 0, -90, 90, -90, 0]
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    d = [0.67183, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    links = [
        dhkin.Revolute(
            d=d[i],
            a=a[i],
            alpha=alpha[i] * DEG,
            qlim=(CORKE_LIM[i][0] * DEG, CORKE_LIM[i][1] * DEG) if limits else None,
        )
        for i in range(6)
    ]
    return dhkin.DHRobot(links, name="puma560_corke")


def random_transform(gen: torch.Generator) -> torch.Tensor:
    """A random rigid transform (float64)."""
    rv = (torch.rand(3, generator=gen, dtype=torch.float64) * 2 - 1) * 2.0
    th = torch.linalg.vector_norm(rv)
    k = rv / th
    K = torch.tensor(
        [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]], dtype=torch.float64
    )
    T = torch.eye(4, dtype=torch.float64)
    T[:3, :3] = torch.eye(3, dtype=torch.float64) + th.sin() * K + (1 - th.cos()) * K @ K
    T[:3, 3] = (torch.rand(3, generator=gen, dtype=torch.float64) * 2 - 1) * 0.5
    return T


def uniform(gen: torch.Generator, lo: float, hi: float) -> float:
    return lo + (hi - lo) * float(torch.rand((), generator=gen, dtype=torch.float64))


def random_puma(seed: int, *, frames: bool = True, limits: bool = False) -> dhkin.DHRobot:
    """A random table of the PUMA family: signs of the twists, lengths, theta, offsets, base,
    tool, and the free a6 and alpha6."""
    gen = torch.Generator().manual_seed(seed)

    def sgn() -> float:
        return 1.0 if float(torch.rand((), generator=gen)) < 0.5 else -1.0

    alpha = [sgn() * PI / 2, 0.0, sgn() * PI / 2, sgn() * PI / 2, sgn() * PI / 2]
    alpha.append(uniform(gen, -PI, PI) if frames else 0.0)
    a = [0.0, uniform(gen, 0.2, 0.6) * sgn(), uniform(gen, -0.1, 0.1), 0.0, 0.0]
    a.append(uniform(gen, -0.1, 0.1) if frames else 0.0)
    d = [uniform(gen, -0.5, 0.5) for _ in range(6)]
    d[4] = 0.0
    d[3] = uniform(gen, 0.2, 0.6) * sgn()
    links = []
    for i in range(6):
        if limits:
            lo = uniform(gen, -3.5, -0.5)
            qlim: tuple[float, float] | None = (lo, lo + uniform(gen, 2.0, 5.0))
        else:
            qlim = None
        links.append(
            dhkin.Revolute(
                theta=uniform(gen, -PI, PI),
                d=d[i],
                a=a[i],
                alpha=alpha[i],
                offset=uniform(gen, -1.0, 1.0),
                qlim=qlim,
            )
        )
    base = random_transform(gen) if frames else None
    tool = random_transform(gen) if frames else None
    return dhkin.DHRobot(links, base=base, tool=tool, name=f"puma_family_{seed}")


def planar(a: list[float], **kw: Any) -> dhkin.DHRobot:
    return dhkin.DHRobot([dhkin.Revolute(a=ai) for ai in a], **kw)


def random_q(robot: dhkin.DHRobot, n: int, gen: torch.Generator, dtype: torch.dtype) -> Any:
    """Configurations inside the limits (continuous joints in [-pi, pi])."""
    lim = robot.qlim.clamp(-PI, PI)
    u = torch.rand(n, robot.n, generator=gen, dtype=torch.float64)
    return (lim[:, 0] + u * (lim[:, 1] - lim[:, 0])).to(dtype)


# ------------------------------------------------------------------------- checkers
def angle_diff(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return torch.remainder(a - b + PI, 2 * PI) - PI


def check_solutions(
    robot: dhkin.DHRobot,
    T: torch.Tensor,
    sols: Any,
    *,
    pose: bool = True,
    tol: float = 1e-9,
) -> None:
    """Valid branches reach T, inside the limits; invalid ones are NaN."""
    v = sols.valid
    assert torch.isnan(sols.q[~v]).all()
    assert torch.isfinite(sols.q[v]).all()
    qv = torch.nan_to_num(sols.q)
    Tq = robot.fk(qv.to(torch.float64))
    Tt = T.to(torch.float64).unsqueeze(-3)
    pos = torch.linalg.vector_norm(Tq[..., :3, 3] - Tt[..., :3, 3], dim=-1)
    assert (pos[v] <= tol * 1.01).all(), pos[v].max()
    if pose:
        rot = torch.linalg.matrix_norm(Tq[..., :3, :3] - Tt[..., :3, :3]) / math.sqrt(2)
        assert (rot[v] <= tol * 1.01).all(), rot[v].max()
    assert robot.within_limits(qv[v]).all()


def check_recovered(q: torch.Tensor, sols: Any, atol: float, mask: Any = None) -> None:
    """One valid branch of each target (where mask) equals q modulo 2 pi."""
    m = slice(None) if mask is None else mask
    d = angle_diff(sols.q[m], q[m].unsqueeze(-2)).abs().amax(-1)
    hit = (d <= atol) & sols.valid[m]
    assert hit.any(-1).all(), q[m][~hit.any(-1)]


# ----------------------------------------------------------------------- PUMA family
@pytest.mark.parametrize("make", [puma560, puma560_corke])
@pytest.mark.parametrize("limits", [False, True])
def test_puma_roundtrip(make: Any, limits: bool) -> None:
    robot = make(limits=limits)
    gen = torch.Generator().manual_seed(1)
    q = random_q(robot, 400, gen, torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    assert sols.branch == PUMA_BRANCHES and sols.q.shape == (400, 8, 6)
    check_solutions(robot, T, sols)
    check_recovered(q, sols, 1e-7)
    if not limits:  # generic targets of an unlimited arm have all eight branches
        assert sols.valid.all()


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_puma_family_random_tables(seed: int, limits: bool) -> None:
    robot = random_puma(seed, limits=limits)
    assert closed_form_family(robot) == "puma"
    gen = torch.Generator().manual_seed(seed)
    q = random_q(robot, 64, gen, torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    check_recovered(q, sols, 1e-6)


def test_puma_float32() -> None:
    robot = puma560_corke(limits=False)
    gen = torch.Generator().manual_seed(2)
    q = random_q(robot, 2000, gen, torch.float64)
    T = robot.fk(q).float()
    sols = analytic(robot, T)
    assert sols.q.dtype == torch.float32 and sols.valid.all()
    check_solutions(robot, T, sols, tol=2e-5)
    # away from the elbow and wrist singularities the configuration comes back
    psi = q[:, 2] + math.atan2(0.4318, 0.0203)
    ok = (psi.sin().abs() > 0.1) & (q[:, 4].sin().abs() > 0.1)
    check_recovered(q.float(), sols, 5e-3, mask=ok)


def test_puma_matches_robotics_toolbox() -> None:
    """Every branch equals rtb's ikine_a with the configuration of the same name."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rtb = pytest.importorskip("roboticstoolbox")
        ref = rtb.models.DH.Puma560()
    robot = puma560_corke(limits=False)
    gen = torch.Generator().manual_seed(3)
    q = random_q(robot, 6, gen, torch.float64)
    T = robot.fk(q)
    np.testing.assert_allclose(ref.fkine(q[0].numpy()).A, T[0].numpy(), atol=1e-12)
    sols = analytic(robot, T)
    for j, label in enumerate(sols.branch):
        config = "".join(word[0] for word in label.split("-"))  # "left-up-noflip" -> "lun"
        for i in range(len(q)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = ref.ikine_a(T[i].numpy(), config=config)
            assert res.success and bool(sols.valid[i, j])
            d = angle_diff(torch.as_tensor(res.q), sols.q[i, j]).abs().max()
            assert d < 1e-8, (label, d)


def _sign(x: torch.Tensor) -> torch.Tensor:
    return torch.where(x < 0, -1.0, 1.0).to(x)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_puma_branch_labels_are_geometric(seed: int) -> None:
    """Shoulder, elbow and wrist labels follow the documented geometry, whatever the signs."""
    robot = random_puma(seed, frames=False)
    gen = torch.Generator().manual_seed(seed)
    q = random_q(robot, 32, gen, torch.float64)
    sols = analytic(robot, robot.fk(q))
    F = robot.fk_all(torch.nan_to_num(sols.q))  # (32, 8, 7, 4, 4)
    o = F[..., :3, 3]
    z0, z1 = F[..., 0, :3, 2], F[..., 1, :3, 2]
    S, E, W = o[..., 1, :], o[..., 2, :], o[..., 4, :]
    # elbow: above the shoulder-wrist line within the arm's plane (normal z1)
    perp = torch.linalg.cross(z1, W - S)
    perp = perp * _sign((perp * z0).sum(-1, keepdim=True))
    up = ((E - S) * perp).sum(-1) > 0
    # shoulder: the offset (z0 axis -> arm plane) lies right of the horizontal reach
    Wh = W - (W * z0).sum(-1, keepdim=True) * z0
    off = (Wh * z1).sum(-1, keepdim=True) * z1
    cross = (torch.linalg.cross(off, Wh - off) * z0).sum(-1)
    right = cross > 0
    # wrist: noflip where z4 . (z3 x z5) <= 0
    z3, z4, z5 = F[..., 3, :3, 2], F[..., 4, :3, 2], F[..., 5, :3, 2]
    noflip = (z4 * torch.linalg.cross(z3, z5)).sum(-1) <= 0
    labels = [lab.split("-") for lab in sols.branch]
    want_right = torch.tensor([lab[0] == "right" for lab in labels])
    want_up = torch.tensor([lab[1] == "up" for lab in labels])
    want_noflip = torch.tensor([lab[2] == "noflip" for lab in labels])
    # skip the near-degenerate cases where a label is not defined
    lat = torch.linalg.vector_norm(off, dim=-1)
    reach = torch.linalg.vector_norm(Wh - off, dim=-1)
    line = (torch.linalg.vector_norm(perp, dim=-1) * ((E - S) * perp).sum(-1).abs()) > 1e-6
    sin5 = torch.linalg.vector_norm(torch.linalg.cross(z3, z5), dim=-1)
    v = sols.valid
    m = v & (lat > 1e-3) & (reach > 1e-3)
    assert (right == want_right)[m].all()
    m = v & line
    assert (up == want_up)[m].all()
    m = v & (sin5 > 1e-6)
    assert (noflip == want_noflip)[m].all()


def test_puma_unreachable() -> None:
    robot = puma560_corke()
    T = torch.eye(4, dtype=torch.float64).repeat(3, 1, 1)
    T[0, :3, 3] = torch.tensor([2.0, 0.0, 0.6])  # beyond the reach
    T[1, :3, 3] = torch.tensor([0.05, 0.0, 0.2])  # inside the shoulder-offset cylinder
    T[2, :3, 3] = torch.tensor([0.0, 0.0, 3.0])
    sols = analytic(robot, T)
    assert not sols.valid.any()
    assert torch.isnan(sols.q).all()
    assert not sols.infinite.any()


def test_puma_stretched_arm() -> None:
    """Elbow straight: up and down coincide and both are valid."""
    robot = puma560_corke(limits=False)
    beta = math.atan2(0.4318, 0.0203)  # link 3's in-plane angle, atan2(-s3 d4, a3)
    q = torch.tensor([[0.3, 0.2, -beta, 0.4, 0.7, -0.2], [-1.0, 2.0, -beta, 1.0, -0.5, 2.0]])
    T = robot.fk(q.double())
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    assert sols.valid.all()
    q_ = sols.q.reshape(2, 2, 2, 2, 6)  # (target, shoulder, elbow, wrist, joint)
    torch.testing.assert_close(q_[:, :, 0], q_[:, :, 1], atol=1e-6, rtol=0)
    check_recovered(q.double(), sols, 1e-6)


def test_puma_shoulder_singularities() -> None:
    # lateral offset: the wrist centre on the offset cylinder, left and right coincide
    robot = puma560_corke(limits=False)
    u, w = 0.0203, 0.4318  # link 3 in the arm's plane: (a3, -s3 d4)
    q = torch.tensor([[0.5, PI / 2, math.atan2(u, w) - PI / 2, 0.3, 0.8, 0.1]], dtype=torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    assert sols.valid.all() and not sols.infinite.any()
    # no lateral offset: the wrist centre on the waist axis, infinitely many q1
    links = list(puma560().links)
    links[1] = dhkin.Revolute(a=0.4318, d=0.0)
    robot = dhkin.DHRobot(links)
    u, w = 0.0, -0.43307
    q = torch.tensor([[0.7, PI / 2, math.atan2(u, w) - PI / 2, 0.3, 0.8, 0.1]], dtype=torch.float64)
    T = robot.fk(q)
    assert robot.fk_all(q)[0, 4, :2, 3].abs().max() < 1e-12  # wrist centre on z0
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    assert sols.valid.any() and bool(sols.infinite)
    assert torch.isfinite(sols.q[sols.valid]).all()
    assert (sols.q[..., 0][sols.valid] == 0.0).all()  # the documented representative


def test_puma_wrist_singularity() -> None:
    robot = puma560_corke()
    q = torch.tensor([[0.3, 0.6, -2.0, 0.8, 0.0, 0.4], [0.3, 0.6, -2.0, -0.7, 0.0, -1.0]])
    T = robot.fk(q.double())
    for dtype, tol in ((torch.float64, TOL64), (torch.float32, 2e-5)):
        sols = analytic(robot, T.to(dtype))
        check_solutions(robot, T.to(dtype), sols, tol=tol)
        assert sols.valid.any(-1).all() and sols.infinite.all()
        assert torch.isfinite(sols.q[sols.valid]).all()
        sing = sols.valid & (sols.q[..., 4].abs() < 1e-3)  # the branches at the singularity
        assert sing.any(-1).all()
        # the documented representative: q4 = 0, and q6 takes up q4 + q6 (alpha4 = -alpha5)
        assert (sols.q[..., 3][sing] == 0.0).all()
        s46 = (sols.q[..., 3] + sols.q[..., 5]).double()
        want = (q[:, 3] + q[:, 5]).double().unsqueeze(-1).expand(2, 8)
        assert angle_diff(s46[sing], want[sing]).abs().max() < 1e-3


def test_puma_joint_limits_and_wrapping() -> None:
    robot = puma560_corke(limits=True)
    gen = torch.Generator().manual_seed(5)
    q = random_q(robot, 300, gen, torch.float64)
    sols = analytic(robot, robot.fk(q))
    lim = robot.qlim
    qv = sols.q[sols.valid]
    assert ((qv >= lim[:, 0]) & (qv <= lim[:, 1])).all()
    # q6 (range wider than 2 pi) takes the value in (-pi, pi] where two fit
    assert (qv[:, 5].abs() <= PI + 1e-12).all()
    # q2 in [-45, 225] deg: values above pi are kept (wrapped into the limits)
    assert (sols.valid.sum(-1) < 8).any()


# ------------------------------------------------------------------------ planar 2R
def test_2r_textbook_solutions() -> None:
    """a1 = a2 = 1, target (1, 1): q = (pi/2, -pi/2) elbow up and (0, pi/2) elbow down."""
    robot = planar([1.0, 1.0])
    sols = analytic(robot, position=torch.tensor([1.0, 1.0], dtype=torch.float64))
    assert sols.branch == ("up", "down") and sols.valid.all()
    torch.testing.assert_close(
        sols.q, torch.tensor([[PI / 2, -PI / 2], [0.0, PI / 2]], dtype=torch.float64)
    )


@pytest.mark.parametrize("tool", [None, "x", "planar", "general"])
def test_2r_roundtrip(tool: str | None) -> None:
    gen = torch.Generator().manual_seed(7)
    T_tool = None
    if tool == "x":
        T_tool = torch.eye(4, dtype=torch.float64)
        T_tool[0, 3] = 0.2
    elif tool == "planar":
        T_tool = torch.eye(4, dtype=torch.float64)
        T_tool[:2, 3] = torch.tensor([0.15, -0.3])
    elif tool == "general":
        T_tool = random_transform(gen)
    links = [
        dhkin.Revolute(a=0.7, d=0.1, theta=0.3, offset=-0.2, qlim=(-2.5, 2.5)),
        dhkin.Revolute(a=0.4, d=-0.05, offset=0.4),
    ]
    robot = dhkin.DHRobot(links, base=random_transform(gen), tool=T_tool)
    q = random_q(robot, 300, gen, torch.float64)
    T = robot.fk(q)
    for sols in (analytic(robot, T), analytic(robot, position=T[:, :3, 3])):
        check_solutions(robot, T, sols, pose=False)
        check_recovered(q, sols, 1e-7)


def test_2r_plane_coordinates() -> None:
    """(..., 2) targets are in the plane of the arm's base frame, at the arm's height."""
    base = torch.eye(4, dtype=torch.float64)
    base[:3, 3] = torch.tensor([1.0, 2.0, 3.0])
    robot = dhkin.DHRobot([dhkin.Revolute(a=1.0, d=0.5), dhkin.Revolute(a=0.5)], base=base)
    sols = analytic(robot, position=torch.tensor([1.2, 0.3], dtype=torch.float64))
    assert sols.valid.all()
    p = robot.fk(sols.q)[..., :3, 3]
    torch.testing.assert_close(p, torch.tensor([2.2, 2.3, 3.5], dtype=torch.float64).expand(2, 3))


def test_2r_elbow_sign_and_limits() -> None:
    gen = torch.Generator().manual_seed(8)
    robot = planar([0.6, 0.5])
    q = random_q(robot, 200, gen, torch.float64)
    sols = analytic(robot, robot.fk(q))
    assert (sols.q[:, 0, 1] <= 1e-12).all() and (sols.q[:, 1, 1] >= -1e-12).all()
    limited = dhkin.DHRobot([dhkin.Revolute(a=0.6), dhkin.Revolute(a=0.5, qlim=(0.0, PI))])
    q[:, 1] = q[:, 1].abs()
    sols = analytic(limited, limited.fk(q))
    assert not sols.valid[:, 0][q[:, 1] > 1e-6].any() and sols.valid[:, 1].all()


def test_2r_full_stretch_and_unreachable() -> None:
    robot = planar([0.6, 0.5])
    p = torch.tensor(
        [[1.1, 0.0, 0.0], [0.0, -1.1, 0.0], [0.1, 0.0, 0.0], [1.5, 0.0, 0.0], [0.5, 0.5, 0.2]],
        dtype=torch.float64,
    )
    sols = analytic(robot, position=p)
    # full stretch and fully folded: both branches valid and equal
    assert sols.valid[:3].all()
    assert angle_diff(sols.q[:3, 0], sols.q[:3, 1]).abs().max() < 1e-7
    # beyond the reach, and off the plane (z = 0.2)
    assert not sols.valid[3:].any() and torch.isnan(sols.q[3:]).all()
    # just beyond the reach, within / outside the tolerance
    s = analytic(
        robot,
        position=torch.tensor(
            [[1.1 + 1e-10, 0.0, 0.0], [1.1 + 1e-8, 0.0, 0.0]], dtype=torch.float64
        ),
    )
    assert s.valid[0].all() and not s.valid[1].any()


def test_2r_infinite_at_base() -> None:
    robot = planar([0.5, 0.5])
    sols = analytic(robot, position=torch.zeros(2, 3, dtype=torch.float64))
    assert sols.infinite.all() and sols.valid.all()
    torch.testing.assert_close(sols.q, torch.tensor([0.0, PI], dtype=torch.float64).expand(2, 2, 2))
    # a joint 1 limited away from 0: the representative is the closest value in the limits
    limited = dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(0.5, 2.0)), dhkin.Revolute(a=0.5)])
    sols = analytic(limited, position=torch.zeros(3, dtype=torch.float64))
    assert bool(sols.infinite) and (sols.q[:, 0] == 0.5).all()
    # a1 != a2: the base is unreachable
    assert not analytic(planar([0.5, 0.4]), position=torch.zeros(3)).valid.any()


# ------------------------------------------------------------------------ planar 3R
def test_3r_roundtrip_and_non_planar_goal() -> None:
    gen = torch.Generator().manual_seed(9)
    links = [
        dhkin.Revolute(a=0.5, d=0.1, offset=0.3),
        dhkin.Revolute(a=0.4, theta=-0.2),
        dhkin.Revolute(a=0.2, qlim=(-2.0, 2.0)),
    ]
    robot = dhkin.DHRobot(links, base=random_transform(gen), tool=random_transform(gen))
    q = random_q(robot, 300, gen, torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    assert sols.branch == ("up", "down")
    check_solutions(robot, T, sols)
    check_recovered(q, sols, 1e-7)
    # a goal rotated out of the plane has no solution
    tilt = torch.eye(4, dtype=torch.float64)
    tilt[1:3, 1:3] = torch.tensor([[math.cos(0.1), -math.sin(0.1)], [math.sin(0.1), math.cos(0.1)]])
    assert not analytic(robot, T @ tilt).valid.any()


# -------------------------------------------------------------------- general behaviour
@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_batch_shapes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    gen = torch.Generator().manual_seed(10)
    robot = puma560()
    n = math.prod(shape)
    q = random_q(robot, n, gen, torch.float64)
    T = robot.fk(q).to(dtype).reshape(*shape, 4, 4)
    sols = analytic(robot, T)
    assert sols.q.shape == (*shape, 8, 6) and sols.q.dtype == dtype
    assert sols.valid.shape == (*shape, 8) and sols.infinite.shape == shape
    assert sols.count.shape == shape
    # batched equals looped
    flat = T.reshape(n, 4, 4)
    for i in range(n):
        one = analytic(robot, flat[i])
        torch.testing.assert_close(one.q, sols.q.reshape(n, 8, 6)[i], equal_nan=True)
    arm = planar([0.5, 0.3])
    p = (torch.rand(*shape, 2, generator=gen, dtype=torch.float64) * 0.6).to(dtype)
    s2 = analytic(arm, position=p)
    assert s2.q.shape == (*shape, 2, 2) and s2.q.dtype == dtype


def test_large_batch_blocks_equal_small(monkeypatch: pytest.MonkeyPatch) -> None:
    mod = importlib.import_module("dhkin.ik._analytic")  # the module, not the function

    robot = puma560_corke()
    gen = torch.Generator().manual_seed(11)
    T = robot.fk(random_q(robot, 50, gen, torch.float64)).reshape(5, 10, 4, 4)
    ref = analytic(robot, T)
    monkeypatch.setattr(mod, "CHUNK", 7)
    assert mod.CHUNK == 7
    got = analytic(robot, T)
    torch.testing.assert_close(got.q, ref.q, equal_nan=True)
    assert torch.equal(got.valid, ref.valid)


def test_batched_parameters() -> None:
    gen = torch.Generator().manual_seed(12)
    base = puma560_corke(limits=False)
    d = base.d + torch.rand(3, 6, generator=gen, dtype=torch.float64) * 0.1 * torch.tensor(
        [1, 1, 1, 1, 0, 1.0]
    )
    robot = base.replace(d=d)
    q = random_q(base, 3, gen, torch.float64)
    T = robot.fk(q)  # (3, 4, 4): each target with its own table
    sols = analytic(robot, T)
    assert sols.q.shape == (3, 8, 6)
    for i in range(3):
        one = base.replace(d=d[i].tolist())
        torch.testing.assert_close(analytic(one, T[i]).q, sols.q[i], equal_nan=True)
    check_recovered(q, sols, 1e-7)
    # a batched base with a constant table
    bases = torch.stack([random_transform(gen) for _ in range(3)])
    robot = dhkin.DHRobot(base.links, base=bases)
    T = robot.fk(q)
    sols = analytic(robot, T)
    for i in range(3):
        one = dhkin.DHRobot(base.links, base=bases[i])
        torch.testing.assert_close(analytic(one, T[i]).q, sols.q[i], equal_nan=True)
    check_recovered(q, sols, 1e-7)


def test_wrap_matches_robot_rule() -> None:
    gen = torch.Generator().manual_seed(13)
    q = (torch.rand(2000, generator=gen, dtype=torch.float64) * 2 - 1) * 12.0
    for lo, hi in [(-PI, PI), (-0.8, 3.9), (-3.9, 0.8), (-7.0, 7.0), (0.5, 2.0), (-10.0, -4.0)]:
        robot = dhkin.DHRobot([dhkin.Revolute(a=1.0, qlim=(lo, hi))])
        want = robot.wrap_to_limits(q.unsqueeze(-1))[:, 0]
        got, ok = _wrap(q, lo, hi, 0.0)
        fits = robot.within_limits(want.unsqueeze(-1))
        assert ok is None or torch.equal(ok, fits)
        torch.testing.assert_close(got[fits], want[fits], atol=1e-12, rtol=0)
    robot = dhkin.DHRobot([dhkin.Revolute(a=1.0)])
    got, ok = _wrap(q, -math.inf, math.inf, 0.0)
    assert ok is None
    torch.testing.assert_close(got, robot.wrap_to_limits(q.unsqueeze(-1))[:, 0], atol=1e-12, rtol=0)


def test_no_closed_form_and_input_errors() -> None:
    ur_like = dhkin.DHRobot(
        [dhkin.Revolute(d=0.1, alpha=PI / 2)]
        + [dhkin.Revolute(a=0.4)] * 2
        + [
            dhkin.Revolute(d=0.1, alpha=PI / 2),
            dhkin.Revolute(d=0.1, alpha=-PI / 2),
            dhkin.Revolute(),
        ]
    )
    cases = [
        ur_like,
        dhkin.DHRobot([dhkin.Revolute(a=1.0), dhkin.Prismatic(a=1.0)]),
        dhkin.DHRobot([dhkin.Revolute(a=1.0)] * 2, convention="modified"),
        dhkin.DHRobot([dhkin.Revolute(a=1.0)] * 4),
        dhkin.DHRobot([dhkin.Revolute(a=1.0, alpha=0.3), dhkin.Revolute(a=1.0)]),
        dhkin.DHRobot([dhkin.Revolute(a=1.0), dhkin.Revolute(a=0.0)]),
    ]
    T = torch.eye(4, dtype=torch.float64)
    for robot in cases:
        with pytest.raises(NoClosedFormError, match=r"dhkin\.ik\.solve"):
            analytic(robot, T)
    robot = puma560()
    with pytest.raises(InputValueError):
        analytic(robot)
    with pytest.raises(InputValueError):
        analytic(robot, T, position=T[:3, 3])
    with pytest.raises(InputValueError, match="position"):
        analytic(robot, position=T[:3, 3])
    with pytest.raises(InputShapeError):
        analytic(robot, T[:3])
    with pytest.raises(InputDTypeError):
        analytic(robot, torch.eye(4, dtype=torch.int64))
    with pytest.raises(InputValueError):
        analytic(robot, torch.full((4, 4), math.nan))
    with pytest.raises(InputShapeError):
        analytic(planar([1.0, 1.0]), position=torch.zeros(4))
    # check=False skips the NaN check and still returns (all invalid)
    assert not analytic(robot, torch.full((4, 4), math.nan), check=False).valid.any()


@pytest.mark.parametrize("pose", [True, False])
def test_fused_residual_check_equals_fk_check(pose) -> None:
    """The generated FK residual test that validates branches decides as robot.fk does."""
    from dhkin.ik._analytic import _fk_ok, _thresholds

    robot = dhkin.load_robot("puma560_corke").replace(
        tool=torch.tensor(
            [[1.0, 0, 0, 0.0], [0, 0, -1.0, 0.05], [0, 1.0, 0, 0.1], [0, 0, 0, 1]],
            dtype=torch.float64,
        )
    )
    g = torch.Generator().manual_seed(7)
    k, B, tol = 3, 400, 1e-3
    q = torch.rand(6, k, B, generator=g, dtype=torch.float64) * 4 - 2
    T = robot.fk(q.permute(1, 2, 0))  # (k, B, 4, 4)
    goal = T[0].reshape(B, 16)[:, :12].clone()
    scale = 10.0 ** (-5.0 + 2.5 * torch.rand(B, 1, generator=g, dtype=torch.float64))
    goal += scale * torch.randn(B, 12, generator=g, dtype=torch.float64)  # straddles tol
    cand = torch.rand(k, B, generator=g) < 0.9
    got = _fk_ok(robot, list(q.unbind(0)), (k, B), cand, goal, pose, tol, None)
    E = (T.reshape(k, B, 16)[..., :12] - goal).square()
    tp, tr = _thresholds(tol)
    want = cand & (E[..., [3, 7, 11]].sum(-1) <= tp)
    if pose:
        want &= E[..., [0, 1, 2, 4, 5, 6, 8, 9, 10]].sum(-1) <= tr
    assert torch.equal(got, want)
    assert 0 < int(want.sum()) < int(cand.sum())  # both outcomes occur


@pytest.mark.parametrize("name", ["puma560_corke", "puma560"])
def test_fused_residual_check_of_joints_with_fewer_values(name) -> None:
    """Joints given at their distinct values per branch (q1 per shoulder, q2 and q3 per
    shoulder and elbow, the wrist per branch), broadcast inside the fused check, decide as
    robot.fk of the expanded (8, B) configurations does."""
    from dhkin.ik._analytic import _fk_ok, _thresholds

    robot = dhkin.load_robot(name)
    g = torch.Generator().manual_seed(3)
    B, tol = 300, 1e-3
    shapes = [(2, 1, 1, B)] + [(2, 2, 1, B)] * 2 + [(2, 2, 2, B)] * 3
    qs = [torch.rand(s, generator=g, dtype=torch.float64) * 4 - 2 for s in shapes]
    q = torch.stack([x.expand(2, 2, 2, B) for x in qs]).reshape(6, 8, B)
    T = robot.fk(q.permute(1, 2, 0))  # (8, B, 4, 4)
    goal = T[5].reshape(B, 16)[:, :12].clone()
    scale = 10.0 ** (-5.0 + 2.5 * torch.rand(B, 1, generator=g, dtype=torch.float64))
    goal += scale * torch.randn(B, 12, generator=g, dtype=torch.float64)  # straddles tol
    cand = torch.rand(8, B, generator=g) < 0.9
    got = _fk_ok(robot, qs, (2, 2, 2, B), cand, goal, True, tol, None)
    E = (T.reshape(8, B, 16)[..., :12] - goal).square()
    tp, tr = _thresholds(tol)
    want = cand & (E[..., [3, 7, 11]].sum(-1) <= tp)
    want &= E[..., [0, 1, 2, 4, 5, 6, 8, 9, 10]].sum(-1) <= tr
    assert torch.equal(got, want)
    assert 0 < int(want.sum()) < int(cand.sum())  # both outcomes occur


def test_fused_residual_check_with_a_constant_tool_point() -> None:
    """A tool point on the only joint's axis is a constant column; it broadcasts."""
    from dhkin.ik._analytic import _fk_ok

    tool = torch.eye(4, dtype=torch.float64)
    tool[2, 3] = 0.1
    robot = dhkin.DHRobot([dhkin.Revolute()], tool=tool)
    q = torch.tensor([[[0.0, 1.0, 2.0], [0.5, 1.5, 2.5]]], dtype=torch.float64)  # (1, 2, 3)
    goal = robot.fk(q[0, 0].unsqueeze(-1)).reshape(3, 16)[:, :12]
    cand = torch.ones(2, 3, dtype=torch.bool)
    got = _fk_ok(robot, [q[0]], (2, 3), cand, goal, True, 1e-6, None)
    assert got.tolist() == [[True, True, True], [False, False, False]]  # rotation differs
    got = _fk_ok(robot, [q[0]], (2, 3), cand, goal, False, 1e-6, None)
    assert got.all()  # the position is the same for every angle
