"""Properties of forward kinematics: shapes, dtypes, paths, gradients, errors.

Reference values against Robotics Toolbox, pytorch-kinematics and yourdfpy live in
test_fk_rtb.py and test_urdf.py; here the checks are structural and against closed forms.
"""

from __future__ import annotations

import math
import re
import warnings
from typing import Any

import numpy as np
import pytest
import seed_tables
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torch.autograd import forward_ad

import dhkin
from dhkin._engine import chain as fkmod
from dhkin._engine.autograd import COLUMNS_UP_TO
from dhkin.fk import dh_modified, dh_standard

PI = math.pi
SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]


def seed_puma() -> dhkin.DHRobot:
    """The seed course's PUMA 560 table (m, rad), written out independently of the YAML."""
    return seed_tables.seed_puma(name="puma")


def mixed_robot(modified: bool, base: bool = True, tool: bool = True) -> dhkin.DHRobot:
    """A 5-joint table with a prismatic joint, offsets, odd twists, base and tool."""
    g = torch.Generator().manual_seed(7)
    r = lambda: float(torch.rand((), generator=g)) * 2 - 1  # noqa: E731
    links = [
        dhkin.Revolute(d=r(), a=r(), alpha=r() * PI, offset=r()),
        dhkin.Prismatic(theta=r() * PI, a=r(), alpha=PI / 2, offset=r() * 0.1),
        dhkin.Revolute(d=0.0, a=r(), alpha=0.0, theta=0.3),
        dhkin.Revolute(d=r(), a=0.0, alpha=-PI / 2),
        dhkin.Revolute(d=r(), a=r(), alpha=r()),
    ]
    T = dhkin_transform(0.3, -0.2, 0.5, 0.1, 0.2, 0.3)
    return dhkin.DHRobot(
        links,
        convention="modified" if modified else "standard",
        base=T if base else None,
        tool=T.inverse() if tool else None,
    )


def dhkin_transform(x: float, y: float, z: float, rx: float, ry: float, rz: float) -> torch.Tensor:
    c, s = math.cos, math.sin
    Rx = torch.tensor([[1, 0, 0], [0, c(rx), -s(rx)], [0, s(rx), c(rx)]], dtype=torch.float64)
    Ry = torch.tensor([[c(ry), 0, s(ry)], [0, 1, 0], [-s(ry), 0, c(ry)]], dtype=torch.float64)
    Rz = torch.tensor([[c(rz), -s(rz), 0], [s(rz), c(rz), 0], [0, 0, 1]], dtype=torch.float64)
    T = torch.eye(4, dtype=torch.float64)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = torch.tensor([x, y, z], dtype=torch.float64)
    return T


def reference_fk(robot: dhkin.DHRobot, q: torch.Tensor, *, tool: bool = True) -> torch.Tensor:
    """Plain product of the single-link matrices, one configuration at a time."""
    link = dh_modified if robot.convention == "modified" else dh_standard
    T = robot.base.clone() if robot.base is not None else torch.eye(4, dtype=q.dtype)
    T = T.to(q.dtype)
    for i, L in enumerate(robot.links):
        th = torch.as_tensor(L.theta, dtype=q.dtype) + (L.offset + q[i] if L.revolute else 0.0)
        d = torch.as_tensor(L.d, dtype=q.dtype) + (0.0 if L.revolute else L.offset + q[i])
        A = link(
            th, d, torch.as_tensor(L.a, dtype=q.dtype), torch.as_tensor(L.alpha, dtype=q.dtype)
        )
        T = T @ A
    if tool and robot.tool is not None:
        T = T @ robot.tool.to(q.dtype)
    return T


# ------------------------------------------------------------------------ closed forms
def test_planar_2r_closed_form() -> None:
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.5), dhkin.Revolute(a=0.5)])
    q = torch.tensor([[PI / 2, -PI / 2], [0.3, 0.4]], dtype=torch.float64)
    T = arm.fk(q)
    x = 0.5 * torch.cos(q[:, 0]) + 0.5 * torch.cos(q[:, 0] + q[:, 1])
    y = 0.5 * torch.sin(q[:, 0]) + 0.5 * torch.sin(q[:, 0] + q[:, 1])
    torch.testing.assert_close(T[:, 0, 3], x)
    torch.testing.assert_close(T[:, 1, 3], y)
    torch.testing.assert_close(T[0, :3, 3], torch.tensor([0.5, 0.5, 0.0], dtype=torch.float64))


