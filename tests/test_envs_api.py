"""The reach envs' Gymnasium contract: registration, checkers, seeding, pickling, errors."""

from __future__ import annotations

import importlib.util
import pickle
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import dhkin
import dhkin_envs
from dhkin.errors import InputShapeError, InputValueError
from dhkin.robots import robot_path

HAS_RENDER = importlib.util.find_spec("dhkin_envs.render") is not None

CASES: list[tuple[str, dict[str, Any]]] = [
    ("dhkin/PlanarReach-v0", {}),
    ("dhkin/PumaReach-v0", {}),
    ("dhkin/PumaReach-v0", {"orientation": True}),
    ("dhkin/PlanarReachGoal-v0", {}),
    ("dhkin/PlanarReachGoal-v0", {"reward_type": "dense"}),
    ("dhkin/PumaReachGoal-v0", {}),
    ("dhkin/PumaReachGoal-v0", {"orientation": True, "reward_type": "dense"}),
]
IDS = [f"{i.split('/')[1]}{'-' + '-'.join(map(str, k.values())) if k else ''}" for i, k in CASES]


def _flat(obs: Any) -> np.ndarray:
    if isinstance(obs, dict):
        return np.concatenate([obs[k] for k in sorted(obs)])
    return np.asarray(obs)


def rollout(env: gym.Env, seed: int, steps: int) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [_flat(obs)]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(np.concatenate([_flat(obs), [r, term, trunc, info["is_success"]]]))
        out.append(np.array([info["pos_err"], info.get("rot_err", 0.0)]))
    return out


def test_registered_with_time_limits() -> None:
    steps = {"PlanarReach": 100, "PumaReach": 200, "PlanarReachGoal": 100, "PumaReachGoal": 200}
    for name, n in steps.items():
        spec = gym.spec(f"dhkin/{name}-v0")
        assert spec.max_episode_steps == n
        env = gym.make(f"dhkin/{name}-v0")
        env.reset(seed=0)
        for t in range(n):
            *_, trunc, _ = env.step(env.action_space.sample())
            assert trunc == (t == n - 1)
    assert set(dhkin_envs.ENV_IDS) >= {f"dhkin/{k}-v0" for k in steps}


@pytest.mark.parametrize(("env_id", "kwargs"), CASES, ids=IDS)
def test_checkers(env_id: str, kwargs: dict[str, Any]) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(env_id, **kwargs).unwrapped, skip_render_check=not HAS_RENDER)
        sb3_check_env(gym.make(env_id, **kwargs).unwrapped, warn=True)


@pytest.mark.parametrize(("env_id", "kwargs"), CASES, ids=IDS)
def test_seeded_determinism_and_pickling(env_id: str, kwargs: dict[str, Any]) -> None:
    a = rollout(gym.make(env_id, **kwargs), 3, 30)
    b = rollout(gym.make(env_id, **kwargs), 3, 30)
    c = rollout(gym.make(env_id, **kwargs), 4, 30)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])
    # a pickled env continues the same episode
    env = gym.make(env_id, **kwargs)
    env.reset(seed=5)
    env.action_space.seed(0)
    for _ in range(7):
        env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        act = env.action_space.sample()
        x, y = env.step(act), clone.step(act)
        assert np.array_equal(_flat(x[0]), _flat(y[0]))
        assert x[1:4] == y[1:4] and x[4] == y[4]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES[:4], ids=IDS[:4])
def test_fresh_arrays(env_id: str, kwargs: dict[str, Any]) -> None:
    env = gym.make(env_id, **kwargs)
    obs0, _ = env.reset(seed=0)
    keep = _flat(obs0).copy()
    obs1, *_ = env.step(env.action_space.sample())
    obs2, *_ = env.step(env.action_space.sample())
    arrays = [obs0, obs1, obs2]
    for o in arrays:
        parts = o.values() if isinstance(o, dict) else [o]
        for p in parts:
            assert isinstance(p, np.ndarray) and p.dtype == np.float32 and p.flags.owndata
    assert np.array_equal(_flat(obs0), keep)


