"""``dhkin robots``, ``fk``, ``jacobian``, ``ik``, ``plan`` and ``render`` from the command line.

Values are checked against independent references: Robotics Toolbox for Python's Puma560 (FK
and Jacobians), hand-written planar kinematics, and the FK of each IK answer against the pose
asked for. Most calls go through ``main`` in-process; the slow tests run each subcommand as its
own process (``python -m dhkin_train.cli``, as the console script does) for the exit status and
stderr.
"""

from __future__ import annotations

import io
import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml

import dhkin
from dhkin_train.cli import main

ROOT = Path(__file__).resolve().parents[1]
rtb = pytest.importorskip("roboticstoolbox")


def run_json(capsys: pytest.CaptureFixture[str], *argv: str, status: int = 0) -> Any:
    assert main([*argv, "--json"]) == status
    out = capsys.readouterr().out
    return json.loads(out)


def error_line(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    """The one stderr line of a failing call (status 2)."""
    assert main(list(argv)) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert cap.out == "" and err and "\n" not in err
    return err


def puma() -> Any:
    return rtb.models.DH.Puma560()


# --- robots -------------------------------------------------------------------------------


def test_robots_table_lists_every_builtin(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for word in ("name", "joints", "convention", "reach (m)", "closed-form IK", "source"):
        assert word in lines[0]
    names = [line.split()[0] for line in lines[2:]]
    assert names == dhkin.list_robots()


def test_robots_json_columns_come_from_the_tables(capsys: pytest.CaptureFixture[str]) -> None:
    rows = run_json(capsys, "robots", "planar2r", "planar3r", "puma560_corke", "stanford")
    by = {r["name"]: r for r in rows}
    # textbook reach: the sum of the link lengths of a planar arm (0.5 + 0.5; 0.4 + 0.3 + 0.2)
    assert by["planar2r"]["reach_m"] == pytest.approx(1.0, abs=1e-4)
    assert by["planar3r"]["reach_m"] == pytest.approx(0.9, abs=1e-4)
    # the farthest of 3000 random configurations by Robotics Toolbox bounds it from below, and
    # rtb's own reach, the bound sum(|a| + |d|), lies well above the true one
    lo, hi = puma().qlim
    q = np.random.default_rng(0).uniform(lo, hi, (3000, 6))
    sampled = np.linalg.norm(np.array(puma().fkine(q).A)[:, :3, 3], axis=1).max()
    assert sampled - 1e-4 <= by["puma560_corke"]["reach_m"] <= sampled + 0.02
    assert by["puma560_corke"]["reach_m"] < puma().reach - 0.1
    assert (by["planar2r"]["closed_form"], by["puma560_corke"]["closed_form"]) == ("2r", "puma")
    assert by["stanford"]["closed_form"] is None
    assert (by["stanford"]["joints"], by["stanford"]["types"]) == (6, "RRPRRR")
    for name, row in by.items():
        table = yaml.safe_load(dhkin.robots.robot_path(name).read_text())
        assert row["source"] == table["description"]
        assert row["convention"] == table["convention"]


def test_robots_of_a_yaml_path(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.7), dhkin.Revolute(a=0.2)], name="my_arm")
    path = tmp_path / "my_arm.yaml"
    path.write_text(arm.to_yaml(description="made in a test"))
    (row,) = run_json(capsys, "robots", str(path))
    assert row["name"] == "my_arm" and row["source"] == "made in a test"
    assert row["reach_m"] == pytest.approx(0.9, abs=1e-4) and row["closed_form"] == "2r"


def test_robots_unknown_name_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    err = error_line(capsys, "robots", "nosuch")
    assert err.startswith("dhkin robots: error: ROBOT: ") and "'nosuch'" in err


# --- fk and jacobian ----------------------------------------------------------------------


