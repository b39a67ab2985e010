"""Tests of dhkin.jacobian: the geometric Jacobian of the tool point.

References: Robotics Toolbox for Python (``jacob0``, ``jacobe``) on random tables, autograd and
central finite differences of an FK written here from the single-link transforms (not the
robot's own FK, whose closed-form backward is built on the Jacobian), and the textbook Jacobian
of the planar 2R arm.
"""

from __future__ import annotations

import math
import warnings
from functools import partial
from typing import Any

import numpy as np
import pytest
import seed_tables
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin._engine import jacobian as jac_module
from dhkin.errors import InputShapeError, InputValueError
from dhkin.fk import dh_modified, dh_standard
from dhkin.jacobian import Frame, jacobian

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb
    from scipy.spatial.transform import Rotation
    from spatialmath import SE3

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

F64 = torch.float64
PI = math.pi
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
FRAMES: tuple[Frame, ...] = ("base", "tool")
PROP = settings(max_examples=30, deadline=None)
FIELDS = ("theta", "d", "a", "alpha", "offset")


def puma(**kw: Any) -> dhkin.DHRobot:
    """The seed course's PUMA 560 table (standard D-H, SI units)."""
    return seed_tables.seed_puma(**kw)


def random_transform(rng: np.random.Generator) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rng.uniform(-2.0, 2.0, 3)).as_matrix()
    T[:3, 3] = rng.uniform(-1.0, 1.0, 3)
    return T