@pytest.mark.parametrize("env_id", ["dhkin/PlanarReach-v0", "dhkin/PumaReachGoal-v0"])
def test_bad_actions_are_named_and_change_nothing(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    before = env.state
    for bad, err, words in [
        (np.zeros(n + 1), InputShapeError, "shape"),
        (np.zeros((1, n)), InputShapeError, "shape"),
        (np.full(n, np.nan), InputValueError, "NaN or Inf"),
        (np.array([0.0] * (n - 1) + [np.inf]), InputValueError, f"joints [{n - 1}]"),
        (["a"] * n, InputValueError, "numbers"),
    ]:
        with pytest.raises(err, match=r"action: .*" + words.replace("[", r"\[")):
            env.step(bad)
        assert env.state is before
    env.step(np.full(n, 5.0, dtype=np.float32))  # outside the box: clipped, fine
    assert np.array_equal(env.state.action, np.ones((1, n)))


def test_unknown_and_bad_kwargs_rejected() -> None:
    with pytest.raises(TypeError, match="bogus"):
        gym.make("dhkin/PlanarReach-v0", bogus=1)
    with pytest.raises(TypeError):
        gym.make("dhkin/PlanarReach-v0", orientation=True)  # planar: no such argument
    with pytest.raises(InputValueError, match="success_tolerance"):
        gym.make("dhkin/PlanarReach-v0", success_tolerance=-1.0)
    with pytest.raises(InputValueError, match="reward_type"):
        gym.make("dhkin/PlanarReachGoal-v0", reward_type="shaped")
    with pytest.raises(InputValueError, match="robot_randomization: unknown field 'radius'"):
        gym.make("dhkin/PlanarReach-v0", robot_randomization={"radius": 0.1})
    with pytest.raises(InputValueError, match=r"robot_randomization\['a'\]"):
        gym.make("dhkin/PlanarReach-v0", robot_randomization={"a": -0.1})
    with pytest.raises(InputValueError, match="robot"):
        gym.make("dhkin/PlanarReach-v0", robot=3)
    with pytest.raises(InputValueError, match="render_mode"):
        dhkin_envs.PlanarReachEnv(render_mode="human")
    env = gym.make("dhkin/PlanarReach-v0").unwrapped
    with pytest.raises(InputValueError, match="options"):
        env.reset(options={"goal": [0, 0]})


def test_robot_by_name_path_and_object() -> None:
    runs = []
    for robot in ["planar2r", robot_path("planar2r"), dhkin.load_robot("planar2r")]:
        runs.append(rollout(gym.make("dhkin/PlanarReach-v0", robot=robot), 0, 10))
    for other in runs[1:]:
        assert all(np.array_equal(x, y) for x, y in zip(runs[0], other, strict=True))
    # another planar arm (3 joints): the spaces follow the robot
    env = gym.make("dhkin/PlanarReach-v0", robot="planar3r")
    assert env.action_space.shape == (3,) and env.observation_space.shape == (18,)
    check_env(env.unwrapped, skip_render_check=True)


def test_success_tolerance_overridable() -> None:
    env = gym.make("dhkin/PlanarReach-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert not info["is_success"]
    env.unwrapped.success_tolerance = 10.0  # evaluation may widen (or tighten) it
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert info["is_success"]
    with pytest.raises(InputValueError, match="success_tolerance"):
        env.unwrapped.success_tolerance = 0.0


def test_terminate_on_success() -> None:
    env = gym.make("dhkin/PlanarReach-v0", terminate_on_success=True, success_tolerance=10.0)
    env.unwrapped.task.success_tolerance = 0.05
    env.reset(seed=0)
    env.unwrapped.success_tolerance = 10.0
    _, _, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
    assert term and info["is_success"] and not trunc


def test_render_mode_metadata() -> None:
    env = gym.make("dhkin/PlanarReach-v0", render_mode="rgb_array")
    assert env.metadata["render_fps"] == 20 and env.unwrapped.render_mode == "rgb_array"
    assert "rgb_array" in env.metadata["render_modes"]
    if HAS_RENDER:
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
        frame = env.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        task, state = env.unwrapped.task, env.unwrapped.state
        scene = task.render_scene(state, 0, np.zeros((4, 3)))
        u, v = scene.to_pixels(state.goal[0])
        r, g, b = frame[int(v), int(u)].astype(int)
        assert g > r + 40 and g > b + 40  # the goal is drawn (green) where it lies
        assert scene.trail is not None and len(env.unwrapped._trail) == 4
        puma = gym.make("dhkin/PumaReach-v0", orientation=True, render_mode="rgb_array")
        puma.reset(seed=0)
        scene = puma.unwrapped.task.render_scene(puma.unwrapped.state)
        assert type(scene).__name__ == "SpatialScene" and scene.goal_axes is not None
        assert puma.render().shape == (480, 480, 3)


def test_robot_pickles() -> None:
    robot = dhkin.load_robot("puma560").replace(a=torch.rand(3, 6, dtype=torch.float64))
    clone = pickle.loads(pickle.dumps(robot))
    q = torch.rand(3, 6, dtype=torch.float64)
    assert torch.equal(clone.fk(q), robot.fk(q)) and clone.name == robot.name
