"""Numeric IK (dhkin.ik.solve): success semantics, limits, seeds, shapes, robots."""

from __future__ import annotations

import math
import warnings

import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.ik._solve import solve, spd_solve

DEG = math.pi / 180.0
F64 = torch.float64


# ------------------------------------------------------------------------------- robots
def puma() -> dhkin.DHRobot:
    return seed_tables.seed_puma(qlim=seed_tables.SEED_QLIM)


def panda() -> dhkin.DHRobot:
    """rtb.models.DH.Panda(): modified D-H (a_{i-1}, alpha_{i-1} stored on link i), tool."""
    rows = [
        (0.333, 0.0, 0.0, (-2.8973, 2.8973)),
        (0.0, 0.0, -math.pi / 2, (-1.7628, 1.7628)),
        (0.316, 0.0, math.pi / 2, (-2.8973, 2.8973)),
        (0.0, 0.0825, math.pi / 2, (-3.0718, -0.0698)),
        (0.384, -0.0825, -math.pi / 2, (-2.8973, 2.8973)),
        (0.0, 0.0, math.pi / 2, (-0.0175, 3.7525)),
        (0.107, 0.088, math.pi / 2, (-2.8973, 2.8973)),
    ]
    c = math.sqrt(0.5)
    tool = torch.tensor([[c, c, 0, 0], [-c, c, 0, 0], [0, 0, 1, 0.103], [0, 0, 0, 1]], dtype=F64)
    links = [dhkin.Revolute(d=d, a=a, alpha=al, qlim=ql) for d, a, al, ql in rows]
    return dhkin.DHRobot(links, convention="modified", tool=tool, name="panda")


def planar(n: int) -> dhkin.DHRobot:
    lengths = [1.0, 0.8, 0.5][:n]
    return dhkin.DHRobot([dhkin.Revolute(a=a, qlim=(-3.0, 3.0)) for a in lengths], name=f"{n}r")


def rpr() -> dhkin.DHRobot:
    """Revolute, prismatic, continuous revolute."""
    return dhkin.DHRobot(
        [
            dhkin.Revolute(d=0.3, alpha=-math.pi / 2, qlim=(-2.0, 2.0)),
            dhkin.Prismatic(alpha=math.pi / 2, qlim=(0.1, 0.8)),
            dhkin.Revolute(a=0.2),
        ],
        name="rpr",
    )


def rtb_puma() -> object:
    """The same table in Robotics Toolbox (its Puma560 model uses another table)."""
    rtb = pytest.importorskip("roboticstoolbox")
    alpha = [-90, 0, 90, -90, 90, 0]
    a = [0, 0.4318, 0, 0, 0, 0]
    d = [0, 0.14909, 0, 0.43307, 0, 0.05625]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rtb.DHRobot([rtb.RevoluteDH(d=d[i], a=a[i], alpha=alpha[i] * DEG) for i in range(6)])


def sample(robot: dhkin.DHRobot, k: int, seed: int = 0, dtype: torch.dtype = F64) -> torch.Tensor:
    lim = robot.qlim.clone()
    lim[:, 0] = torch.where(torch.isfinite(lim[:, 0]), lim[:, 0], -math.pi)
    lim[:, 1] = torch.where(torch.isfinite(lim[:, 1]), lim[:, 1], math.pi)
    g = torch.Generator().manual_seed(seed)
    u = torch.rand(k, robot.n, generator=g, dtype=F64)
    return (lim[:, 0] + (lim[:, 1] - lim[:, 0]) * u).to(dtype)


def gen(seed: int = 1) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def rtb_errors(rtb_robot: object, q: torch.Tensor, T_goal: torch.Tensor) -> tuple[float, float]:
    """Largest position and rotation errors of q against T_goal by Robotics Toolbox's FK."""
    pos, rot = 0.0, 0.0
    for qi, Ti in zip(q.tolist(), T_goal.numpy(), strict=True):
        Tq = rtb_robot.fkine(qi).A  # type: ignore[attr-defined]
        pos = max(pos, float(((Tq[:3, 3] - Ti[:3, 3]) ** 2).sum() ** 0.5))
        c = (float((Tq[:3, :3].T @ Ti[:3, :3]).trace()) - 1.0) / 2.0
        rot = max(rot, math.acos(max(-1.0, min(1.0, c))))
    return pos, rot


# ------------------------------------------------------------------------ success semantics
def test_puma_reachable_targets_are_solved_inside_the_limits() -> None:
    r = puma()
    q_true = sample(r, 300)
    res = solve(r, r.fk(q_true), generator=gen())
    assert res.success.float().mean() >= 0.99
    assert bool(r.within_limits(res.q).all())
    ok = res.success
    assert float(res.pos_err[ok].max()) <= 1e-4 and float(res.rot_err[ok].max()) <= 1e-3
    # the reported errors are those of FK of the returned q
    T = r.fk(res.q)
    p_err = (T[:, :3, 3] - r.fk(q_true)[:, :3, 3]).norm(dim=-1)
    torch.testing.assert_close(res.pos_err, p_err)


