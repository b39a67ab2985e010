"""IK controllers as policies: SB3's predict, observation-only, success rates."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from controller_episodes import batch_success
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import dhkin_envs
from dhkin.errors import InputShapeError, InputValueError
from dhkin_envs import AnalyticIKController, NumericIKController

Controller = type[AnalyticIKController] | type[NumericIKController]


@pytest.fixture(autouse=True)
def one_torch_thread() -> Iterator[None]:
    """The batched task steps small torch kernels: one thread is fastest on shared cores."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def success_rate(env_id: str, cls: Controller, episodes: int, **kwargs: Any) -> float:
    """Final-step success over seeded episodes 0..episodes-1, run as one batch of the task.

    Episode i of the batch is the single env's episode reset with seed i (tested in
    test_envs_tasks); observations are rounded to float32 as the env hands them out.
    """
    env = gym.make(env_id, **kwargs)
    return batch_success(env, cls(env), episodes)


CASES = [
    ("dhkin/PlanarReach-v0", {}),
    ("dhkin/PumaReach-v0", {}),
    ("dhkin/PumaReach-v0", {"orientation": True}),
    ("dhkin/PlanarReachGoal-v0", {}),
    ("dhkin/PumaReachGoal-v0", {}),
    ("dhkin/PumaReachGoal-v0", {"orientation": True}),
]
IDS = [f"{i.split('/')[1]}{'-orientation' if k else ''}" for i, k in CASES]


@pytest.mark.slow
@pytest.mark.parametrize("cls", [AnalyticIKController, NumericIKController])
@pytest.mark.parametrize(("env_id", "kwargs"), CASES, ids=IDS)
def test_success_rate_500_episodes(env_id: str, kwargs: dict[str, Any], cls: Controller) -> None:
    # 500 episodes in one batch; measured 0.5-3.6 s per case (12 cases) on the shared 2 cores
    assert success_rate(env_id, cls, 500, **kwargs) >= 0.99


def test_success_rate_quick() -> None:
    assert success_rate("dhkin/PlanarReach-v0", AnalyticIKController, 100) >= 0.99
    assert success_rate("dhkin/PumaReach-v0", AnalyticIKController, 20, orientation=True) >= 0.95


@pytest.mark.slow
@pytest.mark.parametrize("cls", [AnalyticIKController, NumericIKController])
def test_under_randomization_and_accel_limit(cls: Controller) -> None:
    # the controllers know the nominal table only; the episode's robot is perturbed
    rate = success_rate(
        "dhkin/PlanarReach-v0", cls, 60, robot_randomization={"a": 0.005}, accel_limit=True
    )
    assert rate >= 0.95


@pytest.mark.parametrize("cls", [AnalyticIKController, NumericIKController])
def test_predict_interface(cls: Controller) -> None:
    env = gym.make("dhkin/PumaReach-v0")
    ctrl = cls(env)
    obs, _ = env.reset(seed=0)
    action, state = ctrl.predict(obs)
    assert action.shape == (6,) and action.dtype == np.float32 and state.shape == (1, 12)
    assert env.action_space.contains(action)
    batch = np.stack([obs, obs, obs])
    actions, states = ctrl.predict(batch, None, np.ones(3, bool), deterministic=True)
    assert actions.shape == (3, 6) and states.shape == (3, 12)
    np.testing.assert_array_equal(actions, np.stack([action] * 3))
    with pytest.raises(InputShapeError, match="observation"):
        ctrl.predict(obs[:5])


def test_sees_only_the_observation() -> None:
    # a controller built on one env instance drives another instance's episodes
    builder = gym.make("dhkin/PumaReachGoal-v0")
    ctrl = AnalyticIKController(builder)
    env = gym.make("dhkin/PumaReachGoal-v0")
    wins = 0
    for seed in range(3):
        obs, _ = env.reset(seed=100 + seed)
        state, start = None, np.ones(1, bool)
        for _ in range(200):
            action, state = ctrl.predict(obs, state, start)
            start[:] = False
            obs, _, _, _, info = env.step(action)
        wins += info["is_success"]
    assert wins == 3


def test_works_with_sb3_evaluate_policy() -> None:
    venv = DummyVecEnv([lambda: Monitor(gym.make("dhkin/PlanarReach-v0"))] * 2)
    venv.seed(0)
    ctrl = AnalyticIKController(venv.envs[0])
    episode_rewards, _ = evaluate_policy(ctrl, venv, n_eval_episodes=4, return_episode_rewards=True)
    assert len(episode_rewards) == 4
    # a random policy's return is far lower
    assert np.mean(episode_rewards) > -20.0


def test_rejects_unsupported_envs() -> None:
    with pytest.raises(InputValueError, match="NumericIKController"):
        AnalyticIKController(gym.make("dhkin/PlanarReach-v0", robot="planar3r"))
    assert success_rate("dhkin/PlanarReach-v0", NumericIKController, 20, robot="planar3r") >= 0.95
    with pytest.raises(InputValueError, match="dhkin_envs env"):
        NumericIKController(gym.make("CartPole-v1"))
    assert dhkin_envs.Controller is not None
