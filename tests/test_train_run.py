"""Training runs with tiny budgets: the run folder, saving, resume after SIGKILL and mid-write
crashes, determinism of the first updates, load_policy, and export matching predict."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import dhkin_envs  # noqa: F401
from dhkin_train import load_policy
from dhkin_train._callbacks import better
from dhkin_train.cli import main
from dhkin_train.run import CRASH_ENV, RunDir
from dhkin_train.train import resume

ROOT = Path(__file__).resolve().parents[1]

PPO_TINY: dict[str, Any] = {
    "algo": "ppo",
    "env_id": "dhkin/PlanarReach-v0",
    "n_envs": 2,
    "normalize": True,
    "n_timesteps": 512,
    "seed": 3,
    "threads": 1,
    "checkpoint_freq": 128,
    "evaluation": {"episodes": 2, "frequency": 256, "tolerance": 0.05},
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 2,
    "policy_kwargs": {"net_arch": [16, 16]},
}

SAC_HER_TINY: dict[str, Any] = {
    "algo": "sac",
    "env_id": "dhkin/PlanarReachGoal-v0",
    "n_envs": 2,
    "normalize": {"norm_reward": False},
    "n_timesteps": 400,
    "seed": 1,
    "checkpoint_freq": 300,
    "evaluation": {"episodes": 2, "frequency": 300},
    "learning_starts": 200,
    "batch_size": 32,
    "buffer_size": 1000,
    "replay_buffer_class": "HerReplayBuffer",
    "replay_buffer_kwargs": {"n_sampled_goal": 2, "goal_selection_strategy": "future"},
    "policy_kwargs": {"net_arch": [16, 16]},
}


def write_config(tmp_path: Path, data: dict[str, Any], name: str = "cfg.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def read_metrics(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv") as fh:
        return list(csv.DictReader(fh))


def train_cli(cfg: Path, run: Path, *extra: str) -> None:
    assert main(["train", str(cfg), "--run-dir", str(run), "--no-progress", *extra]) == 0


def env_subprocess() -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(ROOT / p) for p in ("src", "envs", "train")]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    return env


def observations(env_id: str, n: int) -> Any:
    """n observations from seeded episodes (resets and a few random steps)."""
    env = gym.make(env_id)
    env.action_space.seed(0)
    obs: list[Any] = []
    o, _ = env.reset(seed=0)
    while len(obs) < n:
        obs.append(o)
        o, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc or len(obs) % 20 == 0:
            o, _ = env.reset(seed=len(obs))
    if isinstance(obs[0], dict):
        return {k: np.stack([x[k] for x in obs]) for k in obs[0]}
    return np.stack(obs)


# --- the run folder ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("ppo")
    run = tmp / "run"
    train_cli(write_config(tmp, PPO_TINY), run)
    return run


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("sac")
    run = tmp / "run"
    train_cli(write_config(tmp, SAC_HER_TINY), run)
    return run


@pytest.mark.slow
def test_run_folder_layout(ppo_run: Path) -> None:
    for name in ("config.yaml", "env.yaml", "versions.yaml", "seed.txt", "metrics.csv"):
        assert (ppo_run / name).is_file(), name
    cfg = yaml.safe_load((ppo_run / "config.yaml").read_text())
    assert cfg["n_steps"] == 64 and cfg["vectorization"] == "dummy"  # resolved, defaults in
    assert cfg["normalize"]["norm_obs"] is True
    env = yaml.safe_load((ppo_run / "env.yaml").read_text())
    assert env["id"] == "dhkin/PlanarReach-v0" and env["max_episode_steps"] == 100
    assert "dhkin" in yaml.safe_load((ppo_run / "versions.yaml").read_text())
    assert (ppo_run / "seed.txt").read_text().strip() == "3"
    assert any((ppo_run / "tb").glob("events.out.tfevents.*"))
    run = RunDir(ppo_run)
    cks = run.checkpoints()
    assert cks[-1].step == 512 and len(cks) == 3  # the last three are kept
    assert all(c.vecnormalize is not None and c.replay_buffer is None for c in cks)
    assert not list((ppo_run / "checkpoints").glob(".tmp-*"))
    score = json.loads((ppo_run / "best" / "score.json").read_text())
    assert set(score) >= {"success_rate", "mean_return", "num_timesteps"}
    assert (ppo_run / "best" / "vecnormalize.pkl").is_file()


@pytest.mark.slow
def test_metrics_columns(ppo_run: Path) -> None:
    rows = read_metrics(ppo_run)
    cols = set(rows[0])
    assert {"env_steps", "wall_time_s", "eval/success_rate", "eval/mean_return"} <= cols
    assert {"train/value_loss", "train/policy_gradient_loss", "train/entropy_loss"} <= cols
    steps = [int(r["env_steps"]) for r in rows]
    assert steps == sorted(steps) and steps[-1] == 512
    evals = [r for r in rows if r["eval/success_rate"]]
    assert [int(r["env_steps"]) for r in evals] == [256, 512]
    assert any(r["train/value_loss"] for r in rows)
    walls = [float(r["wall_time_s"]) for r in rows]
    assert walls == sorted(walls) and walls[0] > 0


@pytest.mark.slow
def test_off_policy_checkpoint_holds_replay_buffer(sac_run: Path) -> None:
    ck = RunDir(sac_run).latest_checkpoint()
    assert ck is not None and ck.step == 400
    assert ck.replay_buffer is not None and ck.vecnormalize is not None
    cols = set(read_metrics(sac_run)[0])
    assert {"train/actor_loss", "train/critic_loss", "train/ent_coef"} <= cols


# --- loading and export --------------------------------------------------------------------------


def _check_export(run: Path, env_id: str, tmp_path: Path) -> None:
    policy = load_policy(run)
    obs = observations(env_id, 1000)
    expected, _ = policy.predict(obs, deterministic=True)
    out = tmp_path / "policy.pt2"
    assert main(["export", str(run), "--out", str(out)]) == 0
    program = torch.export.load(str(out)).module()
    if isinstance(obs, dict):
        inputs: Any = {k: torch.as_tensor(v) for k, v in obs.items()}
    else:
        inputs = torch.as_tensor(obs)
    with torch.no_grad():
        got = program(inputs).numpy()
    assert got.shape == expected.shape == (1000, 2)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-5)
    # normalisation really is folded in: the raw model on raw observations disagrees
    raw, _ = policy.model.predict(obs, deterministic=True)
    assert np.abs(raw - expected).max() > 1e-3


@pytest.mark.slow
def test_export_matches_predict_ppo(ppo_run: Path, tmp_path: Path) -> None:
    _check_export(ppo_run, "dhkin/PlanarReach-v0", tmp_path)


@pytest.mark.slow
def test_export_matches_predict_sac_her(sac_run: Path, tmp_path: Path) -> None:
    _check_export(sac_run, "dhkin/PlanarReachGoal-v0", tmp_path)


@pytest.mark.slow
def test_load_policy_applies_normalization(ppo_run: Path) -> None:
    policy = load_policy(ppo_run, "last")
    assert policy.normalizer is not None and not policy.normalizer.training
    obs = observations("dhkin/PlanarReach-v0", 8)
    a, state = policy.predict(obs, deterministic=True)
    assert a.shape == (8, 2) and state is None and np.all(np.abs(a) <= 1)
    norm = policy.normalize(obs)
    b, _ = policy.model.predict(norm, deterministic=True)
    np.testing.assert_array_equal(a, b)


# --- determinism ----------------------------------------------------------------------------


@pytest.mark.slow
def test_same_seed_same_metrics(tmp_path: Path) -> None:
    data = {**PPO_TINY, "n_timesteps": 384, "evaluation": {"episodes": 2, "frequency": 256}}
    runs = []
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        run = tmp_path / name
        train_cli(write_config(tmp_path, {**data, "seed": seed}, f"{name}.yaml"), run)
        rows = read_metrics(run)
        for r in rows:
            del r["wall_time_s"]
        runs.append(rows)
    assert len(runs[0]) >= 3 and any(r["train/value_loss"] for r in runs[0])
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]  # the comparison can fail: another seed differs


# --- resume ---------------------------------------------------------------------------------


def _spawn(
    cfg: Path, run: Path, extra_env: dict[str, str] | None = None
) -> subprocess.Popen[bytes]:
    env = env_subprocess()
    env.update(extra_env or {})
    cmd = [sys.executable, "-m", "dhkin_train.cli", "train", str(cfg), "--run-dir", str(run)]
    return subprocess.Popen(
        [*cmd, "--no-progress"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )


@pytest.mark.slow
def test_resume_after_sigkill(tmp_path: Path) -> None:
    data = {**PPO_TINY, "n_timesteps": 2048, "checkpoint_freq": 256}
    cfg = write_config(tmp_path, data)
    run = tmp_path / "run"
    proc = _spawn(cfg, run)
    k_dir = run / "checkpoints" / f"step_{512:09d}"
    deadline = time.monotonic() + 300
    while not (k_dir / "state.json").exists():
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        assert time.monotonic() < deadline
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    folder = RunDir(run)
    at_kill = folder.latest_checkpoint()
    assert at_kill is not None and at_kill.step >= 512
    # a best score that cannot be beaten: the restored score must keep it
    best_before = os.readlink(run / "best")
    score_file = run / "best" / "score.json"
    score = json.loads(score_file.read_text())
    score["success_rate"] = 1.5
    score_file.write_text(json.dumps(score))

    assert main(["train", "--resume", str(run), "--no-progress"]) == 0
    assert folder.resumes()[0]["num_timesteps"] == at_kill.step
    last = folder.latest_checkpoint()
    assert last is not None and last.step == 2048
    assert os.readlink(run / "best") == best_before
    rows = read_metrics(run)
    steps = [int(r["env_steps"]) for r in rows]
    assert steps == sorted(steps) and steps[-1] == 2048
    keyed = [(r["env_steps"], r["eval/success_rate"]) for r in rows]
    assert len(keyed) == len(set(keyed))  # rows after the checkpoint were not kept twice
    walls = [float(r["wall_time_s"]) for r in rows]
    assert walls == sorted(walls)
    assert len(list((run / "tb").iterdir())) >= 2  # one TensorBoard run, a file per process
    assert all(p.is_file() for p in (run / "tb").iterdir())


@pytest.mark.slow
def test_crash_mid_checkpoint_resumes_from_previous(tmp_path: Path) -> None:
    data = {**PPO_TINY, "n_timesteps": 768, "checkpoint_freq": 256}
    cfg = write_config(tmp_path, data)
    run = tmp_path / "run"
    proc = _spawn(cfg, run, {CRASH_ENV: "2"})
    proc.wait(timeout=300)
    assert proc.returncode == -signal.SIGKILL
    partial = list((run / "checkpoints").glob(".tmp-step_*"))
    assert [p.name for p in partial] == [f".tmp-step_{512:09d}"]
    assert (partial[0] / "model.zip").is_file() and not (partial[0] / "state.json").exists()
    folder = RunDir(run)
    assert [c.step for c in folder.checkpoints()] == [256]

    folder2 = resume(run, progress_bar=False)
    assert folder2.resumes()[0]["num_timesteps"] == 256
    assert not list((run / "checkpoints").glob(".tmp-*"))
    assert [c.step for c in folder.checkpoints()] == [256, 512, 768]


def test_better_orders_by_success_then_return() -> None:
    a = {"success_rate": 0.5, "mean_return": -10.0}
    assert better(a, None)
    assert better({"success_rate": 0.6, "mean_return": -99.0}, a)
    assert not better({"success_rate": 0.4, "mean_return": 0.0}, a)
    assert better({"success_rate": 0.5, "mean_return": -9.0}, a)
    assert not better(dict(a), a)


def test_resume_needs_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--resume", str(tmp_path), "--no-progress"]) == 2
    assert "config.yaml" in capsys.readouterr().err


@pytest.mark.slow
def test_measure_record(ppo_run: Path) -> None:
    from dhkin_train.measure import measure

    rec = measure(ppo_run, episodes=20, seed=7)
    assert rec["episodes"] == 20 and rec["env_steps"] == 512
    assert rec["successes"] == round(rec["success_rate"] * 20)
    lo, hi = rec["wilson_95"]
    assert 0 <= lo <= rec["success_rate"] <= hi <= 1
    assert rec["tolerance_m"] == 0.05 and rec["train_wall_time_s"] > 0


TORCH_TINY: dict[str, Any] = {
    **PPO_TINY,
    "vectorization": "torch",
    "n_envs": 16,
    "n_timesteps": 2048,
    "checkpoint_freq": 1024,
    "evaluation": {"episodes": 2, "frequency": 1024, "tolerance": 0.05},
    "n_steps": 64,
    "batch_size": 256,
}


@pytest.mark.slow
def test_torch_vectorization_trains_resumes_and_is_deterministic(tmp_path: Path) -> None:
    pytest.importorskip("dhkin_envs.sb3")
    rows = []
    for name in ("a", "b"):
        run = tmp_path / name
        train_cli(write_config(tmp_path, TORCH_TINY, f"{name}.yaml"), run)
        got = read_metrics(run)
        for r in got:
            del r["wall_time_s"]
        rows.append(got)
    assert rows[0] == rows[1]
    assert any(r["rollout/ep_rew_mean"] for r in rows[0])  # VecMonitor over the adapter
    env = yaml.safe_load((tmp_path / "a" / "env.yaml").read_text())
    assert env["vectorization"] == "torch" and env["vector_entry_point"]
    # resume from the first checkpoint of a copy of run a
    import shutil

    run = tmp_path / "c"
    shutil.copytree(tmp_path / "a", run, symlinks=True)
    shutil.rmtree(run / "checkpoints" / f"step_{2048:09d}")
    resume(run, progress_bar=False)
    assert RunDir(run).resumes()[0]["num_timesteps"] == 1024
    assert RunDir(run).latest_checkpoint().step == 2048  # type: ignore[union-attr]
    # resuming a finished run is a no-op: no new rows, no new checkpoint
    before = (run / "metrics.csv").read_text()
    resume(run, progress_bar=False)
    assert (run / "metrics.csv").read_text() == before
    assert [c.step for c in RunDir(run).checkpoints()][-1] == 2048


@pytest.mark.slow
def test_subproc_vectorization_matches_dummy(tmp_path: Path) -> None:
    data = {**PPO_TINY, "n_timesteps": 256, "evaluation": {"episodes": 2, "frequency": 256}}
    rows = []
    for mode in ("dummy", "subproc"):
        run = tmp_path / mode
        train_cli(write_config(tmp_path, {**data, "vectorization": mode}, f"{mode}.yaml"), run)
        got = read_metrics(run)
        for r in got:
            del r["wall_time_s"]
        rows.append(got)
    # the same single envs, seeded alike, in other processes: the same first rollout (later
    # rows may differ in the last bits: the modes are deterministic each, not equal, as documented)
    assert len(rows[0]) == len(rows[1]) and rows[0][0] == rows[1][0]
    assert rows[1][-1]["env_steps"] == "256" and rows[1][-1]["eval/success_rate"] != ""