def test_solutions_agree_with_robotics_toolbox_fk() -> None:
    ref = rtb_puma()
    r = puma()
    q_true = sample(r, 20, seed=3)
    T_goal = r.fk(q_true)
    res = solve(r, T_goal, generator=gen())
    assert bool(res.success.all())
    pos, rot = rtb_errors(ref, res.q, T_goal)
    assert pos <= 1.01e-4 and rot <= 1.01e-3


def test_unreachable_targets_fail_and_stay_inside_the_limits() -> None:
    r = puma()
    far = torch.tensor([[2.0, 0.0, 0.5], [0.0, 0.0, 3.0]], dtype=F64)
    res = solve(r, position=far, max_iters=30, generator=gen())
    assert not bool(res.success.any())
    assert bool(r.within_limits(res.q).all())
    # the closest approach: reach is about 0.93 m, so the error is the distance beyond it
    assert bool((res.pos_err > 0.9).all()) and bool(torch.isfinite(res.pos_err).all())
    torch.testing.assert_close(res.pos_err, (r.fk(res.q)[:, :3, 3] - far).norm(dim=-1))


def test_pose_reachable_only_outside_the_limits_is_not_a_success() -> None:
    # a 2R whose elbow may only bend one way: targets of the other elbow are unreachable
    arm = dhkin.DHRobot(
        [dhkin.Revolute(a=1.0, qlim=(-3.0, 3.0)), dhkin.Revolute(a=1.0, qlim=(0.1, 2.5))]
    )
    free = dhkin.DHRobot([dhkin.Revolute(a=1.0), dhkin.Revolute(a=1.0)])
    q_other = torch.tensor([[0.3, -1.2], [1.0, -0.5]], dtype=F64)  # elbow the wrong way
    T_goal = free.fk(q_other)
    res = solve(arm, T_goal, max_iters=40, generator=gen())  # full pose: the one solution is out
    assert not bool(res.success.any())
    assert bool(arm.within_limits(res.q).all())
    assert bool((res.rot_err > 1e-3).any() | (res.pos_err > 1e-4).any())
    # position only, the other elbow (inside the limits) reaches the same points
    res_p = solve(arm, position=T_goal[:, :3, 3], generator=gen())
    assert bool(res_p.success.all())
    assert bool((res_p.q[:, 1] > 0).all())


def test_reproducible_with_a_generator() -> None:
    r = puma()
    T_goal = r.fk(sample(r, 64, seed=5))
    a = solve(r, T_goal, generator=gen(7))
    b = solve(r, T_goal, generator=gen(7))
    torch.testing.assert_close(a.q, b.q, rtol=0, atol=0)
    assert torch.equal(a.iterations, b.iterations)
    c = solve(r, T_goal, generator=gen(8), init="random")
    assert c.success.float().mean() > 0.95


def test_warm_start_converges_in_few_iterations() -> None:
    r = puma()
    q_true = sample(r, 32, seed=2)
    res = solve(r, r.fk(q_true), q0=q_true + 0.02, generator=gen())
    assert bool(res.success.all())
    assert int(res.iterations.max()) <= 4
    exact = solve(r, r.fk(q_true), q0=q_true)
    assert int(exact.iterations.max()) == 0
    torch.testing.assert_close(exact.q, q_true)


def test_several_seeds_per_target() -> None:
    r = puma()
    T_goal = r.fk(sample(r, 16, seed=9))
    res = solve(r, T_goal, seeds=4, generator=gen())
    assert bool(res.success.all()) and res.q.shape == (16, 6)


# ------------------------------------------------------------------------- shapes, dtypes
def test_position_only_with_a_3_vector() -> None:
    arm = planar(2)
    res = solve(arm, position=torch.tensor([1.2, 0.5, 0.0], dtype=F64), generator=gen())
    assert res.q.shape == (2,) and res.success.shape == () and bool(res.success)
    assert res.iterations.dtype == torch.int64
    p = arm.fk(res.q)[:3, 3]
    torch.testing.assert_close(p, torch.tensor([1.2, 0.5, 0.0], dtype=F64), atol=1e-4, rtol=0)


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    r = puma()
    k = math.prod(shape)
    q_true = sample(r, k, seed=4, dtype=dtype).reshape(*shape, 6)
    T_goal = r.fk(q_true)
    res = solve(r, T_goal, generator=gen())
    assert res.q.shape == (*shape, 6) and res.q.dtype == dtype
    for t in (res.success, res.pos_err, res.rot_err, res.iterations):
        assert t.shape == shape
    assert res.pos_err.dtype == dtype
    assert bool(res.success.all())


