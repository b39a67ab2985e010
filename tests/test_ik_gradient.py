"""Gradient IK (dhkin.ik.gradient): success rates, loss terms, independence, limits, errors."""

from __future__ import annotations

import warnings

import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.ik import gradient, losses
from dhkin.ik._losses import ResidualTerm

F64 = torch.float64
S = torch.linspace(0.0, 1.0, 6, dtype=F64)  # points along each link


def planar3() -> dhkin.DHRobot:
    return dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-3.0, 3.0)) for _ in range(3)], name="3r")


def puma() -> dhkin.DHRobot:
    return seed_tables.seed_puma(qlim=seed_tables.SEED_QLIM)


def uniform(robot: dhkin.DHRobot, k: int, seed: int, dtype: torch.dtype = F64) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    lim = robot.qlim.to(dtype)
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * torch.rand(k, robot.n, generator=g, dtype=dtype)


def gen(seed: int = 1) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def recomputed_success(robot: dhkin.DHRobot, q: torch.Tensor, T_goal: torch.Tensor) -> torch.Tensor:
    """Success by FK of q, independently of the result: both tolerances and the limits."""
    T = robot.fk(q)
    pos = (T[..., :3, 3] - T_goal[..., :3, 3]).norm(dim=-1)
    rot = dhkin.geodesic_angle(T[..., :3, :3], T_goal[..., :3, :3])
    return (pos <= 1e-4) & (rot <= 1e-3) & robot.within_limits(q)


# --------------------------------------------------------------------------- success rates
@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma560", "panda", "ur5", "planar3r"])
def test_default_arguments_solve_99_percent_of_1000_reachable_poses(name: str) -> None:
    """Issue 10 §1: with default arguments, >= 99% of FK(random q inside the limits)."""
    r = dhkin.load_robot(name)
    T = r.fk(uniform(r, 1000, 0))
    res = gradient(r, T, generator=gen())
    assert float(res.success.double().mean()) >= 0.99
    assert torch.equal(res.success, recomputed_success(r, res.q, T))  # never a false success
    assert bool(r.within_limits(res.q).all())


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_default_arguments_solve_small_batches(name: str) -> None:
    r = dhkin.load_robot(name)
    T = r.fk(uniform(r, 60, 3))
    res = gradient(r, T, generator=gen(4))
    assert float(res.success.double().mean()) >= 0.95
    assert torch.equal(res.success, recomputed_success(r, res.q, T))


def test_position_goal_from_default_seeds() -> None:
    arm = planar3()
    goal = arm.fk(uniform(arm, 40, 0))[:, :3, 3]
    res = gradient(arm, position=goal, generator=gen())
    assert res.q.shape == (40, 3) and res.success.shape == (40,)
    assert bool(res.success.all())
    assert bool(arm.within_limits(res.q).all())
    torch.testing.assert_close(res.pos_err, (arm.fk(res.q)[:, :3, 3] - goal).norm(dim=-1))


@pytest.mark.parametrize("optimizer", ["lm", "adam"])
def test_pose_goal_near_the_seed(optimizer: str) -> None:
    r = puma()
    q_true = uniform(r, 4, 2)
    q0 = (q_true + 0.1).clamp(r.qlim[:, 0], r.qlim[:, 1])
    res = gradient(r, r.fk(q_true), q0=q0, steps=300, optimizer=optimizer)  # type: ignore[arg-type]
    assert res.success.float().mean() >= 0.75
    ok = res.success
    assert float(res.pos_err[ok].max()) <= 1e-4 and float(res.rot_err[ok].max()) <= 1e-3


# ------------------------------------------------------------------------------- obstacles
def link_points(robot: dhkin.DHRobot, q: torch.Tensor) -> torch.Tensor:
    """Six points along each link, (..., 6 n, 3), from the frame origins of fk_all."""
    o = robot.fk_all(q)[..., :3, 3]
    pts = o[..., :-1, None, :] + S[:, None] * (o[..., 1:, None, :] - o[..., :-1, None, :])
    return pts.flatten(-3, -2)