@pytest.mark.parametrize("config", ["qz", "qr", "qs", "qn"])
def test_fk_named_configuration_matches_rtb(
    capsys: pytest.CaptureFixture[str], config: str
) -> None:
    out = run_json(capsys, "fk", "puma560_corke", config)
    ref = puma().fkine(getattr(puma(), config)).A
    np.testing.assert_allclose(out["T"], ref, atol=1e-9)
    np.testing.assert_allclose(out["position"], ref[:3, 3], atol=1e-9)


def test_fk_degrees_and_text(capsys: pytest.CaptureFixture[str]) -> None:
    q_deg = [10.0, 30.0, -60.0, 20.0, 45.0, -15.0]
    out = run_json(capsys, "fk", "puma560_corke", *map(str, q_deg), "--deg")
    ref = puma().fkine(np.radians(q_deg)).A
    np.testing.assert_allclose(out["T"], ref, atol=1e-9)
    np.testing.assert_allclose(out["q"], np.radians(q_deg), atol=1e-15)
    R = dhkin.rotation.rotvec_to_matrix(torch.tensor(out["rotation_vector"]))
    np.testing.assert_allclose(R.numpy(), ref[:3, :3], atol=1e-9)
    assert main(["fk", "puma560_corke", *map(str, q_deg), "--deg"]) == 0
    text = capsys.readouterr().out
    assert f"{ref[0, 3]: .6f}" in text and "rotation vector (rad)" in text


def test_fk_file_and_stdin_give_a_batch(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, (5, 6))
    path = tmp_path / "q.txt"
    path.write_text(
        "# five configurations\n" + "\n".join(", ".join(map(repr, r)) for r in q.tolist())
    )
    from_file = run_json(capsys, "fk", "puma560_corke", str(path))
    monkeypatch.setattr(sys, "stdin", io.StringIO(json.dumps(q.tolist())))
    from_stdin = run_json(capsys, "fk", "puma560_corke", "-")
    assert from_file == from_stdin and len(from_file) == 5
    for row, qi in zip(from_file, q, strict=True):
        np.testing.assert_allclose(row["T"], puma().fkine(qi).A, atol=1e-9)


def test_jacobian_matches_rtb_in_both_frames(capsys: pytest.CaptureFixture[str]) -> None:
    q = [0.3, -0.4, 0.9, 0.2, -0.7, 0.5]
    world = run_json(capsys, "jacobian", "puma560_corke", *map(str, q))
    tool = run_json(capsys, "jacobian", "puma560_corke", *map(str, q), "--frame", "tool")
    np.testing.assert_allclose(world["J"], puma().jacob0(np.array(q)), atol=1e-9)
    np.testing.assert_allclose(tool["J"], puma().jacobe(np.array(q)), atol=1e-9)
    assert (world["frame"], tool["frame"]) == ("base", "tool")


def test_jacobian_planar_by_hand(capsys: pytest.CaptureFixture[str]) -> None:
    q1, q2 = 0.3, 0.2  # planar 2R, a1 = a2 = 0.5: the textbook Jacobian
    J = np.array(run_json(capsys, "jacobian", "planar2r", str(q1), str(q2))["J"])
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    ref = [[-0.5 * s1 - 0.5 * s12, -0.5 * s12], [0.5 * c1 + 0.5 * c12, 0.5 * c12]]
    np.testing.assert_allclose(J[:2], ref, atol=1e-12)
    np.testing.assert_allclose(J[5], [1.0, 1.0], atol=1e-12)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["fk", "nosuch", "0"], "ROBOT: unknown built-in robot 'nosuch'"),
        (["fk", "puma560", "0", "1"], "Q: expected 6 joint values for puma560, got 2"),
        (["fk", "puma560", "0", "1", "x", "0", "0", "0"], "Q: expected a number, got 'x'"),
        (["fk", "puma560", "nan", "0", "0", "0", "0", "0"], "Q: expected a finite number"),
        (["fk", "planar2r", "/no/such/file.txt"], "Q: cannot read '/no/such/file.txt'"),
        (["jacobian", "planar2r", "0", "0", "0"], "Q: expected 2 joint values for planar2r"),
    ],
)
def test_fk_and_jacobian_errors_name_the_argument(
    capsys: pytest.CaptureFixture[str], argv: list[str], expected: str
) -> None:
    err = error_line(capsys, *argv)
    assert err.startswith(f"dhkin {argv[0]}: error: ") and expected in err


