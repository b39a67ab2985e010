"""Training configs: typed validation, lookup tables, overrides, one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
import yaml

from dhkin.errors import DHKinError
from dhkin_train._lookup import ConstantSchedule, LinearSchedule
from dhkin_train.cli import main
from dhkin_train.config import ConfigError, TrainConfig, apply_overrides, load_config

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "configs" / "train").glob("*.yaml"))

BASE = {
    "algo": "ppo",
    "env_id": "dhkin/PlanarReach-v0",
    "n_timesteps": 256,
    "n_envs": 2,
    "n_steps": 64,
    "batch_size": 64,
}


def write(tmp_path: Path, data: object, name: str = "cfg.yaml") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return p


def test_valid_config_is_typed(tmp_path: Path) -> None:
    data = {
        **BASE,
        "normalize": {"norm_reward": False},
        "learning_rate": {"schedule": "linear", "initial": 3.0e-4, "final": 0.0},
        "clip_range": {"schedule": "constant", "value": 0.2},
        "policy_kwargs": {"net_arch": {"pi": [32], "vf": [32]}, "activation_fn": "tanh"},
        "evaluation": {"episodes": 3, "tolerance": 0.05},
    }
    cfg = load_config(write(tmp_path, data))
    assert isinstance(cfg, TrainConfig)
    assert cfg.normalize is not None and not cfg.normalize.norm_reward and cfg.normalize.norm_obs
    assert cfg.evaluation.episodes == 3 and cfg.evaluation.tolerance == 0.05
    kw = cfg.algo_kwargs(2)
    assert kw["policy_kwargs"]["activation_fn"] is torch.nn.Tanh
    lr = kw["learning_rate"]
    assert isinstance(lr, LinearSchedule) and lr(1.0) == 3.0e-4 and lr(0.0) == 0.0
    assert lr(0.5) == pytest.approx(1.5e-4)
    assert kw["clip_range"] == ConstantSchedule(0.2)
    # the resolved config round-trips
    again = load_config(write(tmp_path, cfg.to_dict(), "again.yaml"))
    assert again.to_dict() == cfg.to_dict()


def test_her_and_noise_lookup(tmp_path: Path) -> None:
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    data = {
        "algo": "sac",
        "env_id": "dhkin/PlanarReachGoal-v0",
        "n_timesteps": 100,
        "n_envs": 1,
        "learning_starts": 100,
        "replay_buffer_class": "HerReplayBuffer",
        "replay_buffer_kwargs": {"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        "action_noise": {"type": "normal", "sigma": 0.1},
        "train_freq": [1, "episode"],
    }
    kw = load_config(write(tmp_path, data)).algo_kwargs(2)
    assert kw["replay_buffer_class"] is HerReplayBuffer
    assert isinstance(kw["action_noise"], NormalActionNoise)
    assert kw["train_freq"] == (1, "episode")


def test_overrides_dotted_keys(tmp_path: Path) -> None:
    p = write(tmp_path, BASE)
    cfg = load_config(
        p, ["evaluation.episodes=7", "policy_kwargs.net_arch=[16, 16]", "gamma=0.9", "seed=3"]
    )
    assert cfg.evaluation.episodes == 7 and cfg.seed == 3
    assert cfg.hyperparams["policy_kwargs"] == {"net_arch": [16, 16]}
    assert cfg.hyperparams["gamma"] == 0.9
    with pytest.raises(ConfigError, match="--set"):
        apply_overrides(BASE, ["novalue"], "x.yaml")


@pytest.mark.parametrize(
    ("content", "key"),
    [
        ("algo: ppo\nenv_id: [unclosed\n", "line"),  # bad YAML
        ({**BASE, "n_steps": "many"}, "n_steps"),  # wrong type
        ({**BASE, "learning_rate": "3e-4"}, "learning_rate"),  # PyYAML's string float
        ({**BASE, "n_stepz": 64}, "n_stepz"),  # unknown key
        ({**BASE, "buffer_size": 100}, "buffer_size"),  # not an argument of PPO
        ({**BASE, "env_id": "dhkin/Nope-v0"}, "env_id"),  # unknown env id
        ({**BASE, "env_kwargs": {"bogus": 1}}, "env_kwargs"),  # the env rejects it
        ({**BASE, "policy_kwargs": {"activation_fn": "Tanh()"}}, "policy_kwargs"),  # no eval
        ({**BASE, "evaluation": {"episodez": 3}}, "evaluation.episodez"),
        ({**BASE, "vectorization": "threads"}, "vectorization"),
        ({k: v for k, v in BASE.items() if k != "n_timesteps"}, "n_timesteps"),
        (
            {
                **BASE,
                "env_id": "dhkin/PlanarReachGoal-v0",
                "replay_buffer_class": "HerReplayBuffer",
            },
            "replay_buffer_class",
        ),  # PPO cannot use HER
        (
            {**BASE, "algo": "sac", "replay_buffer_class": "HerReplayBuffer"},
            "replay_buffer_class",
        ),  # HER needs a goal env
        (
            {
                **BASE,
                "algo": "sac",
                "env_id": "dhkin/PlanarReachGoal-v0",
                "replay_buffer_class": "HerReplayBuffer",
                "learning_starts": 100,
            },
            "learning_starts",
        ),  # HER cannot sample before the first episodes end (2 copies x 100 steps)
        (
            {**BASE, "learning_rate": {"schedule": "cosine", "initial": 1.0}},
            "learning_rate",
        ),
    ],
)
def test_config_errors_name_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: object, key: str
) -> None:
    p = write(tmp_path, content)
    run_dir = tmp_path / "run"
    assert main(["train", str(p), "--run-dir", str(run_dir), "--no-progress"]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(p) in lines[0] and key in lines[0]
    assert not run_dir.exists()
    with pytest.raises(DHKinError):
        load_config(p)


def test_missing_file_and_bad_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nope.yaml"
    assert main(["train", str(missing), "--run-dir", str(tmp_path / "r")]) == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and str(missing) in line
    p = write(tmp_path, BASE)
    assert main(["train", str(p), "--set", "n_envs=two", "--run-dir", str(tmp_path / "r")]) == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and str(p) in line and "n_envs" in line
    assert not (tmp_path / "r").exists()


def test_torch_vectorization_is_checked(tmp_path: Path) -> None:
    from dhkin_train._vec import torch_vector_missing

    missing = torch_vector_missing("dhkin/PlanarReach-v0")
    p = write(tmp_path, {**BASE, "vectorization": "torch"})
    if missing is None:
        assert load_config(p).vectorization == "torch"
    else:
        with pytest.raises(ConfigError, match="vectorization: torch needs"):
            load_config(p)


def test_default_copies() -> None:
    from dhkin_train.config import parse_config

    base = {"env_id": "dhkin/PlanarReach-v0", "n_timesteps": 10}
    assert parse_config({**base, "algo": "sac"}).n_envs == 8
    assert parse_config({**base, "algo": "ppo"}).n_envs == 8


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_configs_load(path: Path) -> None:
    cfg = load_config(path)
    assert cfg.evaluation.frequency > 0 and cfg.checkpoint_freq > 0
    assert (path.parent / "RESULTS.md").read_text().count(path.name) >= 1


def test_wilson_interval_matches_scipy() -> None:
    from scipy.stats import binomtest

    from dhkin_train._episodes import wilson_interval

    for k, n in ((0, 500), (480, 500), (500, 500), (7, 13)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert lo == pytest.approx(ci.low, abs=1e-6) and hi == pytest.approx(ci.high, abs=1e-6)
