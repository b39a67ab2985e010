"""``dhkin compare``: the same episodes for every method, float64 errors, honest intervals."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.stats import binomtest

from dhkin_train.cli import main
from dhkin_train.compare import compare, load_compare_config, parse_compare_config
from dhkin_train.compare.rollout import run_method
from dhkin_train.config import ConfigError

REPO = Path(__file__).resolve().parents[1]


def controllers_cfg(episodes: int = 30, **extra: Any) -> Any:
    data = {
        "env_id": "dhkin/PlanarReach-v0",
        "episodes": episodes,
        "seed": 123,
        "gif": False,
        "methods": {
            "analytic-ik": {"controller": "analytic"},
            "numeric": {"controller": "numeric"},
        },
    }
    data.update(extra)
    return parse_compare_config(data, "test.yaml")


class Recorder:
    """A predictor that remembers its first observation and acts at random."""

    def __init__(self, seed: int) -> None:
        self.first: np.ndarray | None = None
        self.rng = np.random.default_rng(seed)

    def predict(
        self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> Any:
        if self.first is None:
            self.first = np.array(obs, copy=True)
        return self.rng.uniform(-1, 1, (len(obs), 2)).astype(np.float32), state


def test_every_method_meets_the_same_episodes() -> None:
    a, b = Recorder(0), Recorder(1)
    ep_a = run_method(a, "dhkin/PlanarReach-v0", {}, 16, 77)
    ep_b = run_method(b, "dhkin/PlanarReach-v0", {}, 16, 77)
    assert a.first is not None and b.first is not None
    np.testing.assert_array_equal(a.first, b.first)  # same starts and goals, copy by copy
    assert len(np.unique(a.first[:, 10:12], axis=0)) == 16  # and 16 different goals
    # different actions, so different outcomes: the results are per method
    assert not np.array_equal(ep_a.final["pos_err"], ep_b.final["pos_err"])
    assert (ep_a.lengths == 100).all()  # PlanarReach's time limit; nothing counted after it


@pytest.mark.slow
def test_controllers_reach_to_float64_precision_and_intervals_are_wilson(tmp_path: Path) -> None:
    res = compare(controllers_cfg(), tmp_path / "out", log=None)
    ana = res.row("analytic-ik")
    # errors come from the float64 state: far below float32 observation rounding (~1e-7 m)
    assert ana["pos_err"]["max"] < 1e-12
    assert ana["within"][0.001]["successes"] == 30
    num = res.row("numeric")
    assert num["within"][0.05]["successes"] == 30
    for row in res.rows:
        for judged in row["within"].values():
            ci = binomtest(judged["successes"], judged["episodes"]).proportion_ci(method="wilson")
            assert judged["wilson_95"] == pytest.approx((ci.low, ci.high), abs=1e-6)
    for name in (
        "report.md",
        "results.csv",
        "config.yaml",
        "errors.png",
        "success_vs_threshold.png",
    ):
        assert (res.out / name).is_file(), name
    assert not list(res.out.glob(".tmp-*"))  # every file was renamed into place
    with open(res.out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == ["analytic-ik", "numeric"]
    assert float(rows[0]["within_0.001m"]) == 1.0
    report = (res.out / "report.md").read_text()
    assert "| analytic-ik |" in report and "Most precise: **analytic-ik**" in report


def test_model_error_costs_nominal_ik_and_calibration_wins_it_back(tmp_path: Path) -> None:
    cfg = controllers_cfg(
        episodes=20,
        env_kwargs={"robot": str(REPO / "configs/compare/planar2r_miscalibrated.yaml")},
        model_robot="planar2r",
        methods={
            "nominal": {"controller": "analytic"},
            "calibrated": {"controller": "analytic", "calibrate": {"poses": 20}},
        },
    )
    res = compare(cfg, tmp_path / "err", log=None)
    # a1 is 2 cm long and a2 1.5 cm short: the nominal model misses by centimetres
    assert res.row("nominal")["pos_err"]["median"] > 5e-3
    assert res.row("calibrated")["pos_err"]["max"] < 1e-9


@pytest.mark.slow
def test_grind_comparison_reports_path_quality(tmp_path: Path) -> None:
    cfg = parse_compare_config(
        {
            "env_id": "dhkin/Grind-v0",
            "episodes": 6,
            "gif": False,
            "methods": {"resolved-rate": {"controller": "resolved-rate"}},
        }
    )
    res = compare(cfg, tmp_path / "grind", log=None)
    row = res.row("resolved-rate")
    assert row["success"]["successes"] == 6  # resolved rate grinds every profile (500/500 here)
    assert row["path_rms"]["max"] < 1e-4 and row["collision_episodes"] == 0
    assert row["removed_fraction"]["mean"] > 0.95
    assert "path RMS" in (res.out / "report.md").read_text()


@pytest.mark.parametrize(
    ("data", "key"),
    [
        (
            {"env_id": "dhkin/PlanarReach-v0", "methods": {"a": {"controller": "x"}}},
            "methods.a.controller",
        ),
        ({"env_id": "dhkin/Nope-v0", "methods": {"a": {"controller": "analytic"}}}, "env_id"),
        ({"env_id": "dhkin/PlanarReach-v0", "methods": {}}, "methods"),
        (
            {
                "env_id": "dhkin/PlanarReach-v0",
                "episodes": 0,
                "methods": {"a": {"controller": "analytic"}},
            },
            "episodes",
        ),
        (
            {
                "env_id": "dhkin/PlanarReach-v0",
                "bogus": 1,
                "methods": {"a": {"controller": "analytic"}},
            },
            "bogus",
        ),
        (
            {
                "env_id": "dhkin/PlanarReach-v0",
                "methods": {"a": {"run": "r", "controller": "analytic"}},
            },
            "methods.a",
        ),
        (
            {
                "env_id": "dhkin/PlanarReach-v0",
                "methods": {"a": {"run": "r", "calibrate": {"poses": 3}}},
            },
            "methods.a.calibrate",
        ),
    ],
)
def test_bad_configs_name_the_key(data: dict[str, Any], key: str) -> None:
    with pytest.raises(ConfigError, match=f"^bad.yaml: {key.replace('.', '[.]')}"):
        parse_compare_config(data, "bad.yaml")


def test_cli_compare_and_its_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "env_id: dhkin/PlanarReach-v0\nepisodes: 8\ngif: false\n"
        "methods: {ppo: {run: no/such/run}, ik: {controller: analytic}}\n"
    )
    assert main(["compare", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "methods.ppo.run" in err[0] and "no/such/run" in err[0]
    assert not (tmp_path / "o" / "report.md").exists()
    status = main(
        [
            "compare",
            str(cfg),
            "--out",
            str(tmp_path / "o"),
            "--set",
            "methods={ik: {controller: analytic}}",
        ]
    )
    assert status == 0
    out = capsys.readouterr().out
    assert "| ik |" in out and str(tmp_path / "o" / "report.md") in out


def test_shipped_compare_configs_load() -> None:
    for path in sorted((REPO / "configs" / "compare").glob("*.yaml")):
        if "miscalibrated" in path.name:
            continue  # a robot table, not a comparison
        cfg = load_compare_config(path)
        assert cfg.episodes >= 500 and cfg.methods


def test_learned_ik_is_a_method(tmp_path: Path) -> None:
    import dhkin
    from dhkin_train.learned_ik import save_learned_ik, train_ik

    model = train_ik(dhkin.load_robot("planar2r"), steps=5, batch=32, hypotheses=2, hidden=16)
    save_learned_ik(model, tmp_path / "lik")
    cfg = controllers_cfg(
        episodes=10,
        methods={
            "net": {"learned_ik": str(tmp_path / "lik")},
            "net+ik": {"learned_ik": str(tmp_path / "lik"), "refine": 5},
        },
    )
    res = compare(cfg, tmp_path / "out", log=None)
    net, refined = res.row("net"), res.row("net+ik")
    assert net["kind"] == "learned-ik" and net["train_wall_time_s"] is not None
    assert "5 ik.solve iterations" in refined["model"]
    # five numeric iterations from the (untrained) network's guess beat the guess itself
    assert refined["pos_err"]["median"] < net["pos_err"]["median"]
    with pytest.raises(ConfigError, match=r"methods\.net\.learned_ik: .* holds no model"):
        compare(controllers_cfg(methods={"net": {"learned_ik": str(tmp_path)}}), tmp_path / "x")
