"""Joint-space trajectories: polynomials, LSPB, via points, minimum-time scaling, the plot.

References are independent: Robotics Toolbox (jtraj, trapezoidal, mstraj), scipy's Hermite
polynomials, and the textbook closed forms of the time-optimal trapezoid.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.trajectory import (
    Trajectory,
    cubic,
    lspb,
    min_time,
    min_time_duration,
    min_time_path,
    mstraj,
    quintic,
    trapezoidal,
)

SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [torch.float32, torch.float64]
F64 = torch.float64
HYP = settings(max_examples=30, deadline=None)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb


def integrate(t: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Cumulative trapezoid integral of x (..., T, n) over t (T,), starting at 0."""
    dt = (t[1:] - t[:-1]).unsqueeze(-1)
    inc = 0.5 * (x[..., 1:, :] + x[..., :-1, :]) * dt
    return torch.cat((torch.zeros_like(x[..., :1, :]), torch.cumsum(inc, dim=-2)), dim=-2)


def assert_consistent(tr: Trajectory, tol_q: float, tol_qd: float) -> None:
    """qd integrates to q, qdd to qd (robust to the jumps of piecewise accelerations)."""
    q, qd, qdd = tr.q.double(), tr.qd.double(), tr.qdd.double()
    t = tr.t.double()
    assert torch.allclose(q - q[..., :1, :], integrate(t, qd), atol=tol_q)
    assert torch.allclose(qd - qd[..., :1, :], integrate(t, qdd), atol=tol_qd)


def vec(data: st.DataObject, n: int, lo: float = -2.0, hi: float = 2.0) -> torch.Tensor:
    xs = data.draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n))
    return torch.tensor(xs, dtype=F64)


# ------------------------------------------------------------------------------ polynomials


@HYP
@given(st.data())
def test_polynomial_boundary_conditions_hold_exactly(data: st.DataObject) -> None:
    q0, q1, v0, v1, a0, a1 = (vec(data, 3) for _ in range(6))
    T = data.draw(st.floats(0.2, 5.0))
    t = torch.linspace(0.0, T, 11, dtype=F64)
    c = cubic(q0, q1, t, v0, v1)
    qn = quintic(q0, q1, t, v0, v1, a0, a1)
    for tr in (c, qn):
        torch.testing.assert_close(tr.q[0], q0, rtol=0, atol=1e-12)
        torch.testing.assert_close(tr.q[-1], q1, rtol=0, atol=1e-12)
        torch.testing.assert_close(tr.qd[0], v0, rtol=0, atol=1e-12)
        torch.testing.assert_close(tr.qd[-1], v1, rtol=0, atol=1e-11)
    torch.testing.assert_close(qn.qdd[0], a0, rtol=0, atol=1e-11)
    torch.testing.assert_close(qn.qdd[-1], a1, rtol=0, atol=1e-10)


def test_polynomials_match_scipy_hermite_polynomials() -> None:
    from scipy.interpolate import BPoly, CubicHermiteSpline

    q0, q1 = np.array([0.1, -0.5, 1.0]), np.array([1.0, 0.4, -2.0])
    v0, v1 = np.array([0.2, 0.0, -1.0]), np.array([0.0, 0.3, 0.1])
    a0, a1 = np.array([1.0, -2.0, 0.0]), np.array([0.5, 0.0, 3.0])
    T = 1.7
    t = np.linspace(0.0, T, 23)
    c = cubic(
        torch.tensor(q0), torch.tensor(q1), torch.tensor(t), torch.tensor(v0), torch.tensor(v1)
    )
    ref = CubicHermiteSpline([0.0, T], np.stack([q0, q1]), np.stack([v0, v1]))
    np.testing.assert_allclose(c.q.numpy(), ref(t), atol=1e-12)
    np.testing.assert_allclose(c.qd.numpy(), ref(t, 1), atol=1e-12)
    np.testing.assert_allclose(c.qdd.numpy(), ref(t, 2), atol=1e-11)
    tq = [torch.tensor(x) for x in (q0, q1, v0, v1, a0, a1)]
    qn = quintic(tq[0], tq[1], torch.tensor(t), tq[2], tq[3], tq[4], tq[5])
    for j in range(3):
        bp = BPoly.from_derivatives([0.0, T], [[q0[j], v0[j], a0[j]], [q1[j], v1[j], a1[j]]])
        np.testing.assert_allclose(qn.q[:, j].numpy(), bp(t), atol=1e-12)
        np.testing.assert_allclose(qn.qd[:, j].numpy(), bp(t, 1), atol=1e-11)
        np.testing.assert_allclose(qn.qdd[:, j].numpy(), bp(t, 2), atol=1e-10)