def obstacle_case(
    robot: dhkin.DHRobot, k: int, radius: float, pose: bool
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Targets with one sphere each that a known solution (the true q) clears by radius + 3 cm.

    The sphere sits on the arm of another solution (the one ``ik.solve`` finds), at its link
    point farthest from the true arm; targets where that point is not clear of the true arm by
    radius + 3 cm are dropped. Returns the true q (K, n), goals (K, 4, 4), centres (K, 3).
    """
    q = uniform(robot, k, 0)
    T = robot.fk(q)
    goal = {"T_goal": T} if pose else {"position": T[:, :3, 3]}
    plain = dhkin.ik.solve(robot, generator=gen(2), **goal)  # type: ignore[arg-type]
    p_true, p_plain = link_points(robot, q), link_points(robot, plain.q)
    gap, i = torch.cdist(p_plain, p_true).amin(dim=-1).max(dim=-1)
    keep = plain.success & (gap > radius + 0.03)
    centre = p_plain[torch.arange(k), i]
    return q[keep], T[keep], centre[keep]


@pytest.mark.parametrize(
    ("name", "pose", "form"),
    [
        ("planar3r", False, "scalar"),
        ("planar3r", True, "residual"),
        ("puma560", True, "scalar"),
        pytest.param("ur5", True, "scalar", marks=pytest.mark.slow),
    ],
)
def test_obstacle_penalty_reaches_the_pose_and_clears_the_sphere(
    name: str, pose: bool, form: str
) -> None:
    """Issue 10 §1: >= 95% reach the pose where a collision-free solution exists, clear of it."""
    r = dhkin.load_robot(name)
    radius = 0.08
    q_true, T, centre = obstacle_case(r, 80, radius, pose)
    assert q_true.shape[0] >= 25
    # the known solution is clear, and the one found without the penalty is not
    assert bool(((link_points(r, q_true) - centre[:, None]).norm(dim=-1) > radius).all())

    def depth(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return torch.relu(radius + 0.02 - (link_points(r, q) - centre[:, None]).norm(dim=-1))

    def keep_out(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:  # docs/ik.md's penalty
        return 100.0 * (depth(q, T) ** 2).sum(dim=-1)

    term = keep_out if form == "scalar" else losses.residual(depth, weight=100.0)
    goal = {"T_goal": T} if pose else {"position": T[:, :3, 3]}
    res = gradient(r, loss=term, generator=gen(), **goal)  # type: ignore[arg-type]
    assert float(res.success.double().mean()) >= 0.95
    clearance = (link_points(r, res.q) - centre[:, None]).norm(dim=-1).amin(dim=-1)
    assert bool((clearance[res.success] > radius).all())
    if pose:
        assert torch.equal(res.success, recomputed_success(r, res.q, T))


def test_obstacle_penalty_moves_the_arm_around_a_sphere() -> None:
    """The planar example of docs/ik.md: the plain solution passes through the sphere."""
    arm = planar3()
    goal = torch.tensor([0.9, 0.6, 0.0], dtype=F64)
    plain = gradient(arm, position=goal, q0=torch.tensor([0.0, 0.3, 0.3], dtype=F64))
    assert bool(plain.success)
    centre = link_points(arm, plain.q)[9] + torch.tensor([0.0, 0.05, 0.0], dtype=F64)
    radius = 0.12
    assert float((link_points(arm, plain.q) - centre).norm(dim=-1).min()) < radius

    def keep_out(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        dist = (link_points(arm, q) - centre).norm(dim=-1)
        return 100.0 * (torch.relu(radius + 0.02 - dist) ** 2).sum(dim=-1)

    res = gradient(arm, position=goal, loss=keep_out, generator=gen(0))
    assert bool(res.success)
    assert float((link_points(arm, res.q) - centre).norm(dim=-1).min()) > radius


# -------------------------------------------------------------------------- independence
@pytest.mark.parametrize("optimizer", ["lm", "adam", "lbfgs"])
@pytest.mark.parametrize("with_term", [False, True])
def test_each_problem_is_solved_independently_of_the_batch(optimizer: str, with_term: bool) -> None:
    """Issue 10 §1: a batch gives what one-at-a-time solves give, for every optimiser."""
    r = dhkin.load_robot("ur5")
    q_true = uniform(r, 5, 7)
    T = r.fk(q_true)
    centre = r.fk_all(q_true)[:, 3, :3, 3] + 0.3  # one sphere per target, beside the arm

    def away(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        dist = (link_points(r, q) - centre[: q.shape[0]][:, None]).norm(dim=-1)
        return 10.0 * (torch.relu(0.15 - dist) ** 2).sum(dim=-1)

    def one_term(i: int) -> object:
        def term(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
            dist = (link_points(r, q) - centre[i]).norm(dim=-1)
            return 10.0 * (torch.relu(0.15 - dist) ** 2).sum(dim=-1)

        return term

    steps = 40 if optimizer == "adam" else 200
    q0 = q_true + 0.05 if optimizer == "adam" else None  # Adam: warm start, no restarts
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)

        def run(i: slice | int) -> dhkin.ik.IKResult:
            term = (away if isinstance(i, slice) else one_term(i)) if with_term else None
            return gradient(
                r,
                T[i],
                q0=None if q0 is None else q0[i],
                loss=term,  # type: ignore[arg-type]
                steps=steps,
                optimizer=optimizer,  # type: ignore[arg-type]
                generator=gen(3),
            )

        batch = run(slice(None))
        single = [run(i) for i in range(5)]
    q_one = torch.stack([s.q for s in single])
    torch.testing.assert_close(batch.q, q_one, atol=1e-8, rtol=0)
    assert torch.equal(batch.success, torch.stack([s.success for s in single]))
    assert torch.equal(batch.iterations, torch.stack([s.iterations for s in single]))
    if optimizer != "adam":
        assert bool(batch.success.all())
    if optimizer == "lm" and not with_term:  # nor on its position in the batch
        rev = gradient(r, T.flip(0), generator=gen(3), steps=steps)
        torch.testing.assert_close(rev.q.flip(0), batch.q, atol=1e-8, rtol=0)


def test_lbfgs_is_a_deprecated_alias_of_lm() -> None:
    r = dhkin.load_robot("planar3r")
    T = r.fk(uniform(r, 4, 1))
    with pytest.warns(DeprecationWarning, match="lbfgs"):
        old = gradient(r, T, optimizer="lbfgs", generator=gen())  # type: ignore[arg-type]
    new = gradient(r, T, optimizer="lm", generator=gen())
    assert torch.equal(old.q, new.q)


# ------------------------------------------------------------------------ limits and errors
def test_unreachable_goal_is_not_a_success_and_q_stays_inside_the_limits() -> None:
    arm = planar3()
    goal = torch.tensor([[3.0, 0.0, 0.0]], dtype=F64)
    q0 = torch.tensor([[1.0, 1.0, 1.0]], dtype=F64)
    res = gradient(arm, position=goal, q0=q0, steps=100)
    assert not bool(res.success.any())
    assert bool(arm.within_limits(res.q).all())
    assert 1.5 - 1e-9 <= float(res.pos_err[0]) < 1.501  # reach 1.5 m: about the nearest


def test_pose_reachable_only_outside_the_limits_is_not_a_success() -> None:
    free = dhkin.load_robot("planar3r")
    narrow = dhkin.DHRobot([dhkin.Revolute(a=float(a), qlim=(-1.0, 1.0)) for a in free.a])
    T = free.fk(torch.tensor([[3.0, 0.0, 0.0]], dtype=F64))
    res = gradient(narrow, T, generator=gen())
    assert not bool(res.success.any())
    assert bool(narrow.within_limits(res.q).all())


@pytest.mark.parametrize("name", ["puma560", "planar3r"])
def test_no_nan_at_singular_targets_and_seeds(name: str) -> None:
    r = dhkin.load_robot(name)
    if name == "puma560":  # wrist singular (q5 = 0), stretched arm, both at once
        q = torch.tensor(
            [[0.3, -0.5, 0.4, 1.0, 0.0, 0.2], [0.0, -1.5708, 1.5708, 0.0, 0.7, 0.0]], dtype=F64
        )
        q = torch.cat((q, torch.tensor([[0.0, -1.5708, 1.5708, 0.0, 0.0, 0.0]], dtype=F64)))
    else:  # stretched, folded back onto itself
        q = torch.tensor([[0.0, 0.0, 0.0], [0.5, 3.14159, 0.0], [1.0, 0.0, 3.14159]], dtype=F64)
    q = q.clamp(r.qlim[:, 0], r.qlim[:, 1])
    T = r.fk(q)
    for q0 in (None, q):  # from the table, and seeded at the singular configuration itself
        res = gradient(r, T, q0=q0, generator=gen())
        assert bool(torch.isfinite(res.q).all()) and bool(torch.isfinite(res.pos_err).all())
        assert bool(torch.isfinite(res.rot_err).all())
        assert torch.equal(res.success, recomputed_success(r, res.q, T))
        assert bool(res.success.all())


def test_loss_without_goal_reports_no_success() -> None:
    arm = planar3()

    def reach_up(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return -T[..., 1, 3]  # as high as possible

    res = gradient(arm, loss=reach_up, q0=torch.zeros(3, dtype=F64), steps=150)
    assert not bool(res.success) and bool(torch.isnan(res.pos_err))
    assert float(arm.fk(res.q)[1, 3]) > 1.4  # reach 1.5 m
    res = gradient(
        arm, loss=reach_up, q0=torch.zeros(3, dtype=F64), steps=150, lr=0.1, optimizer="adam"
    )
    assert float(arm.fk(res.q)[1, 3]) > 1.0


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
@pytest.mark.parametrize("dtype", [torch.float32, F64])
def test_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    r = dhkin.load_robot("puma560")
    k = 1
    for s in shape:
        k *= s
    q = uniform(r, k, 11, dtype).reshape(*shape, 6)
    T = r.fk(q)
    res = gradient(r, T, generator=gen())
    assert res.q.shape == (*shape, 6) and res.q.dtype == dtype
    for t in (res.success, res.pos_err, res.rot_err, res.iterations):
        assert t.shape == shape
    assert res.pos_err.dtype == dtype and res.iterations.dtype == torch.int64
    assert bool(res.success.all())
    # q0 broadcasts against the goals
    near = gradient(r, T, q0=q.reshape(-1, 6)[0].clone(), generator=gen())
    assert near.q.shape == (*shape, 6)


def test_weights_shape_the_path_not_the_tolerances() -> None:
    r = dhkin.load_robot("ur5")
    T = r.fk(uniform(r, 10, 4))
    w = torch.tensor([1.0, 1.0, 1.0, 0.1, 0.1, 0.1], dtype=F64)
    res = gradient(r, T, weights=w, generator=gen())
    assert bool(res.success.all())
    assert torch.equal(res.success, recomputed_success(r, res.q, T))


def test_reproducible_with_a_generator() -> None:
    r = dhkin.load_robot("panda")
    T = r.fk(uniform(r, 6, 3))
    a = gradient(r, T, generator=gen(3))
    b = gradient(r, T, generator=gen(3))
    assert torch.equal(a.q, b.q)


# ----------------------------------------------------------------------------- loss terms
def test_loss_terms_are_composable_callables() -> None:
    r = puma()
    q = uniform(r, 3, 4)
    T = r.fk(q)
    assert torch.allclose(losses.pose(T)(q, T), torch.zeros(3, dtype=F64), atol=1e-12)
    assert torch.allclose(losses.position(T[:, :3, 3])(q, T), torch.zeros(3, dtype=F64))
    assert torch.allclose(losses.seed_distance(q)(q, T), torch.zeros(3, dtype=F64))
    at_limit = r.qlim[:, 1].expand(3, 6)
    barrier = losses.joint_limits(r, margin=0.1)(at_limit, T)
    torch.testing.assert_close(barrier, torch.full((3,), 6.0, dtype=F64))  # 1 per joint at a limit
    # the pose term is differentiable with finite gradients at a rotation of pi
    flip = torch.diag(torch.tensor([1.0, -1.0, -1.0, 1.0], dtype=F64))
    qq = q.clone().requires_grad_(True)
    losses.pose(T @ flip)(qq, r.fk(qq)).sum().backward()
    assert qq.grad is not None and bool(torch.isfinite(qq.grad).all())


def test_residual_terms_are_the_sum_of_their_squared_rows() -> None:
    r = puma()
    q = uniform(r, 4, 5)
    T = r.fk(q)
    Tg = r.fk(uniform(r, 4, 6))
    for term in (losses.pose(Tg), losses.position(Tg[:, :3, 3]), losses.seed_distance(q + 1)):
        assert isinstance(term, ResidualTerm)
        rows = term.rows(q, T)
        torch.testing.assert_close(term(q, T), (rows * rows).sum(dim=-1))
    half = losses.residual(lambda q, T: q[..., :2], weight=4.0)
    torch.testing.assert_close(half(q, T), 4.0 * (q[:, :2] ** 2).sum(dim=-1))
    # weighted pose rows: sqrt(w) e, so that the loss is sum w e^2
    w = torch.tensor([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], dtype=F64)
    torch.testing.assert_close(
        losses.pose(Tg, weights=w).rows(q, T), w.sqrt() * losses.pose(Tg).rows(q, T)
    )
    with pytest.raises(InputValueError, match="weight"):
        losses.residual(lambda q, T: q, weight=-1.0)
    with pytest.raises(InputValueError, match="rows"):
        ResidualTerm(3.0)  # type: ignore[arg-type]


def test_residual_rows_pass_gradcheck() -> None:
    """float64 gradcheck of the built-in residual rows through FK (also near a half turn)."""
    r = puma()
    q = uniform(r, 2, 8).requires_grad_(True)
    Tg = r.fk(uniform(r, 2, 9))
    c, sn = torch.cos(torch.tensor(3.04, dtype=F64)), torch.sin(torch.tensor(3.04, dtype=F64))
    rx = torch.eye(4, dtype=F64)
    rx[1, 1], rx[1, 2], rx[2, 1], rx[2, 2] = c, -sn, sn, c
    half_turn = r.fk(q.detach()) @ rx  # 3.04 rad from the pose at q
    lim_q = (r.qlim[:, 1] - 0.02).expand(2, 6).clone().requires_grad_(True)
    for goal in (Tg, half_turn):
        term = losses.pose(goal)
        assert torch.autograd.gradcheck(lambda x, t=term: t.rows(x, r.fk(x)), (q,))
    pos = losses.position(Tg[:, :3, 3])
    assert torch.autograd.gradcheck(lambda x: pos.rows(x, r.fk(x)), (q,))
    lim = losses.joint_limits(r, margin=0.05)
    assert torch.autograd.gradcheck(lambda x: lim.rows(x, r.fk(x)), (lim_q,))


def test_goals_that_are_not_rigid_transforms_are_rejected() -> None:
    """Issue 10 §3: a scaled rotation (geodesic angle 0) or a bad last row is no goal."""
    r = dhkin.load_robot("puma560")
    T = r.fk(uniform(r, 2, 1))
    scaled = T.clone()
    scaled[0, :3, :3] *= 1.5
    with pytest.raises(InputValueError, match="T_goal: expected a rotation"):
        gradient(r, scaled)
    row = T.clone()
    row[1, 3, :] = torch.tensor([0.0, 0.2, 0.0, 1.0], dtype=F64)
    with pytest.raises(InputValueError, match=r"last row \[0, 0, 0, 1\]"):
        gradient(r, row)
    for opt in ("lm", "adam"):
        with pytest.raises(InputValueError, match="T_goal"):
            gradient(r, scaled, optimizer=opt)  # type: ignore[arg-type]


def test_bad_inputs() -> None:
    arm = planar3()
    T = arm.fk(torch.zeros(3, dtype=F64))
    with pytest.raises(InputValueError, match="T_goal, position"):
        gradient(arm, T, position=T[:3, 3])
    with pytest.raises(InputValueError, match="loss"):
        gradient(arm)
    with pytest.raises(InputValueError, match="optimizer"):
        gradient(arm, T, optimizer="sgd")  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="weights"):
        gradient(arm, T, weights=torch.ones(3))
    with pytest.raises(InputShapeError, match="q0"):
        gradient(arm, T, q0=torch.zeros(2, dtype=F64))
    with pytest.raises(InputValueError, match="loss\\[1\\]"):
        gradient(arm, T, loss=[losses.seed_distance(torch.zeros(3)), 3.0])  # type: ignore[list-item]
    with pytest.raises(InputValueError, match="restart_after"):
        gradient(arm, T, restart_after=0)
    with pytest.raises(InputValueError, match="T_goal"):
        gradient(arm, T * float("nan"))


@pytest.mark.slow
def test_calibration_recovers_a2_and_d4_from_measured_poses() -> None:
    """The calibration example of docs/ik.md: Adam on the D-H table through FK."""
    true = puma()
    q = uniform(true, 50, 0)
    T_meas = true.fk(q)
    a, d = true.a.clone(), true.d.clone()
    a[1] += 0.02
    d[3] -= 0.015
    a_hat, d_hat = a.requires_grad_(True), d.requires_grad_(True)
    model = true.replace(a=a_hat, d=d_hat)
    opt = torch.optim.Adam([a_hat, d_hat], lr=4e-3)
    for _ in range(150):
        opt.zero_grad()
        T = model.fk(q)
        loss = ((T[:, :3, 3] - T_meas[:, :3, 3]) ** 2).sum(-1).mean()
        loss = loss + ((T[:, :3, :3] - T_meas[:, :3, :3]) ** 2).sum((-1, -2)).mean()
        loss.backward()
        opt.step()
    assert float(a_hat[1].detach()) == pytest.approx(0.4318, abs=1e-4)
    assert float(d_hat[3].detach()) == pytest.approx(0.43307, abs=1e-4)
    torch.testing.assert_close(a_hat.detach(), true.a, atol=1e-4, rtol=0)
    torch.testing.assert_close(d_hat.detach(), true.d, atol=1e-4, rtol=0)
