"""The main job's pipeline end to end with the tiny budget: train, compare, gate."""

from __future__ import annotations

from pathlib import Path

import pytest

import dhkin_train.demo as demo
from dhkin.errors import InputValueError
from dhkin_train.cli import main


@pytest.mark.slow
def test_tiny_demo_trains_compares_and_the_gate_fails_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # the tiny budget compares 12 episodes; let the gate judge them so its failure path runs
    monkeypatch.setattr(demo, "MIN_GATE_EPISODES", 1)
    res = demo.run_demo(tmp_path / "d", budget="tiny", gate=0.99, setup_seconds=12.0)
    out = capsys.readouterr().out
    # 4,096 PPO steps cannot reach 99%: the demo fails, says so, and still writes everything
    assert res.status == 1 and res.gate_rate < 0.99
    assert "GATE FAILED" in out and "below the 99% gate" in out
    assert "setup:" in out and "train PlanarReach PPO: 4,096 env steps" in out
    for name in ("planar_reach", "grind", "planar_reach_model_error"):
        folder = res.out / "compare" / name
        assert (folder / "report.md").is_file() and (folder / "results.csv").is_file()
    assert (res.out / "compare" / "planar_reach" / "ppo.gif").is_file()
    assert not list((res.out / "compare" / "grind").glob("*.gif"))  # tiny: no Grind GIFs
    assert (res.out / "planar_reach_ppo" / "config.yaml").is_file()
    summary = (res.out / "summary.md").read_text()
    assert "| setup | 12 s |" in summary and "GATE FAILED" in summary
    for method in ("| ppo |", "| analytic-ik |", "| numeric-ik |", "| resolved-rate |"):
        assert method in summary
    assert set(res.timings) == {"setup", "train PlanarReach", "train Grind", "compare"}


def test_the_gate_needs_enough_episodes_and_a_rate(tmp_path: Path) -> None:
    with pytest.raises(InputValueError, match=r"^gate: .*>= 200"):
        demo.run_demo(tmp_path, budget="tiny", gate=0.95)
    with pytest.raises(InputValueError, match=r"^gate: expected a success rate"):
        demo.run_demo(tmp_path, budget="full", gate=95.0)
    with pytest.raises(InputValueError, match=r"^budget: "):
        demo.run_demo(tmp_path, budget="huge")
    assert not (tmp_path / "summary.md").exists()


def test_demo_cli_rejects_a_bad_gate(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--gate", "high"])
    assert exc.value.code == 2 and "--gate" in capsys.readouterr().err
    assert main(["demo", "--budget", "tiny"]) == 2  # gate on, 12 episodes: refused up front
    assert "gate:" in capsys.readouterr().err
