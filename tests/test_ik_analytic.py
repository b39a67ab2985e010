"""Closed-form IK (:func:`dhkin.ik.analytic`): planar 2R and 3R, the PUMA and UR families.

Properties: every valid branch reaches the target (FK residual), one branch returns the
configuration the target came from, invalid branches are NaN, singular and unreachable targets
give finite results with an honest validity mask. References: textbook 2R solutions, Robotics
Toolbox's ``Puma560.ikine_a`` and its symbolic closed form of the UR5 (independent
implementations), rtb's UR5 FK, the numeric ``ik.solve``, and the branch definitions checked
geometrically on the frames of ``fk_all``.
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
from random_poses import random_transform

import dhkin
from dhkin.errors import InputDTypeError, InputShapeError, InputValueError, NoClosedFormError
from dhkin.ik._analytic import _wrap, analytic, closed_form_family
from dhkin.ik._puma import PUMA_BRANCHES
from dhkin.ik._ur import UR_BRANCHES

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


def uniform(gen: torch.Generator, lo: float, hi: float) -> float:
    return lo + (hi - lo) * float(torch.rand((), generator=gen, dtype=torch.float64))


def random_table(
    gen: torch.Generator,
    d: list[float],
    a: list[float],
    alpha: list[float],
    *,
    limits: bool,
    frames: bool,
    name: str,
) -> dhkin.DHRobot:
    """Six revolute links with the given d, a, alpha and random theta, offsets, limits (if
    ``limits``), base and tool (if ``frames``), all drawn from ``gen``."""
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
    base = random_transform(gen, reach=0.5) if frames else None
    tool = random_transform(gen, reach=0.5) if frames else None
    return dhkin.DHRobot(links, base=base, tool=tool, name=name)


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
    return random_table(gen, d, a, alpha, limits=limits, frames=frames, name=f"puma_family_{seed}")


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


# ------------------------------------------------------------------------- UR family
# Universal Robots' published D-H tables (m; alpha1 = alpha4 = pi/2, alpha5 = -pi/2)
UR_TABLES = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
}


def ur_table(name: str, limits: tuple[float, float] | None = None) -> dhkin.DHRobot:
    """A UR arm written out from the manufacturer's table (independent of ur5.yaml)."""
    d1, a2, a3, d4, d5, d6 = UR_TABLES[name]
    d = [d1, 0.0, 0.0, d4, d5, d6]
    a = [0.0, a2, a3, 0.0, 0.0, 0.0]
    alpha = [PI / 2, 0.0, 0.0, PI / 2, -PI / 2, 0.0]
    links = [dhkin.Revolute(d=d[i], a=a[i], alpha=alpha[i], qlim=limits) for i in range(6)]
    return dhkin.DHRobot(links, name=name)


def random_ur(
    seed: int, *, frames: bool = True, limits: bool = False, d5_zero: bool = False
) -> dhkin.DHRobot:
    """A random table of the UR family: signs of the twists and lengths, the d column
    (lateral offsets d2, d3, d4), theta, offsets, base, tool, and the free a6 and alpha6."""
    gen = torch.Generator().manual_seed(seed)

    def sgn() -> float:
        return 1.0 if float(torch.rand((), generator=gen)) < 0.5 else -1.0

    alpha = [sgn() * PI / 2, 0.0, 0.0, sgn() * PI / 2, sgn() * PI / 2]
    alpha.append(uniform(gen, -PI, PI) if frames else 0.0)
    a = [0.0, uniform(gen, 0.2, 0.6) * sgn(), uniform(gen, 0.15, 0.6) * sgn(), 0.0, 0.0]
    a.append(uniform(gen, -0.1, 0.1) if frames else 0.0)
    d = [uniform(gen, -0.3, 0.3) for _ in range(6)]
    if d5_zero:
        d[4] = 0.0
    return random_table(gen, d, a, alpha, limits=limits, frames=frames, name=f"ur_family_{seed}")


