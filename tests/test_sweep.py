"""``dhkin sweep``: config errors, the statistics of the report (against scipy), and tiny local
Ray Tune sweeps: one that completes with both trials in its report, one whose trial fails once
after its first checkpoint and resumes from it."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from scipy import stats

from dhkin_train._sweep_report import mean_t_interval, summarize, t_quantile_975
from dhkin_train.cli import main
from dhkin_train.measure import measure
from dhkin_train.sweep import FAIL_ONCE_ENV

TINY_TRAIN: dict[str, Any] = {
    "algo": "ppo",
    "env_id": "dhkin/PlanarReach-v0",
    "n_envs": 8,
    "normalize": True,
    "n_timesteps": 512,
    "checkpoint_freq": 256,
    "evaluation": {"episodes": 4, "frequency": 256, "tolerance": 0.05},
    "n_steps": 32,
    "batch_size": 64,
    "n_epochs": 2,
    "policy_kwargs": {"net_arch": [16, 16]},
}


def write_sweep(tmp_path: Path, sweep: dict[str, Any], train: dict[str, Any] = TINY_TRAIN) -> Path:
    (tmp_path / "train.yaml").write_text(yaml.safe_dump(train))
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"train_config": "train.yaml", **sweep}))
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


# --- the statistics ---------------------------------------------------------------------------


def test_t_quantile_matches_scipy() -> None:
    for df in [*range(1, 61), 100, 1000]:
        assert t_quantile_975(df) == pytest.approx(stats.t.ppf(0.975, df), rel=2e-6)


def test_summary_matches_scipy() -> None:
    rates = [0.62, 0.70, 0.58, 0.81]
    trials = [
        {
            "trial": f"c0_seed{i}",
            "config": "c0",
            "seed": i,
            "status": "ok",
            "success_rate": r,
            "successes": round(r * 50),
            "episodes": 50,
            "mean_return": -10.0 + i,
        }
        for i, r in enumerate(rates)
    ]
    trials.append({"trial": "c1_seed0", "config": "c1", "seed": 0, "status": "error"})
    (s0, s1) = summarize(trials, [("c0", {"lr": 1.0e-3}), ("c1", {"lr": 3.0e-4})])
    lo, hi = stats.t.interval(0.95, len(rates) - 1, loc=sum(rates) / 4, scale=stats.sem(rates))
    assert s0.success_mean == pytest.approx(sum(rates) / 4)
    assert s0.t95 == pytest.approx((lo, hi), rel=1e-6)
    k = sum(round(r * 50) for r in rates)
    ci = stats.binomtest(k, 200).proportion_ci(0.95, method="wilson")
    assert (s0.successes, s0.episodes) == (k, 200)
    assert s0.wilson95 == pytest.approx((ci.low, ci.high), abs=1e-6)
    assert s1.failed == ("c1_seed0",) and s1.seeds == () and math.isnan(s1.success_mean)
    low = [{**trials[0], "success_rate": r} for r in (0.0, 0.02)]
    (clipped,) = summarize(low, [("c0", {})])
    assert clipped.t95[0] == 0.0 and mean_t_interval([0.0, 0.02])[1] < 0.0
    mean, lo1, hi1 = mean_t_interval([0.5])
    assert mean == 0.5 and math.isnan(lo1) and math.isnan(hi1)


# --- config errors: exit status 2, one line naming the key, before Ray starts -----------------


@pytest.mark.parametrize(
    ("sweep", "key"),
    [
        ({"seeds": []}, "seeds"),
        ({"seeds": [0, 0]}, "seeds"),
        ({"seeds": [0], "grid": {"learning_rate": 1.0e-3}}, "grid.learning_rate"),
        ({"seeds": [0], "grid": {"seed": [1, 2]}}, "grid.seed"),
        ({"seeds": [0], "set": {"threads": 4}}, "set.threads"),
        ({"seeds": [0], "num_cpus": 2, "cpus_per_trial": 4}, "cpus_per_trial"),
        ({"seeds": [0], "measure": {"episodes": 0}}, "measure.episodes"),
        ({"seeds": [0], "max_failure": 1}, "max_failure"),
        ({"seeds": [0], "train_config": "missing.yaml"}, "train_config"),
        ({"seeds": [0], "grid": {"learning_rate": ["3e-4"]}}, "learning_rate"),
        ({"seeds": [0], "grid": {"n_epoch": [2]}}, "n_epoch"),
    ],
)
def test_bad_sweep_config_exits_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], sweep: dict[str, Any], key: str
) -> None:
    path = write_sweep(tmp_path, sweep)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"dhkin sweep: error: {path}")
    assert f"{key}:" in err
    assert not (tmp_path / "out").exists()


# --- sweeps on a local Ray session ------------------------------------------------------------


@pytest.fixture(scope="module")
def ray_session() -> Iterator[None]:
    """One local Ray instance (2 CPUs, no dashboard) for the module's sweeps."""
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False)
    yield
    ray.shutdown()