def test_empty_batch() -> None:
    res = solve(puma(), torch.zeros(0, 4, 4, dtype=F64))
    assert res.q.shape == (0, 6) and res.success.shape == (0,)


def test_q0_broadcasts_against_the_targets() -> None:
    r = puma()
    q_true = sample(r, 6, seed=6).reshape(2, 3, 6)
    res = solve(r, r.fk(q_true[:, :1]), q0=q_true, generator=gen())  # (2, 1) goals, (2, 3) q0
    assert res.q.shape == (2, 3, 6) and bool(res.success.all())


# --------------------------------------------------------------------------------- robots
@pytest.mark.parametrize("n", [2, 3])
def test_planar_arms_position_and_pose(n: int) -> None:
    arm = planar(n)
    q_true = sample(arm, 40, seed=n)
    T_goal = arm.fk(q_true)
    res = solve(arm, position=T_goal[:, :3, 3], generator=gen())
    assert bool(res.success.all()) and bool(arm.within_limits(res.q).all())
    full = solve(arm, T_goal, generator=gen())  # planar poses are consistent: reachable
    assert full.success.float().mean() >= 0.95


def test_panda_modified_dh_seven_joints() -> None:
    r = panda()
    q_true = sample(r, 100, seed=11)
    res = solve(r, r.fk(q_true), generator=gen())
    assert res.success.float().mean() >= 0.99
    assert bool(r.within_limits(res.q).all())


def test_panda_against_robotics_toolbox() -> None:
    rtb = pytest.importorskip("roboticstoolbox")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = rtb.models.DH.Panda()
    r = panda()
    q_true = sample(r, 8, seed=12)
    T_goal = torch.stack([torch.from_numpy(ref.fkine(qi.tolist()).A) for qi in q_true])  # rtb's
    res = solve(r, T_goal, generator=gen())
    assert bool(res.success.all())
    pos, rot = rtb_errors(ref, res.q, T_goal)
    assert pos <= 1.01e-4 and rot <= 1.01e-3


def test_prismatic_and_continuous_joints() -> None:
    r = rpr()
    q_true = sample(r, 50, seed=13)
    res = solve(r, position=r.fk(q_true)[:, :3, 3], generator=gen())
    assert bool(res.success.all())
    assert bool(r.within_limits(res.q).all())
    cont = res.q[:, 2]
    assert bool(((cont > -math.pi) & (cont <= math.pi)).all())  # continuous: wrapped


def test_limited_revolute_values_inside_the_limits_are_kept() -> None:
    # joint 6 spans ±266°: a solution there may legitimately sit beyond ±180°
    r = puma()
    q_true = sample(r, 1, seed=0)
    q_true[0, 5] = 250.0 * DEG
    res = solve(r, r.fk(q_true), q0=q_true)
    assert float(res.q[0, 5]) == pytest.approx(250.0 * DEG)


# ---------------------------------------------------------------------- special points
def test_no_nan_at_singular_and_boundary_targets() -> None:
    arm = planar(2)
    stretched = torch.tensor([[1.8, 0.0, 0.0], [0.0, 1.8, 0.0], [1.9, 0.0, 0.0]], dtype=F64)
    res = solve(arm, position=stretched, max_iters=30, generator=gen())
    assert bool(torch.isfinite(res.q).all()) and bool(torch.isfinite(res.pos_err).all())
    assert bool(res.success[:2].all()) and not bool(res.success[2])
    r = puma()
    q_sing = torch.zeros(2, 6, dtype=F64)
    q_sing[1, 2] = 90.0 * DEG  # elbow straight (arm stretched); both have q5 = 0 (wrist)
    res = solve(r, r.fk(q_sing), generator=gen())
    assert bool(torch.isfinite(res.q).all()) and bool(res.success.all())
    # goal rotated by exactly pi from a seed: the rotation error has no sine axis there
    T = r.fk(q_sing[:1])
    flip = torch.diag(torch.tensor([-1.0, -1.0, 1.0, 1.0], dtype=F64))  # pi about tool z
    res = solve(r, T @ flip, q0=q_sing[:1], generator=gen())
    assert bool(torch.isfinite(res.q).all()) and bool(res.success.all())


def test_weights_shape_the_path_not_the_tolerances() -> None:
    r = puma()
    T_goal = r.fk(sample(r, 20, seed=14))
    res = solve(r, T_goal, weights=torch.tensor([1.0, 1.0, 1.0, 0.3, 0.3, 0.3]), generator=gen())
    assert bool(res.success.all())


