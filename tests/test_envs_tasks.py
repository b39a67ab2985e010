"""The task definitions: dynamics, goals, rewards, namespaces (NumPy = torch), batching."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import dhkin
import dhkin_envs
from dhkin_envs._xp import NUMPY, TorchNamespace, _on_floats
from dhkin_envs.tasks import (
    ReachGoalTask,
    ReachTask,
    integrate_joints,
    rotation_error,
    rotation_matrix,
)


def rngs(*seeds: int) -> list[np.random.Generator]:
    return [np.random.default_rng(s) for s in seeds]


def planar_fk(q: np.ndarray, a1: float = 0.5, a2: float = 0.5) -> np.ndarray:
    """Textbook 2R forward kinematics (independent of dhkin)."""
    q1, q2 = q[..., 0], q[..., 1]
    return np.stack(
        [a1 * np.cos(q1) + a2 * np.cos(q1 + q2), a1 * np.sin(q1) + a2 * np.sin(q1 + q2)], -1
    )


def test_single_env_draws_like_a_gymnasium_generator() -> None:
    env = gym.make("dhkin/PlanarReach-v0")
    obs, _ = env.reset(seed=11)
    task = ReachTask("planar2r", planar=True)
    state = task.reset(rngs(11), NUMPY)  # default_rng(seed) is Gymnasium's np_random(seed)
    assert np.array_equal(obs, task.observe(state)[0].astype(np.float32))
    q = np.arctan2(obs[2:4], obs[0:2])
    np.testing.assert_allclose(obs[8:10], planar_fk(q), atol=1e-6)
    # the scaled joints: planar2r's limits are ±π
    np.testing.assert_allclose(obs[4:6], q / np.pi, atol=1e-6)


def test_planar_observation_reward_success_by_hand() -> None:
    task = ReachTask("planar2r", planar=True, action_cost=0.25)
    s0 = task.reset(rngs(0), NUMPY)
    a = np.array([[0.3, -0.7]])
    s1, r, term, info = task.step(s0, a)
    q = s0.q + a * 3.0 * 0.05  # qdlim 3 rad/s, dt 0.05 s, away from the limits here
    np.testing.assert_allclose(s1.q, q, rtol=0, atol=1e-15)
    tool, goal = planar_fk(q), s0.goal
    d = np.linalg.norm(goal - tool, axis=-1)
    np.testing.assert_allclose(info["pos_err"], d, atol=1e-12)
    np.testing.assert_allclose(r, -d - 0.25 * np.sum(a * a, -1), atol=1e-12)
    assert info["is_success"].tolist() == (d <= 0.05).tolist() and not term.any()
    obs = task.observe(s1)[0]
    joints = [np.cos(q[0]), np.sin(q[0]), q[0] / np.pi, a[0]]  # limits ±π: q / π is in [-1, 1]
    expect = np.concatenate([*joints, tool[0], goal[0], goal[0] - tool[0]])
    np.testing.assert_allclose(obs, expect, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    q=st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
    qd=st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),
    a=st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),
    accel=st.booleans(),
)
def test_dynamics_limits(q: list[float], qd: list[float], a: list[float], accel: bool) -> None:
    lim = (
        np.array([-2.0, -1.0]),
        np.array([2.0, 1.5]),
        np.array([3.0, 2.0]),
        np.array([10.0, 4.0]),
    )
    q0 = np.clip(np.array([q]), lim[0], lim[1])
    v0 = np.array([qd]) * lim[2]  # a previous velocity is within the limits
    dt = 0.05
    q1, v1 = integrate_joints(NUMPY, q0, v0, np.array([a]), lim, dt, accel)
    assert np.all(q1 >= lim[0]) and np.all(q1 <= lim[1])  # clipped, never wrapped
    assert np.all(np.abs(v1) <= lim[2] + 1e-9)
    if accel:
        cmd = np.clip(np.array([a]) * lim[2], v0 - lim[3] * dt, v0 + lim[3] * dt)
    else:
        cmd = np.array([a]) * lim[2]
    np.testing.assert_allclose(q1, np.clip(q0 + cmd * dt, lim[0], lim[1]), atol=1e-12)


def test_joints_pinned_at_limits_do_not_wrap() -> None:
    task = ReachTask("planar2r", planar=True)
    s = task.reset(rngs(1), NUMPY)
    for _ in range(60):  # 60 * 0.15 rad > 2 pi
        s = task.step(s, np.ones((1, 2))).state
    np.testing.assert_allclose(s.q, [[math.pi, math.pi]])
    np.testing.assert_allclose(s.qd, 0.0, atol=1e-12)


def test_accel_limit_bounds_velocity_change() -> None:
    task = ReachTask("puma560", planar=False, accel_limit=True)
    s = task.reset(rngs(2), NUMPY)
    s1 = task.step(s, np.ones((1, 6))).state
    qddlim = task.robot.qddlim.numpy()
    np.testing.assert_allclose(np.abs(s1.qd[0]), qddlim * task.dt, rtol=1e-9)


@pytest.mark.parametrize("orientation", [False, True])
def test_goals_reachable_and_not_reached_at_start(orientation: bool) -> None:
    task = ReachTask("puma560", planar=False, orientation=orientation, success_tolerance=0.3)
    s = task.reset(rngs(*range(200)), NUMPY)
    pos, rot = task.errors(NUMPY, s.achieved, s.goal)
    assert not task.success(pos, rot).any()  # redrawn while already reached
    # each goal is FK of joints in the limits: numeric IK reaches it (independent check)
    goal_p = torch.from_numpy(s.goal[:20, :3])
    res = dhkin.ik.solve(task.robot, position=goal_p, seeds=4, pos_tol=1e-4)
    assert bool(res.success.all())


def test_rotation_error_matches_scipy() -> None:
    Ra = Rotation.random(64, random_state=1)
    Rb = Rotation.random(64, random_state=2)
    ma, mb = Ra.as_matrix(), Rb.as_matrix()
    a6 = np.concatenate([ma[:, :, 0], ma[:, :, 1]], -1)
    b6 = np.concatenate([mb[:, :, 0], mb[:, :, 1]], -1)
    expect = (Ra.inv() * Rb).magnitude()
    np.testing.assert_allclose(rotation_error(NUMPY, ma, mb), expect, atol=1e-9)
    np.testing.assert_allclose(rotation_matrix(NUMPY, a6), ma, atol=1e-12)
    task = ReachTask("puma560", planar=False, orientation=True)
    goal_a = np.concatenate([np.zeros((64, 3)), a6], -1)
    goal_b = np.concatenate([np.ones((64, 3)), b6], -1)
    pos, rot = task.errors(NUMPY, goal_a, goal_b)
    np.testing.assert_allclose(rot, expect, atol=1e-9)
    np.testing.assert_allclose(pos, np.sqrt(3.0), atol=1e-12)
    np.testing.assert_allclose(rotation_error(NUMPY, ma, ma), 0.0, atol=1e-7)
    t = TorchNamespace(torch.float64)
    x = torch.from_numpy(ma).requires_grad_()
    err = rotation_error(t, x, torch.from_numpy(ma))  # at the zero angle
    err.sum().backward()
    assert torch.isfinite(x.grad).all()


@pytest.mark.parametrize(
    ("task_kw", "draws"),
    [
        ({"robot": "planar2r", "planar": True}, {}),
        ({"robot": "puma560", "planar": False, "orientation": True}, {}),
        ({"robot": "puma560", "planar": False}, {"a": 0.005, "d": 0.005, "alpha": 0.01}),
    ],
)
def test_batch_equals_single_and_torch_equals_numpy(task_kw: dict, draws: dict) -> None:
    task = ReachTask(**task_kw, robot_randomization=draws or None)
    seeds = (3, 4, 5)
    t64 = TorchNamespace(torch.float64)
    batch = task.reset(rngs(*seeds), NUMPY)
    torch_b = task.reset(rngs(*seeds), t64)
    singles = [task.reset(rngs(s), NUMPY) for s in seeds]
    act_rng = np.random.default_rng(0)
    for _ in range(15):
        a = act_rng.uniform(-1.2, 1.2, (3, task.n))
        batch, r, _, info = task.step(batch, a)
        torch_b, rt, _, info_t = task.step(torch_b, torch.from_numpy(a))
        np.testing.assert_allclose(rt.numpy(), r, atol=1e-10)
        np.testing.assert_allclose(task.observe(torch_b).numpy(), task.observe(batch), atol=1e-10)
        assert np.array_equal(info_t["is_success"].numpy(), info["is_success"])
        for i, s in enumerate(singles):
            singles[i], ri, _, _ = task.step(s, a[i : i + 1])
            np.testing.assert_allclose(ri, r[i : i + 1], atol=1e-12)
            np.testing.assert_allclose(task.observe(singles[i]), task.observe(batch)[i : i + 1])


def test_robot_randomization_per_episode() -> None:
    std = {"a": 0.01, "d": 0.01}
    task = ReachTask("puma560", planar=False, robot_randomization=std)
    s = task.reset(rngs(0, 1, 2, 3), NUMPY)
    a = s.robot.a.numpy()
    nominal = task.robot.a.numpy()
    assert a.shape == (4, 6) and np.all(np.abs(a - nominal) > 0)
    assert 0.002 < np.std(a - nominal) < 0.03
    # the tool follows the perturbed table
    mine = s.robot.fk(torch.from_numpy(s.q))[:, :3, 3].numpy()
    np.testing.assert_allclose(s.achieved, mine, atol=1e-12)
    # the single env (rebuilt on floats) equals the batch's episode
    one = task.reset(rngs(2), NUMPY)
    np.testing.assert_allclose(one.achieved, s.achieved[2:3], atol=1e-12)
    np.testing.assert_allclose(one.goal, s.goal[2:3], atol=1e-12)
    env = gym.make("dhkin/PumaReach-v0", robot_randomization=std)
    o1, _ = env.reset(seed=0)
    o2, _ = env.reset(seed=0)
    assert np.array_equal(o1, o2)


def test_numpy_float_path_equals_dhkin() -> None:
    for name in ("planar2r", "puma560", "stanford"):
        robot = dhkin.load_robot(name)
        q = np.random.default_rng(0).uniform(-1, 1, (1, robot.n))
        qt = torch.from_numpy(q)
        assert np.array_equal(NUMPY.fk(robot, q), robot.fk(qt).numpy())
        assert np.array_equal(NUMPY.fk_all(robot, q), robot.fk_all(qt).numpy())
        assert np.array_equal(NUMPY.jacobian(robot, q), robot.jacobian(qt).numpy())
        # the fast path is taken (dhkin's chain still offers its float programs)
        assert _on_floats(robot, "fk", q, (1, 4, 4)) is not None


def test_goal_reward_exact_and_vectorised() -> None:
    for kw in ({"robot": "planar2r", "planar": True}, {"robot": "puma560", "planar": False}):
        for reward_type in ("sparse", "dense"):
            env = gym.make(
                "dhkin/PlanarReachGoal-v0" if kw["planar"] else "dhkin/PumaReachGoal-v0",
                reward_type=reward_type,
            )
            env.reset(seed=1)
            ach, des, rewards = [], [], []
            for _ in range(20):
                obs, r, *_ = env.step(env.action_space.sample())
                ach.append(obs["achieved_goal"])
                des.append(obs["desired_goal"])
                rewards.append(r)
                assert (
                    env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}) == r
                )
            batch = env.unwrapped.compute_reward(np.stack(ach), np.stack(des), [{}] * 20)
            assert batch.shape == (20,) and batch.tolist() == rewards
            if reward_type == "sparse":
                assert set(batch.tolist()) <= {0.0, -1.0}
                # relabelled with the achieved goal: success
                assert np.all(env.unwrapped.compute_reward(np.stack(ach), np.stack(ach), None) == 0)


def test_only_goal_envs_define_compute_reward() -> None:
    assert hasattr(dhkin_envs.PlanarReachGoalEnv, "compute_reward")
    assert hasattr(dhkin_envs.PumaReachGoalEnv, "compute_reward")
    assert not hasattr(dhkin_envs.PlanarReachEnv, "compute_reward")
    assert not hasattr(dhkin_envs.PumaReachEnv, "compute_reward")
    assert not hasattr(ReachGoalTask, "compute_reward")


def test_torch_step_is_differentiable() -> None:
    task = ReachTask("puma560", planar=False, orientation=True)
    xp = TorchNamespace(torch.float64)
    s = task.reset(rngs(0, 1), xp)
    a = torch.full((2, 6), 0.1, dtype=torch.float64, requires_grad=True)
    total = torch.zeros((), dtype=torch.float64)
    for _ in range(3):
        s, r, _, _ = task.step(s, a)
        total = total + r.sum()
    total.backward()
    assert a.grad is not None and torch.isfinite(a.grad).all() and a.grad.abs().sum() > 0


def test_goal_task_on_torch_float32_rewards_its_observed_goals() -> None:
    task = ReachGoalTask("puma560", planar=False, orientation=True, reward_type="dense")
    xp = TorchNamespace(torch.float32)
    s = task.reset(rngs(0, 1, 2, 3), xp)
    s, r, _, _ = task.step(s, torch.full((4, 6), 0.3))
    obs = task.observe(s)
    assert obs["achieved_goal"].dtype == torch.float32 and r.dtype == torch.float32
    again = task.goal_reward(xp, obs["achieved_goal"], obs["desired_goal"])
    assert torch.equal(r, again)


def test_compute_reward_through_sb3_env_method() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make("dhkin/PlanarReachGoal-v0")])
    obs = venv.reset()
    ach = np.repeat(obs["achieved_goal"], 5, axis=0)
    des = np.repeat(obs["desired_goal"], 5, axis=0)
    out = venv.env_method("compute_reward", ach, des, [{}] * 5, indices=[0])
    assert isinstance(out, list) and len(out) == 1
    assert isinstance(out[0], np.ndarray) and out[0].shape == (5,)
    assert np.all(out[0] == -1.0)  # a goal is never reached at the start
