"""Gradient IK (dhkin.ik.gradient): goals, loss terms, limits, success semantics, calibration."""

from __future__ import annotations

import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.ik._gradient import gradient, losses

F64 = torch.float64


def planar3() -> dhkin.DHRobot:
    return dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-3.0, 3.0)) for _ in range(3)], name="3r")


def puma() -> dhkin.DHRobot:
    return seed_tables.seed_puma(qlim=seed_tables.SEED_QLIM)


def uniform(robot: dhkin.DHRobot, k: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    lim = robot.qlim
    return lim[:, 0] + (lim[:, 1] - lim[:, 0]) * torch.rand(k, robot.n, generator=g, dtype=F64)


def test_position_goal_from_random_seeds() -> None:
    arm = planar3()
    goal = arm.fk(uniform(arm, 8, 0))[:, :3, 3]
    res = gradient(arm, position=goal, steps=300, generator=torch.Generator().manual_seed(1))
    assert res.q.shape == (8, 3) and res.success.shape == (8,)
    assert res.success.float().mean() >= 0.75
    assert bool(arm.within_limits(res.q).all())
    torch.testing.assert_close(res.pos_err, (arm.fk(res.q)[:, :3, 3] - goal).norm(dim=-1))


@pytest.mark.parametrize("optimizer", ["adam", "lbfgs"])
def test_pose_goal_near_the_seed(optimizer: str) -> None:
    r = puma()
    q_true = uniform(r, 4, 2)
    q0 = (q_true + 0.1).clamp(r.qlim[:, 0], r.qlim[:, 1])
    res = gradient(r, r.fk(q_true), q0=q0, steps=300, optimizer=optimizer)  # type: ignore[arg-type]
    assert res.success.float().mean() >= 0.75
    ok = res.success
    assert float(res.pos_err[ok].max()) <= 1e-4 and float(res.rot_err[ok].max()) <= 1e-3


def test_obstacle_penalty_moves_the_arm_around_a_sphere() -> None:
    arm = planar3()
    goal = torch.tensor([0.9, 0.6, 0.0], dtype=F64)
    s = torch.linspace(0.0, 1.0, 6, dtype=F64)

    def points(q: torch.Tensor) -> torch.Tensor:
        o = arm.fk_all(q)[..., :3, 3]
        return o[..., :-1, None, :] + s[:, None] * (o[..., 1:, None, :] - o[..., :-1, None, :])

    plain = gradient(arm, position=goal, q0=torch.tensor([0.0, 0.3, 0.3], dtype=F64))
    assert bool(plain.success)
    center = points(plain.q)[1, 3] + torch.tensor([0.0, 0.05, 0.0], dtype=F64)
    radius = 0.12
    assert float((points(plain.q) - center).norm(dim=-1).min()) < radius  # plain one collides

    def keep_out(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        dist = (points(q) - center).norm(dim=-1)
        return 100.0 * (torch.relu(radius + 0.02 - dist) ** 2).sum(dim=(-1, -2))

    seeds = -3.0 + 6.0 * torch.rand(16, 3, generator=torch.Generator().manual_seed(0), dtype=F64)
    res = gradient(arm, position=goal, loss=[keep_out], q0=seeds, steps=300)
    clearance = (points(res.q) - center).norm(dim=-1).amin(dim=(-1, -2))
    assert bool(res.success.any())
    assert bool((clearance[res.success] > radius).all())


def test_unreachable_goal_is_not_a_success_and_q_stays_inside_the_limits() -> None:
    arm = planar3()
    goal = torch.tensor([[3.0, 0.0, 0.0]], dtype=F64)
    q0 = torch.tensor([[1.0, 1.0, 1.0]], dtype=F64)
    res = gradient(arm, position=goal, q0=q0, steps=100)
    assert not bool(res.success.any())
    assert bool(arm.within_limits(res.q).all())
    seed_err = float((arm.fk(q0)[0, :3, 3] - goal[0]).norm())
    assert 1.5 - 1e-9 <= float(res.pos_err[0]) < seed_err  # reach is 1.5 m: closer, not there


def test_loss_without_goal_reports_no_success() -> None:
    arm = planar3()

    def reach_up(q: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        return -T[..., 1, 3]  # as high as possible

    res = gradient(arm, loss=reach_up, q0=torch.zeros(3, dtype=F64), steps=150, lr=0.1)
    assert not bool(res.success) and bool(torch.isnan(res.pos_err))
    assert float(arm.fk(res.q)[1, 3]) > 1.0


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


def test_reproducible_with_a_generator() -> None:
    arm = planar3()
    goal = torch.tensor([[0.8, 0.4, 0.0], [0.2, 1.0, 0.0]], dtype=F64)
    a = gradient(arm, position=goal, steps=40, generator=torch.Generator().manual_seed(3))
    b = gradient(arm, position=goal, steps=40, generator=torch.Generator().manual_seed(3))
    assert torch.equal(a.q, b.q)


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
