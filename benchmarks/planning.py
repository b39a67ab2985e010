"""Planning speed and success of ``dhkin.planning.plan`` against OMPL's RRTConnect, one process.

Peer (DESIGN.md §5): OMPL (PyPI ``ompl``) RRTConnect in a ``RealVectorStateSpace`` with the same
joint bounds, a Python state-validity callback on the same scene and the same capsule model,
and ``simplifySolution()``. Two validity callbacks are available (``--peer``):

- ``numpy``: a NumPy port of the capsule model for one configuration (D-H product, exact
  segment-sphere and segment-box distances) -- the fastest Python callback we could write;
- ``dhkin``: ``dhkin.planning.CollisionModel.clearance`` on one configuration.

Scenes: a planar 2R (links 0.5 m, radius 3 cm, limits +-pi) with the box
[0.35, 0.65] x [-0.15, 0.15] (x [-0.15, 0.15] in z) in front of it, and the seed PUMA (radius
5 cm) with a ball of radius 0.2 m at (0.35, 0, 0.15). 100 seeded random queries per scene (start
and goal collision free), a 1 s budget for each planner. The box disconnects the 2R's joint
space (limited joints do not wrap), so many 2R queries are infeasible and both planners spend
their whole budget on them; nothing here special-cases a scene.

Times are those of the whole call: for dhkin ``plan`` (validation, search, shortcut smoothing,
time parameterisation), for OMPL ``solve`` plus ``simplifySolution`` (its ``SimpleSetup`` is built
outside the timer). Wall-clock and process CPU time are both reported: the CPU time does not
depend on other load on the machine. Queries are interleaved (dhkin, then OMPL, per query); a
solved query is run a second time by each planner and the faster run counts, so that neither is
timed right after the other has flushed the caches. Every solved path is re-checked densely (no
capsule point moves more than 2 mm between checked configurations).

Run: ``.venv/bin/python benchmarks/planning.py`` (``--queries 20`` for a quick look,
``--peer both`` to time both callbacks). Needs the ``bench`` extra (ompl).
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch

import dhkin
from dhkin.planning import Box, CollisionModel, Sphere, plan

warnings.filterwarnings("ignore")
D2R = math.pi / 180.0


# ------------------------------------------------------------------------------------ scenes
@dataclass
class Scene:
    name: str
    robot: dhkin.DHRobot
    obstacles: list


def planar2r() -> Scene:
    arm = dhkin.DHRobot(
        [dhkin.Revolute(a=0.5, qlim=(-math.pi, math.pi), radius=0.03) for _ in range(2)],
        name="planar2r",
    )
    box = Box.from_bounds([0.35, -0.15, -0.15], [0.65, 0.15, 0.15])
    return Scene("2R + box", arm, [box])


def puma() -> Scene:
    alpha = [-90, 0, 90, -90, 90, 0]
    a = [0.0, 0.4318, 0.0, 0.0, 0.0, 0.0]
    d = [0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625]
    lim = [160, 125, 135, 170, 100, 170]  # illustrative symmetric limits (deg)
    links = [
        dhkin.Revolute(
            d=d[i], a=a[i], alpha=alpha[i] * D2R, qlim=(-lim[i] * D2R, lim[i] * D2R), radius=0.05
        )
        for i in range(6)
    ]
    return Scene(
        "PUMA + sphere", dhkin.DHRobot(links, name="puma"), [Sphere([0.35, 0.0, 0.15], 0.2)]
    )


# ----------------------------------------------------------------- NumPy port of the checker
class NumpyChecker:
    """The capsule model of ``dhkin.planning`` for one configuration, in NumPy (standard D-H)."""

    def __init__(self, scene: Scene) -> None:
        r = scene.robot
        self.d, self.a, self.alpha = (x.numpy() for x in (r.d, r.a, r.alpha))
        self.ca, self.sa = np.cos(self.alpha), np.sin(self.alpha)
        self.theta = (r.theta + r.offset).numpy()
        self.rad = r.radius.numpy()
        self.obstacles = scene.obstacles

    def origins(self, q: np.ndarray) -> np.ndarray:
        n = len(q)
        out = np.zeros((n + 1, 3))
        R = np.eye(3)
        p = np.zeros(3)
        th = q + self.theta
        ct, st = np.cos(th), np.sin(th)
        for i in range(n):
            ca, sa = self.ca[i], self.sa[i]
            A = np.array(
                [[ct[i], -st[i] * ca, st[i] * sa], [st[i], ct[i] * ca, -ct[i] * sa], [0.0, sa, ca]]
            )
            p = p + R @ np.array([self.a[i] * ct[i], self.a[i] * st[i], self.d[i]])
            R = R @ A
            out[i + 1] = p
        return out

    def clearance(self, q: np.ndarray) -> float:
        o = self.origins(q)
        p0, p1 = o[:-1], o[1:]
        best = math.inf
        for ob in self.obstacles:
            if isinstance(ob, Sphere):
                c, rad = ob.center.numpy(), float(ob.radius)
                u = p1 - p0
                uu = (u * u).sum(1)
                t = np.clip(
                    np.where(uu > 0, ((c - p0) * u).sum(1) / np.where(uu > 0, uu, 1), 0), 0, 1
                )
                dist = np.linalg.norm(p0 + t[:, None] * u - c, axis=1) - rad
            else:  # box: exact minimum over the 7 pieces cut by the face planes
                R = ob.rotation.numpy()
                h = ob.half_extents.numpy()
                a = (p0 - ob.center.numpy()) @ R
                u = (p1 - p0) @ R
                with np.errstate(divide="ignore", invalid="ignore"):
                    cuts = np.concatenate(((h - a) / u, (-h - a) / u), axis=1)
                cuts = np.clip(np.nan_to_num(cuts, nan=0, posinf=0, neginf=0), 0, 1)
                T = np.sort(
                    np.concatenate((np.zeros((len(a), 1)), np.ones((len(a), 1)), cuts), 1), 1
                )
                lo, hi = T[:, :-1], T[:, 1:]
                mid = 0.5 * (lo + hi)
                y = a[:, None] + mid[..., None] * u[:, None]
                s = np.where(np.abs(y) > h, np.sign(y), 0.0)
                num = (s * (s * a[:, None] - h) * u[:, None]).sum(-1)
                den = (s * s * u[:, None] ** 2).sum(-1)
                t = np.clip(np.where(den > 0, -num / np.where(den > 0, den, 1), mid), lo, hi)
                y = a[:, None] + t[..., None] * u[:, None]
                qq = np.abs(y) - h
                f = np.linalg.norm(np.maximum(qq, 0), axis=-1) + np.minimum(qq.max(-1), 0)
                dist = f.min(1)
            best = min(best, float((dist - self.rad).min()))
        return best


# ---------------------------------------------------------------------------------- queries
def queries(scene: Scene, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    model = CollisionModel(scene.robot, scene.obstacles)
    lim = scene.robot.qlim.numpy()
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < count:
        q = lim[:, 0] + rng.random((2, scene.robot.n)) * (lim[:, 1] - lim[:, 0])
        if (model.clearance_np(q) > 0).all():
            out.append((q[0], q[1]))
    return out


def dense_free(model: CollisionModel, path: np.ndarray, step_m: float = 0.002) -> bool:
    """Whether a path is free at configurations no more than ``step_m`` of point motion apart."""
    pts = [path[:1]]
    for a, b in itertools.pairwise(path):
        k = max(1, math.ceil(float(model.motion_bound(b - a)) / step_m))
        t = np.arange(1, k + 1)[:, None] / k
        pts.append(a + t * (b - a))
    return bool((model.clearance_np(np.concatenate(pts)) > 0).all())


# ------------------------------------------------------------------------------------- OMPL
Solver = Callable[[np.ndarray, np.ndarray], tuple[bool, float, float, float, "np.ndarray | None"]]


def ompl_solver(scene: Scene, clearance: Callable[[np.ndarray], float], budget: float) -> Solver:
    from ompl import base as ob
    from ompl import geometric as og

    n = scene.robot.n
    lim = scene.robot.qlim.numpy()
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lim[i, 0]))
        bounds.setHigh(i, float(lim[i, 1]))
    space.setBounds(bounds)

    def valid(state) -> bool:  # type: ignore[no-untyped-def]
        return clearance(np.array([state[i] for i in range(n)])) > 0

    def solve(
        qs: np.ndarray, qg: np.ndarray
    ) -> tuple[bool, float, float, float, np.ndarray | None]:
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        ss.getSpaceInformation().setStateValidityCheckingResolution(0.01)  # OMPL's default
        start, goal = space.allocState(), space.allocState()
        for i in range(n):
            start[i], goal[i] = float(qs[i]), float(qg[i])
        ss.setStartAndGoalStates(start, goal)
        ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
        c0 = time.process_time()
        t0 = time.perf_counter()
        ss.solve(budget)
        ok = bool(ss.haveExactSolutionPath())
        t_solve = time.perf_counter() - t0
        if ok:
            ss.simplifySolution()
        dt = time.perf_counter() - t0
        cpu = time.process_time() - c0
        path = None
        if ok:
            p = ss.getSolutionPath()
            path = np.array(
                [[p.getState(k)[i] for i in range(n)] for k in range(p.getStateCount())]
            )
        return ok, dt, t_solve, cpu, path

    return solve


# ------------------------------------------------------------------------------------ table
@dataclass
class Run:
    ok: list[bool] = field(default_factory=list)
    t: list[float] = field(default_factory=list)  # whole call (s)
    t_search: list[float] = field(default_factory=list)  # OMPL: solve() only
    cpu: list[float] = field(default_factory=list)  # process CPU time of the whole call (s)
    free: list[bool] = field(default_factory=list)  # collision free at 2 mm checks
    length: list[float] = field(default_factory=list)  # joint-space path length (rad)
    direct: list[bool] = field(default_factory=list)  # dhkin: the straight edge was free


def path_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def run_scene(
    scene: Scene, count: int, budget: float, peers: list[str], seed: int
) -> dict[str, Run]:
    qs = queries(scene, count, seed)
    model = CollisionModel(scene.robot, scene.obstacles)
    npc = NumpyChecker(scene)
    checkers = {
        "numpy": npc.clearance,
        "dhkin": lambda q: float(model.clearance(torch.from_numpy(q))),
    }
    for q in qs[:20]:  # the port computes the library's clearance
        assert abs(npc.clearance(q[0]) - float(model.clearance(torch.from_numpy(q[0])))) < 1e-9
    solvers = {f"OMPL ({p} check)": ompl_solver(scene, checkers[p], budget) for p in peers}
    runs = {name: Run() for name in ["dhkin", *solvers]}
    plan(scene.robot, torch.from_numpy(qs[0][0]), torch.from_numpy(qs[0][1]), scene.obstacles)

    def run_dhkin(k: int, a: np.ndarray, b: np.ndarray) -> tuple[object, float, float]:
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = plan(
            scene.robot,
            torch.from_numpy(a),
            torch.from_numpy(b),
            scene.obstacles,
            time_limit=budget,
            seed=k,
        )
        return res, time.perf_counter() - t0, time.process_time() - c0

    for k, (a, b) in enumerate(qs):
        # Interleaved per query; a solved query is run once more by every planner and the
        # faster run counts, so neither is timed with caches left cold by the other.
        res, dt, cpu = run_dhkin(k, a, b)
        if res.success:  # type: ignore[attr-defined]
            _, dt2, cpu2 = run_dhkin(k, a, b)  # same seed: the same work
            dt, cpu = min(dt, dt2), min(cpu, cpu2)
        r = runs["dhkin"]
        ok = bool(res.success)  # type: ignore[attr-defined]
        r.ok.append(ok)
        r.t.append(dt)
        r.cpu.append(cpu)
        r.t_search.append(dt)
        r.free.append(dense_free(model, res.path.numpy()) if ok else False)  # type: ignore[attr-defined]
        r.length.append(res.path_length)  # type: ignore[attr-defined]
        r.direct.append(ok and len(res.raw_path) == 2)  # type: ignore[attr-defined]
        for name, solve in solvers.items():
            ok, dt, ts, cpu, path = solve(a, b)
            if ok:
                ok2, dt2, ts2, cpu2, path2 = solve(a, b)
                if ok2 and dt2 < dt:
                    dt, ts, cpu, path = dt2, ts2, cpu2, path2
            r = runs[name]
            r.ok.append(ok)
            r.t.append(dt)
            r.cpu.append(cpu)
            r.t_search.append(ts)
            r.free.append(dense_free(model, path) if ok and path is not None else False)
            r.length.append(path_length(path) if ok and path is not None else math.inf)
    return runs


def median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else float("nan")


def report(scene: Scene, runs: dict[str, Run], budget: float) -> None:
    d = runs["dhkin"]
    print(
        f"\n{scene.name}: {len(d.ok)} queries, budget {budget:g} s each, torch threads "
        f"{torch.get_num_threads()}, float64, CPU"
    )
    head = (
        f"{'planner':<22}{'solved':>7}{'both':>6}{'only':>6}{'free*':>7}"
        f"{'median ms':>11}{'ratio':>8}{'cpu ms':>9}{'ratio':>7}{'search ms':>11}"
        f"{'path rad':>10}{'fail s':>8}"
    )
    print(head)
    print("-" * len(head))
    for name, r in runs.items():
        ref = next(x for k, x in runs.items() if k != name) if len(runs) > 1 else r
        if name != "dhkin":
            ref = d
        both = [i for i in range(len(r.ok)) if r.ok[i] and ref.ok[i]]
        only = sum(1 for i in range(len(r.ok)) if r.ok[i] and not ref.ok[i])
        med = median([r.t[i] for i in both]) * 1e3
        search = median([r.t_search[i] for i in both]) * 1e3
        plen = median([r.length[i] for i in both])
        fails = median([r.t[i] for i in range(len(r.ok)) if not r.ok[i]])
        cpu = median([r.cpu[i] for i in both]) * 1e3
        ratio = "" if name == "dhkin" else f"{med / (median([d.t[i] for i in both]) * 1e3):.1f}x"
        cratio = "" if name == "dhkin" else f"{cpu / (median([d.cpu[i] for i in both]) * 1e3):.1f}x"
        print(
            f"{name:<22}{sum(r.ok):>7}{len(both):>6}{only:>6}{sum(r.free):>7}"
            f"{med:>11.2f}{ratio:>8}{cpu:>9.2f}{cratio:>7}{search:>11.2f}{plen:>10.3f}{fails:>8.3f}"
        )
    print(
        f"dhkin: {sum(d.direct)} of {sum(d.ok)} solved queries by the straight edge (tried first)."
    )
    print(
        "both: solved by this planner and the other (dhkin: against the first peer); only: solved"
        " here but not there;\nfree*: solved paths collision free at 2 mm checks; median ms: whole"
        " call over the both-solved queries;\nratio: peer median / dhkin median on the same"
        " queries; cpu ms: the same in process CPU time (insensitive to other load);\nsearch ms:"
        " OMPL solve() without simplifySolution() (wall); path rad: median\n"
        "joint-space length of the returned (simplified) paths; fail s: median time of the"
        " failed queries."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--peer", choices=["numpy", "dhkin", "both"], default="numpy")
    ap.add_argument("--scene", choices=["2r", "puma", "all"], default="all")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(args.seed + 1)
    peers = ["numpy", "dhkin"] if args.peer == "both" else [args.peer]
    scenes = {"2r": [planar2r()], "puma": [puma()], "all": [planar2r(), puma()]}[args.scene]
    for scene in scenes:
        runs = run_scene(scene, args.queries, args.budget, peers, args.seed)
        report(scene, runs, args.budget)


if __name__ == "__main__":
    main()