@pytest.mark.slow
def test_two_trial_sweep_reports_both_and_reruns(
    ray_session: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(
        tmp_path,
        {"seeds": [0], "grid": {"learning_rate": [1.0e-3, 3.0e-4]}, "measure": {"episodes": 10}},
    )
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"report: {out / 'report.md'}" in printed

    trials = read_csv(out / "trials.csv")
    assert [(t["trial"], t["status"], t["learning_rate"]) for t in trials] == [
        ("c0_seed0", "ok", "0.001"),
        ("c1_seed0", "ok", "0.0003"),
    ]
    results = read_csv(out / "results.csv")
    assert [r["config"] for r in results] == ["c0", "c1"]
    assert sum(r["best"] == "True" for r in results) == 1
    for t, r in zip(trials, results, strict=True):
        run = Path(t["run_dir"])
        assert run.parent == out / "trials"
        cfg = yaml.safe_load((run / "config.yaml").read_text())
        assert (cfg["threads"], cfg["seed"], cfg["learning_rate"]) == (
            1,
            0,
            float(t["learning_rate"]),
        )
        assert int(t["env_steps"]) == 512 and int(t["resumes"]) == 0
        # the reported success is the held-out measure of the trial's best policy, measured again
        again = measure(run, episodes=10)
        assert int(t["successes"]) == again["successes"]
        assert float(r["success_mean"]) == pytest.approx(again["success_rate"], abs=1e-4)
        assert int(r["episodes"]) == 10 and r["success_t95_low"] == ""  # one seed: no t-interval
    report = (out / "report.md").read_text()
    assert "c0_seed0" in report and "c1_seed0" in report and "Best configuration: **c" in report

    # the same sweep again over the same folder: the trials are trained already, only measured
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0
    assert read_csv(out / "trials.csv") == trials
    assert not (Path(trials[0]["run_dir"]) / "resumes.jsonl").exists()

    # ... but not with another grid: c0_seed0's folder holds a run with learning_rate 0.001
    changed = write_sweep(tmp_path, {"seeds": [0], "grid": {"learning_rate": [5.0e-4]}})
    assert main(["sweep", str(changed), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "c0_seed0: learning_rate: the run folder holds" in err


@pytest.mark.slow
def test_injected_failure_resumes_from_checkpoint(
    ray_session: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    train = {**TINY_TRAIN, "n_timesteps": 1024}
    path = write_sweep(
        tmp_path, {"seeds": [5], "max_failures": 1, "measure": {"episodes": 10}}, train
    )
    monkeypatch.setenv(FAIL_ONCE_ENV, "c0_seed5")
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0

    (trial,) = read_csv(out / "trials.csv")
    assert trial["status"] == "ok" and int(trial["env_steps"]) == 1024
    run = Path(trial["run_dir"])
    assert (
        (run / "injected_failure.txt")
        .read_text()
        .startswith("failed after checkpoint step_000000256")
    )
    resumes = [json.loads(line) for line in (run / "resumes.jsonl").read_text().splitlines()]
    assert [r["num_timesteps"] for r in resumes] == [256]  # resumed once, from checkpoint 1
    assert int(trial["resumes"]) == 1
    rows = read_csv(run / "metrics.csv")
    steps = [int(r["env_steps"]) for r in rows]
    walls = [float(r["wall_time_s"]) for r in rows]
    # continued: steps and wall time never go back (a restart would begin again at 256, 0 s)
    assert steps == sorted(steps) and walls == sorted(walls)
    assert steps[0] == 256 and steps[-1] == 1024
    assert (
        len(list((run / "tb").glob("events.out.tfevents*"))) == 2
    )  # one TensorBoard run, continued