def test_puma_position_closed_form() -> None:
    """Wrist-centre position of the PUMA against the textbook closed form (Spong, Craig)."""
    puma = seed_puma()
    q = torch.rand(50, 6, dtype=torch.float64) * 4 - 2
    Ts = puma.fk_all(q)
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    d2, a2, d4 = 0.14909, 0.4318, 0.43307
    # wrist centre = origin of frame 4 (= 3 with d4 along z3)
    r = a2 * torch.cos(q2) + d4 * torch.sin(q2 + q3)
    x = torch.cos(q1) * r - d2 * torch.sin(q1)
    y = torch.sin(q1) * r + d2 * torch.cos(q1)
    z = -a2 * torch.sin(q2) + d4 * torch.cos(q2 + q3)
    torch.testing.assert_close(Ts[:, 4, :3, 3], torch.stack([x, y, z], -1))


# ---------------------------------------------------------------------- structure
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("modified", [False, True])
def test_shapes_dtypes_and_batched_equals_looped(shape, dtype, modified) -> None:
    robot = mixed_robot(modified)
    q = torch.rand(*shape, robot.n, dtype=dtype) * 2 - 1
    T = robot.fk(q)
    Ts = robot.fk_all(q)
    assert T.shape == (*shape, 4, 4) and T.dtype == dtype
    assert Ts.shape == (*shape, robot.n + 1, 4, 4) and Ts.dtype == dtype
    flat = q.reshape(-1, robot.n).double()
    tol = 1e-5 if dtype == torch.float32 else 1e-12
    for k, qk in enumerate(flat):
        ref = reference_fk(robot, qk)
        torch.testing.assert_close(T.reshape(-1, 4, 4)[k].double(), ref, atol=tol, rtol=0)
        ref_last = reference_fk(robot, qk, tool=False)
        torch.testing.assert_close(
            Ts.reshape(-1, robot.n + 1, 4, 4)[k, -1].double(), ref_last, atol=tol, rtol=0
        )


