"""``algo: apg``: gradients through the rollout (every parameter, finite differences), its
config keys, and tiny-budget runs that train, save, resume, load, predict, export and learn."""

from __future__ import annotations

import csv
import dataclasses
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml
from gymnasium.vector import AutoresetMode

import dhkin_envs  # noqa: F401
from dhkin_train import export_policy, load_config, load_policy
from dhkin_train._apg_config import APGParams
from dhkin_train._apg_model import Actor, APGPolicy, ObsNormalizer
from dhkin_train._episodes import run_episodes
from dhkin_train._metrics import Clock
from dhkin_train.apg import APGTrainer, _new_model, window_loss
from dhkin_train.cli import main
from dhkin_train.config import ConfigError
from dhkin_train.measure import measure
from dhkin_train.run import RunDir
from dhkin_train.train import resume, train

pytestmark = pytest.mark.usefixtures("one_thread")

TINY: dict[str, Any] = {
    "algo": "apg",
    "env_id": "dhkin/PlanarReach-v0",
    "n_envs": 8,
    "normalize": True,
    "n_timesteps": 800,
    "seed": 0,
    "checkpoint_freq": 400,
    "evaluation": {"episodes": 4, "frequency": 400, "tolerance": 0.05},
    "window": 5,
    "policy_kwargs": {"net_arch": [16, 16]},
}


def _write(tmp_path: Path, cfg: dict[str, Any], name: str = "apg.yaml") -> Path:
    f = tmp_path / name
    f.write_text(yaml.safe_dump(cfg))
    return f


@pytest.mark.parametrize("critic", [False, True])
def test_gradient_reaches_every_parameter(tmp_path: Path, critic: bool) -> None:
    cfg = load_config(_write(tmp_path, {**TINY, "critic": critic}))
    run = RunDir.create(tmp_path / "run", cfg.to_dict(), {})
    model = _new_model(cfg, APGParams.of(cfg.hyperparams))
    trainer = APGTrainer(cfg, run, model, 0, Clock(), None)
    before = [p.detach().clone() for p in model.actor.net.parameters()]
    stats = trainer.window()
    for p, b in zip(model.actor.net.parameters(), before, strict=True):
        assert p.grad is not None and bool(torch.isfinite(p.grad).all())
        assert float(p.grad.abs().sum()) > 0.0  # every parameter gets a gradient
        assert not torch.equal(p.detach(), b)  # and the step moved it
    assert np.isfinite(stats["train/actor_loss"])
    if critic:
        assert model.critic is not None
        assert all(p.grad is not None for p in model.critic.parameters())
        assert np.isfinite(stats["train/critic_loss"])
    assert model.num_timesteps == 8 * 5
    trainer.envs.close()