def test_ur5_builtin_is_the_ur_family() -> None:
    robot = dhkin.load_robot("ur5")
    assert closed_form_family(robot) == "ur"
    mine = ur_table("ur5", limits=(-2 * PI, 2 * PI))
    torch.testing.assert_close(robot.d, mine.d, rtol=0, atol=1e-15)
    torch.testing.assert_close(robot.a, mine.a, rtol=0, atol=1e-15)
    torch.testing.assert_close(robot.alpha, mine.alpha, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["ur3", "ur5", "ur10"])
def test_ur_roundtrip(name: str) -> None:
    robot = dhkin.load_robot("ur5") if name == "ur5" else ur_table(name)
    gen = torch.Generator().manual_seed(21)
    q = random_q(robot, 500, gen, torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    assert sols.branch == UR_BRANCHES and sols.q.shape == (500, 8, 6)
    check_solutions(robot, T, sols)
    check_recovered(q, sols, 1e-7)
    assert not sols.infinite.any()
    # the wrist branch moves joint 5's centre by 2 d5, so not every target has all eight,
    # but most have
    assert sols.valid.float().mean() > 0.8


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans(), st.booleans())
def test_ur_family_random_tables(seed: int, limits: bool, d5_zero: bool) -> None:
    robot = random_ur(seed, limits=limits, d5_zero=d5_zero)
    assert closed_form_family(robot) == "ur"
    gen = torch.Generator().manual_seed(seed)
    q = random_q(robot, 64, gen, torch.float64)
    T = robot.fk(q)
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    check_recovered(q, sols, 1e-6)


def test_ur5_float32() -> None:
    robot = dhkin.load_robot("ur5")
    gen = torch.Generator().manual_seed(22)
    q = random_q(robot, 2000, gen, torch.float64)
    T = robot.fk(q).float()
    sols = analytic(robot, T)
    assert sols.q.dtype == torch.float32 and sols.valid.any(-1).all()
    check_solutions(robot, T, sols, tol=2e-5)
    # away from the elbow and wrist singularities the configuration comes back
    ok = (q[:, 2].sin().abs() > 0.1) & (q[:, 4].sin().abs() > 0.1)
    check_recovered(q.float(), sols, 5e-3, mask=ok)


def _rtb_ur5() -> Any:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rtb = pytest.importorskip("roboticstoolbox")
        ref = rtb.models.DH.UR5()
    assert abs(ref.links[0].d - 0.089459) < 1e-15  # rtb's d1; UR publishes 0.089159
    ref.links[0].d = 0.089159
    return ref


def test_ur5_targets_from_robotics_toolbox() -> None:
    """Poses made by rtb's UR5 (an independent FK of the table) are solved, and one branch
    gives back the joints rtb was given."""
    ref = _rtb_ur5()
    robot = dhkin.load_robot("ur5")
    q = np.random.default_rng(23).uniform(-PI, PI, (50, 6))
    T = torch.tensor(np.stack([ref.fkine(qi).A for qi in q]))
    sols = analytic(robot, T)
    check_solutions(robot, T, sols, tol=1e-9)
    check_recovered(torch.tensor(q), sols, 1e-7)


