"""The SB3 adapter (dhkin_envs.sb3.SB3VecEnv) against SB3's own DummyVecEnv of single envs.

DummyVecEnv over ``gym.make`` envs seeded ``seed + i`` is the reference: same-step autoreset,
``terminal_observation``, ``TimeLimit.truncated`` and ``is_success`` must agree with it step by
step (float64 vector env, so values agree to float32 rounding).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO, SAC, HerReplayBuffer
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import dhkin_envs  # noqa: F401  (registers the ids)
from dhkin.errors import InputValueError
from dhkin_envs.sb3 import SB3VecEnv

SAME = AutoresetMode.SAME_STEP


pytestmark = pytest.mark.usefixtures("one_thread")  # small ops: threads only contend


def _adapter(env_id: str, n: int, **kwargs: Any) -> SB3VecEnv:
    return SB3VecEnv(gym.make_vec(env_id, num_envs=n, autoreset_mode=SAME, **kwargs))


def _close(a: Any, b: Any) -> None:
    if isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            _close(a[k], b[k])
        return
    np.testing.assert_allclose(np.asarray(a, np.float64), np.asarray(b), rtol=1e-6, atol=1e-7)


def test_rejects_other_autoreset_modes_and_non_vector_envs() -> None:
    with pytest.raises(InputValueError, match="SAME_STEP"):
        SB3VecEnv(gym.make_vec("dhkin/PlanarReach-v0", num_envs=2))
    with pytest.raises(InputValueError, match="VectorEnv"):
        SB3VecEnv(gym.make("dhkin/PlanarReach-v0"))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        (
            "dhkin/PlanarReach-v0",
            {"max_episode_steps": 9, "terminate_on_success": True, "success_tolerance": 0.45},
        ),
        ("dhkin/PumaReachGoal-v0", {"max_episode_steps": 5}),
    ],
)
def test_same_step_autoreset_matches_dummy_vec_env(env_id: str, kwargs: dict[str, Any]) -> None:
    N, T = 5, 30
    ours = _adapter(env_id, N, dtype=torch.float64, **kwargs)
    ref = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(N)])
    ours.seed(13)
    ref.seed(13)
    _close(ours.reset(), ref.reset())
    assert ours.reset_infos == [{} for _ in range(N)]
    rng = np.random.default_rng(0)
    seen = {"terminated": 0, "truncated": 0}
    for _ in range(T):
        a = rng.uniform(-1, 1, (N, *ours.action_space.shape)).astype(np.float32)
        obs, rew, done, infos = ours.step(a)
        obs_r, rew_r, done_r, infos_r = ref.step(a)
        _close(obs, obs_r)
        _close(rew, rew_r)
        _close(rew, rew_r)
        assert rew.dtype == np.float32 and done.dtype == np.bool_
        np.testing.assert_array_equal(done, done_r)
        for i in range(N):
            if not done[i]:
                assert infos[i] == {}  # cheap infos: nothing but at episode ends
                continue
            mine, theirs = infos[i], infos_r[i]
            _close(mine["terminal_observation"], theirs["terminal_observation"])
            assert mine["TimeLimit.truncated"] == theirs["TimeLimit.truncated"]
            assert mine["is_success"] == theirs["is_success"]
            assert isinstance(mine["is_success"], bool)
            assert mine["pos_err"] == pytest.approx(theirs["pos_err"], rel=1e-6)
            seen["truncated" if mine["TimeLimit.truncated"] else "terminated"] += 1
        assert ours.reset_infos == ref.reset_infos
    assert seen["truncated"] > 0
    if kwargs.get("terminate_on_success"):
        assert seen["terminated"] > 0


def test_seed_and_options_apply_at_the_next_reset() -> None:
    env = _adapter("dhkin/PumaReach-v0", 4)
    direct = gym.make_vec("dhkin/PumaReach-v0", num_envs=4, numpy=True)
    assert env.seed(21) == [21, 22, 23, 24]
    np.testing.assert_array_equal(env.reset(), direct.reset(seed=21)[0])
    assert env._seeds == [None] * 4  # used once
    unseeded = env.reset()
    assert not np.array_equal(unseeded, direct.reset(seed=21)[0])
    # options reach the vector env's reset: a partial reset keeps copies 1 and 3
    obs, *_ = env.step(np.zeros((4, 6), np.float32))
    env.set_options({"reset_mask": np.array([True, False, True, False])})
    again = env.reset()
    np.testing.assert_array_equal(again[[1, 3]], obs[[1, 3]])
    assert not np.allclose(again[0], obs[0])
    env.set_options({"no_such_option": 1})
    with pytest.raises(InputValueError, match="options"):
        env.reset()


def test_ppo_seed_seeds_the_envs() -> None:
    first = []
    for _ in range(2):
        env = _adapter("dhkin/PlanarReach-v0", 3)
        model = PPO("MlpPolicy", env, n_steps=8, batch_size=24, seed=5)
        model._setup_learn(24)
        first.append(model._last_obs.copy())  # type: ignore[union-attr]
    np.testing.assert_array_equal(first[0], first[1])
    direct = gym.make_vec("dhkin/PlanarReach-v0", num_envs=3, numpy=True)
    np.testing.assert_array_equal(first[0], direct.reset(seed=5)[0])


def test_attributes_methods_and_wrappers() -> None:
    env = _adapter("dhkin/PlanarReachGoal-v0", 6, success_tolerance=0.6)
    assert env.env_is_wrapped(Monitor) == [False] * 6
    assert env.env_is_wrapped(Monitor, indices=[2]) == [False]
    assert env.get_attr("success_tolerance") == [0.6] * 6
    assert env.get_attr("max_episode_steps", indices=[0, 1]) == [100, 100]
    env.set_attr("success_tolerance", 0.55)
    assert env.venv.task.success_tolerance == 0.55  # type: ignore[attr-defined]
    with pytest.raises(InputValueError, match="indices"):
        env.set_attr("success_tolerance", 0.2, indices=[0])
    with pytest.raises(AttributeError):
        env.get_attr("no_such_attr")
    assert env.has_attr("compute_reward") and not env.has_attr("no_such_attr")
    env.set_attr("success_tolerance", 0.9)  # wide: random actions then reach some goals
    env.seed(0)  # seeded, so which steps succeed is fixed
    env.reset()
    rng = np.random.default_rng(0)
    rewards = set()
    for _ in range(40):
        obs, rew, _, _ = env.step(rng.uniform(-1, 1, (6, 2)).astype(np.float32))
        ag, dg = obs["achieved_goal"], obs["desired_goal"]
        out = env.env_method("compute_reward", ag, dg, [{} for _ in range(6)], indices=[0])
        assert isinstance(out, list) and len(out) == 1
        assert isinstance(out[0], np.ndarray) and out[0].dtype == np.float32
        np.testing.assert_array_equal(out[0], rew)
        rewards |= set(rew.tolist())
    assert rewards == {-1.0, 0.0}


@pytest.mark.parametrize("orientation", [False, True])
def test_dense_compute_reward_is_exactly_the_step_reward(orientation: bool) -> None:
    env = _adapter("dhkin/PumaReachGoal-v0", 256, reward_type="dense", orientation=orientation)
    env.seed(0)
    env.reset()
    rng = np.random.default_rng(1)
    for _ in range(5):
        obs, rew, _, _ = env.step(rng.uniform(-1, 1, (256, 6)).astype(np.float32))
        out = env.env_method(
            "compute_reward", obs["achieved_goal"], obs["desired_goal"], [{}] * 256, indices=[0]
        )
        assert out[0].dtype == rew.dtype == np.float32
        np.testing.assert_array_equal(out[0], rew)  # bit for bit, not to rounding
        assert len(set(rew.tolist())) > 200  # dense: real distances, not -1/0


def test_vec_monitor_and_vec_normalize() -> None:
    raw = _adapter("dhkin/PlanarReach-v0", 4, max_episode_steps=10)
    env = VecNormalize(VecMonitor(raw), norm_reward=True)
    env.seed(0)
    env.reset()
    returns = np.zeros(4)
    episodes = 0
    for _ in range(25):
        obs, _, done, infos = env.step(np.full((4, 2), 0.5, np.float32))
        returns += env.get_original_reward()
        assert np.all(np.abs(obs) <= env.clip_obs)
        for i in np.flatnonzero(done):
            ep = infos[i]["episode"]
            assert ep["l"] == 10 and ep["r"] == pytest.approx(returns[i], rel=1e-5)
            assert "is_success" in infos[i] and infos[i]["TimeLimit.truncated"]
            # VecNormalize normalised the terminal observation too
            term = infos[i]["terminal_observation"]
            assert np.all(np.abs(term) <= env.clip_obs)
            returns[i] = 0.0
            episodes += 1
    assert episodes == 8
    assert env.obs_rms.count > 25 * 4


@pytest.mark.parametrize("algo", ["ppo", "sac", "sac_her"])
def test_sb3_algorithms_learn_a_few_hundred_steps(algo: str, tmp_path: Path) -> None:
    env_id = "dhkin/PlanarReachGoal-v0" if algo == "sac_her" else "dhkin/PlanarReach-v0"
    env = VecMonitor(_adapter(env_id, 4, max_episode_steps=20))
    model: Any
    if algo == "ppo":
        model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=2, seed=0)
    elif algo == "sac":
        model = SAC("MlpPolicy", env, learning_starts=64, batch_size=64, seed=0)
    else:
        model = SAC(
            "MultiInputPolicy",
            env,
            replay_buffer_class=HerReplayBuffer,
            replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
            learning_starts=100,
            batch_size=64,
            seed=0,
        )
    before = [p.detach().clone() for p in model.policy.parameters()]
    evaluate = EvalCallback(
        VecMonitor(_adapter(env_id, 2, max_episode_steps=20)),
        n_eval_episodes=2,
        eval_freq=50,
        log_path=str(tmp_path),
    )
    model.learn(400, callback=evaluate)
    # EvalCallback read is_success at the terminal steps of its episodes
    assert evaluate.evaluations_successes and all(
        len(s) == 2 and all(isinstance(x, bool) for x in s) for s in evaluate.evaluations_successes
    )
    assert model.num_timesteps >= 400
    # episodes ended and were counted, with their success flags, as SB3 reports them
    assert len(model.ep_info_buffer) == 4 * (model.num_timesteps // 4 // 20)
    assert len(model.ep_success_buffer) == len(model.ep_info_buffer)
    assert all(ep["l"] == 20 for ep in model.ep_info_buffer)
    after = list(model.policy.parameters())
    assert any(not torch.equal(b, a.detach()) for b, a in zip(before, after, strict=True))


def test_works_over_gymnasiums_sync_vector_env_too() -> None:
    """final_obs as Gymnasium's object array of rows (SyncVectorEnv in SAME_STEP mode)."""
    kwargs = {"max_episode_steps": 4}
    sync = gym.make_vec(
        "dhkin/PlanarReachGoal-v0",
        num_envs=3,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": SAME},
        **kwargs,
    )
    ours, ref = (
        SB3VecEnv(sync),
        DummyVecEnv([lambda: gym.make("dhkin/PlanarReachGoal-v0", **kwargs) for _ in range(3)]),
    )
    ours.seed(2)
    ref.seed(2)
    _close(ours.reset(), ref.reset())
    for _ in range(9):
        a = np.full((3, 2), 0.4, np.float32)
        obs, rew, done, infos = ours.step(a)
        obs_r, rew_r, done_r, infos_r = ref.step(a)
        _close(obs, obs_r)
        _close(rew, rew_r)
        np.testing.assert_array_equal(done, done_r)
        for i in np.flatnonzero(done):
            _close(infos[i]["terminal_observation"], infos_r[i]["terminal_observation"])
            assert (
                infos[i]["TimeLimit.truncated"]
                and infos[i]["is_success"] == (infos_r[i]["is_success"])
            )
