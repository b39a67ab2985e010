"""Differentiable rollouts of the vector envs: gradients through the kinematics, checked.

The gradient of a reach episode's summed reward with respect to its actions is checked against
finite differences (float64 ``torch.autograd.gradcheck``) with the clamp, away from the joint
limits; the joint clip's two gradients and :meth:`detach_state` are checked on their own.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import pytest
import torch

from dhkin_envs import vector


@pytest.fixture(autouse=True)
def _one_thread() -> Any:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _episode_return(envs: Any, seed: int, margins: list[float] | None = None):  # type: ignore[no-untyped-def]
    """The summed reward of one T-step episode as a function of its (T, N, n) actions."""

    def f(actions: torch.Tensor) -> torch.Tensor:
        envs.reset(seed=seed)
        total = actions.new_zeros(())
        for a in actions:
            _, reward, *_ = envs.step(a)
            total = total + reward.sum()
            if margins is not None:  # distance of every joint to its nearer limit
                q, (lo, hi) = envs.state.q.detach(), envs.state.limits[:2]
                margins.append(float(torch.minimum(q - lo, hi - q).min()))
        return total

    return f


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("dhkin/PlanarReach-v0", {}),
        ("dhkin/PumaReach-v0", {"orientation": True}),
        ("dhkin/PlanarReach-v0", {"accel_limit": True, "robot_randomization": {"a": 0.01}}),
    ],
)
def test_summed_reward_gradient_matches_finite_differences(
    env_id: str, kwargs: dict[str, Any]
) -> None:
    T, N = 6, 2
    envs = gym.make_vec(
        env_id,
        num_envs=N,
        dtype=torch.float64,
        differentiable=True,
        max_episode_steps=T,
        **kwargs,
    )
    n = envs.single_action_space.shape[0]
    # small actions (|a| < 1, so the action clip is inactive too)
    gen = torch.Generator().manual_seed(0)
    actions = 0.3 * torch.randn(T, N, n, dtype=torch.float64, generator=gen)
    actions = actions.clamp(-0.8, 0.8).requires_grad_()
    for seed in range(50):  # an episode whose joints stay 0.05 clear of every limit
        margins: list[float] = []
        _episode_return(envs, seed, margins)(actions.detach())
        if min(margins) > 0.05:
            break
    assert min(margins) > 0.05
    f = _episode_return(envs, seed)
    assert torch.autograd.gradcheck(f, (actions,), eps=1e-6, atol=1e-5, rtol=1e-4)
    # the gradient is not trivially zero
    (g,) = torch.autograd.grad(f(actions), actions)
    assert float(g.abs().min()) > 0.0


def test_outputs_carry_the_graph_only_when_differentiable() -> None:
    envs = gym.make_vec("dhkin/PlanarReach-v0", num_envs=3, differentiable=True)
    envs.reset(seed=0)
    a = torch.zeros(3, 2, requires_grad=True)
    obs, rew, _, _, info = envs.step(a)
    assert obs.requires_grad and rew.requires_grad and info["pos_err"].requires_grad
    plain = gym.make_vec("dhkin/PlanarReach-v0", num_envs=3)
    plain.reset(seed=0)
    obs, rew, _, _, _ = plain.step(a)
    assert not obs.requires_grad and not rew.requires_grad


def _push_to_limit(clip_gradient: str) -> tuple[torch.Tensor, float]:
    """Drive joint 0 of copy 0 into its upper limit, then d q0 / d a0 of the last step."""
    envs = vector.PlanarReachVectorEnv(
        num_envs=1, dtype=torch.float64, differentiable=True, clip_gradient=clip_gradient
    )
    envs.reset(seed=1)
    push = torch.tensor([[1.0, 0.0]], dtype=torch.float64)
    for _ in range(60):  # 3 rad/s * 0.05 s a step: at most 42 steps from -pi to pi
        envs.step(push)
    envs.detach_state()
    a = torch.tensor([[0.9, 0.2]], dtype=torch.float64, requires_grad=True)
    envs.step(a)
    q = envs.state.q
    (g,) = torch.autograd.grad(q[0, 0] + q[0, 1], a)
    hi = float(envs.state.limits[1][0])
    assert float(q[0, 0].detach()) == hi  # clipped forward values in either mode
    return g[0], envs.task.dt * float(envs.state.limits[2][0])


def test_joint_clip_gradient_clamp_or_straight_through() -> None:
    g, rate = _push_to_limit("clamp")
    assert float(g[0]) == 0.0  # against the limit: no gradient
    assert float(g[1]) == pytest.approx(rate)  # the free joint moves
    g, rate = _push_to_limit("straight_through")
    assert float(g[0]) == pytest.approx(rate)  # as if unclipped
    assert float(g[1]) == pytest.approx(rate)


def test_detach_state_cuts_the_graph_between_windows() -> None:
    envs = gym.make_vec("dhkin/PumaReach-v0", num_envs=2, differentiable=True)
    envs.reset(seed=0)
    a1 = torch.full((2, 6), 0.2, requires_grad=True)
    a2 = torch.full((2, 6), -0.1, requires_grad=True)
    envs.step(a1)
    _, r_linked, *_ = envs.step(a2)
    g1, g2 = torch.autograd.grad(r_linked.sum(), (a1, a2), allow_unused=True)
    assert g1 is not None and float(g1.abs().sum()) > 0 and g2 is not None
    envs.reset(seed=0)
    envs.step(a1)
    envs.detach_state()
    _, r_cut, *_ = envs.step(a2)
    torch.testing.assert_close(r_cut.detach(), r_linked.detach())  # same values
    g1, g2 = torch.autograd.grad(r_cut.sum(), (a1, a2), allow_unused=True)
    assert g1 is None and g2 is not None


def test_grind_reward_gradient_matches_finite_differences() -> None:
    """Grind's total reward over a few steps (its differentiable terms; GrindVectorEnv docs)."""
    T, N = 3, 2
    envs = gym.make_vec(
        "dhkin/Grind-v0", num_envs=N, dtype=torch.float64, differentiable=True, max_episode_steps=T
    )
    gen = torch.Generator().manual_seed(1)
    actions = (0.2 * torch.randn(T, N, 2, dtype=torch.float64, generator=gen)).requires_grad_()
    f = _episode_return(envs, seed=3)
    assert torch.autograd.gradcheck(f, (actions,), eps=1e-6, atol=1e-5, rtol=1e-4)
    (g,) = torch.autograd.grad(f(actions), actions)
    assert bool(torch.isfinite(g).all()) and float(g.abs().sum()) > 0.0