@pytest.mark.parametrize("with_rates", [False, True])
def test_quintic_matches_rtb_jtraj(with_rates: bool) -> None:
    q0, q1 = np.array([0.1, -0.5, 1.0, 2.0]), np.array([1.0, 0.4, -2.0, 2.5])
    v0 = np.array([0.2, 0.0, -1.0, 0.5]) if with_rates else None
    v1 = np.array([0.0, 0.3, 0.1, -0.2]) if with_rates else None
    t = np.linspace(0.0, 2.5, 31)
    ref = rtb.jtraj(q0, q1, t, v0, v1)
    tr = quintic(
        torch.tensor(q0),
        torch.tensor(q1),
        torch.tensor(t),
        None if v0 is None else torch.tensor(v0),
        None if v1 is None else torch.tensor(v1),
    )
    np.testing.assert_allclose(tr.q.numpy(), ref.q, atol=1e-12)
    np.testing.assert_allclose(tr.qd.numpy(), ref.qd, atol=1e-12)
    np.testing.assert_allclose(tr.qdd.numpy(), ref.qdd, atol=1e-11)


def test_polynomial_velocities_are_derivatives_of_positions() -> None:
    t = torch.linspace(0.0, 2.0, 2001, dtype=F64)
    q0, q1 = torch.tensor([0.3, -1.0], dtype=F64), torch.tensor([2.0, 0.5], dtype=F64)
    for tr in (cubic(q0, q1, t, q1 * 0.3), quintic(q0, q1, t, None, q0, q1)):
        fd = torch.gradient(tr.q, spacing=(t,), dim=-2)[0]
        fdd = torch.gradient(tr.qd, spacing=(t,), dim=-2)[0]
        assert torch.allclose(fd[1:-1], tr.qd[1:-1], atol=1e-5)
        assert torch.allclose(fdd[1:-1], tr.qdd[1:-1], atol=1e-4)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("dtype", DTYPES)
def test_batch_shapes_and_dtypes(shape: tuple[int, ...], dtype: torch.dtype) -> None:
    g = torch.Generator().manual_seed(1)
    q0 = torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    q1 = torch.randn(*shape, 3, generator=g, dtype=F64).to(dtype)
    outs = [
        cubic(q0, q1, 9, duration=2.0),
        quintic(q0, q1, torch.linspace(0, 1, 9, dtype=dtype)),
        lspb(q0, q1, 9, duration=1.5),
        lspb(q0, q1, 9, qdlim=1.0, qddlim=2.0),
        min_time(q0, q1, 1.0, 2.0, 9),
    ]
    for tr in outs:
        assert tr.q.shape == (*shape, 9, 3) and tr.qd.shape == tr.q.shape
        assert tr.qdd.shape == tr.q.shape and tr.t.shape == (9,)
        assert tr.q.dtype == dtype and tr.t.dtype == dtype
        assert tr.duration.shape == shape
    via = torch.stack((q0, q1, -q0), dim=-2)
    tr = mstraj(via, 0.05, 0.2, qdlim=1.0)
    assert tr.q.shape[:-2] == shape and tr.q.shape[-1] == 3 and tr.q.dtype == dtype
    assert tr.via_times is not None and tr.via_times.shape == (*shape, 3)


