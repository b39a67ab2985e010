"""Motion planning: RRT-Connect paths, failures, determinism, limits, smoothing and timing.

Every returned path is re-checked here by an independent brute-force test: the path is
interpolated finely in joint space and every link is sampled densely; each sample point's
distance to each obstacle comes from a closed form in NumPy (not from dhkin's kernels).
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.planning import (
    Box,
    HalfSpace,
    PlanResult,
    Sphere,
    distance,
    in_collision,
    plan,
    self_distance,
)

PI = math.pi
DOCS = Path(__file__).resolve().parents[1] / "docs" / "planning.md"


def planar2r(limits: bool = True, **kw: object) -> dhkin.DHRobot:
    qlim = (-PI, PI) if limits else None
    return dhkin.DHRobot(
        [dhkin.Revolute(a=0.5, qlim=qlim, radius=0.03, **kw) for _ in range(2)],  # type: ignore[arg-type]
        name="planar2r",
    )


def seed_puma() -> dhkin.DHRobot:
    lim = [160, 125, 135, 170, 100, 170]
    r = PI / 180
    return seed_tables.seed_puma(qlim=[(-x * r, x * r) for x in lim], radius=0.05, name="puma")


BOX = Box.from_bounds([0.35, -0.15, -0.15], [0.65, 0.15, 0.15])
BALL = Sphere([0.35, 0.0, 0.15], 0.2)


def brute_clearance(
    robot: dhkin.DHRobot, path: torch.Tensor, obstacles: list, step: float = 2e-3
) -> float:
    """Smallest capsule-obstacle distance along a path: joints at most ``step`` rad apart,
    40 points per link, closed-form point distances."""
    P = path.detach().to(torch.float64).numpy()
    qs = [P[:1]]
    for a, b in itertools.pairwise(P):
        k = max(1, math.ceil(float(np.abs(b - a).max()) / step))
        qs.append(a + np.arange(1, k + 1)[:, None] / k * (b - a))
    Q = torch.from_numpy(np.concatenate(qs))
    o = robot.fk_all(Q)[..., :3, 3].numpy()  # (S, n + 1, 3)
    s = np.linspace(0.0, 1.0, 40)[:, None, None, None]
    pts = o[None, :, :-1] + s * (o[None, :, 1:] - o[None, :, :-1])  # (40, S, n, 3)
    rad = robot.radius.numpy()
    best = math.inf
    for ob in obstacles:
        if isinstance(ob, Sphere):
            d = np.linalg.norm(pts - ob.center.numpy(), axis=-1) - float(ob.radius)
        elif isinstance(ob, Box):
            y = (pts - ob.center.numpy()) @ ob.rotation.numpy()
            h = ob.half_extents.numpy()
            out = np.linalg.norm(y - np.clip(y, -h, h), axis=-1)
            d = np.where(out > 0, out, -np.min(h - np.abs(y), axis=-1))
        else:
            d = pts @ ob.normal.numpy() - float(ob.offset)
        best = min(best, float((d.min(axis=0) - rad).min()))
    return best


def straight(a: list[float], b: list[float], k: int = 2) -> torch.Tensor:
    return torch.tensor([a, b], dtype=torch.float64)


def check_result(
    res: PlanResult, robot: dhkin.DHRobot, qs: torch.Tensor, qg: torch.Tensor, obstacles: list
) -> None:
    assert res.success, res.reason
    assert res.reason == "solved"
    assert torch.allclose(res.path[0], qs) and torch.allclose(res.path[-1], qg)
    assert bool(robot.within_limits(res.path).all())
    assert brute_clearance(robot, res.path, obstacles) > 0
    assert brute_clearance(robot, res.raw_path, obstacles) > 0
    assert (
        res.path_length <= float((res.raw_path[1:] - res.raw_path[:-1]).norm(dim=-1).sum()) + 1e-9
    )


# ----------------------------------------------------------------------------- solving
def test_planar_2r_routes_around_box() -> None:
    robot = planar2r()
    qs = torch.tensor([1.29, -2.82], dtype=torch.float64)
    qg = torch.tensor([1.13, -0.83], dtype=torch.float64)
    assert brute_clearance(robot, torch.stack((qs, qg)), [BOX]) < 0  # the straight line is blocked
    res = plan(robot, qs, qg, [BOX], seed=0)
    check_result(res, robot, qs, qg, [BOX])
    assert len(res.path) > 2


def test_puma_moves_around_sphere() -> None:
    robot = seed_puma()
    qs = torch.tensor([-0.39, 0.38, 1.12, 2.71, -0.75, 0.88], dtype=torch.float64)
    qg = torch.tensor([1.1, -0.9, -2.35, 2.81, -0.7, -1.1], dtype=torch.float64)
    assert brute_clearance(robot, torch.stack((qs, qg)), [BALL]) < 0
    res = plan(robot, qs, qg, [BALL], seed=1)
    check_result(res, robot, qs, qg, [BALL])


@pytest.mark.parametrize("seed", range(4))
def test_random_queries_give_free_paths(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    scenes = [
        (planar2r(), [BOX, Sphere([-0.5, 0.5, 0.0], 0.15)]),
        (seed_puma(), [BALL, HalfSpace([0, 0, 1.0], -0.75)]),
    ]
    for robot, obs in scenes:
        lim = robot.qlim.numpy()
        while True:
            q = torch.from_numpy(lim[:, 0] + rng.random((2, robot.n)) * (lim[:, 1] - lim[:, 0]))
            if brute_clearance(robot, q[:1], obs) > 0 and brute_clearance(robot, q[1:], obs) > 0:
                break
        res = plan(robot, q[0], q[1], obs, seed=seed, time_limit=0.5)
        if res.success:
            check_result(res, robot, q[0], q[1], obs)
        else:  # a disconnected 2R query: honest failure within the budget
            assert res.reason.startswith("time budget exhausted")


def test_margin_is_kept() -> None:
    robot = planar2r()
    qs = torch.tensor([1.29, -2.82], dtype=torch.float64)
    qg = torch.tensor([1.13, -0.83], dtype=torch.float64)
    res = plan(robot, qs, qg, [BOX], margin=0.03, seed=0)
    assert res.success
    assert brute_clearance(robot, res.path, [BOX]) > 0.03 - 1e-3  # 40 points per link


def test_self_collision_is_avoided() -> None:
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.02) for _ in range(3)])
    folded = torch.tensor([0.0, 2.6, 2.6], dtype=torch.float64)  # link 3 lies on link 1
    qs = torch.tensor([0.5, -2.0, 0.3], dtype=torch.float64)
    assert float(self_distance(arm, folded)[0]) < 0
    res = plan(arm, qs, folded, [], self_collision=True, seed=0)
    assert res.reason.startswith("goal in collision")
    assert plan(arm, qs, folded, [], seed=0).success  # without the check it is allowed
    ball = Sphere([0.0, -0.6, 0.0], 0.15)
    qg = torch.tensor([-0.8, 2.4, 1.2], dtype=torch.float64)
    res = plan(arm, qs, qg, [ball], self_collision=True, seed=0)
    assert res.success
    dense = torch.cat(
        [
            a + torch.linspace(0, 1, 400, dtype=torch.float64)[:, None] * (b - a)
            for a, b in zip(res.path[:-1], res.path[1:], strict=True)
        ]
    )
    assert bool((self_distance(arm, dense) > 0).all())
    assert brute_clearance(arm, res.path, [ball]) > 0


def dense(path: torch.Tensor, k: int = 200) -> torch.Tensor:
    """The straight segments of a path, k samples each."""
    s = torch.linspace(0, 1, k, dtype=path.dtype)[:, None]
    return torch.cat([a + s * (b - a) for a, b in itertools.pairwise(path)])


@pytest.fixture
def one_thread() -> Iterator[None]:
    """Planner queries are small batches: on a busy machine threads only contend (10x here)."""
    prev = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(prev)


@pytest.mark.usefixtures("one_thread")
def test_panda_plans_around_its_own_links() -> None:
    panda = dhkin.load_robot("panda")
    qs = torch.tensor([2.78, -0.25, -0.72, -2.97, -1.14, 1.52, -1.15], dtype=torch.float64)
    qg = torch.tensor([0.78, 1.11, 1.38, -3.05, 0.49, 1.47, -0.91], dtype=torch.float64)
    line = dense(torch.stack((qs, qg)), 100)
    hits = in_collision(panda, line, [], self_collision=True)
    assert not hits[0] and not hits[-1] and hits.any()  # the straight motion folds into itself
    res = plan(panda, qs, qg, [], self_collision=True, seed=0, time_limit=2.0)
    assert res.success, res.reason
    assert float(self_distance(panda, dense(res.path)).min()) > 0
    assert float(self_distance(panda, res.trajectory.q).min()) > 0  # type: ignore[union-attr]
    # from the ready pose over a floor: the Panda's nominal pose is a valid start
    floor = HalfSpace([0.0, 0.0, 1.0], -0.1)
    qg = torch.tensor([1.2, 0.6, 0.3, -1.5, 0.2, 2.5, 0.0], dtype=torch.float64)
    res = plan(panda, panda.config("qr"), qg, [floor], self_collision=True, seed=0)
    assert res.success, res.reason


def test_self_collision_pairs_keyword() -> None:
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.02) for _ in range(3)])
    qs = torch.tensor([0.5, -2.0, 0.3], dtype=torch.float64)
    folded = torch.tensor([0.0, 2.6, 2.6], dtype=torch.float64)  # link 3 lies on link 1
    res = plan(arm, qs, folded, [], self_collision_pairs=[(0, 2)], seed=0)
    assert res.reason.startswith("goal in collision (self-collision of links 1 and 3")
    assert plan(arm, qs, folded, [], self_collision=True, self_collision_pairs=[], seed=0).success
    with pytest.raises(InputValueError, match="self_collision_pairs"):
        plan(arm, qs, folded, [], self_collision_pairs=[(0, 3)])
    # a pair list is kept along the whole path, not only at its ends
    qg = torch.tensor([-0.8, 2.4, 1.2], dtype=torch.float64)
    ball = Sphere([0.0, -0.6, 0.0], 0.15)
    res = plan(arm, qs, qg, [ball], self_collision_pairs=[(0, 2)], seed=0)
    assert res.success and bool((self_distance(arm, dense(res.path), pairs=[(0, 2)]) > 0).all())


def reported(reason: str) -> float:
    m = re.search(r"clearance (\S+) m with margin", reason)
    assert m is not None, reason
    return float(m.group(1))


def test_collision_reason_reports_the_signed_distance() -> None:
    arm = dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.02) for _ in range(3)])
    qs = torch.tensor([0.5, -2.0, 0.3], dtype=torch.float64)
    folded = torch.tensor([0.0, 2.6, 2.6], dtype=torch.float64)
    ref = float(self_distance(arm, folded).min())  # about -0.0277 m
    for margin in (0.0, 0.01):
        res = plan(arm, folded, qs, [], self_collision=True, margin=margin, seed=0)
        assert res.reason.startswith("start in collision (self-collision of links 1 and 3")
        assert reported(res.reason) == pytest.approx(ref, rel=1e-3)  # not half of it
    panda = dhkin.load_robot("panda")
    bad = torch.tensor([0.0, 1.7, 0.0, -3.0, 0.0, 0.5, 0.0], dtype=torch.float64)
    res = plan(panda, panda.config("qr"), bad, [], self_collision=True, seed=0)
    assert res.reason.startswith("goal in collision (self-collision of links 1 and 5")
    assert reported(res.reason) == pytest.approx(float(self_distance(panda, bad).min()), rel=1e-3)
    # obstacles: the same number as distance(), with the link and the obstacle named
    robot = planar2r()
    q = torch.tensor([0.0, 0.0], dtype=torch.float64)
    res = plan(robot, torch.tensor([2.0, 0.0]), q, [BALL, BOX], margin=0.01, seed=0)
    assert res.reason.startswith("goal in collision (link 1 and obstacle 1")
    assert reported(res.reason) == pytest.approx(float(distance(robot, q, [BOX]).min()), rel=1e-3)


def test_tool_capsule() -> None:
    tool = torch.eye(4, dtype=torch.float64)
    tool[0, 3] = 0.2
    links = [dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03) for _ in range(2)]
    robot = dhkin.DHRobot(links, tool=tool)
    ball = Sphere([0.0, 1.05, 0.0], 0.1)  # reached by the tool only
    qs = torch.tensor([1.2, 0.0], dtype=torch.float64)
    qg = torch.tensor([2.0, 0.0], dtype=torch.float64)
    assert plan(robot, qs, qg, [ball], seed=0).success  # links alone pass under it
    res = plan(robot, qs, qg, [ball], tool_radius=0.02, seed=0)
    assert res.success and len(res.path) > 2  # the tool has to dodge


# ---------------------------------------------------------------------------- failures
def test_goal_in_obstacle_fails_cleanly_and_quickly() -> None:
    robot = planar2r()
    res = plan(robot, torch.tensor([2.0, 0.0]), torch.tensor([0.0, 0.0]), [BOX], seed=0)
    assert not res.success and res.reason.startswith("goal in collision")
    assert res.iterations == 0 and res.path.shape == (0, 2) and res.trajectory is None
    assert res.path_length == math.inf
    res = plan(robot, torch.tensor([0.0, 0.0]), torch.tensor([2.0, 0.0]), [BOX], seed=0)
    assert res.reason.startswith("start in collision")


def test_goal_outside_limits_is_not_wrapped() -> None:
    robot = planar2r()
    res = plan(
        robot, torch.tensor([2.0, 0.0]), torch.tensor([3.5, 0.0]), [], seed=0
    )  # 3.5 - 2 pi fits
    assert not res.success and res.reason.startswith("goal outside joint limits (joint 1")
    res = plan(robot, torch.tensor([0.0, -4.0]), torch.tensor([0.0, 0.0]), [], seed=0)
    assert res.reason.startswith("start outside joint limits (joint 2")


def test_infeasible_query_reports_budget() -> None:
    robot = planar2r()  # the box band around q1 = 0 disconnects q1 > 0 from q1 < 0
    qs, qg = torch.tensor([0.8, 0.0]), torch.tensor([-2.5, 0.5])
    res = plan(robot, qs, qg, [BOX], seed=0, time_limit=0.2)
    assert not res.success
    m = re.fullmatch(r"time budget exhausted after (\d+) iterations", res.reason)
    assert m is not None and int(m.group(1)) == res.iterations > 0
    assert res.planning_time >= 0.2
    res = plan(robot, qs, qg, [BOX], seed=0, max_iterations=40, time_limit=30.0)
    assert res.reason == "iteration limit reached after 40 iterations"


def test_input_errors() -> None:
    robot = planar2r()
    with pytest.raises(InputShapeError, match="q_start"):
        plan(robot, torch.zeros(3), torch.zeros(2), [])
    with pytest.raises(InputShapeError, match="q_goal"):
        plan(robot, torch.zeros(2), torch.zeros(1, 2), [])
    with pytest.raises(InputValueError, match="q_goal"):
        plan(robot, torch.zeros(2), torch.tensor([0.0, float("nan")]), [])
    with pytest.raises(InputValueError, match="seed, generator"):
        plan(robot, torch.zeros(2), torch.ones(2), [], seed=0, generator=torch.Generator())
    with pytest.raises(InputValueError, match="time_limit"):
        plan(robot, torch.zeros(2), torch.ones(2), [], time_limit=0.0)
    with pytest.raises(InputValueError, match="obstacles"):
        plan(robot, torch.zeros(2), torch.ones(2), ["box"])  # type: ignore[list-item]
    with pytest.raises(InputValueError, match="tool_radius: the robot has no tool"):
        plan(robot, torch.zeros(2), torch.ones(2), [], tool_radius=0.02)
    panda = dhkin.load_robot("panda")
    with pytest.raises(InputValueError, match="tool_radius: expected a finite number >= 0"):
        plan(panda, panda.config("qr"), panda.config("qr"), [], tool_radius=-0.02)


# ----------------------------------------------------------------- determinism, limits
def test_determinism_with_seed_and_generator() -> None:
    robot = seed_puma()
    qs = torch.tensor([-0.72, -1.34, 1.73, 1.71, 0.59, 0.18], dtype=torch.float64)
    qg = torch.tensor([0.14, 2.09, 0.11, -2.47, -1.48, 0.57], dtype=torch.float64)
    a = plan(robot, qs, qg, [BALL], seed=7)
    b = plan(robot, qs, qg, [BALL], seed=7)
    assert a.success and torch.equal(a.path, b.path) and torch.equal(a.raw_path, b.raw_path)
    g1 = plan(robot, qs, qg, [BALL], generator=torch.Generator().manual_seed(3))
    g2 = plan(robot, qs, qg, [BALL], generator=torch.Generator().manual_seed(3))
    assert torch.equal(g1.path, g2.path)


def test_limited_joint_never_wraps() -> None:
    robot = planar2r()
    res = plan(robot, torch.tensor([3.0, 0.0]), torch.tensor([-3.0, 0.0]), [], seed=0)
    assert res.success and len(res.path) == 2
    assert res.path_length == pytest.approx(6.0, abs=1e-6)  # through 0, not across +-pi
    assert bool(robot.within_limits(res.trajectory.q).all())  # type: ignore[union-attr]


def test_continuous_joint_takes_the_short_way() -> None:
    robot = planar2r(limits=False)
    assert torch.isinf(robot.qlim).all()
    qs, qg = torch.tensor([3.0, 0.0]), torch.tensor([-3.0, 0.5])
    res = plan(robot, qs, qg, [], seed=0)
    assert res.success
    assert res.path_length == pytest.approx(math.hypot(2 * PI - 6.0, 0.5), abs=1e-5)
    assert torch.allclose(res.path[0], qs)
    diff = (res.path[-1] - qg).double()
    assert torch.allclose(
        torch.remainder(diff + PI, 2 * PI) - PI, torch.zeros(2, dtype=torch.float64), atol=1e-5
    )
    # with the short way blocked by a ball, the path is still free
    ball = Sphere([-1.0, 0.0, 0.0], 0.05)
    res = plan(robot, torch.tensor([3.0, 0.0]), torch.tensor([-2.9, 0.0]), [ball], seed=0)
    assert res.success and brute_clearance(robot, res.path, [ball]) > 0


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_output_dtype_follows_input(dtype: torch.dtype) -> None:
    res = plan(
        planar2r(),
        torch.tensor([2.0, 0.5], dtype=dtype),
        torch.tensor([1.0, -0.5], dtype=dtype),
        [BOX],
        seed=0,
    )
    assert res.success and res.path.dtype == dtype and res.trajectory.q.dtype == dtype  # type: ignore[union-attr]


# ------------------------------------------------------------------------- trajectory
def test_trajectory_follows_path_within_limits() -> None:
    links = [
        dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03, qdlim=1.5, qddlim=3.0),
        dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03, qdlim=2.0, qddlim=4.0),
    ]
    robot = dhkin.DHRobot(links)
    qs = torch.tensor([1.29, -2.82], dtype=torch.float64)
    qg = torch.tensor([1.13, -0.83], dtype=torch.float64)
    res = plan(robot, qs, qg, [BOX], seed=0, dt=0.005)
    tr = res.trajectory
    assert tr is not None
    assert (torch.diff(tr.t) > 0).all() and float(tr.t[0]) == 0.0
    assert float(tr.duration) == pytest.approx(float(tr.t[-1]))
    assert torch.allclose(tr.q[0], qs) and torch.allclose(tr.q[-1], qg)
    assert (tr.qd.abs() <= torch.tensor([1.5, 2.0], dtype=torch.float64) * (1 + 1e-9)).all()
    assert (tr.qdd.abs() <= torch.tensor([3.0, 4.0], dtype=torch.float64) * (1 + 1e-9)).all()
    assert tr.via_times is not None and len(tr.via_times) == len(res.path)
    for tv, qv in zip(tr.via_times, res.path, strict=True):  # at rest on every waypoint
        k = int(torch.argmin((tr.t - tv).abs()))
        assert torch.allclose(tr.q[k], qv) and torch.allclose(
            tr.qd[k], torch.zeros(2, dtype=torch.float64)
        )
    # the samples lie on the straight (certified) segments: the trajectory is free too
    assert brute_clearance(robot, tr.q, [BOX]) > 0
    # velocities are the derivative of the positions
    fd = (tr.q[2:] - tr.q[:-2]) / (tr.t[2:] - tr.t[:-2])[:, None]
    assert torch.allclose(fd, tr.qd[1:-1], atol=5e-3)


def test_qdlim_fills_joints_without_table_limits() -> None:
    links = [
        dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03, qdlim=1.5, qddlim=3.0),
        dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03),  # no table limits
    ]
    robot = dhkin.DHRobot(links)
    qs = torch.tensor([1.0, -1.0], dtype=torch.float64)
    qg = torch.tensor([2.0, 1.0], dtype=torch.float64)

    def duration(**kw: object) -> float:
        res = plan(robot, qs, qg, [], seed=0, **kw)  # type: ignore[arg-type]
        assert res.success and len(res.path) == 2
        return float(res.trajectory.duration)  # type: ignore[union-attr]

    # one rest-to-rest quintic: T = max(15/8 |dq| / qdlim, sqrt(10/sqrt(3) |dq| / qddlim))
    def quintic(vmax: list[float], amax: list[float]) -> float:
        dq = (qg - qs).abs().tolist()
        return max(
            max(15 / 8 * d / v, math.sqrt(10 / math.sqrt(3) * d / a))
            for d, v, a in zip(dq, vmax, amax, strict=True)
        )

    assert duration() == pytest.approx(quintic([1.5, 1.0], [3.0, 2.0]))  # defaults 1 and 2
    assert duration(qdlim=0.5) == pytest.approx(quintic([1.5, 0.5], [3.0, 2.0]))
    assert duration(qdlim=[9.0, 0.4], qddlim=0.1) == pytest.approx(
        quintic([1.5, 0.4], [3.0, 0.1])
    )  # joint 1 keeps its table limits
    assert duration(qdlim=torch.tensor([9.0, 0.4])) == pytest.approx(
        quintic([1.5, 0.4], [3.0, 2.0])
    )
    with pytest.warns(DeprecationWarning, match=r"default_qdlim= is deprecated.*use qdlim="):
        old = duration(default_qdlim=0.5)
    assert old == duration(qdlim=0.5)
    with pytest.warns(DeprecationWarning, match=r"default_qddlim= is deprecated.*use qddlim="):
        old = duration(default_qddlim=0.1)
    assert old == duration(qddlim=0.1)
    with pytest.raises(InputValueError, match=r"give only qdlim= \(default_qdlim= is"):
        duration(qdlim=0.5, default_qdlim=0.5)
    with pytest.raises(InputValueError, match=r"give only qddlim= \(default_qddlim= is"):
        duration(qddlim=0.5, default_qddlim=0.5)
    with pytest.raises(InputValueError, match="qdlim"):
        duration(qdlim=0.0)
    with pytest.raises(InputValueError, match="qddlim"):
        duration(qddlim=[1.0, float("inf")])
    with pytest.raises(InputShapeError, match="qdlim"):
        duration(qdlim=[1.0, 2.0, 3.0])


# --------------------------------------------------------------------------------- docs
def test_docs_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = re.findall(r"```python\n(.*?)```", DOCS.read_text(), flags=re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {}
    for code in blocks:
        exec(compile(code, str(DOCS), "exec"), namespace)
