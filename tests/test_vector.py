"""The torch vector envs (dhkin_envs.vector): construction, spaces, outputs, autoreset, seeding.

Gymnasium 1.x has no vector env checker, so the contract is checked here explicitly. The
reference for autoreset is Gymnasium's own ``SyncVectorEnv`` over the single envs (its
``autoreset_mode`` logic, not ours): in float64 the torch vector env must give the same
observations, rewards, terminations, truncations and info masks, step by step, in both modes.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import dhkin_envs
from dhkin.errors import InputShapeError, InputValueError
from dhkin_envs import vector

IDS = dhkin_envs.ENV_IDS
REACH_IDS = [i for i in IDS if "Reach" in i]


pytestmark = pytest.mark.usefixtures("one_thread")  # small ops: threads only contend


def _np(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _np(v) for k, v in x.items()}
    return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else np.asarray(x)


def _close(a: Any, b: Any, **tol: float) -> None:
    if isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            _close(a[k], b[k], **tol)
        return
    np.testing.assert_allclose(np.asarray(a, dtype=np.float64), np.asarray(b), **tol)


# -- construction ------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_uses_the_vector_entry_point(env_id: str) -> None:
    spec = gym.spec(env_id)
    envs = gym.make_vec(env_id, num_envs=3)
    assert isinstance(envs, vector.TaskVectorEnv)
    assert envs.num_envs == 3
    assert envs.max_episode_steps == spec.max_episode_steps
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    explicit = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert type(explicit) is type(envs)
    sync = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, gym.vector.SyncVectorEnv)
    obs, _ = sync.reset(seed=0)
    assert sync.observation_space.contains(obs)  # the classic path still works
    assert sync.single_observation_space == envs.single_observation_space
    assert sync.single_action_space == envs.single_action_space


def test_single_env_kwargs_and_vector_kwargs() -> None:
    envs = gym.make_vec(
        "dhkin/PumaReach-v0",
        num_envs=2,
        orientation=True,
        success_tolerance=0.02,
        max_episode_steps=7,
        dtype=torch.float64,
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    assert envs.task.orientation and envs.task.success_tolerance == 0.02
    assert envs.max_episode_steps == 7 and envs.dtype == torch.float64
    assert envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert envs.single_observation_space.shape == (45,)
    with pytest.raises(TypeError, match="no_such_kwarg"):
        gym.make_vec("dhkin/PlanarReach-v0", num_envs=2, no_such_kwarg=1)
    with pytest.raises(InputValueError, match="dtype"):
        gym.make_vec("dhkin/PlanarReach-v0", num_envs=2, dtype=torch.int32)
    with pytest.raises(InputValueError, match="autoreset_mode"):
        gym.make_vec("dhkin/PlanarReach-v0", num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(InputValueError, match="differentiable"):
        gym.make_vec("dhkin/PlanarReach-v0", num_envs=2, numpy=True, differentiable=True)
    with pytest.raises(InputValueError, match="num_envs"):
        vector.PlanarReachVectorEnv(num_envs=0)
    with pytest.raises(InputValueError, match="clip_gradient"):
        vector.PlanarReachVectorEnv(num_envs=1, clip_gradient="soft")


# -- spaces and outputs ------------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("numpy", [False, True])
def test_spaces_and_outputs_are_in_the_declared_spaces(env_id: str, numpy: bool) -> None:
    N = 5
    single = gym.make(env_id)
    envs = gym.make_vec(env_id, num_envs=N, numpy=numpy, max_episode_steps=4)
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space == batch_space(single.observation_space, N)
    assert envs.action_space == batch_space(single.action_space, N)
    obs, info = envs.reset(seed=3)
    assert info == {}
    envs.action_space.seed(0)
    seen_reset = False
    for _ in range(6):
        kind = np.ndarray if numpy else torch.Tensor
        for x in obs.values() if isinstance(obs, dict) else [obs]:
            assert isinstance(x, kind) and x.dtype in (np.float32, torch.float32)
        assert envs.observation_space.contains(_np(obs))
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        for x, dt in ((rew, np.float32), (term, np.bool_), (trunc, np.bool_)):
            assert isinstance(x, kind) and x.shape == (N,)
            assert _np(x).dtype == dt
        for key in ("is_success", "pos_err"):
            assert _np(info[key]).shape == (N,) and _np(info["_" + key]).shape == (N,)
        seen_reset |= bool(_np(trunc).any())
    assert seen_reset


def test_float64_spaces_and_torch_device() -> None:
    envs = gym.make_vec("dhkin/PlanarReachGoal-v0", num_envs=2, dtype="float64")
    obs, _ = envs.reset(seed=0)
    assert envs.single_observation_space["observation"].dtype == np.float64
    assert envs.action_space.dtype == np.float64
    for x in obs.values():
        assert x.dtype == torch.float64 and x.device.type == "cpu"
    assert envs.observation_space.contains(_np(obs))


# -- the single env, reproduced ----------------------------------------------------------


@pytest.mark.parametrize("env_id", REACH_IDS)
def test_one_copy_in_float64_reproduces_the_single_env(env_id: str) -> None:
    """Two episodes (one autoreset) of gym.make's env and of the vector env at N = 1."""
    single = gym.make(env_id)
    envs = gym.make_vec(env_id, num_envs=1, dtype=torch.float64)
    T = single.spec.max_episode_steps
    rng = np.random.default_rng(5)
    obs_s, _ = single.reset(seed=11)
    obs_v, _ = envs.reset(seed=11)

    def row0(obs: Any) -> Any:
        obs = _np(obs)
        return {k: v[0] for k, v in obs.items()} if isinstance(obs, dict) else obs[0]

    _close(row0(obs_v), obs_s, rtol=1e-6, atol=1e-7)
    steps = 0
    for _ in range(T + T // 2):
        a = rng.uniform(-1.0, 1.0, single.action_space.shape).astype(np.float32)
        obs_v, r_v, te_v, tr_v, info_v = envs.step(a[None])
        if steps == T:  # NEXT_STEP: this step resets copy 0
            obs_s, _ = single.reset()
            steps = 0
            assert float(r_v[0]) == 0.0 and not bool(te_v[0] | tr_v[0])
            assert not bool(info_v["_is_success"][0])
        else:
            obs_s, r_s, te_s, tr_s, info_s = single.step(a)
            steps += 1
            np.testing.assert_allclose(float(r_v[0]), r_s, rtol=1e-6, atol=1e-7)
            assert (bool(te_v[0]), bool(tr_v[0])) == (te_s, tr_s)
            assert bool(info_v["is_success"][0]) == info_s["is_success"]
            np.testing.assert_allclose(float(info_v["pos_err"][0]), info_s["pos_err"], rtol=1e-6)
        _close(row0(obs_v), obs_s, rtol=1e-6, atol=1e-7)


# -- autoreset against Gymnasium's SyncVectorEnv -----------------------------------------

CASES = [
    # (id, kwargs): short time limits for truncations, a wide tolerance with
    # terminate_on_success for terminations at varied steps, and per-episode robots
    ("dhkin/PlanarReach-v0", {"max_episode_steps": 6}),
    (
        "dhkin/PlanarReach-v0",
        {"max_episode_steps": 9, "terminate_on_success": True, "success_tolerance": 0.45},
    ),
    (
        "dhkin/PumaReachGoal-v0",
        {
            "max_episode_steps": 8,
            "terminate_on_success": True,
            "success_tolerance": 0.4,
            "orientation": True,
            "rotation_tolerance": 2.5,
            "robot_randomization": {"a": 0.01, "alpha": 0.01},
        },
    ),
    # collisions terminate random grinding early; per-episode workpieces are merged by row
    ("dhkin/Grind-v0", {"max_episode_steps": 12}),
]


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_autoreset_matches_gymnasium_sync(
    env_id: str, kwargs: dict[str, Any], mode: AutoresetMode
) -> None:
    N, T = (3, 25) if env_id == "dhkin/Grind-v0" else (6, 40)
    envs = gym.make_vec(
        env_id, num_envs=N, dtype=torch.float64, numpy=True, autoreset_mode=mode, **kwargs
    )
    ref = gym.make_vec(
        env_id,
        num_envs=N,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **kwargs,
    )
    assert envs.metadata["autoreset_mode"] is mode
    tol = {"rtol": 1e-6, "atol": 1e-7}
    obs, _ = envs.reset(seed=21)
    obs_r, _ = ref.reset(seed=21)
    _close(obs, obs_r, **tol)
    rng = np.random.default_rng(0)
    counts = {"terminated": 0, "truncated": 0}
    for _ in range(T):
        a = rng.uniform(-1.0, 1.0, ref.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, info = envs.step(a)
        obs_r, rew_r, term_r, trunc_r, info_r = ref.step(a)
        _close(obs, obs_r, **tol)
        _close(rew, rew_r, **tol)
        np.testing.assert_array_equal(term, term_r)
        np.testing.assert_array_equal(trunc, trunc_r)
        counts["terminated"] += int(term.sum())
        counts["truncated"] += int((trunc & ~term).sum())
        for key in ("is_success", "pos_err"):
            mask = info_r.get("_" + key, np.zeros(N, bool))
            np.testing.assert_array_equal(info["_" + key], mask)
            if mask.any():
                _close(info[key][mask], info_r[key][mask], **tol)
        if mode == AutoresetMode.SAME_STEP:
            ended = term_r | trunc_r
            np.testing.assert_array_equal(info.get("_final_obs", np.zeros(N, bool)), ended)
            for i in np.flatnonzero(ended):
                final = info["final_obs"]
                mine = {k: v[i] for k, v in final.items()} if isinstance(final, dict) else final[i]
                _close(mine, info_r["final_obs"][i], **tol)
                assert info["final_info"]["is_success"][i] == info_r["final_info"]["is_success"][i]
    assert counts["truncated"] > 0
    if kwargs.get("terminate_on_success"):
        assert counts["terminated"] > 0


def test_disabled_mode_and_partial_resets() -> None:
    envs = gym.make_vec(
        "dhkin/PlanarReach-v0",
        num_envs=4,
        max_episode_steps=2,
        autoreset_mode=AutoresetMode.DISABLED,
        dtype=torch.float64,
    )
    envs.reset(seed=1)
    a = torch.full((4, 2), 0.3, dtype=torch.float64)
    envs.step(a)
    obs, _, _, trunc, _ = envs.step(a)
    assert bool(trunc.all())
    with pytest.raises(InputValueError, match="reset_mask"):
        envs.step(a)
    mask = np.array([True, False, True, False])
    obs_p, _ = envs.reset(options={"reset_mask": mask})
    # the copies not reset keep their observation; the others start new episodes
    torch.testing.assert_close(obs_p[~torch.from_numpy(mask)], obs[~torch.from_numpy(mask)])
    assert not torch.allclose(obs_p[0], obs[0])
    with pytest.raises(InputValueError, match="reset_mask"):
        envs.step(a)  # copies 1 and 3 still ended
    envs.reset(options={"reset_mask": ~mask})
    envs.step(a)
    assert envs.elapsed_steps.tolist() == [1, 1, 1, 1]
    with pytest.raises(InputShapeError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.ones(3, bool)})
    with pytest.raises(InputValueError, match="options"):
        envs.reset(options={"goal": 1})


# -- seeding -----------------------------------------------------------------------------


def _rollout(envs: Any, seed: Any, steps: int = 25) -> list[np.ndarray]:
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(1)
    out = [_np(obs)]
    for _ in range(steps):
        obs, rew, term, trunc, _ = envs.step(rng.uniform(-1, 1, envs.action_space.shape))
        out += [_np(obs), _np(rew), _np(term), _np(trunc)]
    return out


def test_seeded_determinism_and_per_copy_seeds() -> None:
    make = lambda: gym.make_vec("dhkin/PumaReach-v0", num_envs=4, max_episode_steps=10)  # noqa: E731
    a, b = _rollout(make(), 7), _rollout(make(), 7)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    c = _rollout(make(), 8)
    assert not np.array_equal(a[0], c[0])
    # copy i is seeded seed + i: a list of seeds gives the same as the int
    d = _rollout(make(), [7, 8, 9, 10])
    for x, y in zip(a, d, strict=True):
        np.testing.assert_array_equal(x, y)
    # and copy i alone equals copy 0 of an env seeded seed + i
    envs = make()
    obs, _ = envs.reset(seed=7)
    one = gym.make_vec("dhkin/PumaReach-v0", num_envs=1)
    obs2, _ = one.reset(seed=9)
    torch.testing.assert_close(obs[2], obs2[0])
    # reset(seed=None) continues each copy's generator: a new episode, not a replay
    obs3, _ = envs.reset()
    assert not torch.equal(obs3, obs)


# -- actions -----------------------------------------------------------------------------


def test_bad_actions_name_the_copies_and_change_nothing() -> None:
    envs = gym.make_vec("dhkin/PlanarReach-v0", num_envs=5)
    twin = gym.make_vec("dhkin/PlanarReach-v0", num_envs=5)
    envs.reset(seed=2)
    twin.reset(seed=2)
    bad = np.zeros((5, 2), np.float32)
    bad[1, 0], bad[3, 1] = np.nan, np.inf
    with pytest.raises(InputValueError, match=r"NaN or Inf in episodes \[1, 3\]"):
        envs.step(bad)
    with pytest.raises(InputShapeError, match=r"expected shape \(5, 2\)"):
        envs.step(np.zeros((4, 2)))
    with pytest.raises(InputShapeError, match="action"):
        envs.step(np.zeros(2))
    good = np.full((5, 2), 0.5, np.float32)
    out, ref = envs.step(good), twin.step(good)
    torch.testing.assert_close(out[0], ref[0])
    assert envs.elapsed_steps.tolist() == [1] * 5
    # torch actions and out-of-range values (clipped, as in the single env)
    out2 = envs.step(torch.full((5, 2), 7.0))
    ref2 = twin.step(np.ones((5, 2)))
    torch.testing.assert_close(out2[0], ref2[0])


# -- goal envs ---------------------------------------------------------------------------


def test_goal_env_compute_reward_numpy_and_torch() -> None:
    envs = gym.make_vec(
        "dhkin/PlanarReachGoal-v0", num_envs=8, success_tolerance=0.6, reward_type="sparse"
    )
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(40):
        obs, rew, *_ = envs.step(rng.uniform(-1, 1, (8, 2)))
        ag, dg = obs["achieved_goal"], obs["desired_goal"]
        r_np = envs.compute_reward(ag.numpy(), dg.numpy(), [{}] * 8)
        assert isinstance(r_np, np.ndarray)
        np.testing.assert_array_equal(r_np, rew.numpy())
        torch.testing.assert_close(envs.compute_reward(ag, dg, None), rew)
        seen |= set(rew.tolist())
    assert seen == {-1.0, 0.0}
    dense = gym.make_vec("dhkin/PlanarReachGoal-v0", num_envs=2, reward_type="dense")
    dense.reset(seed=0)
    ag = torch.zeros(2, 2, requires_grad=True)
    dense.compute_reward(ag, torch.ones(2, 2), None).sum().backward()
    assert ag.grad is not None and torch.all(ag.grad != 0)


def test_success_tolerance_is_the_tasks() -> None:
    envs = gym.make_vec("dhkin/PlanarReach-v0", num_envs=2)
    envs.success_tolerance = 0.2
    assert envs.task.success_tolerance == 0.2 == envs.single_env.success_tolerance
    with pytest.raises(InputValueError, match="success_tolerance"):
        envs.success_tolerance = -1.0


@pytest.mark.parametrize("numpy", [False, True])
def test_outputs_are_fresh_arrays(numpy: bool) -> None:
    """Writing into returned observations or infos leaves the env's state alone."""
    envs = gym.make_vec("dhkin/PlanarReachGoal-v0", num_envs=3, numpy=numpy)
    obs, _ = envs.reset(seed=0)
    goal = _np(obs["desired_goal"]).copy()
    obs["desired_goal"][:] = 9.0
    obs, *_, info = envs.step(np.zeros((3, 2), np.float32))
    np.testing.assert_array_equal(_np(obs["desired_goal"]), goal)
    obs["desired_goal"][:] = 9.0
    info["pos_err"][:] = -1.0
    obs2, *_, info2 = envs.step(np.zeros((3, 2), np.float32))
    np.testing.assert_array_equal(_np(obs2["desired_goal"]), goal)
    assert bool((_np(info2["pos_err"]) >= 0).all())


@pytest.mark.parametrize("env_id", ["dhkin/PlanarReach-v0", "dhkin/PumaReach-v0"])
def test_render_gives_one_frame_per_copy(env_id: str) -> None:
    envs = gym.make_vec(env_id, num_envs=3, render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert frames is not None and len(frames) == 3
    for f in frames:
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3
    assert not np.array_equal(frames[0], frames[1])  # different arms and goals
    single = gym.make(env_id, render_mode="rgb_array")
    single.reset(seed=1)  # copy 1 is seeded 0 + 1
    np.testing.assert_array_equal(frames[1], single.render())
    with pytest.warns(UserWarning, match="render_mode"):
        assert gym.make_vec(env_id, num_envs=2).render() is None