def test_batched_equals_looped() -> None:
    g = torch.Generator().manual_seed(2)
    q0 = torch.randn(4, 3, generator=g, dtype=F64)
    q1 = torch.randn(4, 3, generator=g, dtype=F64)
    vm = torch.tensor([1.0, 0.5, 2.0], dtype=F64)
    batched = lspb(q0, q1, dt=0.01, qdlim=vm, qddlim=3.0)
    via = torch.stack((q0, q1, 2 * q1), dim=-2)
    ms = mstraj(via, 0.01, 0.1, qdlim=vm, qddlim=5.0)
    for i in range(4):
        one = lspb(q0[i], q1[i], dt=0.01, qdlim=vm, qddlim=3.0)
        T = len(one)
        torch.testing.assert_close(batched.q[i, :T], one.q)
        torch.testing.assert_close(batched.qd[i, :T], one.qd)
        assert torch.allclose(batched.q[i, T:], q1[i])  # holds after its own end
        torch.testing.assert_close(batched.duration[i], one.duration)
        m1 = mstraj(via[i], 0.01, 0.1, qdlim=vm, qddlim=5.0)
        torch.testing.assert_close(ms[i].q[: len(m1)], m1.q)
        torch.testing.assert_close(ms.via_times[i], m1.via_times)  # type: ignore[index]


