"""Forward kinematics against Robotics Toolbox for Python (rtb), an independent implementation.

Random tables (standard and modified, revolute and prismatic, offsets, base and tool) and rtb's
own models (Puma560, Panda, Stanford, Cobra600, UR5) at their named and random configurations.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from random_poses import random_transform

import dhkin
from dhkin.robots import load_robot

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb
    from spatialmath import SE3

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

TOL = 1e-12
PI = math.pi


# --------------------------------------------------------------------------- helpers
def rtb_fk(robot: Any, q: np.ndarray) -> np.ndarray:
    """rtb fkine of a batch (B, n) -> (B, 4, 4)."""
    return np.stack([robot.fkine(qi).A for qi in q])


def rtb_fk_all(robot: Any, q: np.ndarray) -> np.ndarray:
    """rtb fkine_all of a batch (B, n) -> (B, n + 1, 4, 4)."""
    return np.stack([np.stack([T.A for T in robot.fkine_all(qi)]) for qi in q])


@st.composite
def tables(draw: st.DrawFn) -> dict[str, Any]:
    """A random D-H table as plain numbers: kinds, params, convention, base, tool."""
    n = draw(st.integers(1, 7))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kinds = draw(st.lists(st.booleans(), min_size=n, max_size=n))  # True = revolute
    return {
        "revolute": kinds,
        "modified": draw(st.booleans()),
        "theta": rng.uniform(-PI, PI, n),
        "d": rng.uniform(-1.0, 1.0, n),
        "a": rng.uniform(-1.0, 1.0, n),
        "alpha": rng.choice([0.0, PI / 2, -PI / 2, PI, 1.0], n) * (rng.uniform(size=n) < 0.7)
        + rng.uniform(-PI, PI, n) * (rng.uniform(size=n) >= 0.7),
        "offset": rng.uniform(-1.0, 1.0, n),
        "base": random_transform(rng).numpy() if draw(st.booleans()) else None,
        "tool": random_transform(rng).numpy() if draw(st.booleans()) else None,
        "rng": rng,
    }


def build_ours(t: dict[str, Any]) -> dhkin.DHRobot:
    links = []
    for i, rev in enumerate(t["revolute"]):
        kw: dict[str, Any] = {f: float(t[f][i]) for f in ("theta", "d", "a", "alpha", "offset")}
        links.append(dhkin.Revolute(**kw) if rev else dhkin.Prismatic(**kw))
    return dhkin.DHRobot(
        links,
        convention="modified" if t["modified"] else "standard",
        base=None if t["base"] is None else torch.tensor(t["base"]),
        tool=None if t["tool"] is None else torch.tensor(t["tool"]),
    )


def build_rtb(t: dict[str, Any]) -> Any:
    """The same table in rtb: its constant joint term is `offset` (theta or d plus our offset)."""
    links = []
    for i, rev in enumerate(t["revolute"]):
        th, d, a, al, off = (float(t[f][i]) for f in ("theta", "d", "a", "alpha", "offset"))
        if t["modified"]:
            L = (
                rtb.RevoluteMDH(d=d, a=a, alpha=al, offset=th + off)
                if rev
                else rtb.PrismaticMDH(theta=th, a=a, alpha=al, offset=d + off, qlim=[-2, 2])
            )
        else:
            L = (
                rtb.RevoluteDH(d=d, a=a, alpha=al, offset=th + off)
                if rev
                else rtb.PrismaticDH(theta=th, a=a, alpha=al, offset=d + off, qlim=[-2, 2])
            )
        links.append(L)
    kw: dict[str, Any] = {}
    if t["base"] is not None:
        kw["base"] = SE3(t["base"], check=False)
    if t["tool"] is not None:
        kw["tool"] = SE3(t["tool"], check=False)
    return rtb.DHRobot(links, **kw)


def random_q(rng: np.random.Generator, batch: int, n: int) -> np.ndarray:
    return rng.uniform(-PI, PI, (batch, n))


# ----------------------------------------------------------------------- random tables
@settings(max_examples=30, deadline=None)
@given(tables(), st.sampled_from([3, 40]))
def test_random_tables_fk_and_fk_all(t: dict[str, Any], batch: int) -> None:
    """Both FK paths (small-batch matrix path and batched SoA path) equal rtb to 1e-12."""
    ours, ref = build_ours(t), build_rtb(t)
    q = random_q(t["rng"], batch, ours.n)
    qt = torch.tensor(q)
    np.testing.assert_allclose(ours.fk(qt).numpy(), rtb_fk(ref, q), rtol=0, atol=TOL)
    np.testing.assert_allclose(ours.fk_all(qt).numpy(), rtb_fk_all(ref, q), rtol=0, atol=TOL)


@settings(max_examples=15, deadline=None)
@given(tables())
def test_random_tables_tensor_parameters(t: dict[str, Any]) -> None:
    """Tensor parameters with gradients (the generated path) give the same poses as rtb."""
    ours, ref = build_ours(t), build_rtb(t)
    params = {f: torch.tensor(t[f], requires_grad=True) for f in ("d", "a", "alpha", "offset")}
    robot = ours.replace(**params)
    q = random_q(t["rng"], 4, ours.n)
    T = robot.fk(torch.tensor(q))
    np.testing.assert_allclose(T.detach().numpy(), rtb_fk(ref, q), rtol=0, atol=TOL)
    Ts = robot.fk_all(torch.tensor(q))
    np.testing.assert_allclose(Ts.detach().numpy(), rtb_fk_all(ref, q), rtol=0, atol=TOL)


@settings(max_examples=10, deadline=None)
@given(tables())
def test_random_tables_float32(t: dict[str, Any]) -> None:
    ours, ref = build_ours(t), build_rtb(t)
    q = random_q(t["rng"], 5, ours.n)
    T = ours.fk(torch.tensor(q, dtype=torch.float32))
    assert T.dtype == torch.float32
    np.testing.assert_allclose(T.double().numpy(), rtb_fk(ref, q), rtol=0, atol=2e-5)


# ------------------------------------------------------------------------- rtb models
@pytest.fixture(scope="module")
def rtb_puma() -> Any:
    return rtb.models.DH.Puma560()


@pytest.fixture(scope="module")
def rtb_panda() -> Any:
    return rtb.models.DH.Panda()


@pytest.mark.parametrize("config", ["qz", "qr", "qs", "qn"])
def test_puma560_corke_named_configs(rtb_puma: Any, config: str) -> None:
    robot = load_robot("puma560_corke")
    q_ref = np.asarray(getattr(rtb_puma, config), dtype=np.float64)
    q = robot.config(config)
    np.testing.assert_allclose(q.numpy(), q_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.fk(q).numpy(), rtb_puma.fkine(q_ref).A, rtol=0, atol=TOL)
    np.testing.assert_allclose(
        robot.fk_all(q).numpy(), rtb_fk_all(rtb_puma, q_ref[None])[0], rtol=0, atol=TOL
    )


def test_puma560_corke_table_and_limits(rtb_puma: Any) -> None:
    robot = load_robot("puma560_corke")
    for f in ("d", "a", "alpha", "offset"):
        ref = [float(getattr(L, f)) for L in rtb_puma.links]
        np.testing.assert_allclose(getattr(robot, f).numpy(), ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.qlim.numpy(), np.asarray(rtb_puma.qlim).T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rtb_puma.base.A, np.eye(4))
    assert robot.base is None or torch.equal(robot.base, torch.eye(4, dtype=torch.float64))


def test_puma560_corke_random(rtb_puma: Any) -> None:
    robot = load_robot("puma560_corke")
    q = random_q(np.random.default_rng(0), 25, 6)
    np.testing.assert_allclose(
        robot.fk(torch.tensor(q)).numpy(), rtb_fk(rtb_puma, q), rtol=0, atol=TOL
    )


@pytest.mark.parametrize("config", ["qz", "qr", "random"])
def test_panda(rtb_panda: Any, config: str) -> None:
    robot = load_robot("panda")
    if config == "random":
        lim = np.asarray(rtb_panda.qlim)
        q = np.random.default_rng(1).uniform(lim[0], lim[1], (20, 7))
    else:
        q = np.asarray(getattr(rtb_panda, config), dtype=np.float64)[None]
        np.testing.assert_allclose(robot.config(config).numpy(), q[0], rtol=0, atol=1e-15)
    qt = torch.tensor(q)
    np.testing.assert_allclose(robot.fk(qt).numpy(), rtb_fk(rtb_panda, q), rtol=0, atol=TOL)
    np.testing.assert_allclose(robot.fk_all(qt).numpy(), rtb_fk_all(rtb_panda, q), rtol=0, atol=TOL)


def test_panda_tool_and_limits(rtb_panda: Any) -> None:
    robot = load_robot("panda")
    assert robot.convention == "modified"
    assert robot.tool is not None
    np.testing.assert_allclose(robot.tool.numpy(), rtb_panda.tool.A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.qlim.numpy(), np.asarray(rtb_panda.qlim).T, rtol=0, atol=0)


@pytest.mark.parametrize(
    ("ours", "model"), [("stanford", "Stanford"), ("scara", "Cobra600"), ("ur5", "UR5")]
)
def test_other_models(ours: str, model: str) -> None:
    """Stanford, SCARA and UR5 against rtb (UR5 with the manufacturer's d1 = 0.089159 m)."""
    robot = load_robot(ours)
    ref = getattr(rtb.models.DH, model)()
    if model == "UR5":
        assert abs(ref.links[0].d - 0.089459) < 1e-15  # rtb's value, differs from UR's table
        ref.links[0].d = 0.089159
    else:
        lim = np.asarray(ref.qlim).T
        ours_lim = robot.qlim.numpy()
        finite = np.isfinite(ours_lim)
        np.testing.assert_allclose(ours_lim[finite], lim[finite], rtol=0, atol=1e-15)
    assert robot.revolute == tuple(bool(L.isrevolute) for L in ref.links)
    q = np.random.default_rng(2).uniform(-1.0, 1.0, (10, robot.n))
    qt = torch.tensor(q)
    np.testing.assert_allclose(robot.fk(qt).numpy(), rtb_fk(ref, q), rtol=0, atol=TOL)
    np.testing.assert_allclose(robot.fk_all(qt).numpy(), rtb_fk_all(ref, q), rtol=0, atol=TOL)
