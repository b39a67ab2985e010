"""rl-baselines3-zoo reads configs/zoo/dhkin.yml and trains a dhkin env through its own CLI."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_rl_zoo_trains_from_the_shipped_config(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    env = dict(os.environ)
    paths = [str(ROOT / p) for p in ("src", "envs", "train")]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    cmd = [
        sys.executable, "-m", "rl_zoo3.train",
        "--gym-packages", "dhkin_envs",
        "--env", "dhkin/PlanarReach-v0",
        "--algo", "ppo",
        "-conf", str(ROOT / "configs" / "zoo" / "dhkin.yml"),
        "-n", "1000",
        "-f", str(tmp_path / "logs"),
        "--seed", "0",
        "--eval-freq", "-1",
    ]  # fmt: skip
    proc = subprocess.run(cmd, env=env, cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "logs" / "ppo" / "dhkin-PlanarReach-v0_1"
    assert (run / "dhkin-PlanarReach-v0.zip").is_file()
    assert (run / "dhkin-PlanarReach-v0" / "vecnormalize.pkl").is_file()