def test_gradcheck_polynomials_and_fixed_duration_lspb() -> None:
    t = torch.tensor([0.0, 0.13, 0.61, 0.97, 1.4, 2.0], dtype=F64)
    g = torch.Generator().manual_seed(3)
    q0, q1, v0 = (torch.randn(2, generator=g, dtype=F64, requires_grad=True) for _ in range(3))
    T = torch.tensor(1.9, dtype=F64, requires_grad=True)

    def f(q0: torch.Tensor, q1: torch.Tensor, v0: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
        a = cubic(q0, q1, t, v0, duration=T)
        b = quintic(q0, q1, t, v0, None, v0, duration=T)
        c = lspb(q0, q1, t, duration=T)
        return torch.cat([x.reshape(-1) for tr in (a, b, c) for x in (tr.q, tr.qd, tr.qdd)])

    assert torch.autograd.gradcheck(f, (q0, q1, v0, T))


# -------------------------------------------------------------------------------------- LSPB


def test_lspb_matches_rtb_trapezoidal() -> None:
    t = np.linspace(0.0, 2.0, 41)
    for q0, q1, V in [(0.3, 1.7, None), (0.3, -1.7, None), (0.3, 1.7, 0.93), (1.0, -0.5, 1.2)]:
        ref = rtb.trapezoidal(q0, q1, t, V)
        tr = lspb(
            torch.tensor([q0], dtype=F64),
            torch.tensor([q1], dtype=F64),
            torch.tensor(t),
            velocity=V,
        )
        np.testing.assert_allclose(tr.q[:, 0].numpy(), ref.q, atol=1e-12)
        np.testing.assert_allclose(tr.qd[:, 0].numpy(), ref.qd, atol=1e-12)
        np.testing.assert_allclose(tr.qdd[:, 0].numpy(), ref.qdd, atol=1e-12)
    assert trapezoidal is lspb


def test_lspb_triangular_textbook_values() -> None:
    # distance 0.5 < vmax²/amax = 2: no cruise; peak sqrt(D a) = 1, time 2 sqrt(D / a) = 1
    tr = lspb(
        torch.zeros(1, dtype=F64), torch.full((1,), 0.5, dtype=F64), 1001, qdlim=2.0, qddlim=2.0
    )
    assert math.isclose(float(tr.duration), 1.0, rel_tol=1e-12)
    assert math.isclose(float(tr.qd.amax()), 1.0, rel_tol=1e-12)
    # distance 3 >= 1: trapezoid, T = D / v + v / a = 3.5 with a cruise at exactly v
    tr = lspb(
        torch.zeros(1, dtype=F64), torch.full((1,), 3.0, dtype=F64), 1001, qdlim=1.0, qddlim=2.0
    )
    assert math.isclose(float(tr.duration), 3.5, rel_tol=1e-12)
    assert (tr.qd == 1.0).sum() > 100
    # a cruise velocity above 2 D / T cannot be reached: triangular at 2 D / T
    tr = lspb(torch.zeros(1, dtype=F64), torch.ones(1, dtype=F64), 101, duration=2.0, velocity=5.0)
    assert math.isclose(float(tr.qd.amax()), 1.0, rel_tol=1e-12)
    torch.testing.assert_close(tr.q[-1], torch.ones(1, dtype=F64))


@HYP
@given(st.data())
def test_lspb_limits_never_exceeded_and_joints_arrive_together(data: st.DataObject) -> None:
    n = 4
    q0, q1 = vec(data, n, -3, 3), vec(data, n, -3, 3)
    vmax, amax = vec(data, n, 0.1, 3.0), vec(data, n, 0.1, 5.0)
    tr = lspb(q0, q1, dt=0.005, qdlim=vmax, qddlim=amax)
    assert bool((tr.qd.abs() <= vmax).all()) and bool((tr.qdd.abs() <= amax).all())
    torch.testing.assert_close(tr.q[-1], q1, rtol=0, atol=1e-12)
    # textbook minimum time of each joint; the slowest sets the duration
    D = (q1 - q0).abs().numpy()
    v, a = vmax.numpy(), amax.numpy()
    tj = np.where(v * v / a <= D, D / v + v / a, 2 * np.sqrt(D / a))
    assert math.isclose(float(tr.duration), tj.max(), rel_tol=1e-12, abs_tol=1e-12)
    torch.testing.assert_close(min_time_duration(q0, q1, vmax, amax), tr.duration)
    if float(tr.duration) < 1e-3:
        return
    # synchronised: every moving joint is still moving until the end
    moving = torch.from_numpy(D > 1e-6)
    k = int(torch.searchsorted(tr.t, tr.duration * 0.98))
    assert bool((tr.qd[k].abs() > 0)[moving].all())
    # a sample interval that straddles an acceleration switch (+a to -a at most) integrates
    # with an error up to 2 amax dt
    assert_consistent(tr, 1e-4, 2.0 * float(amax.max()) * 0.005 + 1e-9)
    # fixed duration with the same limits (anything longer than the minimum is feasible)
    fixed = lspb(q0, q1, 101, duration=float(tr.duration) * 1.3, qdlim=vmax, qddlim=amax)
    assert bool((fixed.qd.abs() <= vmax).all()) and bool(
        (fixed.qdd.abs() <= amax * (1 + 1e-12)).all()
    )


def test_lspb_unsynchronised_joints_run_their_own_profiles() -> None:
    q0, q1 = torch.zeros(2, dtype=F64), torch.tensor([1.0, 4.0], dtype=F64)
    tr = lspb(q0, q1, dt=0.001, qdlim=1.0, qddlim=1.0, sync=False)
    # joint 1: trapezoid 1 / 1 + 1 = 2 s, joint 2: 4 + 1 = 5 s
    done = tr.t[(tr.q[:, 0] - 1.0).abs() < 1e-12][0]
    assert math.isclose(float(done), 2.0, abs_tol=1e-3) and math.isclose(float(tr.duration), 5.0)


def test_lspb_fixed_duration_too_short_is_an_error_naming_the_shortest() -> None:
    with pytest.raises(dhkin.DHKinError, match=r"shortest feasible duration is 3\.5"):
        lspb(torch.zeros(1), torch.full((1,), 3.0), 11, duration=2.0, qdlim=1.0, qddlim=2.0)
    with pytest.raises(dhkin.DHKinError, match="velocity"):
        lspb(torch.zeros(1), torch.ones(1), 11, duration=1.0, velocity=0.5)


def test_rest_and_zero_moves() -> None:
    q = torch.tensor([0.3, 0.3], dtype=F64)
    for tr in (
        lspb(q, q, 5, qdlim=1.0, qddlim=1.0),
        lspb(q, q, 5, duration=1.0),
        cubic(q, q, 5, duration=1.0),
    ):
        assert torch.equal(tr.q, q.expand(5, 2)) and not tr.qd.any() and not tr.qdd.any()


def test_input_errors_name_the_argument() -> None:
    q = torch.zeros(2)
    with pytest.raises(dhkin.DHKinError, match="duration"):
        cubic(q, q, 10)
    with pytest.raises(dhkin.DHKinError, match="duration"):
        quintic(q, q, 10, duration=-1.0)
    with pytest.raises(dhkin.DHKinError, match="q1"):
        cubic(q, torch.zeros(3), 10, duration=1.0)
    with pytest.raises(dhkin.DHKinError, match="q0"):
        cubic(torch.zeros(2, dtype=torch.int64), q, 10, duration=1.0)
    with pytest.raises(dhkin.DHKinError, match="finite"):
        cubic(torch.tensor([0.0, math.nan]), q, 10, duration=1.0)
    with pytest.raises(dhkin.DHKinError, match="qddlim"):
        lspb(q, q + 1, 10, qdlim=1.0)
    with pytest.raises(dhkin.DHKinError, match="qdlim"):
        lspb(q, q + 1, 10, qdlim=-1.0, qddlim=1.0)
    with pytest.raises(dhkin.DHKinError, match="qdlim, tsegment"):
        mstraj(torch.zeros(3, 2), 0.1)
    with pytest.raises(dhkin.DHKinError, match="tsegment"):
        mstraj(torch.tensor([[0.0], [1.0]]), 0.1, 1.0, tsegment=torch.tensor([0.5]))


# ---------------------------------------------------------------------------------- mstraj


def test_mstraj_without_blends_matches_rtb() -> None:
    via = np.array([[0.0, 0.0, 0.1], [1.03, 2.07, -0.5], [2.11, 0.33, 0.4], [0.5, 0.5, 0.5]])
    qdmax = np.array([1.0, 2.0, 0.7])
    ref = rtb.mstraj(via, 0.01, 0.0, qdmax=qdmax)
    tr = mstraj(torch.tensor(via), 0.01, 0.0, qdlim=torch.tensor(qdmax))
    K = ref.q.shape[0]  # rtb's sample i lies at time (i + 1) dt
    np.testing.assert_allclose(tr.q[1 : K + 1].numpy(), ref.q, atol=1e-12)
    np.testing.assert_allclose(tr.qd[1 : K + 1].numpy(), ref.qd, atol=1e-12)
    arrive = np.cumsum([info.segtime for info in ref.info[:-1]])
    assert tr.via_times is not None
    np.testing.assert_allclose(tr.via_times[1:].numpy(), arrive, atol=1e-12)
    # every joint is at each via at the same sample
    for k, tk in enumerate(tr.via_times):
        i = int(torch.argmin((tr.t - tk).abs()))
        np.testing.assert_allclose(tr.q[i].numpy(), via[k], atol=1e-12)


@HYP
@given(st.data())
def test_mstraj_limits_never_exceeded(data: st.DataObject) -> None:
    n, m = 3, data.draw(st.integers(1, 4))
    via = torch.stack([vec(data, n, -2, 2) for _ in range(m + 1)])
    qdmax, qddmax = vec(data, n, 0.2, 2.0), vec(data, n, 0.5, 5.0)
    tacc = data.draw(st.floats(0.0, 0.5))
    tr = mstraj(via, 0.01, tacc, qdlim=qdmax, qddlim=qddmax)
    assert bool((tr.qd.abs() <= qdmax * (1 + 1e-12)).all())
    assert bool((tr.qdd.abs() <= qddmax * (1 + 1e-12)).all())
    torch.testing.assert_close(tr.q[0], via[0], rtol=0, atol=1e-12)
    torch.testing.assert_close(tr.q[-1], via[-1], rtol=0, atol=1e-9)
    assert not tr.qd[0].any() and torch.allclose(tr.qd[-1], torch.zeros(n, dtype=F64), atol=1e-9)
    assert_consistent(tr, 1e-3, 0.05)


def test_mstraj_segment_time_from_slowest_joint() -> None:
    via = torch.tensor([[0.0, 0.0], [1.0, 3.0], [3.0, 3.0]], dtype=F64)
    tr = mstraj(via, 0.01, 0.2, qdlim=torch.tensor([1.0, 2.0], dtype=F64), round_to_dt=False)
    # segment 1: joint 2 is slowest (3 / 2 = 1.5 s); segment 2: joint 1 (2 / 1 = 2 s)
    vt = tr.via_times
    assert vt is not None
    assert math.isclose(float(vt[1] - 0.1), 1.5, abs_tol=1e-12)
    assert math.isclose(float(vt[2] - vt[1] - 0.1), 2.0, abs_tol=1e-12)
    mid1 = int(torch.searchsorted(tr.t, torch.tensor(0.8, dtype=F64)))
    torch.testing.assert_close(tr.qd[mid1], torch.tensor([1 / 1.5, 2.0], dtype=F64))


# ------------------------------------------------------------------------- min-time scaling


@HYP
@given(st.data())
def test_min_time_path_respects_joint_limits(data: st.DataObject) -> None:
    n, S = 3, data.draw(st.integers(2, 12))
    pts = torch.cumsum(torch.stack([vec(data, n, -0.5, 0.5) for _ in range(S)]), dim=0)
    pts = pts + 1e-3 * torch.arange(S, dtype=F64).unsqueeze(-1)  # distinct samples
    vmax, amax = vec(data, n, 0.2, 2.0), vec(data, n, 0.5, 5.0)
    tr = min_time_path(pts, vmax, amax, dt=0.01)
    assert bool((tr.qd.abs() <= vmax * (1 + 1e-9)).all())
    assert bool((tr.qdd.abs() <= amax * (1 + 1e-9)).all())
    torch.testing.assert_close(tr.q[0], pts[0], rtol=0, atol=1e-12)
    torch.testing.assert_close(tr.q[-1], pts[-1], rtol=0, atol=1e-9)
    assert_consistent(tr, 2e-3, 0.05)


def test_min_time_path_of_a_straight_line_is_the_coordinated_trapezoid() -> None:
    q0, q1 = torch.tensor([0.0, 0.0], dtype=F64), torch.tensor([2.0, 1.0], dtype=F64)
    vmax, amax = torch.tensor([1.0, 1.0], dtype=F64), torch.tensor([1.0, 4.0], dtype=F64)
    tr = min_time_path(
        torch.stack((q0, q1)), vmax, amax, s=torch.tensor([0.0, 1.0], dtype=F64), dt=0.001
    )
    # u in [0, 1]: speed min(1/2, 1/1) = 0.5, accel min(1/2, 4/1) = 0.5 -> T = 1/0.5 + 0.5/0.5 = 3
    assert math.isclose(float(tr.duration), 3.0, rel_tol=1e-12)
    ratio = tr.q[:, 1] / torch.where(tr.q[:, 0] > 0, tr.q[:, 0], torch.ones_like(tr.q[:, 0]))
    assert torch.allclose(ratio[1:], torch.full_like(ratio[1:], 0.5))  # stays on the line


def test_min_time_samples_at_given_times() -> None:
    q0, q1 = torch.zeros(2, dtype=F64), torch.tensor([1.0, -2.0], dtype=F64)
    full = min_time(q0, q1, 1.0, 2.0, dt=0.01)
    t = torch.linspace(0.0, 4.0, 9, dtype=F64)
    some = min_time(q0, q1, 1.0, 2.0, t)
    torch.testing.assert_close(some.duration, full.duration)
    torch.testing.assert_close(some.q[-1], q1)  # holds after the end (2.5 s)
    torch.testing.assert_close(some.q[2], full.q[100])  # t = 1 s


def test_trajectory_indexing_selects_a_problem() -> None:
    q0 = torch.zeros(3, 2, dtype=F64)
    q1 = torch.arange(6, dtype=F64).reshape(3, 2)
    tr = lspb(q0, q1, 7, qdlim=1.0, qddlim=1.0)
    one = tr[1]
    assert one.q.shape == (7, 2) and one.duration.shape == () and len(one) == 7
    torch.testing.assert_close(one.q, tr.q[1])


# -------------------------------------------------------------------------------------- plot


def test_plot_joint_trajectory_writes_a_png(tmp_path: Path) -> None:
    from PIL import Image

    from dhkin.plot.trajectory import plot_joint_trajectory

    tr = lspb(torch.zeros(3), torch.tensor([1.0, -1.0, 0.5]), 50, qdlim=1.0, qddlim=2.0)
    out = plot_joint_trajectory(tr, tmp_path / "traj.png", title="lspb")
    assert out.exists()
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(out) as im:
        im.verify()
    with pytest.raises(dhkin.DHKinError, match="unbatched"):
        plot_joint_trajectory(
            lspb(torch.zeros(2, 3), torch.ones(2, 3), 5, duration=1.0), tmp_path / "x.png"
        )


# ----------------------------------------------------------------- deprecated limit keywords


def _close(a: Trajectory, b: Trajectory) -> None:
    for x, y in ((a.t, b.t), (a.q, b.q), (a.qd, b.qd), (a.qdd, b.qdd), (a.duration, b.duration)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)


def _warns(call: Any, names: dict[str, str]) -> Any:
    """Run ``call``; each old name gives a DeprecationWarning naming its replacement."""
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        out = call()
    msgs = [str(w.message) for w in rec if issubclass(w.category, DeprecationWarning)]
    for old, new in names.items():
        assert any(f"{old}= is deprecated" in m and f"use {new}=" in m for m in msgs), msgs
    return out


def test_deprecated_limit_keywords_warn_and_give_equal_results() -> None:
    q0 = torch.zeros(2, dtype=F64)
    q1 = torch.tensor([1.0, -2.0], dtype=F64)
    lim = torch.tensor([1.0, 0.7], dtype=F64)
    via = torch.tensor([[0.0, 0.0], [1.0, 2.0], [2.0, 0.5]], dtype=F64)
    path = torch.stack((torch.linspace(0, 1, 5, dtype=F64), torch.linspace(0, 2, 5, dtype=F64)), -1)
    pairs = [
        (
            lambda: lspb(q0, q1, dt=0.01, qdlim=lim, qddlim=2.0),
            lambda: lspb(q0, q1, dt=0.01, vmax=lim, amax=2.0),
            {"vmax": "qdlim", "amax": "qddlim"},
        ),
        (
            lambda: lspb(q0, q1, 51, duration=4.0, qdlim=lim, qddlim=2.0),
            lambda: lspb(q0, q1, 51, duration=4.0, vmax=lim, amax=2.0),
            {"vmax": "qdlim", "amax": "qddlim"},
        ),
        (
            lambda: mstraj(via, 0.01, 0.2, qdlim=lim, qddlim=3.0),
            lambda: mstraj(via, 0.01, 0.2, qdmax=lim, qddmax=3.0),
            {"qdmax": "qdlim", "qddmax": "qddlim"},
        ),
        (
            lambda: min_time(q0, q1, qdlim=lim, qddlim=2.0, t=20),
            lambda: min_time(q0, q1, vmax=lim, amax=2.0, t=20),
            {"vmax": "qdlim", "amax": "qddlim"},
        ),
        (
            lambda: min_time_path(path, qdlim=lim, qddlim=2.0, dt=0.05),
            lambda: min_time_path(path, vmax=lim, amax=2.0, dt=0.05),
            {"vmax": "qdlim", "amax": "qddlim"},
        ),
    ]
    for new, old, names in pairs:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # the new names do not warn
            ref = new()
        _close(ref, _warns(old, names))
    d = _warns(lambda: min_time_duration(q0, q1, vmax=lim, amax=2.0), {"vmax": "qdlim"})
    torch.testing.assert_close(d, min_time_duration(q0, q1, qdlim=lim, qddlim=2.0))
    torch.testing.assert_close(d, min_time_duration(q0, q1, lim, 2.0))  # positional as before


def test_old_and_new_limit_keywords_together_are_an_error() -> None:
    q0, q1 = torch.zeros(2), torch.ones(2)
    with pytest.raises(dhkin.DHKinError, match=r"give only qdlim= \(vmax= is its deprecated"):
        lspb(q0, q1, dt=0.01, qdlim=1.0, vmax=1.0, qddlim=1.0)
    with pytest.raises(dhkin.DHKinError, match=r"give only qddlim= \(amax= is its deprecated"):
        min_time(q0, q1, 1.0, 1.0, amax=1.0)
    with pytest.raises(dhkin.DHKinError, match=r"give only qddlim= \(qddmax= is its deprecated"):
        mstraj(torch.zeros(3, 2), 0.1, qdlim=1.0, qddlim=1.0, qddmax=1.0)
    with pytest.raises(dhkin.DHKinError, match="qdlim, qddlim"):
        min_time_path(torch.zeros(3, 2), qdlim=1.0)