def test_lm_rotation_error_is_the_log_map_also_near_pi() -> None:
    from scipy.spatial.transform import Rotation

    from dhkin.ik._solve import _pose_error

    rng = torch.Generator().manual_seed(5)
    R = torch.from_numpy(Rotation.random(64, random_state=1).as_matrix())
    rv = torch.randn(64, 3, generator=rng, dtype=F64)
    angle = torch.rand(64, generator=rng, dtype=F64) * math.pi
    angle[:8] = math.pi - torch.logspace(-12, -2, 8, dtype=F64)  # near and at pi
    angle[8] = math.pi
    rv = rv / rv.norm(dim=-1, keepdim=True) * angle[:, None]
    Rg = torch.from_numpy(Rotation.from_rotvec(rv.numpy()).as_matrix()) @ R  # R_goal R^T = exp(rv)
    T = torch.eye(4, dtype=F64).repeat(64, 1, 1)
    T[:, :3, :3] = R
    goal = torch.cat((torch.zeros(3, 64, dtype=F64), Rg.reshape(64, 9).t()))
    e, pos_err, rot_err = _pose_error(T, goal, True)
    torch.testing.assert_close(rot_err, angle, atol=1e-7, rtol=0)
    er = e[3:].t()
    same = (er - rv).norm(dim=-1) < 1e-6
    flipped = (er + rv).norm(dim=-1) < 1e-6  # at pi, u and -u are the same rotation
    assert bool((same | (flipped & (angle > math.pi - 1e-5))).all())
    assert bool(torch.isfinite(e).all()) and float(pos_err.abs().max()) == 0.0


def test_spd_solve_matches_linalg_solve() -> None:
    g = gen(3)
    for m in (2, 3, 6, 7):
        J = torch.randn(m, m, 50, generator=g, dtype=F64)
        A = (J.unsqueeze(1) * J.unsqueeze(0)).sum(dim=2) + 0.1 * torch.eye(m, dtype=F64)[..., None]
        b = torch.randn(m, 50, generator=g, dtype=F64)
        ref = torch.linalg.solve(A.permute(2, 0, 1), b.t()).t()
        torch.testing.assert_close(spd_solve(A.clone(), b.clone()), ref)


# ------------------------------------------------------------------------------- errors
def test_bad_inputs_raise_named_errors() -> None:
    r = puma()
    T = r.fk(torch.zeros(6, dtype=F64))
    with pytest.raises(InputValueError, match="T_goal, position"):
        solve(r, T, position=T[:3, 3])
    with pytest.raises(InputValueError, match="T_goal, position"):
        solve(r)
    with pytest.raises(InputShapeError, match="T_goal"):
        solve(r, T[:3])
    with pytest.raises(InputShapeError, match="position"):
        solve(r, position=torch.zeros(2, dtype=F64))
    with pytest.raises(InputShapeError, match="weights"):
        solve(r, T, weights=torch.ones(3))
    with pytest.raises(InputShapeError, match="q0"):
        solve(r, T, q0=torch.zeros(5, dtype=F64))
    with pytest.raises(InputValueError, match="init"):
        solve(r, T, init="best")  # type: ignore[arg-type]
    with pytest.raises(InputValueError, match="T_goal"):
        solve(r, T * float("nan"))
    assert issubclass(InputValueError, ValueError)


@pytest.mark.parametrize("dtype", [torch.float32, F64])
def test_goals_that_are_not_rigid_transforms_are_rejected(dtype: torch.dtype) -> None:
    """Issue 10: a scaled rotation (geodesic angle 0 to I) or a bad last row is no goal."""
    r = puma()
    T = r.fk(sample(r, 3, 5, dtype=dtype))
    scaled = T.clone()
    scaled[1, :3, :3] *= 1.5
    with pytest.raises(InputValueError, match=r"T_goal: expected a rotation"):
        solve(r, scaled)
    row = T.clone()
    row[2, 3, 0] = 0.1
    with pytest.raises(InputValueError, match=r"T_goal: expected .*last row \[0, 0, 0, 1\]"):
        solve(r, row)
    mirrored = T.clone()
    mirrored[0, :3, 2] *= -1.0  # orthonormal, det -1
    with pytest.raises(InputValueError, match="T_goal"):
        solve(r, mirrored)
    # within the documented tolerance (1e-6 in float64, 1e-4 in float32) is accepted
    tol = 1e-6 if dtype == F64 else 1e-4
    near = T.clone()
    near[0, 0, 0] += 0.3 * tol
    assert solve(r, near, generator=gen()).q.shape == (3, 6)
    solve(r, scaled, check=False)  # check=False skips the validation (hot loops)