@pytest.mark.parametrize("B", [1, fkmod.SMALL_BATCH, fkmod.SMALL_BATCH + 1, fkmod.CHUNK + 5])
def test_evaluation_paths_agree(B) -> None:
    """The small-batch matrix path, the generated path and the chunked path give one answer."""
    robot = mixed_robot(False)
    q = torch.rand(B, robot.n, dtype=torch.float64) * 6 - 3
    T = robot.fk(q)
    Ts = robot.fk_all(q)
    ref = torch.stack([reference_fk(robot, qk) for qk in q[:: max(1, B // 50)]])
    torch.testing.assert_close(T[:: max(1, B // 50)], ref, atol=1e-12, rtol=0)
    torch.testing.assert_close(Ts[..., -1, :, :] @ robot.tool, T, atol=1e-12, rtol=0)
    with torch.no_grad():
        torch.testing.assert_close(robot.fk(q), T, atol=1e-13, rtol=0)


def test_one_configuration_takes_the_float_path() -> None:
    """One CPU configuration of a constant robot runs on Python floats; others do not."""
    robot = mixed_robot(True)
    chain = robot._chain
    for shape in [(), (1,), (1, 1)]:
        for dtype in DTYPES:
            assert chain.takes_scalar(torch.zeros(*shape, robot.n, dtype=dtype))
    assert not chain.takes_scalar(torch.zeros(2, robot.n, dtype=torch.float64))
    assert not chain.takes_scalar(torch.zeros(robot.n, dtype=torch.float16))
    batched = robot.replace(d=robot.d.clone().requires_grad_())
    assert not batched._chain.takes_scalar(torch.zeros(robot.n, dtype=torch.float64))


def test_one_configuration_under_tracers_and_transforms() -> None:
    """Python floats would escape a trace or a transform: torch.jit.trace, vmap and
    forward-mode AD of one configuration take the tensor paths and stay correct."""
    robot = mixed_robot(False)
    q = torch.rand(4, robot.n, dtype=torch.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tracer warns about Python values in the model
        traced = torch.jit.trace(lambda x: robot.fk(x, check=False), (q[0],), check_trace=False)
    torch.testing.assert_close(traced(q[1]), robot.fk(q[1]), atol=1e-12, rtol=0)
    for f in (robot.fk, robot.fk_all, robot.jacobian):
        got = torch.vmap(lambda x, f=f: f(x, check=False))(q)
        torch.testing.assert_close(got, f(q), atol=1e-12, rtol=0)
    v = torch.rand(robot.n, dtype=torch.float64)
    with forward_ad.dual_level():
        T = robot.fk(forward_ad.make_dual(q[0], v))
        dp = forward_ad.unpack_dual(T).tangent[:3, 3]
    torch.testing.assert_close(dp, robot.jacobian(q[0])[:3] @ v, atol=1e-12, rtol=0)


@pytest.mark.parametrize("modified", [False, True])
def test_torch_func_transforms(modified) -> None:
    """torch.func.grad, jacrev and vmap (inner batches on the matrix path and on the generated
    path) of fk, fk_all and jacobian equal the eager results; so does a gradient in the table
    (a robot built inside the transform, with base and tool)."""
    robot = mixed_robot(modified)
    q = torch.rand(3, robot.n, dtype=torch.float64) * 2 - 1
    qg = q.clone().requires_grad_()
    robot.fk(qg).square().sum().backward()
    g = torch.func.grad(lambda x: robot.fk(x).square().sum())(q)
    torch.testing.assert_close(g, qg.grad, atol=1e-12, rtol=0)
    J = torch.func.jacrev(lambda x: robot.fk(x)[:3, 3])(q[0])
    torch.testing.assert_close(J, robot.jacobian(q[0])[:3], atol=1e-12, rtol=0)
    for inner in (5, fkmod.SMALL_BATCH + 4):
        qb = torch.rand(2, inner, robot.n, dtype=torch.float64)
        for f in (robot.fk, robot.fk_all, robot.jacobian):
            got = torch.vmap(lambda x, f=f: f(x, check=False))(qb)
            torch.testing.assert_close(got, f(qb), atol=1e-12, rtol=0)
    bad = torch.rand(2, 5, robot.n, dtype=torch.float64)
    bad[1, 3, 0] = math.nan
    with pytest.raises(dhkin.DHKinError, match="q: expected finite"):  # checked under vmap
        torch.vmap(robot.fk)(bad)
    d = robot.d.clone().requires_grad_()
    robot.replace(d=d).fk(q).sum().backward()
    gd = torch.func.grad(lambda p: robot.replace(d=p).fk(q).sum())(robot.d.clone())
    torch.testing.assert_close(gd, d.grad, atol=1e-12, rtol=0)


def test_torch_func_edges() -> None:
    """A transform running while q itself is a plain leaf; chunked inner batches under vmap;
    vmap over the tool; plain forward-mode AD above the matrix path."""
    robot = mixed_robot(False)
    n = robot.n
    for B in (1, fkmod.SMALL_BATCH + 4):
        qg = torch.rand(B, n, dtype=torch.float64, requires_grad=True)
        got = torch.func.grad(lambda x, qg=qg: robot.fk(qg).sum() * x)(torch.tensor(2.0).double())
        torch.testing.assert_close(got, robot.fk(qg.detach()).sum(), atol=1e-12, rtol=0)
    big = torch.rand(fkmod.CHUNK + 3, n, dtype=torch.float64)
    with torch.no_grad():
        J = torch.vmap(lambda x: robot.jacobian(x, check=False))(big.unsqueeze(0))
        torch.testing.assert_close(J[0], robot.jacobian(big), atol=1e-12, rtol=0)
        ds = robot.d + 0.01 * torch.rand(2, n, dtype=torch.float64)
        T = torch.vmap(lambda d: robot.replace(d=d).fk(big))(ds)
        torch.testing.assert_close(T[1], robot.replace(d=ds[1]).fk(big), atol=1e-12, rtol=0)
    tools = torch.stack([robot.tool, robot.tool @ robot.base])
    q = torch.rand(3, n, dtype=torch.float64)
    T = torch.vmap(lambda tool: robot.replace(tool=tool).fk(q))(tools)
    torch.testing.assert_close(T[1], robot.replace(tool=tools[1]).fk(q), atol=1e-12, rtol=0)
    qb = torch.rand(fkmod.SMALL_BATCH + 4, n, dtype=torch.float64)
    v = torch.rand(fkmod.SMALL_BATCH + 4, n, dtype=torch.float64)
    with forward_ad.dual_level():
        dp = forward_ad.unpack_dual(robot.fk(forward_ad.make_dual(qb, v))).tangent[:, :3, 3]
    want = (robot.jacobian(qb)[:, :3] @ v.unsqueeze(-1)).squeeze(-1)
    torch.testing.assert_close(dp, want, atol=1e-12, rtol=0)


@pytest.mark.parametrize("B", [1, fkmod.SMALL_BATCH + 4])
def test_torch_compile_fullgraph_with_grad(B) -> None:
    """A compiled loss of fk with grad traces in one graph (eager backend: quick)."""
    robot = seed_puma()
    f = torch.compile(lambda x: robot.fk(x).square().sum(), fullgraph=True, backend="eager")
    q = torch.rand(B, 6, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(f(q), q)
    (want,) = torch.autograd.grad(robot.fk(q).square().sum(), q)
    torch.testing.assert_close(g, want, atol=1e-12, rtol=0)


def test_one_configuration_with_an_infinity_and_checks_off() -> None:
    """NaN and Inf with checks off give what the tensor paths give (at batch 1 and above),
    for a revolute and for a prismatic joint."""
    robot = mixed_robot(True)
    for j in (0, 1):  # joint 1 is prismatic
        q = torch.zeros(2, robot.n, dtype=torch.float64)
        q[:, j] = math.inf
        for f in (robot.fk, robot.fk_all, robot.jacobian):
            one, two = f(q[0], check=False), f(q, check=False)[0]
            assert torch.equal(one.isnan(), two.isnan())
            torch.testing.assert_close(one, two, equal_nan=True, atol=1e-12, rtol=0)


@pytest.mark.parametrize("modified", [False, True])
@pytest.mark.parametrize("dtype", DTYPES)
def test_one_configuration_equals_its_row_in_a_batch(modified, dtype) -> None:
    """The float path (batch 1) against the matrix path (a batch of 3 holding the same q), and
    float32 rounded from the float64 arithmetic."""
    robot = mixed_robot(modified)
    q = torch.rand(3, robot.n, dtype=torch.float64) * 4 - 2
    batch = robot.fk(q.to(dtype))
    for k in range(3):
        one = robot.fk(q[k].to(dtype))
        assert one.shape == (4, 4) and one.dtype == dtype
        tol = 2e-6 if dtype == torch.float32 else 1e-13
        torch.testing.assert_close(one, batch[k], atol=tol, rtol=0)
        if dtype == torch.float32:
            exact = robot.fk(q[k].to(dtype).double())
            torch.testing.assert_close(one, exact.float(), atol=1e-7, rtol=0)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.booleans(),  # revolute
            st.floats(-1, 1),  # theta (constant of a prismatic joint)
            st.floats(-1, 1),  # d
            st.floats(-1, 1),  # a
            st.sampled_from([0.0, PI / 2, -PI / 2, PI, 0.4]),  # alpha
            st.floats(-0.5, 0.5),  # offset
        ),
        min_size=1,
        max_size=7,
    ),
    st.booleans(),
    st.floats(-3, 3),
)
def test_one_configuration_property(rows, modified, q0) -> None:
    """Random tables: FK, fk_all, the Jacobian and FK's gradient of one configuration on
    Python floats equal the batched matrix path and its backward."""
    links = [
        dhkin.Revolute(d=d, a=a, alpha=al, offset=o, theta=th)
        if rev
        else dhkin.Prismatic(theta=th, a=a, alpha=al, offset=o)
        for rev, th, d, a, al, o in rows
    ]
    T = dhkin_transform(0.1, 0.2, -0.3, 0.4, -0.5, 0.6)
    robot = dhkin.DHRobot(
        links, convention="modified" if modified else "standard", base=T, tool=T.inverse()
    )
    q = (q0 + torch.arange(robot.n, dtype=torch.float64)).requires_grad_()
    q2 = q.detach().repeat(2, 1).requires_grad_()
    G = torch.randn(4, 4, dtype=torch.float64)
    one, two = robot.fk(q), robot.fk(q2)
    torch.testing.assert_close(one, two[0], atol=1e-12, rtol=0)
    torch.testing.assert_close(robot.fk_all(q.detach()), robot.fk_all(q2)[0], atol=1e-12, rtol=0)
    J, J2 = robot.jacobian(q.detach()), robot.jacobian(q2.detach())[0]
    torch.testing.assert_close(J, J2, atol=1e-12, rtol=0)
    (dq,) = torch.autograd.grad((one * G).sum(), q)
    (dq2,) = torch.autograd.grad((two * G).sum(), q2)
    torch.testing.assert_close(dq, dq2[0], atol=1e-11, rtol=0)


def test_fk_all_frame_zero_is_base_and_tool_not_applied() -> None:
    robot = mixed_robot(True)
    q = torch.rand(4, robot.n, dtype=torch.float64)
    Ts = robot.fk_all(q)
    torch.testing.assert_close(Ts[:, 0], robot.base.expand(4, 4, 4))
    torch.testing.assert_close(Ts[:, -1] @ robot.tool, robot.fk(q))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=6, max_size=6))
def test_result_is_se3(qs) -> None:
    T = seed_puma().fk(torch.tensor(qs, dtype=torch.float64))
    R = T[:3, :3]
    torch.testing.assert_close(R.T @ R, torch.eye(3, dtype=torch.float64), atol=1e-12, rtol=0)
    assert abs(float(torch.det(R)) - 1.0) < 1e-12
    torch.testing.assert_close(T[3], torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=torch.float64))


def test_prismatic_only_chain() -> None:
    robot = dhkin.DHRobot([dhkin.Prismatic(), dhkin.Prismatic(alpha=PI / 2, theta=PI / 2)])
    for B in (1, 40):
        q = torch.rand(B, 2, dtype=torch.float64)
        ref = torch.stack([reference_fk(robot, qk) for qk in q])
        torch.testing.assert_close(robot.fk(q), ref, atol=1e-12, rtol=0)


def test_output_follows_q_dtype_with_tensor_parameters() -> None:
    robot = seed_puma().replace(
        a=torch.tensor([0.0, 0.4318, 0.0, 0.0, 0.0, 0.0], dtype=torch.float64)
    )
    T = robot.fk(torch.zeros(6, dtype=torch.float32))
    assert T.dtype == torch.float32


# ------------------------------------------------------------------ batched params
def test_batched_parameters_broadcast_against_q() -> None:
    puma = seed_puma()
    d = puma.d.expand(5, 6).clone()
    d[:, 3] = torch.linspace(0.3, 0.5, 5, dtype=torch.float64)
    batch = puma.replace(d=d)
    q = torch.rand(6, dtype=torch.float64)
    T = batch.fk(q)
    assert T.shape == (5, 4, 4)
    for k in range(5):
        torch.testing.assert_close(T[k], puma.replace(d=d[k].tolist()).fk(q), atol=1e-12, rtol=0)
    q2 = torch.rand(2, 1, 6, dtype=torch.float64)
    assert batch.fk(q2).shape == (2, 5, 4, 4)
    assert batch.fk_all(q2).shape == (2, 5, 7, 4, 4)


def test_batched_base_and_tool() -> None:
    robot = mixed_robot(False)
    bases = torch.stack([dhkin_transform(0.1 * k, 0, 0, 0, 0, 0.2 * k) for k in range(3)])
    r2 = robot.replace(base=bases)
    q = torch.rand(3, robot.n, dtype=torch.float64)
    T = r2.fk(q)
    for k in range(3):
        torch.testing.assert_close(T[k], bases[k] @ torch.linalg.solve(robot.base, robot.fk(q[k])))


# --------------------------------------------------------------------- gradients
@pytest.mark.parametrize("modified", [False, True])
def test_gradcheck_joints(modified) -> None:
    robot = mixed_robot(modified)
    q = (torch.rand(3, robot.n, dtype=torch.float64) * 2 - 1).requires_grad_()
    assert torch.autograd.gradcheck(robot.fk, (q,))
    assert torch.autograd.gradcheck(robot.fk, (q[0].detach().requires_grad_(),))  # float path
    assert torch.autograd.gradcheck(robot.fk_all, (q,))


@pytest.mark.parametrize("field", ["theta", "d", "a", "alpha", "offset"])
@pytest.mark.parametrize("modified", [False, True])
def test_gradcheck_parameters(field, modified) -> None:
    robot = mixed_robot(modified)
    q = torch.rand(2, robot.n, dtype=torch.float64)
    p0 = getattr(robot, field).clone().requires_grad_()

    def f(p: torch.Tensor) -> torch.Tensor:
        return robot.replace(**{field: p}).fk(q)

    assert torch.autograd.gradcheck(f, (p0,))


def test_gradcheck_base_tool() -> None:
    robot = mixed_robot(False)
    q = torch.rand(2, robot.n, dtype=torch.float64)
    base = robot.base.clone().requires_grad_()
    tool = robot.tool.clone().requires_grad_()
    assert torch.autograd.gradcheck(lambda b, t: robot.replace(base=b, tool=t).fk(q), (base, tool))


@pytest.mark.parametrize("B", [1, 2, fkmod.SMALL_BATCH + 4])
def test_double_backward(B) -> None:
    """With create_graph the backward is Jᵀ g at every batch size (the faster first-order
    routes are checked against plain autograd in test_backward_equals_plain_autograd)."""
    robot = mixed_robot(False)
    q = torch.rand(B, robot.n, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradgradcheck(robot.fk, (q,))
    d = robot.d.clone().requires_grad_()
    assert torch.autograd.gradgradcheck(lambda p: robot.replace(d=p).fk(q.detach()), (d,))


@pytest.mark.parametrize(
    "q",
    [
        [0.0] * 6,  # theta = 0
        [PI] * 6,  # theta = pi
        [0.0, -PI / 2, PI / 2, 0.0, 0.0, 0.0],  # stretched arm (elbow singular)
        [0.3, -0.4, 0.5, 0.7, 0.0, 0.2],  # wrist singularity (q5 = 0)
    ],
)
def test_gradients_finite_at_special_points(q) -> None:
    puma = seed_puma()
    qt = torch.tensor(q, dtype=torch.float64, requires_grad=True)
    params = puma.alpha.clone().requires_grad_()
    T = puma.replace(alpha=params).fk(qt)
    (T**2).sum().backward()
    assert torch.isfinite(qt.grad).all() and torch.isfinite(params.grad).all()


# ---------------------------------------------------------------------- compile
@pytest.mark.slow
def test_torch_compile_fullgraph() -> None:
    puma = seed_puma()
    f = torch.compile(puma.fk, fullgraph=True)
    for B in (4, 100):
        q = torch.rand(B, 6, dtype=torch.float64)
        torch.testing.assert_close(f(q), puma.fk(q), atol=1e-12, rtol=0)


@pytest.mark.slow
def test_torch_compile_backward() -> None:
    """Gradients through a compiled fk (graph breaks allowed) equal the eager ones."""
    puma = seed_puma()
    f = torch.compile(puma.fk)
    for B in (4, 100):
        q = torch.rand(B, 6, dtype=torch.float64, requires_grad=True)
        (g,) = torch.autograd.grad((f(q) ** 2).sum(), q)
        q2 = q.detach().clone().requires_grad_()
        (g2,) = torch.autograd.grad((puma.fk(q2) ** 2).sum(), q2)
        torch.testing.assert_close(g, g2, atol=1e-12, rtol=0)


# ------------------------------------------------------------------------ errors
def test_error_wrong_last_dim() -> None:
    with pytest.raises(dhkin.DHKinError, match=r"q: expected shape \(\.\.\., 6\)"):
        seed_puma().fk(torch.zeros(5))
    with pytest.raises(dhkin.DHKinError, match="q: expected shape"):
        seed_puma().fk(torch.tensor(0.0))


def test_error_integer_dtype() -> None:
    with pytest.raises(dhkin.InputDTypeError, match=r"^q: expected float32 or float64 .*int64"):
        seed_puma().fk(torch.zeros(6, dtype=torch.int64))


# ------------------------------------------------------------------- the one dtype rule
# float32 and float64 only, everywhere (dhkin._checks): every other dtype gets one message
DTYPE_MESSAGE = r"^{name}: expected float32 or float64 \(float16 and bfloat16 are not supported"
REJECTED = [torch.float16, torch.bfloat16, torch.int64, torch.int32, torch.bool, torch.complex64]


def _dtype_cases() -> list[tuple[str, str, Any]]:
    """(id, argument name, call(dtype) -> output) for the public functions that take tensors."""
    from dhkin import planning, trajectory

    puma = dhkin.load_robot("puma560")
    q64 = torch.full((2, 6), 0.3, dtype=torch.float64)
    T64 = puma.fk(q64)
    arm = dhkin.load_robot("planar2r")
    p64 = torch.tensor([[0.5, 0.7, 0.0]], dtype=torch.float64)

    def q(dt: torch.dtype) -> torch.Tensor:
        return q64.to(dt)

    def T(dt: torch.dtype) -> torch.Tensor:
        return T64.to(dt)

    sphere = planning.Sphere([1.0, 0.0, 0.0], 0.1)
    return [
        ("fk", "q", lambda dt: puma.fk(q(dt))),
        ("fk_all", "q", lambda dt: puma.fk_all(q(dt))),
        ("jacobian", "q", lambda dt: puma.jacobian(q(dt))),
        ("jacobian_tool", "q", lambda dt: dhkin.jacobian.jacobian(puma, q(dt), frame="tool")),
        ("wrap_to_limits", "q", lambda dt: puma.wrap_to_limits(q(dt))),
        ("ik.solve", "T_goal", lambda dt: dhkin.ik.solve(puma, T(dt)).q),
        (
            "ik.solve_position",
            "position",
            lambda dt: dhkin.ik.solve(puma, position=T(dt)[..., :3, 3]).q,
        ),
        ("ik.gradient", "T_goal", lambda dt: dhkin.ik.gradient(puma, T(dt), steps=1).q),
        (
            "ik.gradient_q0",
            "q0",
            lambda dt: dhkin.ik.gradient(puma, loss=lambda q, T: q.sum(-1), q0=q(dt), steps=1).q,
        ),
        ("ik.analytic", "T_goal", lambda dt: dhkin.ik.analytic(puma, T(dt)).q),
        (
            "ik.analytic_position",
            "position",
            lambda dt: dhkin.ik.analytic(arm, position=p64.to(dt)).q,
        ),
        ("transform_inverse", "T", lambda dt: dhkin.transform_inverse(T(dt))),
        ("matrix_to_quat_wxyz", "R", lambda dt: dhkin.matrix_to_quat_wxyz(T(dt)[..., :3, :3])),
        ("manipulability", "q", lambda dt: dhkin.manipulability(puma, q(dt))),
        ("cubic", "q0", lambda dt: trajectory.cubic(q(dt)[0], q64[1], 5, duration=1.0).q),
        (  # a second argument follows the first's dtype, but only after the same rule
            "lspb_q1",
            "q1",
            lambda dt: (
                trajectory.lspb(
                    q64[0].to(torch.float64 if dt in REJECTED else dt), q(dt)[1], 5, duration=1.0
                ).q
            ),
        ),
        ("link_capsules", "q", lambda dt: planning.link_capsules(puma, q(dt))[0]),
        ("distance", "q", lambda dt: planning.distance(puma, q(dt), [sphere])),
        (
            "DHRobot.base",
            "base",
            lambda dt: dhkin.DHRobot([dhkin.Revolute(a=1.0)], base=torch.eye(4, dtype=dt)).fk(
                torch.zeros(1, dtype=dt)
            ),
        ),
        (
            "Revolute.a",
            "a",
            lambda dt: dhkin.DHRobot([dhkin.Revolute(a=torch.tensor(1.0, dtype=dt))]).fk(
                torch.zeros(1, dtype=dt)
            ),
        ),
        ("config", "dtype", lambda dt: puma.config("qz", dtype=dt)),
        (
            "ik.gradient_dtype",
            "dtype",
            lambda dt: (
                dhkin.ik.gradient(puma, loss=lambda q, T: (q * q).sum(-1), steps=1, dtype=dt).q
            ),
        ),
    ]


@pytest.mark.parametrize("case", _dtype_cases(), ids=lambda c: c[0])
def test_one_dtype_rule(case: tuple[str, str, Any]) -> None:
    """float32 and float64 are accepted, and the output follows them; every other dtype raises
    InputDTypeError with the same message, naming the argument."""
    _, name, call = case
    for dt in (torch.float32, torch.float64):
        out = call(dt)
        assert out.dtype == dt
    for dt in REJECTED:
        with pytest.raises(
            dhkin.DHKinError, match=DTYPE_MESSAGE.format(name=re.escape(name))
        ) as info:
            call(dt)
        assert str(dt) in str(info.value)


def test_dtype_rule_for_numpy_and_python_input() -> None:
    """NumPy arrays follow the rule too; Python numbers and lists become a float dtype."""
    puma = dhkin.load_robot("puma560")
    for bad in (np.zeros(6, dtype=np.float16), np.zeros(6, dtype=np.int64)):
        with pytest.raises(dhkin.InputDTypeError, match=DTYPE_MESSAGE.format(name="q")):
            puma.fk(bad)
    assert puma.fk(np.zeros(6, dtype=np.float32)).dtype == torch.float32
    assert puma.fk(np.zeros(6)).dtype == torch.float64
    assert puma.fk([0, 0, 0, 0, 0, 0]).dtype == torch.get_default_dtype()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("shape", [(3,), (), (1, 1)])  # one configuration: checked on floats
@pytest.mark.parametrize("grad", [False, True])
def test_error_nan_inf(bad, shape, grad) -> None:
    q = torch.zeros(*shape, 6)
    q.view(-1, 6)[-1, 2] = bad
    q.requires_grad_(grad)
    for fk in (seed_puma().fk, seed_puma().fk_all):
        with pytest.raises(dhkin.DHKinError, match="q: expected finite"):
            fk(q)
        assert not fk(q, check=False).isfinite().all()  # skipped on request


def test_error_empty_table_and_convention() -> None:
    with pytest.raises(dhkin.DHKinError, match="links: expected at least one link"):
        dhkin.DHRobot([])
    with pytest.raises(dhkin.DHKinError, match="convention: expected 'standard' or 'modified'"):
        dhkin.DHRobot([dhkin.Revolute()], convention="craig")  # type: ignore[arg-type]


def test_error_bad_link_fields() -> None:
    with pytest.raises(dhkin.DHKinError, match="qlim"):
        dhkin.Revolute(qlim=(1.0, -1.0))
    with pytest.raises(dhkin.DHKinError, match="d: expected a finite number"):
        dhkin.Revolute(d=math.nan)
    with pytest.raises(dhkin.DHKinError, match="base"):
        dhkin.DHRobot([dhkin.Revolute()], base=torch.zeros(3, 3))
    with pytest.raises(dhkin.DHKinError, match="tool: expected a rotation"):
        dhkin.DHRobot([dhkin.Revolute()], tool=torch.diag(torch.tensor([2.0, 1.0, 1.0, 1.0])))
    with pytest.raises(dhkin.DHKinError, match="joint names must be unique"):
        dhkin.DHRobot([dhkin.Revolute(name="j"), dhkin.Revolute(name="j")])
    with pytest.raises(dhkin.DHKinError, match="configs"):
        dhkin.DHRobot([dhkin.Revolute()], configs={"bad": [math.nan]})


def test_errors_are_value_errors() -> None:
    assert issubclass(dhkin.DHKinError, ValueError)


@pytest.mark.parametrize("name", ["mixed_standard", "mixed_modified", "puma560", "panda"])
@pytest.mark.parametrize(
    "B", [1, 5, fkmod.SMALL_BATCH + 1, COLUMNS_UP_TO + 1, fkmod.CHUNK + 7], ids=str
)
def test_backward_equals_plain_autograd(name, B) -> None:
    """The closed-form backward (Python floats at batch 1, saved frames up to SMALL_BATCH,
    the saved columns' VJP in columns up to COLUMNS_UP_TO and in rows above, the chunked
    replay above CHUNK) equals plain autograd through the recursion, for a random G and for
    the stride-0 G of ``fk(q).sum()``."""
    if name.startswith("mixed"):  # prismatic joints, offsets, base and tool
        robot = mixed_robot(name == "mixed_modified")
    else:  # no base: the VJP skips the lever arm of the world origin
        robot = dhkin.load_robot(name).replace(tool=dhkin_transform(0.01, -0.02, 0.1, 0.3, 0, 0))
    g = torch.Generator().manual_seed(B)
    q = (torch.rand(B, robot.n, generator=g, dtype=torch.float64) * 4 - 2).requires_grad_()
    G = torch.randn(B, 4, 4, generator=g, dtype=torch.float64)
    plain = robot.replace(d=robot.d.clone().requires_grad_())  # tensor parameter: plain autograd
    q2 = q.detach().clone().requires_grad_()
    for loss, loss2 in (
        ((robot.fk(q) * G).sum(), (plain.fk(q2) * G).sum()),
        (robot.fk(q).sum(), plain.fk(q2).sum()),
        # a transposed upstream gradient, and one broadcast over the batch but not the entries
        ((robot.fk(q).mT * G).sum(), (plain.fk(q2).mT * G).sum()),
        ((robot.fk(q) * G[0]).sum(), (plain.fk(q2) * G[0]).sum()),
    ):
        (dq,) = torch.autograd.grad(loss, q)
        (dq2,) = torch.autograd.grad(loss2, q2)
        torch.testing.assert_close(dq, dq2, atol=1e-12, rtol=0)


def test_batched_parameters_in_no_grad_blocks() -> None:
    """Above CHUNK without grad, FK and the Jacobian run in blocks; batched parameters (one
    table per configuration) and a batched base are sliced with them."""
    puma = seed_puma()
    B = fkmod.CHUNK + 5
    g = torch.Generator().manual_seed(5)
    q = torch.rand(B, 6, generator=g, dtype=torch.float64)
    d = puma.d + 0.01 * torch.rand(B, 6, generator=g, dtype=torch.float64)
    bases = torch.eye(4, dtype=torch.float64).repeat(B, 1, 1)
    bases[:, :3, 3] = torch.rand(B, 3, generator=g, dtype=torch.float64)
    batched = puma.replace(d=d, base=bases)
    with torch.no_grad():
        T = batched.fk(q)
        J = batched.jacobian(q)
    idx = [0, fkmod.CHUNK - 1, fkmod.CHUNK, B - 1]  # both sides of the block boundary
    for i in idx:
        one = puma.replace(d=d[i], base=bases[i])
        torch.testing.assert_close(T[i], one.fk(q[i]), atol=1e-12, rtol=0)
        torch.testing.assert_close(J[i], one.jacobian(q[i]), atol=1e-12, rtol=0)