@pytest.mark.slow
def test_ur5_matches_robotics_toolbox_closed_form() -> None:
    """The valid branches are exactly the solutions of rtb's symbolic closed form for the
    UR5 (``analytic_ik().solve``, derived by rtb in ~30 s), as sets modulo 2 pi."""
    ref = _rtb_ur5()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ik = ref.analytic_ik()
    robot = dhkin.load_robot("ur5")
    q = np.random.default_rng(24).uniform(-PI, PI, (20, 6))
    T = robot.fk(torch.tensor(q))
    sols = analytic(robot, T)
    for i in range(len(q)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = torch.as_tensor(ik.solve(T[i].numpy()).q)
        ours = sols.q[i][sols.valid[i]]
        d = angle_diff(ours.unsqueeze(1), theirs.unsqueeze(0)).abs().amax(-1)  # (ours, theirs)
        assert len(theirs) > 0 and (d.amin(0) < 1e-7).all(), i  # each of theirs is ours
        assert (d.amin(1) < 1e-7).all(), i  # and each of ours is theirs


def test_ur5_agrees_with_numeric_ik() -> None:
    """10,000 targets, half reachable and half random poses in a 1 m box: a target that
    ik.solve reaches has a valid branch, and a target with a valid branch is one that
    ik.solve reaches (at its tolerances, 1e-4 m and 1e-3 rad, which analytic is given)."""
    robot = dhkin.load_robot("ur5")
    gen = torch.Generator().manual_seed(25)
    n = 5000
    q = random_q(robot, n, gen, torch.float64)
    T_reach = robot.fk(q)
    T_box = T_reach[torch.randperm(n, generator=gen)].clone()
    T_box[:, :3, 3] = torch.rand(n, 3, generator=gen, dtype=torch.float64) * 2 - 1
    T = torch.cat([T_reach, T_box])
    res = dhkin.ik.solve(robot, T, generator=torch.Generator().manual_seed(26))
    assert res.success[:n].float().mean() > 0.99
    # a target within a hair of the workspace boundary may go either way: compare with
    # analytic at half and twice the tolerances
    inner = analytic(robot, T, pos_tol=0.5e-4, rot_tol=0.5e-3).valid.any(-1)
    outer = analytic(robot, T, pos_tol=2e-4, rot_tol=2e-3).valid.any(-1)
    assert inner[:n].all()
    assert 0.2 < inner[n:].float().mean() < 0.8  # both outcomes are common
    assert not (res.success & ~outer).any()  # everything ik.solve reaches has a branch
    missed = inner & ~res.success  # ik.solve's local minima: rare ...
    assert int(missed.sum()) <= 0.002 * int(inner.sum())
    if missed.any():  # ... and ik.solve accepts the analytic branch there
        sols = analytic(robot, T[missed], pos_tol=0.5e-4, rot_tol=0.5e-3)
        first = sols.valid.float().argmax(-1)
        q0 = sols.q[torch.arange(len(first)), first]
        assert dhkin.ik.solve(robot, T[missed], q0=q0).success.all()


def test_ur_branch_labels_are_geometric() -> None:
    """Shoulder, wrist and elbow labels follow the documented geometry, whatever the signs."""
    for seed in range(12):
        robot = random_ur(seed, frames=False)
        gen = torch.Generator().manual_seed(seed)
        q = random_q(robot, 64, gen, torch.float64)
        sols = analytic(robot, robot.fk(q))
        F = robot.fk_all(torch.nan_to_num(sols.q))  # (64, 8, 7, 4, 4)
        o = F[..., :3, 3]
        z = F[..., :3, 2]
        z0, z1, z3, z4, z5 = z[..., 0, :], z[..., 1, :], z[..., 3, :], z[..., 4, :], z[..., 5, :]
        S, E, W3, W = o[..., 1, :], o[..., 2, :], o[..., 3, :], o[..., 5, :]
        labels = [lab.split("-") for lab in sols.branch]
        want_right = torch.tensor([lab[0] == "right" for lab in labels])
        want_wup = torch.tensor([lab[1] == "wristup" for lab in labels])
        want_eup = torch.tensor([lab[2] == "elbowup" for lab in labels])
        v = sols.valid
        # shoulder: the offset (z0 axis -> arm plane) lies right of the horizontal reach to o5
        Wh = W - (W * z0).sum(-1, keepdim=True) * z0
        off = (Wh * z1).sum(-1, keepdim=True) * z1
        right = (torch.linalg.cross(off, Wh - off) * z0).sum(-1) > 0
        lat = torch.linalg.vector_norm(off, dim=-1)
        reach = torch.linalg.vector_norm(Wh - off, dim=-1)
        m = v & (lat > 1e-3) & (reach > 1e-3)
        assert (right == want_right)[m].all()
        # wrist: up where z4 . (z3 x z5) <= 0
        trip = (z4 * torch.linalg.cross(z3, z5)).sum(-1)
        m = v & (trip.abs() > 1e-6)
        assert ((trip <= 0) == want_wup)[m].all()
        # elbow: above the line from the shoulder to o3, where o3 and o5 lie on the same
        # side of the vertical through the shoulder (in the arm's plane)
        side = torch.linalg.cross(z1, z0)  # horizontal, in the arm's plane
        same = ((W3 - S) * side).sum(-1) * ((W - S) * side).sum(-1) > 1e-6
        perp = torch.linalg.cross(z1, W3 - S)
        perp = perp * _sign((perp * z0).sum(-1, keepdim=True))
        above = ((E - S) * perp).sum(-1)
        m = v & same & (above.abs() > 1e-6)
        assert ((above > 0) == want_eup)[m].all()
        assert m.float().mean() > 0.5


def test_ur5_wrist_label_is_the_sign_of_q5() -> None:
    robot = dhkin.load_robot("ur5")
    gen = torch.Generator().manual_seed(27)
    sols = analytic(robot, robot.fk(random_q(robot, 200, gen, torch.float64)))
    up = torch.tensor(["wristup" in lab for lab in sols.branch])
    s5 = sols.q[..., 4].sin()
    v = sols.valid
    assert (s5[v & up] <= 0).all() and (s5[v & ~up] >= 0).all()


def test_ur_unreachable() -> None:
    robot = dhkin.load_robot("ur5")
    T = torch.eye(4, dtype=torch.float64).repeat(3, 1, 1)
    T[0, :3, 3] = torch.tensor([2.0, 0.0, 0.3])  # beyond the reach
    T[1, :3, 3] = torch.tensor([0.0, 0.05, 0.0823 + 0.3])  # o5 inside the offset cylinder
    T[2, :3, 3] = torch.tensor([0.0, 0.0, 3.0])
    sols = analytic(robot, T)
    assert not sols.valid.any()
    assert torch.isnan(sols.q).all()
    assert not sols.infinite.any()


@pytest.mark.parametrize("q5", [0.0, PI])
def test_ur5_wrist_singularity(q5: float) -> None:
    """Tool axis parallel to the shoulder axes: a continuum; every target still gets a
    valid representative (none is NaN), also near the edges of the elbow's reach, where
    setting q6 = 0 would leave joint 5's centre out of reach."""
    robot = dhkin.load_robot("ur5")
    gen = torch.Generator().manual_seed(28)
    q = random_q(robot, 300, gen, torch.float64)
    q[:100, 2] = torch.rand(100, generator=gen, dtype=torch.float64) * 0.2 - 0.1  # stretched
    q[100:150, 2] = PI - torch.rand(50, generator=gen, dtype=torch.float64) * 0.1  # folded
    q[:, 4] = q5
    T = robot.fk(q)
    for dtype, tol in ((torch.float64, TOL64), (torch.float32, 2e-5)):
        sols = analytic(robot, T.to(dtype))
        check_solutions(robot, T.to(dtype), sols, tol=tol)
        assert sols.valid.any(-1).all()
        if dtype == torch.float64:
            assert sols.infinite.all()
        else:  # float32 rounding puts a few exactly singular targets just off the singularity
            assert sols.infinite.float().mean() > 0.95
        assert torch.isfinite(sols.q[sols.valid]).all()
        # the representatives at the singularity: q5 = q5, and the same rotation about the
        # common axis, q2 + q3 + q4 ± q6, as the configuration the target came from
        sing = sols.valid & (angle_diff(sols.q[..., 4].double(), torch.tensor(q5)).abs() < 1e-3)
        assert sing.any(-1).all()
        pm = 1.0 if q5 == 0.0 else -1.0  # Rx(a4) Rz(q5) Rx(a5) = I or Rz(pi)-flip
        s = sols.q[..., 1:4].sum(-1).double() + pm * sols.q[..., 5].double()
        want = (q[:, 1:4].sum(-1) + pm * q[:, 5]).unsqueeze(-1).expand(300, 8)
        assert angle_diff(s[sing], want[sing]).abs().max() < 1e-3


def test_ur_shoulder_and_elbow_singularities() -> None:
    # no lateral offset (d2 + d3 + d4 = 0) and o5 on the waist axis: infinitely many q1
    links = list(ur_table("ur5").links)
    links[3] = dhkin.Revolute(d=0.0, alpha=PI / 2)
    robot = dhkin.DHRobot(links)
    gen = torch.Generator().manual_seed(29)
    q = random_q(robot, 2000, gen, torch.float64)
    T = robot.fk(q)
    o5 = robot.fk_all(q)[:, 5, :3, 3]
    # move each target so that o5 lands on z0 (translate the whole pose): still reachable?
    # instead pick configurations with o5 on z0 by solving q2 for it: keep those within 1e-12
    on_axis = torch.linalg.vector_norm(o5[:, :2], dim=-1) < 0.05
    assert on_axis.any()
    T_axis = T[on_axis].clone()
    T_axis[:, :2, 3] -= o5[on_axis, :2]  # o5 exactly on z0, the pose otherwise unchanged
    sols = analytic(robot, T_axis)
    check_solutions(robot, T_axis, sols)
    ok = sols.valid.any(-1)
    assert ok.float().mean() > 0.5 and sols.infinite[ok].all()
    assert (sols.q[..., 0][sols.valid] == 0.0).all()  # the documented representative
    # |a2| = |a3| and o3 on joint 2's axis: infinitely many q2
    links = list(ur_table("ur5").links)
    links[2] = dhkin.Revolute(a=-0.425)
    robot = dhkin.DHRobot(links)
    q = torch.tensor([[0.4, 0.7, PI, -0.3, 0.9, 0.2]], dtype=torch.float64)  # folded elbow
    T = robot.fk(q)
    assert robot.fk_all(q)[0, 3, :3, 3].sub(robot.fk_all(q)[0, 1, :3, 3]).norm() < 1e-12
    sols = analytic(robot, T)
    check_solutions(robot, T, sols)
    assert sols.valid.any() and bool(sols.infinite)
    # both elbows of the target's own shoulder and wrist take the representative q2 = 0
    # (the other wrist branch puts o3 elsewhere, off the axis)
    assert int(((sols.q[..., 1] == 0.0) & sols.valid).sum()) >= 2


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
        T_tool = random_transform(gen, reach=0.5)
    links = [
        dhkin.Revolute(a=0.7, d=0.1, theta=0.3, offset=-0.2, qlim=(-2.5, 2.5)),
        dhkin.Revolute(a=0.4, d=-0.05, offset=0.4),
    ]
    robot = dhkin.DHRobot(links, base=random_transform(gen, reach=0.5), tool=T_tool)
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
    robot = dhkin.DHRobot(
        links, base=random_transform(gen, reach=0.5), tool=random_transform(gen, reach=0.5)
    )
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
@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_batch_shapes(shape: tuple[int, ...], dtype: torch.dtype, name: str) -> None:
    gen = torch.Generator().manual_seed(10)
    robot = puma560() if name == "puma560" else dhkin.load_robot(name)
    n = math.prod(shape)
    q = random_q(robot, n, gen, torch.float64)
    T = robot.fk(q).to(dtype).reshape(*shape, 4, 4)
    sols = analytic(robot, T)
    assert sols.q.shape == (*shape, 8, 6) and sols.q.dtype == dtype
    assert sols.valid.reshape(n, 8).any(-1).all()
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


@pytest.mark.parametrize("name", ["puma560_corke", "ur5"])
def test_large_batch_blocks_equal_small(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    mod = importlib.import_module("dhkin.ik._analytic")  # the module, not the function

    robot = dhkin.load_robot(name)
    gen = torch.Generator().manual_seed(11)
    T = robot.fk(random_q(robot, 50, gen, torch.float64)).reshape(5, 10, 4, 4)
    ref = analytic(robot, T)
    monkeypatch.setattr(mod, "CHUNK", 7)
    assert mod.CHUNK == 7
    got = analytic(robot, T)
    torch.testing.assert_close(got.q, ref.q, equal_nan=True)
    assert torch.equal(got.valid, ref.valid)


@pytest.mark.parametrize("name", ["puma560_corke", "ur5"])
def test_batched_parameters(name: str) -> None:
    gen = torch.Generator().manual_seed(12)
    base = puma560_corke(limits=False) if name == "puma560_corke" else ur_table(name)
    free_d5 = 1.0 if name == "ur5" else 0.0  # the PUMA family needs d5 = 0
    d = base.d + torch.rand(3, 6, generator=gen, dtype=torch.float64) * 0.1 * torch.tensor(
        [1, 1, 1, 1, free_d5, 1.0]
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
    bases = torch.stack([random_transform(gen, reach=0.5) for _ in range(3)])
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
    def ur_like(alpha3: float = 0.0, a2: float = 0.4) -> dhkin.DHRobot:
        return dhkin.DHRobot(
            [
                dhkin.Revolute(d=0.1, alpha=PI / 2),
                dhkin.Revolute(a=a2),
                dhkin.Revolute(a=0.4, alpha=alpha3),
                dhkin.Revolute(d=0.1, alpha=PI / 2),
                dhkin.Revolute(d=0.1, alpha=-PI / 2),
                dhkin.Revolute(),
            ]
        )

    assert closed_form_family(ur_like()) == "ur"
    with pytest.raises(NoClosedFormError, match=r"neither the PUMA family .* nor the UR family"):
        analytic(ur_like(alpha3=0.3), torch.eye(4, dtype=torch.float64))
    with pytest.raises(NoClosedFormError, match="UR family with a2 = 0"):
        analytic(ur_like(a2=0.0), torch.eye(4, dtype=torch.float64))
    cases = [
        ur_like(alpha3=0.3),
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
    got = _fk_ok(robot, list(q.unbind(0)), (k, B), cand, goal, pose, (tol, tol), None)
    E = (T.reshape(k, B, 16)[..., :12] - goal).square()
    tp, tr = _thresholds(tol, tol)
    want = cand & (E[..., [3, 7, 11]].sum(-1) <= tp)
    if pose:
        want &= E[..., [0, 1, 2, 4, 5, 6, 8, 9, 10]].sum(-1) <= tr
    assert torch.equal(got, want)
    assert 0 < int(want.sum()) < int(cand.sum())  # both outcomes occur


@pytest.mark.parametrize("name", ["puma560_corke", "puma560", "ur5"])
def test_fused_residual_check_of_joints_with_fewer_values(name) -> None:
    """Joints given at their distinct values per branch (PUMA: q1 per shoulder, q2 and q3
    per shoulder and elbow, the wrist per branch; UR: q1 per shoulder, q5 and q6 per shoulder
    and wrist, q2 to q4 per branch), broadcast inside the fused check, decide as robot.fk of
    the expanded (8, B) configurations does."""
    from dhkin.ik._analytic import _fk_ok, _thresholds

    robot = dhkin.load_robot(name)
    g = torch.Generator().manual_seed(3)
    B, tol = 300, 1e-3
    if name == "ur5":
        shapes = [(2, 1, 1, B)] + [(2, 2, 2, B)] * 3 + [(2, 2, 1, B)] * 2
    else:
        shapes = [(2, 1, 1, B)] + [(2, 2, 1, B)] * 2 + [(2, 2, 2, B)] * 3
    qs = [torch.rand(s, generator=g, dtype=torch.float64) * 4 - 2 for s in shapes]
    q = torch.stack([x.expand(2, 2, 2, B) for x in qs]).reshape(6, 8, B)
    T = robot.fk(q.permute(1, 2, 0))  # (8, B, 4, 4)
    goal = T[5].reshape(B, 16)[:, :12].clone()
    scale = 10.0 ** (-5.0 + 2.5 * torch.rand(B, 1, generator=g, dtype=torch.float64))
    goal += scale * torch.randn(B, 12, generator=g, dtype=torch.float64)  # straddles tol
    cand = torch.rand(8, B, generator=g) < 0.9
    got = _fk_ok(robot, qs, (2, 2, 2, B), cand, goal, True, (tol, tol), None)
    E = (T.reshape(8, B, 16)[..., :12] - goal).square()
    tp, tr = _thresholds(tol, tol)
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
    got = _fk_ok(robot, [q[0]], (2, 3), cand, goal, True, (1e-6, 1e-6), None)
    assert got.tolist() == [[True, True, True], [False, False, False]]  # rotation differs
    got = _fk_ok(robot, [q[0]], (2, 3), cand, goal, False, (1e-6, 1e-6), None)
    assert got.all()  # the position is the same for every angle


# ---------------------------------------------------------------- tolerances and goals
def test_tolerances_pos_tol_and_rot_tol() -> None:
    """pos_tol bounds the position residual and rot_tol the rotation, each on its own."""
    arm3 = planar([0.5, 0.4, 0.2])
    q = torch.tensor([0.3, 0.5, -0.4], dtype=torch.float64)
    tilt = torch.eye(4, dtype=torch.float64)
    c, s_ = math.cos(1e-6), math.sin(1e-6)
    tilt[1:3, 1:3] = torch.tensor([[c, -s_], [s_, c]], dtype=torch.float64)
    T = arm3.fk(q) @ tilt  # tilted out of the plane by 1e-6 rad; the position is reachable
    assert not analytic(arm3, T).valid.any()
    assert analytic(arm3, T, rot_tol=2e-6).valid.all()
    assert not analytic(arm3, T, rot_tol=0.5e-6, pos_tol=1.0).valid.any()
    arm2 = planar([0.5, 0.4])
    p = torch.tensor([0.6, 0.3, 1e-6], dtype=torch.float64)  # 1e-6 m off the plane
    assert not analytic(arm2, position=p).valid.any()
    assert analytic(arm2, position=p, pos_tol=2e-6).valid.all()
    assert not analytic(arm2, position=p, pos_tol=0.5e-6, rot_tol=1.0).valid.any()
    for bad in (0.0, -1e-3, math.nan):
        with pytest.raises(InputValueError, match="pos_tol"):
            analytic(arm2, position=p, pos_tol=bad)
        with pytest.raises(InputValueError, match="rot_tol"):
            analytic(arm3, T, rot_tol=bad)


def test_tol_is_a_deprecated_alias() -> None:
    robot = planar([0.5, 0.4, 0.2])
    gen = torch.Generator().manual_seed(30)
    tilt = torch.eye(4, dtype=torch.float64)
    c, s_ = math.cos(3e-6), math.sin(3e-6)
    tilt[1:3, 1:3] = torch.tensor([[c, -s_], [s_, c]], dtype=torch.float64)
    T = robot.fk(random_q(robot, 20, gen, torch.float64)) @ tilt  # valid at 1e-5 only
    with pytest.deprecated_call(match="pos_tol"):
        old = analytic(robot, T, tol=1e-5)
    new = analytic(robot, T, pos_tol=1e-5, rot_tol=1e-5)
    torch.testing.assert_close(old.q, new.q, equal_nan=True, rtol=0, atol=0)
    assert torch.equal(old.valid, new.valid) and new.valid.any()
    assert not analytic(robot, T).valid.any()
    for kw in ({"pos_tol": 1e-5}, {"rot_tol": 1e-5}):
        with pytest.raises(InputValueError, match="tol"):
            analytic(robot, T, tol=1e-5, **kw)


@pytest.mark.parametrize("name", ["puma560", "ur5", "planar3r", "planar2r"])
def test_goal_must_be_a_rigid_transform(name: str) -> None:
    robot = dhkin.load_robot(name)
    gen = torch.Generator().manual_seed(31)
    T = robot.fk(random_q(robot, 4, gen, torch.float64))
    assert analytic(robot, T).valid.any(-1).all()
    scaled = T.clone()
    scaled[1, :3, :3] *= 1.5  # a rotation block scaled by 1.5
    with pytest.raises(InputValueError, match=r"T_goal: expected a rotation"):
        analytic(robot, scaled)
    with pytest.raises(InputValueError, match=r"T_goal: expected a rotation"):
        analytic(robot, scaled.float())
    mirrored = T.clone()
    mirrored[2, :3, 0] *= -1.0  # orthonormal with det -1
    with pytest.raises(InputValueError, match=r"T_goal: expected a rotation"):
        analytic(robot, mirrored)
    row = T.clone()
    row[0, 3, :] = torch.tensor([0.0, 0.0, 0.1, 1.0])  # a bad last row
    with pytest.raises(InputValueError, match=r"T_goal: .*last row"):
        analytic(robot, row)
    # within the documented tolerance (1e-6 per entry in float64) a goal is accepted
    near = T.clone()
    near[:, :3, :3] *= 1.0 + 2e-7
    analytic(robot, near)
    # check=False skips the check (hot loops): the branches then fail the FK test (the 2R
    # reads only the position)
    assert analytic(robot, scaled, check=False).valid[1].any() == (name == "planar2r")
