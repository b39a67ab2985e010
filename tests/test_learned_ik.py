"""Learned IK (dhkin_train.learned_ik): gradients, the loss, save/load/export, success rates.

The success-rate thresholds were measured on the shared 2-core machine with the seeds below
(the measured value is in each test's comment) and are asserted with a margin.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from controller_episodes import batch_success

import dhkin
import dhkin_envs  # noqa: F401  (registers the envs)
from dhkin.errors import InputValueError
from dhkin_train.cli import main
from dhkin_train.config import ConfigError
from dhkin_train.learned_ik import (
    LearnedIK,
    LearnedIKController,
    LossWeights,
    evaluate_ik,
    export_learned_ik,
    held_out_targets,
    ik_loss,
    load_learned_ik,
    sample_targets,
    save_learned_ik,
    train_ik,
)
from dhkin_train.learned_ik.model import encode_target


@pytest.fixture(autouse=True)
def one_torch_thread() -> Iterator[None]:
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def tiny_3r() -> LearnedIK:
    """A planar 3R pose model after a few steps (for plumbing, not accuracy)."""
    robot = dhkin.load_robot("planar3r")
    return train_ik(robot, steps=20, batch=64, hypotheses=3, hidden=32, layers=2, seed=0)


def test_gradients_reach_every_parameter() -> None:
    robot = dhkin.load_robot("puma560")
    model = train_ik(robot, steps=0, hypotheses=4, hidden=16, layers=2)
    net = model.net.train()
    _, T = sample_targets(robot, 32, generator=torch.Generator().manual_seed(0))
    ik_loss(robot, net(encode_target(T, "pose")), T, "pose").mean().backward()
    for name, p in net.named_parameters():
        assert p.grad is not None, name
        assert bool(torch.isfinite(p.grad).all()), name
        assert float(p.grad.abs().max()) > 0.0, name


@pytest.mark.parametrize(("robot_name", "target"), [("planar3r", "pose"), ("planar2r", "position")])
def test_loss_gradcheck(robot_name: str, target: str) -> None:
    robot = dhkin.load_robot(robot_name)
    gen = torch.Generator().manual_seed(1)
    _, T = sample_targets(robot, 2, generator=gen, dtype=torch.float64)
    q = sample_targets(robot, 6, generator=gen, dtype=torch.float64)[0].reshape(2, 3, robot.n)
    q[0, 0, 0] = robot.qlim[0, 1] - 0.01  # inside the barrier's margin: that term counts too
    weights = LossWeights(limits=0.1)
    q.requires_grad_(True)
    assert torch.autograd.gradcheck(
        lambda x: ik_loss(robot, x, T, target, weights),  # type: ignore[arg-type]
        (q,),
    )


def test_loss_is_the_best_hypothesis() -> None:
    # one exact hypothesis among bad ones: the loss is its (zero) error plus the mean term
    robot = dhkin.load_robot("puma560")
    gen = torch.Generator().manual_seed(2)
    q_true, T = sample_targets(robot, 16, generator=gen, dtype=torch.float64)
    bad = sample_targets(robot, 16 * 3, generator=gen, dtype=torch.float64)[0].reshape(16, 3, 6)
    w = LossWeights(limits=0.0, mean=0.0)
    hyp = torch.cat([bad, q_true[:, None]], 1)
    assert float(ik_loss(robot, hyp, T, "pose", w).max()) < 1e-5
    assert float(ik_loss(robot, bad, T, "pose", w).min()) > 1e-3


def test_outputs_inside_the_limits(tiny_3r: LearnedIK) -> None:
    T = held_out_targets(tiny_3r, 500)
    hyp = tiny_3r.hypotheses(T)
    assert hyp.shape == (500, 3, 3)
    assert bool(tiny_3r.robot.within_limits(hyp).all())


def test_train_save_load_predict_export(tiny_3r: LearnedIK, tmp_path: Path) -> None:
    folder = save_learned_ik(tiny_3r, tmp_path / "model")
    assert {p.name for p in folder.iterdir()} == {"robot.yaml", "model.json", "weights.pt"}
    back = load_learned_ik(folder)
    T = held_out_targets(tiny_3r, 1000)
    torch.testing.assert_close(back.hypotheses(T), tiny_3r.hypotheses(T), rtol=0, atol=0)
    assert back.robot.to_yaml() == tiny_3r.robot.to_yaml()
    assert back.info["steps"] == 20
    res = back.solve(T[:5])
    assert res.q.shape == (5, 3) and res.pos_err.shape == (5,)
    # the exported program matches the module on 1,000 targets
    out = export_learned_ik(back, tmp_path / "ik.pt2")
    program = torch.export.load(str(out)).module()
    torch.testing.assert_close(
        program(T.float()), back.net(encode_target(T.float(), "pose")), rtol=1e-5, atol=1e-5
    )
    if importlib.util.find_spec("onnx") is None:
        with pytest.raises(ConfigError, match="onnx"):
            export_learned_ik(back, tmp_path / "ik.onnx")
    else:  # pragma: no cover - onnx is not installed on the development machine
        assert export_learned_ik(back, tmp_path / "ik.onnx").is_file()
    with pytest.raises(ConfigError, match=r"model\.json"):
        load_learned_ik(tmp_path)


def test_branch_choice_near_joints(tiny_3r: LearnedIK) -> None:
    # no slack: the best hypothesis by FK error; unlimited slack: the one nearest q_near
    T = held_out_targets(tiny_3r, 300)
    hyp = tiny_3r.hypotheses(T)
    q_near = hyp[:, 1] + 0.01
    best = tiny_3r.solve(T)
    assert torch.equal(tiny_3r.solve(T, q_near=q_near, branch_slack=0.0).q, best.q)
    nearest = tiny_3r.solve(T, q_near=q_near, branch_slack=float("inf"))
    torch.testing.assert_close(nearest.q, hyp[:, 1], rtol=0, atol=0)
    assert float(nearest.pos_err.mean()) >= float(best.pos_err.mean())


def test_refinement_reaches_tolerance(tiny_3r: LearnedIK) -> None:
    # 20 training steps leave the network far off; 30 ik.solve iterations from it do not
    T = held_out_targets(tiny_3r, 200)
    raw = evaluate_ik(tiny_3r, T)
    refined = evaluate_ik(tiny_3r, T, refine=30)
    assert raw.success[0] < 0.05  # measured: 0% within 1 cm (median 0.75 m)
    assert refined.success[2] >= 0.95  # measured: 100% within 1e-4 m / 1e-3 rad


def test_cli_train_ik(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m"
    argv = ["train-ik", "--robot", "planar2r", "--steps", "5", "--batch", "32", "--hidden", "16"]
    assert main([*argv, "--out", str(out), "--eval-targets", "50", "--refine", "3"]) == 0
    text = capsys.readouterr().out
    assert "held-out evaluation" in text and "refine  3" in text
    assert load_learned_ik(out).target == "position"
    assert main(["train-ik", "--robot", "planar2r", "--batch", "0"]) == 2


def success_rate(env_id: str, model: LearnedIK, episodes: int, refine: int = 0, **kw: Any) -> float:
    """Final-step success over seeded episodes 0..episodes-1, run as one batch of the task
    (as tests/test_envs_controllers.py runs the IK controllers), float32 observations."""
    env = gym.make(env_id, **kw)
    return batch_success(env, LearnedIKController(env, model, refine=refine), episodes)


@pytest.fixture(scope="module")
def small_2r() -> LearnedIK:
    """A planar 2R position model, K = 4 (two elbow branches, each side of the ±π seam of
    the shoulder), 600 steps (about 7 s on the shared cores)."""
    robot = dhkin.load_robot("planar2r")
    return train_ik(
        robot, steps=600, batch=256, hypotheses=4, hidden=128, layers=3, lr=3e-3, seed=0
    )


@pytest.mark.slow
def test_small_model_held_out_accuracy(small_2r: LearnedIK) -> None:
    scores = evaluate_ik(small_2r, held_out_targets(small_2r, 2000))
    assert scores.success[0] >= 0.33  # measured: 40.4% within 1 cm
    assert scores.median_pos <= 0.016  # measured: 12.1 mm


@pytest.mark.slow
def test_controller_planar_reach(small_2r: LearnedIK) -> None:
    # the env's 5 cm tolerance; the network alone, then with 3 iterations of ik.solve
    assert success_rate("dhkin/PlanarReach-v0", small_2r, 300) >= 0.85  # measured: 90.0%
    assert success_rate("dhkin/PlanarReach-v0", small_2r, 300, refine=3) >= 0.95  # 98.7%


@pytest.mark.slow
def test_controller_predict_interface(small_2r: LearnedIK) -> None:
    env = gym.make("dhkin/PlanarReach-v0")
    ctrl = LearnedIKController(env, small_2r)
    obs, _ = env.reset(seed=0)
    action, state = ctrl.predict(obs)
    assert action.shape == (2,) and action.dtype == np.float32 and state.shape == (1, 4)
    assert env.action_space.contains(action)
    with pytest.raises(InputValueError, match="model"):
        LearnedIKController(gym.make("dhkin/PumaReach-v0"), small_2r)


@pytest.mark.slow
def test_controller_puma_reach_refined() -> None:
    # a 2 s network is far off (median 0.2 m); 10 refining iterations (and the position-only
    # fallback where the kept orientation is out of reach) make the controller succeed
    robot = dhkin.load_robot("puma560")
    model = train_ik(
        robot, steps=200, batch=256, hypotheses=4, hidden=64, layers=3, lr=3e-3, seed=0
    )
    assert success_rate("dhkin/PumaReach-v0", model, 100, refine=10) >= 0.95  # measured: 99%
    assert success_rate("dhkin/PumaReach-v0", model, 100) <= 0.1  # measured: 0% (raw)