@st.composite
def tables(draw: st.DrawFn) -> dict[str, Any]:
    """A random D-H table: kinds, parameters, convention, base and tool (or None)."""
    n = draw(st.integers(1, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    special = rng.choice([0.0, PI / 2, -PI / 2, PI, 1.0], n)
    return {
        "revolute": draw(st.lists(st.booleans(), min_size=n, max_size=n)),
        "modified": draw(st.booleans()),
        "theta": rng.uniform(-PI, PI, n),
        "d": rng.uniform(-1.0, 1.0, n) * (rng.uniform(size=n) < 0.7),
        "a": rng.uniform(-1.0, 1.0, n) * (rng.uniform(size=n) < 0.7),
        "alpha": np.where(rng.uniform(size=n) < 0.7, special, rng.uniform(-PI, PI, n)),
        "offset": rng.uniform(-1.0, 1.0, n),
        "base": random_transform(rng) if draw(st.booleans()) else None,
        "tool": random_transform(rng) if draw(st.booleans()) else None,
        "rng": rng,
    }


def build_ours(t: dict[str, Any]) -> dhkin.DHRobot:
    links = []
    for i, rev in enumerate(t["revolute"]):
        kw: dict[str, Any] = {f: float(t[f][i]) for f in FIELDS}
        links.append(dhkin.Revolute(**kw) if rev else dhkin.Prismatic(**kw))
    return dhkin.DHRobot(
        links,
        convention="modified" if t["modified"] else "standard",
        base=None if t["base"] is None else torch.tensor(t["base"]),
        tool=None if t["tool"] is None else torch.tensor(t["tool"]),
    )


def build_rtb(t: dict[str, Any]) -> Any:
    """The same table in rtb, whose constant joint term is `offset` (theta or d plus ours)."""
    links: list[Any] = []
    for i, rev in enumerate(t["revolute"]):
        th, d, a, al, off = (float(t[f][i]) for f in FIELDS)
        if rev:
            rcls = rtb.RevoluteMDH if t["modified"] else rtb.RevoluteDH
            links.append(rcls(d=d, a=a, alpha=al, offset=th + off))
        else:
            pcls = rtb.PrismaticMDH if t["modified"] else rtb.PrismaticDH
            links.append(pcls(theta=th, a=a, alpha=al, offset=d + off, qlim=[-2, 2]))
    kw: dict[str, Any] = {}
    for key in ("base", "tool"):
        if t[key] is not None:
            kw[key] = SE3(t[key], check=False)
    return rtb.DHRobot(links, **kw)


def reference_fk(robot: dhkin.DHRobot, q: torch.Tensor) -> torch.Tensor:
    """Tool pose (4, 4) of one configuration from the link matrices, base and tool."""
    link = dh_modified if robot.convention == "modified" else dh_standard
    T = torch.eye(4, dtype=q.dtype) if robot.base is None else robot.base.to(q.dtype)
    for i, lk in enumerate(robot.links):
        theta, d, a, alpha, off = (torch.as_tensor(getattr(lk, f), dtype=q.dtype) for f in FIELDS)
        if lk.revolute:
            theta = theta + off + q[i]
        else:
            d = d + off + q[i]
        T = T @ link(theta, d, a, alpha)
    return T if robot.tool is None else T @ robot.tool.to(q.dtype)


def omega_of(dR: torch.Tensor, R: torch.Tensor) -> torch.Tensor:
    """Angular velocity from dR/dt: vee(dR Rᵀ)."""
    S = dR @ R.mT
    return 0.5 * torch.stack((S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]))


def random_robot(seed: int, n: int = 5, **kw: Any) -> dhkin.DHRobot:
    rng = np.random.default_rng(seed)
    t = {
        "revolute": [bool(b) for b in rng.uniform(size=n) < 0.7],
        "modified": kw.pop("modified", False),
        **{f: rng.uniform(-1.0, 1.0, n) for f in FIELDS},
        "base": random_transform(rng),
        "tool": random_transform(rng),
    }
    return build_ours(t)


# ------------------------------------------------------------------ independent references
@PROP
@given(t=tables())
def test_matches_rtb_jacob0_and_jacobe(t: dict[str, Any]) -> None:
    ours, ref = build_ours(t), build_rtb(t)
    q = t["rng"].uniform(-PI, PI, (3, ours.n))
    J0 = np.stack([ref.jacob0(qi) for qi in q])
    Je = np.stack([ref.jacobe(qi) for qi in q])
    qt = torch.tensor(q)
    np.testing.assert_allclose(jacobian(ours, qt).numpy(), J0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(jacobian(ours, qt, frame="tool").numpy(), Je, rtol=0, atol=1e-12)
    # one configuration: the code on Python floats
    np.testing.assert_allclose(jacobian(ours, qt[0]).numpy(), J0[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(jacobian(ours, qt[1], frame="tool").numpy(), Je[1], atol=1e-12)
    # the generated path (tensor parameters) and the matrix path (small constant batch) agree
    tens = ours.replace(d=torch.tensor(t["d"]))
    np.testing.assert_allclose(jacobian(tens, qt).numpy(), J0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tens.jacobian(qt, frame="tool").numpy(), Je, rtol=0, atol=1e-12)


@pytest.mark.parametrize("modified", [False, True], ids=["standard", "modified"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_autograd_of_fk(modified: bool, seed: int) -> None:
    robot = random_robot(seed, 6, modified=modified)
    q = torch.tensor(np.random.default_rng(seed).uniform(-PI, PI, 6))
    dT = torch.autograd.functional.jacobian(lambda x: reference_fk(robot, x), q)  # (4, 4, n)
    R = reference_fk(robot, q)[:3, :3]
    v = dT[:3, 3, :]
    w = torch.stack([omega_of(dT[:3, :3, i], R) for i in range(robot.n)], dim=-1)
    torch.testing.assert_close(jacobian(robot, q), torch.cat((v, w)), rtol=0, atol=1e-12)


@PROP
@given(t=tables())
def test_matches_finite_differences(t: dict[str, Any]) -> None:
    robot = build_ours(t)
    q = torch.tensor(t["rng"].uniform(-PI, PI, robot.n))
    h = 1e-6
    T = reference_fk(robot, q)
    cols = []
    for i in range(robot.n):
        e = torch.zeros_like(q)
        e[i] = h
        dT = (reference_fk(robot, q + e) - reference_fk(robot, q - e)) / (2 * h)
        cols.append(torch.cat((dT[:3, 3], omega_of(dT[:3, :3], T[:3, :3]))))
    torch.testing.assert_close(jacobian(robot, q), torch.stack(cols, -1), rtol=0, atol=1e-8)
    # the tool-frame Jacobian is the same twist, rotated into the tool frame
    Rt = T[:3, :3].mT
    J = jacobian(robot, q)
    expect = torch.cat((Rt @ J[:3], Rt @ J[3:]))
    torch.testing.assert_close(jacobian(robot, q, frame="tool"), expect, rtol=0, atol=1e-12)


def test_planar_2r_textbook() -> None:
    # J of the planar 2R: [[-a1 s1 - a2 s12, -a2 s12], [a1 c1 + a2 c12, a2 c12]], w = (0, 0, 1)
    a1, a2 = 0.7, 0.4
    arm = dhkin.DHRobot([dhkin.Revolute(a=a1), dhkin.Revolute(a=a2)])
    q = torch.tensor([0.3, -1.1], dtype=F64)
    s1, c1 = math.sin(0.3), math.cos(0.3)
    s12, c12 = math.sin(-0.8), math.cos(-0.8)
    expect = torch.tensor(
        [
            [-a1 * s1 - a2 * s12, -a2 * s12],
            [a1 * c1 + a2 * c12, a2 * c12],
            [0, 0],
            [0, 0],
            [0, 0],
            [1, 1],
        ],
        dtype=F64,
    )
    torch.testing.assert_close(arm.jacobian(q), expect, rtol=0, atol=1e-15)
    torch.testing.assert_close(arm.jacobian(q.expand(300, 2)), expect.expand(300, 6, 2))


def test_puma_wrist_column_is_exactly_zero() -> None:
    # no tool and a = 0 on link 6: the tool point is on joint 6's axis, so v_6 is exactly 0
    robot = puma()
    q = torch.rand(500, 6, dtype=F64)
    assert bool((robot.jacobian(q)[..., :3, 5] == 0).all())
    assert bool((robot.jacobian(q[:2])[..., :3, 5].abs() < 1e-16).all())


# -------------------------------------------------------------------------- shapes, paths
@pytest.mark.parametrize("shape", SHAPES, ids=str)
@pytest.mark.parametrize("dtype", DTYPES, ids=str)
@pytest.mark.parametrize("frame", ["base", "tool"])
def test_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype, frame: Frame) -> None:
    robot = random_robot(3)
    q = torch.rand(*shape, robot.n, dtype=dtype)
    J = robot.jacobian(q, frame=frame)
    assert J.shape == (*shape, 6, robot.n)
    assert J.dtype == dtype
    flat = q.reshape(-1, robot.n)
    looped = torch.stack([robot.jacobian(qi, frame=frame) for qi in flat])
    torch.testing.assert_close(J.reshape(-1, 6, robot.n), looped)


@pytest.mark.parametrize("modified", [False, True], ids=["standard", "modified"])
@pytest.mark.parametrize("frame", ["base", "tool"])
def test_batched_paths_equal_looped(modified: bool, frame: Frame, monkeypatch: Any) -> None:
    """Matrix path (small batch), generated path, and the chunked no-grad path agree."""
    monkeypatch.setattr(jac_module, "CHUNK", 64)
    robot = random_robot(4, 6, modified=modified)
    q = torch.rand(300, 6, dtype=F64) * 6 - 3
    J = robot.jacobian(q, frame=frame)  # chunked: 300 > 64
    with torch.enable_grad():
        Jg = robot.jacobian(q.requires_grad_(), frame=frame)
    looped = torch.cat([robot.jacobian(q[k : k + 100], frame=frame) for k in range(0, 300, 100)])
    torch.testing.assert_close(J, looped, rtol=0, atol=1e-13)
    torch.testing.assert_close(Jg.detach(), looped, rtol=0, atol=1e-13)
    assert J.is_contiguous()


def test_float32_matches_float64() -> None:
    robot = puma(tool=torch.tensor(random_transform(np.random.default_rng(5))))
    q = torch.rand(400, 6, dtype=F64) * 6 - 3
    for frame in FRAMES:
        J64 = robot.jacobian(q, frame=frame)
        J32 = robot.jacobian(q.float(), frame=frame)
        torch.testing.assert_close(J32.double(), J64, rtol=0, atol=2e-6)


def test_tensor_parameters_broadcast_and_match_floats() -> None:
    """Batched d (3, 1, n), base (3, 1, 4, 4) and tool (2, 4, 4): each slice is a robot."""
    base_robot = random_robot(6, 4)
    rng = np.random.default_rng(6)
    d = torch.tensor(rng.uniform(-1, 1, (3, 1, 4)), requires_grad=True)
    bases = torch.tensor(np.stack([random_transform(rng) for _ in range(3)]))[:, None]
    tools = torch.tensor(np.stack([random_transform(rng) for _ in range(2)]))
    robot = base_robot.replace(d=d, base=bases, tool=tools)
    q = torch.rand(2, 4, dtype=F64)
    for frame in FRAMES:
        J = robot.jacobian(q, frame=frame)
        assert J.shape == (3, 2, 6, 4)
        for i in range(3):
            for j in range(2):
                one = base_robot.replace(d=d[i, 0].detach(), base=bases[i, 0], tool=tools[j])
                expect = one.jacobian(q[j], frame=frame)
                torch.testing.assert_close(J[i, j].detach(), expect, rtol=0, atol=1e-12)
        J.sum().backward()
        assert d.grad is not None and bool(torch.isfinite(d.grad).all())


# -------------------------------------------------------------------------------- gradients
@pytest.mark.parametrize("modified", [False, True], ids=["standard", "modified"])
@pytest.mark.parametrize("frame", ["base", "tool"])
def test_gradcheck_joints(modified: bool, frame: Frame) -> None:
    robot = random_robot(7, 4, modified=modified)
    q = torch.rand(2, 4, dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda x: robot.jacobian(x, frame=frame), (q,))
    q1 = q[0].detach().requires_grad_()  # one configuration with grad: not the float path
    assert torch.autograd.gradcheck(lambda x: robot.jacobian(x, frame=frame), (q1,))
    # the generated path, reached through a tensor parameter
    tens = robot.replace(a=robot.a.clone())
    assert torch.autograd.gradcheck(lambda x: tens.jacobian(x, frame=frame), (q,))


@pytest.mark.parametrize("field", ["theta", "d", "a", "alpha", "offset"])
def test_gradcheck_parameters(field: str) -> None:
    robot = random_robot(8, 4)
    q = torch.rand(3, 4, dtype=F64)
    p0 = getattr(robot, field).clone().requires_grad_()

    def f(p: torch.Tensor) -> torch.Tensor:
        return robot.replace(**{field: p}).jacobian(q, frame="tool")

    assert torch.autograd.gradcheck(f, (p0,))


def test_gradcheck_base_tool() -> None:
    robot = random_robot(9, 3)
    q = torch.rand(1, 3, dtype=F64)
    assert robot.base is not None and robot.tool is not None
    base = robot.base.clone().requires_grad_()
    tool = robot.tool.clone().requires_grad_()
    for frame in FRAMES:
        assert torch.autograd.gradcheck(
            lambda b, t: robot.replace(base=b, tool=t).jacobian(q, frame=frame),  # noqa: B023
            (base, tool),
        )


def test_gradgradcheck_joints() -> None:
    robot = puma()
    q = torch.rand(2, 6, dtype=F64, requires_grad=True)
    assert torch.autograd.gradgradcheck(robot.jacobian, (q,))


@pytest.mark.parametrize(
    "q",
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # theta = 0 everywhere (also the wrist singularity)
        [PI, PI, PI, PI, PI, PI],  # theta = pi
        [0.3, -0.5, PI / 2, 0.2, 0.4, 0.1],  # the stretched arm (elbow singularity)
        [0.3, -0.5, 0.7, 0.2, 0.0, 0.1],  # the wrist singularity, q5 = 0
    ],
    ids=["zero", "pi", "stretched", "wrist"],
)
def test_finite_gradients_at_special_points(q: list[float]) -> None:
    robot = puma(tool=torch.tensor(random_transform(np.random.default_rng(1))))
    qt = torch.tensor(q, dtype=F64, requires_grad=True)
    tens = robot.replace(a=robot.a.clone().requires_grad_())
    for r in (robot, tens):
        for frame in FRAMES:
            J = r.jacobian(qt, frame=frame)
            (g,) = torch.autograd.grad((J * torch.randn_like(J)).sum(), qt)
            assert bool(torch.isfinite(J).all()) and bool(torch.isfinite(g).all())


# ----------------------------------------------------------------------------------- errors
def test_errors() -> None:
    robot = puma()
    with pytest.raises(InputValueError, match="frame"):
        robot.jacobian(torch.zeros(6), frame="world")  # type: ignore[arg-type]
    with pytest.raises(InputShapeError, match="q"):
        robot.jacobian(torch.zeros(5))
    with pytest.raises(InputValueError, match="q"):
        robot.jacobian(torch.full((6,), math.nan))
    J = robot.jacobian(torch.full((6,), math.nan), check=False)
    assert J.shape == (6, 6)
    with pytest.raises(InputValueError, match="q"):
        robot.jacobian(torch.full((1, 6), math.inf))
    J = robot.jacobian(torch.full((1, 6), math.inf), check=False)  # math.cos(inf) raises
    assert J.shape == (1, 6, 6) and not J.isfinite().all()
    assert issubclass(InputValueError, dhkin.DHKinError)


@pytest.mark.parametrize("frame", FRAMES)
def test_torch_compile_fullgraph_on_a_fresh_robot(frame: Frame) -> None:
    """Tracing before any eager call (no generated code yet) takes the frames path."""
    for robot in (random_robot(10, 5), random_robot(11, 5).replace(a=torch.rand(5))):
        f = torch.compile(partial(robot.jacobian, frame=frame), fullgraph=True, backend="eager")
        q = torch.rand(2, 150, robot.n, dtype=F64)
        J = f(q)  # traced first: the eager call below generates the code afterwards
        torch.testing.assert_close(J, robot.jacobian(q, frame=frame), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["puma560", "panda", "stanford", "scara"])
@pytest.mark.parametrize("B", [3, 300])
def test_jacobian_with_pose_equals_fk_and_jacobian(name, B) -> None:
    """The fused pose + Jacobian program of numeric IK gives exactly fk and jacobian."""
    from dhkin.jacobian import jacobian_pose_batch_last

    tool = torch.tensor(
        [[0.0, -1.0, 0.0, 0.01], [1.0, 0.0, 0.0, 0.02], [0.0, 0.0, 1.0, 0.1], [0, 0, 0, 1]],
        dtype=torch.float64,
    )
    robot = dhkin.load_robot(name).replace(tool=tool)
    qT = torch.rand(robot.n, B, generator=torch.Generator().manual_seed(B), dtype=torch.float64)
    J, p, R = jacobian_pose_batch_last(robot, qT)
    T = robot.fk(qT.t())
    torch.testing.assert_close(J, robot.jacobian(qT.t()).permute(1, 2, 0), atol=1e-14, rtol=0)
    torch.testing.assert_close(p, T[:, :3, 3].t(), atol=1e-14, rtol=0)
    torch.testing.assert_close(R, T[:, :3, :3].permute(1, 2, 0), atol=1e-14, rtol=0)