# --- ik -----------------------------------------------------------------------------------


def _random_targets(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Reachable PUMA poses: FK (Robotics Toolbox) of random joints inside the limits."""
    rng = np.random.default_rng(seed)
    lo, hi = puma().qlim
    q = rng.uniform(lo, hi, (n, 6))
    return q, np.stack([puma().fkine(qi).A for qi in q])


def test_ik_numeric_success_rate_on_random_poses(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    _, T = _random_targets(20, seed=1)
    rows = []
    for Ti in T:
        rv = dhkin.rotation.matrix_to_rotvec(torch.from_numpy(Ti[:3, :3]))
        rows.append([*Ti[:3, 3].tolist(), *rv.tolist()])
    path = tmp_path / "targets.txt"
    path.write_text("\n".join(" ".join(map(repr, r)) for r in rows))
    status = main(["ik", "puma560_corke", "--pose", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    solved = [r["success"] for r in out]
    assert status == (0 if all(solved) else 1)
    assert sum(solved) >= 19  # 20 reachable poses, 8 seeds each
    for r, Ti in zip(out, T, strict=True):
        if r["success"]:  # the answer's FK, by Robotics Toolbox, is the pose asked for
            A = puma().fkine(np.array(r["q"])).A
            assert np.linalg.norm(A[:3, 3] - Ti[:3, 3]) < 1e-4
            cos = (np.trace(A[:3, :3].T @ Ti[:3, :3]) - 1) / 2
            assert math.acos(min(1.0, cos)) < 2e-3


def test_ik_matrix_and_analytic_branches(capsys: pytest.CaptureFixture[str]) -> None:
    q, T = _random_targets(1, seed=4)
    flat = [repr(v) for v in T[0].reshape(-1).tolist()]
    out = run_json(capsys, "ik", "puma560_corke", "--matrix", *flat, "--analytic")
    assert out["method"] == "analytic" and len(out["branches"]) == 8
    valid = [b for b in out["branches"] if b["valid"]]
    assert valid  # the pose came from joints inside the limits
    for b in valid:
        np.testing.assert_allclose(puma().fkine(np.array(b["q"])).A, T[0], atol=1e-7)
    assert any(np.allclose(b["q"], q[0], atol=1e-6) for b in valid)  # the branch it came from


def test_ik_matrix_file_of_four_lines(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    _, T = _random_targets(2, seed=5)
    path = tmp_path / "T.txt"
    path.write_text("\n".join(" ".join(map(repr, row)) for row in T.reshape(-1, 4).tolist()))
    out = run_json(capsys, "ik", "puma560_corke", "--matrix", str(path), "--analytic")
    assert len(out) == 2
    for r, Ti in zip(out, T, strict=True):
        for b in (b for b in r["branches"] if b["valid"]):
            np.testing.assert_allclose(puma().fkine(np.array(b["q"])).A, Ti, atol=1e-7)


def test_ik_planar_position_only_analytic(capsys: pytest.CaptureFixture[str]) -> None:
    out = run_json(capsys, "ik", "planar2r", "--pose", "0.6", "0.3", "0", "--analytic", "--deg")
    assert [b["branch"] for b in out["branches"]] == ["up", "down"]
    for b in out["branches"]:
        q1, q2 = np.radians(b["q"])
        x = 0.5 * math.cos(q1) + 0.5 * math.cos(q1 + q2)
        y = 0.5 * math.sin(q1) + 0.5 * math.sin(q1 + q2)
        assert (x, y) == (pytest.approx(0.6, abs=1e-9), pytest.approx(0.3, abs=1e-9))


def test_ik_unreachable_exits_1_and_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ik", "planar2r", "--pose", "3", "0", "0"]) == 1
    assert "NOT solved" in capsys.readouterr().out
    out = run_json(capsys, "ik", "planar2r", "--pose", "3", "0", "0", "--analytic", status=1)
    assert not any(b["valid"] for b in out["branches"])


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["ik", "puma560", "--pose", "0.1", "0.2"], "--pose: expected 3 or 6 numbers"),
        (["ik", "puma560", "--matrix", "1", "0"], "--matrix: expected 16 numbers"),
        (["ik", "puma560", "--matrix", "1", "0", "0", "0"], "--matrix: expected 16 numbers"),
        (
            [
                "ik",
                "puma560",
                "--matrix",
                *(["1", "0", "0", "0", "0", "1", "0", "0"] * 2)[:-1],
                "2",
            ],
            "--matrix: ",
        ),
        (
            ["ik", "stanford", "--pose", "0.4", "0", "0.3", "0", "0", "0", "--analytic"],
            "--analytic: ",
        ),
        (["ik", "puma560", "--pose", "0.4", "0", "0.3", "--q0", "0"], "--q0: expected 6 joint"),
    ],
)
def test_ik_errors_name_the_argument(
    capsys: pytest.CaptureFixture[str], argv: list[str], expected: str
) -> None:
    assert expected in error_line(capsys, *argv)


# --- plan ---------------------------------------------------------------------------------

OBSTACLES = """\
- sphere: {center: [0.0, 0.75, 0.0], radius: 0.1}
- box: {lower: [-0.75, -0.6, -0.1], upper: [-0.55, -0.4, 0.1]}
- halfspace: {normal: [0, 0, 1], offset: -1.0}
"""


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t * (b - a) - p))


def test_plan_path_avoids_the_obstacles(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "obstacles.yaml"
    path.write_text(OBSTACLES)
    start, goal = ["0.0", "0.0"], ["2.0", "0.0"]  # straight through the sphere at (0, 0.75)
    for seed in range(3):  # success rate: every seed finds a path
        out = run_json(
            capsys, "plan", "planar2r", "--start", *start, "--goal", *goal,
            "--obstacles", str(path), "--seed", str(seed),
        )  # fmt: skip
        assert out["success"] and out["reason"] == "solved" and out["obstacles"] == 3
        wp = np.array(out["path"])
        np.testing.assert_allclose(wp[[0, -1]], [[0.0, 0.0], [2.0, 0.0]], atol=1e-12)
        # dense joint samples along the waypoints, links by hand (a1 = a2 = 0.5, radius 0.03)
        s = np.concatenate([np.linspace(a, b, 200) for a, b in itertools.pairwise(wp)])
        elbow = 0.5 * np.stack([np.cos(s[:, 0]), np.sin(s[:, 0])], axis=1)
        tool = elbow + 0.5 * np.stack([np.cos(s.sum(1)), np.sin(s.sum(1))], axis=1)
        centre = np.array([0.0, 0.75])
        clear = [
            min(
                _segment_point_distance(np.zeros(2), e, centre),
                _segment_point_distance(e, t, centre),
            )
            for e, t in zip(elbow, tool, strict=True)
        ]
        assert min(clear) > 0.1 + 0.03 - 1e-6
        # the box [-0.75, -0.55] x [-0.6, -0.4]: no point of either link comes within 0.03 m
        u = np.linspace(0.0, 1.0, 21)[:, None, None]
        pts = np.concatenate((u * elbow, elbow + u * (tool - elbow))).reshape(-1, 2)
        gap = np.maximum(np.abs(pts - [-0.65, -0.5]) - 0.1, 0.0)
        assert np.linalg.norm(gap, axis=1).min() > 0.03 - 1e-6


def test_plan_blocked_goal_exits_1(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO("- sphere: {center: [1.0, 0, 0], radius: 0.2}"))
    out = run_json(
        capsys, "plan", "planar2r", "--start", "1.5", "0", "--goal", "0", "0",
        "--obstacles", "-", status=1,
    )  # fmt: skip
    assert not out["success"] and out["reason"].startswith("goal in collision")


@pytest.mark.parametrize(
    ("obstacles", "expected"),
    [
        ("- box: {center: [0, 0, 0], size: 1}", "obstacles[0].box.size: unknown field"),
        ("- sphere: {center: [0, 0, 0]}", "obstacles[0].sphere.radius: missing"),
        ("- sphere: {center: [0, 0], radius: 1}", "obstacles[0].sphere.center: expected shape"),
        ("- cone: {}", "obstacles[0]: unknown kind 'cone'"),
        ("- sphere: {center: [0, 0, 0], radius: -1}", "obstacles[0].sphere.radius: expected"),
        ("- halfspace: {normal: [0, 0, 1], offset: x}", "halfspace.offset: expected numbers"),
        ("sphere: 1", "--obstacles: expected a YAML list"),
        ("- [unclosed", "--obstacles: invalid YAML"),
    ],
)
def test_plan_bad_obstacle_file_names_the_field(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, obstacles: str, expected: str
) -> None:
    path = tmp_path / "o.yaml"
    path.write_text(obstacles)
    argv = ["plan", "planar2r", "--start", "0", "0", "--goal", "1", "0", "--obstacles", str(path)]
    err = error_line(capsys, *argv)
    assert err.startswith("dhkin plan: error: --obstacles: ") and expected in err


def test_plan_start_errors(capsys: pytest.CaptureFixture[str]) -> None:
    err = error_line(capsys, "plan", "puma560", "--start", "qz", "--goal", "0", "0")
    assert "--goal: expected 6 joint values for puma560, got 2" in err
    err = error_line(capsys, "plan", "puma560", "--start", "-", "--goal", "-")
    assert "at most one of them can read stdin" in err


# --- render -------------------------------------------------------------------------------


def test_render_gif_of_an_ik_controller(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from PIL import Image

    out = tmp_path / "reach.gif"
    data = run_json(
        capsys, "render", "PlanarReach-v0", "--policy", "analytic", "--out", str(out),
        "--steps", "12",
    )  # fmt: skip
    assert data["out"] == str(out) and data["env_id"] == "dhkin/PlanarReach-v0"
    with Image.open(out) as gif:
        assert gif.size == (480, 480) and 2 <= gif.n_frames <= 13


def test_render_png_is_the_last_frame(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import gymnasium as gym
    from PIL import Image

    import dhkin_envs

    out = tmp_path / "puma.png"
    assert main(["render", "dhkin/PumaReach-v0", "--policy", "numeric", "--out", str(out),
                 "--steps", "5", "--seed", "3"]) == 0  # fmt: skip
    assert str(out) in capsys.readouterr().out
    env = gym.make("dhkin/PumaReach-v0", render_mode="rgb_array")
    ctrl = dhkin_envs.NumericIKController(env)
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(ctrl.predict(obs)[0])
    with Image.open(out) as png:
        np.testing.assert_array_equal(np.asarray(png.convert("RGB")), env.render())


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["render", "Nope-v0", "--policy", "analytic", "--out", "x.gif"], "ENV_ID: unknown env"),
        (
            ["render", "dhkin/Grind-v0", "--policy", "analytic", "--out", "x.gif"],
            "--policy analytic: ",
        ),
        (
            ["render", "dhkin/Grind-v0", "--policy", "/no/run", "--out", "x.gif"],
            "--policy: expected",
        ),
        (["render", "dhkin/Grind-v0", "--policy", "resolved-rate", "--out", "x.bmp"], "--out: "),
        (
            [
                "render",
                "dhkin/Grind-v0",
                "--policy",
                "resolved-rate",
                "--out",
                "x.gif",
                "--steps",
                "0",
            ],
            "--steps: ",
        ),
        (
            ["render", "Grind-v0", "--policy", "resolved-rate", "--out", "x.gif", "--fps", "0"],
            "--fps: ",
        ),
    ],
)
def test_render_errors_name_the_argument(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    argv: list[str], expected: str,
) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    assert expected in error_line(capsys, *argv)
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_render_a_run_folder(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from PIL import Image

    cfg = {
        "algo": "ppo", "env_id": "dhkin/PlanarReach-v0", "n_envs": 1, "n_timesteps": 64,
        "seed": 0, "threads": 1, "n_steps": 64, "batch_size": 64, "n_epochs": 1,
        "policy_kwargs": {"net_arch": [8]},
    }  # fmt: skip
    (tmp_path / "cfg.yaml").write_text(yaml.safe_dump(cfg))
    run = tmp_path / "run"
    assert main(["train", str(tmp_path / "cfg.yaml"), "--run-dir", str(run), "--no-progress"]) == 0
    capsys.readouterr()
    out = tmp_path / "ppo.gif"
    assert main(["render", "PlanarReach-v0", "--policy", str(run), "--out", str(out),
                 "--steps", "6"]) == 0  # fmt: skip
    assert str(out) in capsys.readouterr().out
    with Image.open(out) as gif:
        assert gif.n_frames >= 2
    err = error_line(capsys, "render", "PumaReach-v0", "--policy", str(run), "--out", str(out))
    assert "ENV_ID: the run" in err and "dhkin/PlanarReach-v0" in err


# --- the console entry point, one process per subcommand ------------------------------------


def _dhkin(
    *argv: str, stdin: str = "", cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    paths = [str(ROOT / p) for p in ("src", "envs", "train")]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "dhkin_train.cli", *argv],
        input=stdin, capture_output=True, text=True, env=env, cwd=cwd, timeout=300,
    )  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv",
    [
        ["robots", "planar2r", "--json"],
        ["fk", "planar2r", "-", "--json"],
        ["jacobian", "planar2r", "-", "--json"],
        ["ik", "planar2r", "--pose", "-", "--json"],
        ["plan", "planar2r", "--start", "0", "0", "--goal", "1", "0", "--obstacles", "-", "--json"],
        [
            "render",
            "PlanarReach-v0",
            "--policy",
            "numeric",
            "--out",
            "r.gif",
            "--steps",
            "3",
            "--json",
        ],
    ],
    ids=lambda a: a[0],
)
def test_subcommand_as_a_process(argv: list[str], tmp_path: Path) -> None:
    stdin = {"fk": "0.3 0.2\n", "jacobian": "0.3 0.2\n", "ik": "0.6 0.3 0\n"}.get(argv[0], "")
    if argv[0] == "plan":
        stdin = "- sphere: {center: [0, 0.9, 0], radius: 0.05}\n"
    proc = _dhkin(*argv, stdin=stdin, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out  # parses; the values themselves are checked in-process above
    if argv[0] == "fk":
        np.testing.assert_allclose(
            out[0]["position"][:2],
            [0.5 * math.cos(0.3) + 0.5 * math.cos(0.5), 0.5 * math.sin(0.3) + 0.5 * math.sin(0.5)],
            atol=1e-12,
        )
    if argv[0] == "render":
        assert (tmp_path / "r.gif").stat().st_size > 0


@pytest.mark.slow
def test_errors_as_a_process_are_one_line_with_status_2() -> None:
    proc = _dhkin("fk", "puma560", "0", "1")
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "dhkin fk: error: Q: expected 6 joint values for puma560, got 2\n"


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["fk"], "dhkin fk: error: the following arguments are required: ROBOT, Q"),
        (["render", "x", "--policy", "a", "--out", "f", "--steps", "abc"], "argument --steps"),
        (["jacobian", "planar2r", "0", "0", "--frame", "up"], "argument --frame: invalid choice"),
    ],
)
def test_usage_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], expected: str
) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and expected in err


@pytest.mark.parametrize("command", ["robots", "fk", "jacobian", "ik", "plan", "render"])
def test_help_shows_an_example(capsys: pytest.CaptureFixture[str], command: str) -> None:
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "example:" in out and f"  dhkin {command} " in out and "--json" in out