def test_window_gradient_matches_finite_differences() -> None:
    """d loss / d actor parameters through 4 env steps and dhkin's FK, float64 gradcheck."""
    torch.manual_seed(0)
    N, H = 2, 4
    envs = gym.make_vec(
        "dhkin/PlanarReach-v0",
        num_envs=N,
        dtype=torch.float64,
        differentiable=True,
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    spec = {"net_arch": [3], "activation_fn": "tanh", "layer_norm": True}
    norm = ObsNormalizer(envs.single_observation_space.shape[0])
    actor = Actor(envs.single_observation_space.shape[0], 2, spec, norm).double()
    with torch.no_grad():
        actor.net[-1].weight.mul_(10.0)  # undo the small init: actions of order 0.3
        norm.mean.fill_(0.1)
        norm.var.fill_(0.5)
    names = [n for n, _ in actor.named_parameters()]
    params = tuple(p.detach().clone().requires_grad_() for p in actor.parameters())
    value = torch.nn.Linear(envs.single_observation_space.shape[0], 1).double()

    def loss(*ps: torch.Tensor) -> torch.Tensor:
        obs, _ = envs.reset(seed=5)

        def act(o: torch.Tensor) -> torch.Tensor:
            return torch.func.functional_call(actor, dict(zip(names, ps, strict=True)), (o,))

        out, _ = window_loss(act, envs, obs, H, 0.9, lambda o: value(o).squeeze(-1))
        return out

    q0 = envs.reset(seed=5)[0]
    q = envs.state.q
    lo, hi = envs.state.limits[:2]
    assert float(torch.minimum(q - lo, hi - q).min()) > 0.5, q0  # far from the joint limits
    assert torch.autograd.gradcheck(loss, params, eps=1e-6, atol=1e-6, rtol=1e-4)
    grads = torch.autograd.grad(loss(*params), params)
    assert all(float(g.abs().sum()) > 0 for g in grads)


def test_apg_config_keys_are_validated(tmp_path: Path) -> None:
    cfg = load_config(_write(tmp_path, TINY), ["critic=true", "window=7"])
    assert cfg.algo == "apg" and cfg.vectorization == "torch"
    assert cfg.hyperparams["window"] == 7 and cfg.hyperparams["critic"] is True
    bad = [
        ({"window": 0}, "window: expected an integer >= 1"),
        ({"n_steps": 64}, "n_steps: unknown key"),
        ({"gamma": 1.5}, "gamma: expected a number in [0, 1]"),
        ({"learning_rate": "3e-4"}, "PyYAML reads 1e-4"),
        ({"clip_gradient": "wrap"}, "clip_gradient: expected clamp or straight_through"),
        ({"policy_kwargs": {"net_arch": [8], "ortho_init": True}}, "ortho_init: unknown key"),
        ({"vectorization": "dummy"}, "vectorization: expected one of torch"),
        ({"env_id": "dhkin/PlanarReachGoal-v0"}, "apg needs flat Box observations"),
    ]
    for change, message in bad:
        f = _write(tmp_path, {**TINY, **change}, "bad.yaml")
        with pytest.raises(ConfigError) as err:
            load_config(f)
        assert message in str(err.value) and str(f) in str(err.value)
        assert "\n" not in str(err.value)


@pytest.mark.slow
def test_tiny_run_trains_saves_resumes_loads_predicts_exports(tmp_path: Path) -> None:
    f = _write(tmp_path, {**TINY, "critic": True})
    run_dir = tmp_path / "run"
    assert main(["train", str(f), "--run-dir", str(run_dir), "--no-progress"]) == 0
    run = RunDir(run_dir)
    for name in ("config.yaml", "env.yaml", "versions.yaml", "seed.txt", "metrics.csv"):
        assert (run_dir / name).is_file()
    assert list(run.tb_dir.glob("events.out.tfevents*"))
    assert [c.step for c in run.checkpoints()] == [400, 800]
    best = run.best_score()
    assert best is not None and best["num_timesteps"] in (400, 800)
    rows = list(csv.DictReader(run.metrics_file.read_text().splitlines()))
    assert {"train/actor_loss", "train/critic_loss", "eval/success_rate"} <= set(rows[0])
    assert any(r["eval/success_rate"] for r in rows) and any(r["train/actor_loss"] for r in rows)

    # a crash after checkpoint 400: the resume continues from its step count
    shutil.rmtree(run.checkpoints_dir / "step_000000800")
    resume(run_dir, progress_bar=False)
    assert run.resumes()[-1]["num_timesteps"] == 400
    assert [c.step for c in run.checkpoints()] == [400, 800]
    steps = [int(r["env_steps"]) for r in csv.DictReader(run.metrics_file.read_text().splitlines())]
    assert steps == sorted(steps) and steps[-1] == 800
    state = torch.load(run.checkpoints()[-1].model, weights_only=True)
    assert state["num_timesteps"] == 800 and state["n_updates"] == 800 // 40

    # load_policy: the actor with its normalisation applied to raw observations
    policy = load_policy(run_dir, "last")
    assert isinstance(policy, APGPolicy)
    env = gym.make("dhkin/PlanarReach-v0")
    obs = np.stack([env.reset(seed=i)[0] for i in range(16)])
    actions, _ = policy.predict(obs, deterministic=True)
    assert actions.shape == (16, 2) and np.all(np.abs(actions) <= 1.0)
    a = policy.actor
    assert float(a.normalizer.count) > 800  # statistics of the training observations
    x = (torch.as_tensor(obs, dtype=torch.float64) - a.normalizer.mean) / torch.sqrt(
        a.normalizer.var + a.normalizer.eps
    )
    manual = torch.tanh(a.net(x.clamp(-10, 10).float())).detach().numpy()
    np.testing.assert_allclose(actions, manual, atol=1e-6)
    single, _ = policy.predict(obs[0])
    np.testing.assert_allclose(single, actions[0], atol=1e-6)

    # export: the program's actions match predict on 1,000 observations
    program = torch.export.load(str(export_policy(run_dir, tmp_path / "p.pt2", "last"))).module()
    space = env.observation_space
    space.seed(0)
    many = np.stack([space.sample() for _ in range(1000)]).astype(np.float32)
    with torch.no_grad():
        exported = program(torch.as_tensor(many)).numpy()
    np.testing.assert_allclose(exported, policy.predict(many)[0], atol=1e-5)
    rec = measure(run_dir, episodes=4)
    assert rec["algo"] == "apg" and rec["env_steps"] == 800


@pytest.mark.slow
def test_apg_learns_planar_reach(tmp_path: Path) -> None:
    """A short run reaches most goals: the success rate, not only that it runs."""
    cfg = load_config(
        _write(
            tmp_path,
            {
                **TINY,
                "n_envs": 128,
                "n_timesteps": 300_000,
                "checkpoint_freq": 0,
                "evaluation": {"episodes": 100, "frequency": 0, "tolerance": 0.1},
                "window": 10,
                "learning_rate": 3.0e-3,
                "policy_kwargs": {"net_arch": [64, 64]},
            },
        )
    )
    one_update = train(dataclasses.replace(cfg, n_timesteps=1), tmp_path / "r0", False)
    run = train(cfg, tmp_path / "r1", progress_bar=False)
    before = run_episodes(load_policy(one_update.path), cfg.env_id, {}, 100, 2_000_000_000, 0.1)
    after = run_episodes(load_policy(run.path), cfg.env_id, {}, 100, 2_000_000_000, 0.1)
    assert before.success_rate < 0.2
    assert after.success_rate >= 0.5
    assert after.mean_return > 0.5 * before.mean_return  # returns are negative distances


@pytest.mark.slow
def test_same_seed_same_metrics(tmp_path: Path) -> None:
    """CPU, one thread, the same config and seed: the same metrics.csv, wall time aside."""
    cfg = load_config(_write(tmp_path, {**TINY, "critic": True, "evaluation": {"frequency": 0}}))
    tables = []
    for name in ("a", "b"):
        run = train(cfg, tmp_path / name, progress_bar=False)
        rows = list(csv.DictReader(run.metrics_file.read_text().splitlines()))
        tables.append([{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows])
    assert tables[0] == tables[1] and len(tables[0]) >= 2
    other = train(dataclasses.replace(cfg, seed=1), tmp_path / "c", progress_bar=False)
    rows = list(csv.DictReader(other.metrics_file.read_text().splitlines()))
    assert [r["train/actor_loss"] for r in rows] != [r["train/actor_loss"] for r in tables[0]]
