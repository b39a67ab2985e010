"""URDF export: the XML structure, and FK of the exported file in yourdfpy and pytorch-kinematics.

yourdfpy parses the origins in float64, so its poses must match ``DHRobot.fk``/``fk_all`` to
1e-12. pytorch-kinematics parses them in float32 (relative rounding ~6e-8 per origin), so its
poses are compared to 1e-6 for the built-in robots (reach below 2 m) and to 1e-6 per 2 m of reach
for random tables (whose reach with prismatic travel reaches 30 m).
"""

from __future__ import annotations

import io
import math
import warnings
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.errors import InputValueError
from dhkin.robots import list_robots, load_robot
from dhkin.urdf import (
    END_LINK,
    ROOT_LINK,
    UNLIMITED_EFFORT,
    UNLIMITED_POSITION,
    UNLIMITED_VELOCITY,
    matrix_to_rpy,
    to_pk,
    to_urdf,
)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import yourdfpy
    from scipy.spatial.transform import Rotation

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

PI = math.pi


def random_transform(rng: np.random.Generator) -> torch.Tensor:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rng.uniform(-3.0, 3.0, 3)).as_matrix()
    T[:3, 3] = rng.uniform(-1.0, 1.0, 3)
    return torch.tensor(T)


@st.composite
def robots(draw: st.DrawFn, max_n: int = 7) -> tuple[dhkin.DHRobot, np.random.Generator]:
    """Random robots: both conventions, prismatic joints, offsets, limits or none, base, tool."""
    n = draw(st.integers(1, max_n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    links = []
    for i in range(n):
        kw = {f: float(rng.uniform(-PI, PI)) for f in ("theta", "alpha")}
        kw.update({f: float(rng.uniform(-1.0, 1.0)) for f in ("d", "a", "offset")})
        lo = float(rng.uniform(-3.0, 0.0))
        qlim = draw(st.sampled_from([None, (lo, lo + float(rng.uniform(0.1, 5.0)))]))
        qdlim = draw(st.sampled_from([None, float(rng.uniform(0.5, 5.0))]))
        revolute = draw(st.booleans())
        cls = dhkin.Revolute if revolute else dhkin.Prismatic
        links.append(
            cls(**kw, qlim=qlim, qdlim=qdlim, name=draw(st.sampled_from([None, f"j_{i}"])))
        )
    robot = dhkin.DHRobot(
        links,
        convention=draw(st.sampled_from(["standard", "modified"])),
        base=random_transform(rng) if draw(st.booleans()) else None,
        tool=random_transform(rng) if draw(st.booleans()) else None,
        name="random_arm",
    )
    return robot, rng


def reach(robot: dhkin.DHRobot) -> float:
    """Upper bound on the distance of any frame from the world origin for |q| <= pi (m)."""
    out = 1.0 + sum(
        abs(float(link.d))
        + abs(float(link.a))
        + abs(float(link.offset))
        + (0.0 if link.revolute else PI)
        for link in robot.links
    )
    return out + sum(float(T[:3, 3].norm()) for T in (robot.base, robot.tool) if T is not None)


def load_yourdfpy(text: str) -> Any:
    return yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)


# ------------------------------------------------------------------------------ structure
@settings(max_examples=30, deadline=None)
@given(robots())
def test_xml_structure_and_limits(case: tuple[dhkin.DHRobot, np.random.Generator]) -> None:
    robot, _ = case
    root = ET.fromstring(to_urdf(robot))
    assert root.tag == "robot"
    assert root.get("name") == "random_arm"
    joints = root.findall("joint")
    links = root.findall("link")
    assert len(joints) == 2 * robot.n + 2
    assert len(links) == 2 * robot.n + 3
    link_names = {el.get("name") for el in links}
    assert {ROOT_LINK, END_LINK} <= link_names
    moving = [j for j in joints if j.get("type") != "fixed"]
    assert [j.get("name") for j in moving] == list(robot.joint_names)
    for j, link in zip(moving, robot.links, strict=True):
        assert j.get("type") == (
            "prismatic" if link.prismatic else "continuous" if link.qlim is None else "revolute"
        )
        axis = j.find("axis")
        assert axis is not None
        assert [float(v) for v in (axis.get("xyz") or "").split()] == [0.0, 0.0, 1.0]
        lim = j.find("limit")
        assert lim is not None
        velocity = UNLIMITED_VELOCITY if link.qdlim is None else link.qdlim
        assert float(lim.get("velocity") or "nan") == velocity
        assert float(lim.get("effort") or "nan") == UNLIMITED_EFFORT
        if link.qlim is not None:  # exact round trip of the limits (repr of floats)
            assert (float(lim.get("lower") or "nan"), float(lim.get("upper") or "nan")) == link.qlim
        elif link.revolute:
            assert lim.get("lower") is None and lim.get("upper") is None


# ----------------------------------------------------------------------- limits as parsed
def _limit_table() -> dhkin.DHRobot:
    """Every combination: limited / continuous revolute, limited / unlimited prismatic,
    with and without a velocity limit."""
    return dhkin.DHRobot(
        [
            dhkin.Revolute(a=0.3, qlim=(-2.0, 2.5), qdlim=1.5, qddlim=4.0),
            dhkin.Revolute(a=0.2, qdlim=None),
            dhkin.Prismatic(alpha=0.4, qlim=(0.0, 0.4), qdlim=0.25),
            dhkin.Prismatic(a=0.1),
            dhkin.Revolute(d=0.1, qlim=(-1.0, 1.0)),
        ],
        name="limits",
    )


def test_limits_as_yourdfpy_reads_them() -> None:
    """Velocity is qdlim where the table has one; no joint is written unable to move."""
    robot = _limit_table()
    model = load_yourdfpy(to_urdf(robot))
    joints = [model.joint_map[name] for name in robot.joint_names]
    assert [j.type for j in joints] == [
        "revolute",
        "continuous",
        "prismatic",
        "prismatic",
        "revolute",
    ]
    velocities = [j.limit.velocity for j in joints]
    assert velocities == [1.5, UNLIMITED_VELOCITY, 0.25, UNLIMITED_VELOCITY, UNLIMITED_VELOCITY]
    assert all(j.limit.effort == UNLIMITED_EFFORT for j in joints)
    assert all(j.limit.effort > 0 and j.limit.velocity > 0 for j in joints)
    bounds = [(j.limit.lower, j.limit.upper) for j in joints]
    assert bounds[0] == (-2.0, 2.5) and bounds[2] == (0.0, 0.4) and bounds[4] == (-1.0, 1.0)
    assert bounds[3] == (-UNLIMITED_POSITION, UNLIMITED_POSITION)


def test_limits_as_pytorch_kinematics_reads_them() -> None:
    robot = _limit_table()
    chain = to_pk(robot, dtype=torch.float64)
    vlo, vhi = chain.get_joint_velocity_limits()
    elo, ehi = chain.get_joint_effort_limits()
    expected = [1.5, UNLIMITED_VELOCITY, 0.25, UNLIMITED_VELOCITY, UNLIMITED_VELOCITY]
    np.testing.assert_allclose(np.asarray(vhi), expected, rtol=1e-7)
    np.testing.assert_allclose(np.asarray(vlo), [-v for v in expected], rtol=1e-7)
    np.testing.assert_allclose(np.asarray(ehi), [UNLIMITED_EFFORT] * robot.n, rtol=1e-7)
    assert (np.asarray(elo) < 0).all()


@pytest.mark.parametrize("name", list_robots())
def test_builtin_robots_can_move(name: str) -> None:
    """Every built-in joint is written with its table's velocity limit and a non-zero effort."""
    robot = load_robot(name)
    model = load_yourdfpy(robot.to_urdf())
    for name_j, link in zip(robot.joint_names, robot.links, strict=True):
        lim = model.joint_map[name_j].limit
        assert lim.velocity == (UNLIMITED_VELOCITY if link.qdlim is None else link.qdlim)
        assert lim.effort == UNLIMITED_EFFORT


# ----------------------------------------------------------------------------- yourdfpy
@settings(max_examples=30, deadline=None)
@given(robots())
def test_yourdfpy_matches_fk(case: tuple[dhkin.DHRobot, np.random.Generator]) -> None:
    robot, rng = case
    model = load_yourdfpy(to_urdf(robot))
    assert list(model.actuated_joint_names) == list(robot.joint_names)
    for _ in range(2):
        q = rng.uniform(-PI, PI, robot.n)
        model.update_cfg(q)
        qt = torch.tensor(q)
        np.testing.assert_allclose(
            model.get_transform(END_LINK, ROOT_LINK), robot.fk(qt).numpy(), rtol=0, atol=1e-12
        )
        Ts = robot.fk_all(qt).numpy()
        for i in range(robot.n + 1):
            np.testing.assert_allclose(
                model.get_transform(f"frame{i}", ROOT_LINK), Ts[i], rtol=0, atol=1e-12
            )


# ------------------------------------------------------------------- pytorch-kinematics
@settings(max_examples=30, deadline=None)
@given(robots())
def test_pk_matches_fk(case: tuple[dhkin.DHRobot, np.random.Generator]) -> None:
    robot, rng = case
    chain = to_pk(robot, dtype=torch.float64)
    assert chain.get_joint_parameter_names() == list(robot.joint_names)
    q = torch.tensor(rng.uniform(-PI, PI, (6, robot.n)))
    T_pk = chain.forward_kinematics(q).get_matrix()
    assert T_pk.dtype == torch.float64
    tol = 5e-7 * reach(robot)
    torch.testing.assert_close(T_pk, robot.fk(q), rtol=0, atol=tol)
    frames = chain.forward_kinematics(q, end_only=False)
    Ts = robot.fk_all(q)
    for i in range(robot.n + 1):
        torch.testing.assert_close(frames[f"frame{i}"].get_matrix(), Ts[:, i], rtol=0, atol=tol)


def test_pk_default_dtype_and_limits() -> None:
    robot = load_robot("panda")
    chain = to_pk(robot)
    assert chain.dtype == torch.float32
    lo, hi = chain.get_joint_limits()
    np.testing.assert_allclose(np.stack([lo, hi], -1), robot.qlim.numpy(), rtol=1e-6)
    q = robot.config("qr", dtype=torch.float32)
    torch.testing.assert_close(
        chain.forward_kinematics(q).get_matrix()[0], robot.fk(q), rtol=0, atol=1e-5
    )


@pytest.mark.parametrize("name", list_robots())
def test_builtin_robots_export(name: str) -> None:
    robot = load_robot(name)
    text = robot.to_urdf()
    assert text == to_urdf(robot)
    model = load_yourdfpy(text)
    for cfg in robot.configs.values():
        model.update_cfg(np.asarray(cfg))
        np.testing.assert_allclose(
            model.get_transform(END_LINK, ROOT_LINK),
            robot.fk(torch.tensor(cfg, dtype=torch.float64)).numpy(),
            rtol=0,
            atol=1e-12,
        )
    chain = robot.to_pk().to(dtype=torch.float64)
    assert chain.get_joint_parameter_names() == list(robot.joint_names)
    q = torch.tensor(np.random.default_rng(4).uniform(-PI, PI, (8, robot.n)))
    q = torch.where(torch.tensor(robot.revolute), q, q.abs() / PI)  # prismatic in [0, 1] m
    torch.testing.assert_close(
        chain.forward_kinematics(q).get_matrix(), robot.fk(q), rtol=0, atol=1e-6
    )


# --------------------------------------------------------------------------- rpy, errors
def _rotations() -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    mats = list(Rotation.random(20, random_state=rng).as_matrix())
    for pitch in (PI / 2, -PI / 2, PI / 2 - 1e-9, -PI / 2 + 1e-12):  # at and near gimbal lock
        for roll, yaw in ((0.3, -1.2), (0.0, 0.0), (2.5, 3.0)):
            mats.append(Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix())
    mats += [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    return mats


@pytest.mark.parametrize("R", _rotations())
def test_matrix_to_rpy_round_trip(R: np.ndarray) -> None:
    """URDF rpy (extrinsic x-y-z, as scipy's lower-case 'xyz') reproduces the matrix."""
    rpy = matrix_to_rpy(R)
    assert all(-PI <= v <= PI for v in rpy)
    np.testing.assert_allclose(Rotation.from_euler("xyz", rpy).as_matrix(), R, rtol=0, atol=1e-14)


def test_batched_parameters_rejected() -> None:
    robot = load_robot("planar2r").replace(d=torch.zeros(3, 2, dtype=torch.float64))
    with pytest.raises(InputValueError, match=r"links\[0\]\.d"):
        to_urdf(robot)
    batched_base = torch.eye(4, dtype=torch.float64).expand(2, 4, 4)
    with pytest.raises(InputValueError, match="base"):
        to_urdf(load_robot("planar2r").replace(base=batched_base))


def test_scalar_tensor_parameters_accepted() -> None:
    robot = load_robot("planar3r")
    robot2 = robot.replace(a=torch.tensor([0.4, 0.3, 0.2], dtype=torch.float64, requires_grad=True))
    assert to_urdf(robot2) == to_urdf(robot)


@pytest.mark.parametrize("bad", ["base", "dh2", "q1"])
def test_joint_name_clash_rejected(bad: str) -> None:
    links = [dhkin.Revolute(a=0.5), dhkin.Revolute(a=0.5, name=bad)]
    with pytest.raises(InputValueError, match="joint_names"):
        to_urdf(dhkin.DHRobot(links))
