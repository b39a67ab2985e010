"""dhkin/Grind-v0: the env's checks, its rules against hand values, and the resolved-rate
controller's success rate."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import dhkin
import dhkin_envs
from dhkin.errors import DHKinError
from dhkin_envs import GrindEnv, ResolvedRateController
from dhkin_envs._xp import NUMPY, TorchNamespace
from dhkin_envs.tasks.grind import material, profile
from dhkin_envs.tasks.grind.task import MAX_STEPS, OBS_LAYOUT, GrindTask
from dhkin_envs.tasks.grind.tool import DISC_RADIUS, SHANK_LENGTH

ID = "dhkin/Grind-v0"


def _rollout_batched(seeds, shift=0.0, task=None):
    """The controller on B episodes at once (the task's batched rules, NumPy).

    Episode i is the single env's episode seeded ``seeds[i]``. ``shift`` moves the profile the
    controller is shown along its normal (m), to make it cut too deep or too shallow.
    Returns the infos of each episode's final step and the steps it took.
    """
    task = task or GrindTask()
    env = GrindEnv()
    ctrl = ResolvedRateController(env)
    state = task.reset([np.random.default_rng(s) for s in seeds], NUMPY)
    B = len(seeds)
    done = np.zeros(B, bool)
    final: dict[str, np.ndarray] = {}
    length = np.zeros(B, int)
    for k in range(task.max_episode_steps):
        obs = task.observe(state).astype(np.float32)
        if shift:
            for key in ("a", "b"):
                n = obs[:, OBS_LAYOUT["normal_a" if key == "a" else "normal_b"]]
                obs[:, OBS_LAYOUT[key]] += shift * n
        action, _ = ctrl.predict(obs)
        state, _, terminated, info = task.step(state, action)
        end = terminated & ~done
        if k == task.max_episode_steps - 1:
            end = ~done
        for key, v in info.items():
            final.setdefault(key, np.zeros(B, v.dtype))[end] = v[end]
        length[end] = k + 1
        done |= end
        if done.all():
            break
    return final, length


# ------------------------------------------------------------------------- registration


def test_registered_with_the_time_limit():
    spec = gym.spec(ID)
    assert spec.max_episode_steps == MAX_STEPS == 750  # 0.2 m at 0.02 m/s, plus 50%, dt 0.02
    env = gym.make(ID)
    assert isinstance(env.unwrapped, GrindEnv)
    assert env.unwrapped.task.dt == 0.02
    assert ID in dhkin_envs.ENV_IDS


def test_gymnasium_check_env_with_warnings_as_errors():
    env = gym.make(ID, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(GrindEnv(), warn=True)


def test_unknown_and_bad_arguments_are_rejected():
    with pytest.raises(TypeError):
        gym.make(ID, speed=1.0)
    with pytest.raises(DHKinError, match="robot"):
        GrindEnv(robot="puma560")
    with pytest.raises(DHKinError, match="gouge_weight"):
        GrindEnv(gouge_weight=-1.0)
    with pytest.raises(DHKinError, match="min_removed"):
        GrindEnv(min_removed=1.5)
    with pytest.raises(DHKinError, match="success_tolerance"):
        GrindEnv(success_tolerance=0.0)


# ---------------------------------------------------------------------- episode basics


def test_start_state_is_one_disc_radius_above_a_elbow_up():
    env = GrindEnv()
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        s = env.state
        a, n = s.start[0], s.normal[0]
        tool = s.robot.fk(torch.from_numpy(s.q))[0, :2, 3].numpy()
        np.testing.assert_allclose(tool, a + DISC_RADIUS * n, atol=1e-9)
        assert s.q[0, 1] <= 0.0  # elbow up
        np.testing.assert_allclose(obs[OBS_LAYOUT["tool"]], tool, atol=1e-6)
        np.testing.assert_allclose(obs[OBS_LAYOUT["a"]], a, atol=1e-6)
        np.testing.assert_allclose(obs[OBS_LAYOUT["progress"]], [0.0], atol=1e-6)
        v = float(obs[OBS_LAYOUT["target_speed"]][0])
        assert 0.02 <= v <= 0.10
        assert 0.10 <= s.length[0] <= 0.20
        # the samples ahead: the disc's edge 5 mm ahead (r - sqrt(r² - 5²) mm, between cell
        # centres), then the untouched layer
        h = obs[OBS_LAYOUT["heights"]]
        edge = DISC_RADIUS - np.sqrt(DISC_RADIUS**2 - 0.005**2)
        assert h[0] == pytest.approx(edge, abs=1e-4)
        np.testing.assert_allclose(h[1:8], material.LAYER, rtol=1e-6)
        assert env.observation_space.contains(obs)


def test_shank_is_the_tool_transform():
    arm = GrindEnv().task.robot
    T = arm.fk(torch.zeros(2, dtype=torch.float64))
    np.testing.assert_allclose(T[:3, 3].numpy(), [1.0 + SHANK_LENGTH, 0.0, 0.0], atol=1e-12)


def test_seeded_determinism():
    def roll(seed):
        env = gym.make(ID)
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        hist = [obs]
        for _ in range(30):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            hist += [obs, np.array([r, term, trunc]), np.array(list(info.values()), float)]
            if term:
                break
        return hist

    a, b = roll(3), roll(3)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    c = roll(4)
    assert not np.array_equal(a[0], c[0])


def test_pickling_continues_the_same_episode():
    env = gym.make(ID)
    env.reset(seed=1)
    a = np.array([0.1, -0.2], np.float32)
    env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(3):
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan, 0.0], np.float32), "NaN or Inf"),
        (np.array([0.0, np.inf], np.float32), "NaN or Inf"),
        (np.zeros(3, np.float32), "shape"),
        (np.zeros((1, 2), np.float32), "shape"),
    ],
)
def test_bad_actions_raise_and_change_nothing(action, match):
    env, ref = GrindEnv(), GrindEnv()
    env.reset(seed=2)
    ref.reset(seed=2)
    with pytest.raises(DHKinError, match=match):
        env.step(action)
    a = np.array([0.3, 0.1], np.float32)
    np.testing.assert_array_equal(env.step(a)[0], ref.step(a)[0])


def test_infos_and_reward_terms():
    env = GrindEnv(speed_weight=0.0, smoothness_weight=0.0, removal_weight=2.0)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(2, np.float32))  # at rest: speed error is v*
    for key in (
        "is_success",
        "pos_err",
        "path_rms",
        "speed_rms",
        "removed_fraction",
        "max_gouge",
        "collisions",
    ):
        assert key in info
    assert info["reward_speed"] == pytest.approx(-1.0)
    assert info["reward_removal"] == 0.0  # nothing new under a disc at rest
    assert r == pytest.approx(
        2.0 * info["reward_removal"] + info["reward_gouge"] + 10.0 * info["reward_collision"]
    )
    v = env.state.target_speed[0]
    assert info["speed_rms"] == pytest.approx(v)
    assert not info["is_success"]


def test_pushing_into_the_workpiece_gouges_then_collides():
    env = GrindEnv()
    env.reset(seed=0)
    robot = env.task.robot
    info, term = {}, False
    for _ in range(100):
        s = env.state
        qd = dhkin.resolved_rate(
            robot,
            torch.from_numpy(s.q[0]),
            torch.tensor([*(-0.05 * s.normal[0]), 0.0], dtype=torch.float64),
            which="position",
        )
        _, _, term, _, info = env.step((qd.numpy() / 3.0).astype(np.float32))
        if term:
            break
    assert term and info["collisions"] == 1 and info["reward_collision"] == -1.0
    # the shank (radius 5 mm) ends at the disc centre: contact once the disc is 5 mm deep
    assert info["max_gouge"] >= DISC_RADIUS - 0.005 - 0.001
    assert not info["is_success"]


# --------------------------------------------------------------- the controller's results


def test_controller_on_one_env_succeeds():
    env = gym.make(ID)
    ctrl = ResolvedRateController(env)
    obs, _ = env.reset(seed=0)
    action, state = ctrl.predict(obs)
    assert action.shape == (2,) and action.dtype == np.float32 and state.size == 0
    assert isinstance(ctrl, dhkin_envs.Controller)
    with pytest.raises(DHKinError, match="observation"):
        ctrl.predict(obs[:-1])
    with pytest.raises(DHKinError, match="Grind"):
        ResolvedRateController(gym.make("dhkin/PlanarReach-v0"))
    batch, _ = ctrl.predict(np.stack([obs, obs]))
    np.testing.assert_array_equal(batch[0], action)
    obs, _ = env.reset(seed=0)
    removal = []
    for _ in range(MAX_STEPS):
        obs, _, term, trunc, info = env.step(ctrl.predict(obs)[0])
        removal.append(info["reward_removal"])
        if term or trunc:
            break
    assert term and not trunc
    # cutting the full layer at v*, the removal term is about 1 per step (scallops aside)
    assert 0.9 <= float(np.median(removal)) <= 1.0
    assert info["is_success"] and info["max_gouge"] <= 0.0005 and info["collisions"] == 0
    assert info["removed_fraction"] >= 0.95 and info["path_rms"] < 1e-4


def test_batched_episodes_equal_single_envs():
    seeds = [11, 12]
    task = GrindTask()
    state = task.reset([np.random.default_rng(s) for s in seeds], NUMPY)
    envs = [GrindEnv() for _ in seeds]
    obs1 = [e.reset(seed=s)[0] for e, s in zip(envs, seeds, strict=True)]
    rng = np.random.default_rng(0)
    for _ in range(5):
        np.testing.assert_allclose(task.observe(state).astype(np.float32), np.stack(obs1))
        a = rng.uniform(-0.3, 0.3, (2, 2)).astype(np.float32)
        state, reward, _, _ = task.step(state, a)
        outs = [e.step(a[i]) for i, e in enumerate(envs)]
        obs1 = [o[0] for o in outs]
        np.testing.assert_allclose(reward, [o[1] for o in outs], rtol=1e-12, atol=1e-12)


def test_cutting_too_deep_gouges_and_too_shallow_leaves_material():
    seeds = [0, 2]
    deep, _ = _rollout_batched(seeds, shift=-0.001)  # the disc 1 mm below the profile
    assert np.allclose(deep["max_gouge"], 0.001, atol=1e-4)
    assert not deep["is_success"].any() and (deep["collisions"] == 0).all()
    shallow, _ = _rollout_batched(seeds, shift=0.001)  # 1 mm above: half the layer stays
    assert np.allclose(shallow["removed_fraction"], 0.5, atol=0.02)
    assert not shallow["is_success"].any() and (shallow["max_gouge"] == 0).all()


@pytest.mark.slow
def test_controller_success_rate_500_episodes():
    # 500 episodes in one batch: 6 s on the idle 2 cores, 19-67 s under load (500/500 succeeded)
    final, steps = _rollout_batched(list(range(500)))
    assert final["is_success"].mean() >= 0.95
    assert (steps < MAX_STEPS).all()
    assert (final["max_gouge"] <= 0.0005).all()
    assert (final["collisions"] == 0).all()


# -------------------------------------------------------------------------------- torch


def test_torch_path_equals_numpy_and_is_differentiable():
    task = GrindTask()
    seeds = [5, 6]
    sn = task.reset([np.random.default_rng(s) for s in seeds], NUMPY)
    tx = TorchNamespace(dtype=torch.float64)
    st = task.reset([np.random.default_rng(s) for s in seeds], tx)
    rng = np.random.default_rng(1)
    for _ in range(4):
        a = rng.uniform(-0.2, 0.2, (2, 2))
        sn, rn, tn, infn = task.step(sn, a)
        st, rt, tt, inft = task.step(st, torch.from_numpy(a))
        np.testing.assert_allclose(rt.numpy(), rn, atol=1e-12)
        np.testing.assert_array_equal(tt.numpy(), tn)
        np.testing.assert_allclose(task.observe(st).numpy(), task.observe(sn), atol=1e-12)
        for k in infn:
            np.testing.assert_allclose(inft[k].numpy(), infn[k], atol=1e-12)

    # gradients of the differentiable terms with respect to the action, against finite
    # differences (float64)
    def terms(act):
        _, _, _, info = task.step(st, act)
        return (0.5 * info["reward_speed"] + 0.1 * info["reward_smoothness"]).sum()

    a0 = torch.tensor([[0.05, -0.03], [0.02, 0.04]], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(terms, (a0,), eps=1e-7, atol=1e-5)
    obs_grad = torch.autograd.grad(task.observe(task.step(st, a0)[0]).sum(), a0)[0]
    assert torch.isfinite(obs_grad).all() and obs_grad.abs().sum() > 0


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_differentiable_rollout_through_several_steps(dtype):
    task = GrindTask()
    state = task.reset([np.random.default_rng(s) for s in (0, 1)], TorchNamespace(dtype=dtype))
    actions = torch.full((6, 2, 2), 0.02, dtype=dtype, requires_grad=True)
    total = torch.zeros((), dtype=dtype)
    for k in range(6):
        state, reward, _, _ = task.step(state, actions[k])
        total = total + reward.sum()
    assert task.observe(state).dtype == dtype
    (grad,) = torch.autograd.grad(total, actions)
    assert torch.isfinite(grad).all() and grad.abs().sum() > 0


def test_profile_of_the_observation_is_the_workpiece():
    env = GrindEnv()
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        o = obs.astype(np.float64)[None]
        prof = profile.from_ends(
            o[:, OBS_LAYOUT["a"]],
            o[:, OBS_LAYOUT["b"]],
            o[:, OBS_LAYOUT["normal_a"]],
            o[:, OBS_LAYOUT["normal_b"]],
            o[:, OBS_LAYOUT["curvature"]][:, 0],
        )
        s = env.state
        np.testing.assert_allclose(prof.length, s.length, atol=1e-5)
        np.testing.assert_allclose(prof.tangent, s.tangent, atol=1e-5)


def test_robot_randomization_starts_above_a():
    env = GrindEnv(robot_randomization={"a": 0.005})
    env.reset(seed=3)
    s = env.state
    tool = env.task.tool_point(NUMPY, s.robot, s.q)[0]
    np.testing.assert_allclose(tool, s.start[0] + DISC_RADIUS * s.normal[0], atol=1e-9)


def test_scene_shows_the_arm_workpiece_and_material():
    env = GrindEnv()
    env.reset(seed=0)
    ctrl = ResolvedRateController(env)
    obs = env.task.observe(env.state)[0].astype(np.float32)
    for _ in range(20):
        obs = env.step(ctrl.predict(obs)[0])[0]
    scene = env.task.scene(env.state)
    s = env.state
    k = int(s.cell_mask.sum())
    assert scene["workpiece"].shape == (k, 2) and scene["normals"].shape == (k, 2)
    np.testing.assert_array_equal(scene["material"], s.heights[0, :k])
    assert (scene["material"][:5] < material.LAYER).all()  # cut behind the disc
    assert scene["material"][-1] == material.LAYER  # untouched at B
    np.testing.assert_allclose(
        scene["origins"][-1] + SHANK_LENGTH * scene["frames"][-1, :2, 0],
        scene["tool_point"],
        atol=1e-12,
    )
    np.testing.assert_allclose(scene["target_path"][0], s.start[0] + DISC_RADIUS * s.normal[0])
    # the env's frames: arm, workpiece, material (cut and left), tool trail
    env = GrindEnv(render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        obs = env.step(ctrl.predict(obs)[0])[0]
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    assert env.metadata["render_fps"] == 50
    assert not np.array_equal(first, frame)
    scene = env.task.render_scene(env.state)
    np.testing.assert_array_equal(scene.material, env.state.heights[0, :k])
    assert scene.disc_radius == DISC_RADIUS and scene.workpiece.shape == (k, 2)


def test_each_episode_is_limited_by_its_own_path_length() -> None:
    # the rule: the path's length over the slowest v* (0.02 m/s), plus 50%, at dt 0.02 s
    import math

    import gymnasium as gym
    import torch

    lengths, counts = [], []
    for seed in (0, 2):
        env = gym.make("dhkin/Grind-v0")
        env.reset(seed=seed)
        length = float(env.unwrapped.state.length[0])  # type: ignore[attr-defined]
        n, truncated = 0, False
        while not truncated:
            _, _, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
            assert not terminated  # holding still never reaches B
            n += 1
        lengths.append(length)
        counts.append(n)
        assert n == math.ceil(1.5 * length / 0.02 / 0.02) < 750
    assert counts[0] != counts[1]  # not one limit for all
    with torch.no_grad():
        envs = gym.make_vec("dhkin/Grind-v0", num_envs=1, dtype=torch.float64)
        envs.reset(seed=0)
        for k in range(counts[0]):
            *_, trunc, _ = envs.step(torch.zeros(1, 2, dtype=torch.float64))
            assert bool(trunc[0]) == (k == counts[0] - 1)
