"""Closed-form IK speed of dhkin against Robotics Toolbox, measured in one process.

dhkin solves all eight branches of a batch (PUMA 560 and UR5) and validates each of them
(reality, joint limits, and the FK residual of every branch, by a generated recursion fused
with the residual test; the goal's rigidity check is included, as with default arguments).
Large batches run in blocks with one intra-op thread each (``dhkin._engine.parallel``).
The peers are per-pose Python solvers, timed on a few hundred poses and extrapolated per
target:

- PUMA 560: Robotics Toolbox's ``Puma560.ikine_a``, one branch (``config="lun"``) that also
  checks its answer by forward kinematics. Ratios are rtb's time over dhkin's, per target
  (rtb solving one branch, dhkin eight) and per branch (rtb's per-target time times eight).
- UR5: rtb has no ``ikine_a`` for its UR5; its ``analytic_ik()`` derives a symbolic closed form
  of the table once (tens of seconds, reported, not counted), whose ``solve(T)`` returns every
  solution of one pose, checked by FK and the joint limits. Per target and per branch are
  then the same ratio. rtb's UR5 table differs from ours in d1 (0.3 mm); it is set to ours.

Run: ``.venv/bin/python benchmarks/ik_analytic.py`` (``--quick`` for fewer repeats, ``--batch``
to change the batch, ``--no-rtb-ur5`` to skip rtb's UR5 derivation). Needs the ``dev`` extra
(roboticstoolbox-python).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import statistics
import time
import warnings
from collections.abc import Callable

import torch

import dhkin
from dhkin._checks import check_rigid
from dhkin.ik._analytic import analytic

warnings.filterwarnings("ignore")

DEG = math.pi / 180.0
BUDGET_US = 3.0  # the target: at most 3 us per target (all branches, validated) at batch 1e5


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median wall and process-CPU seconds per call over ``repeats`` calls (after a warm-up).

    The CPU time (all threads) is what the call costs on a busy shared machine, where the wall
    time also counts the time other processes hold the cores.
    """
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def puma560_corke(limits: bool) -> dhkin.DHRobot:
    """Robotics Toolbox's Puma560 table (and its joint limits)."""
    alpha = [90, 0, -90, 90, -90, 0]
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    d = [0.67183, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    lim = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
    links = [
        dhkin.Revolute(
            d=d[i],
            a=a[i],
            alpha=alpha[i] * DEG,
            qlim=(lim[i][0] * DEG, lim[i][1] * DEG) if limits else None,
        )
        for i in range(6)
    ]
    return dhkin.DHRobot(links, name="puma560_corke" + ("" if limits else " (no limits)"))


def targets(robot: dhkin.DHRobot, batch: int, seed: int = 0) -> torch.Tensor:
    """Reachable float64 targets: FK of uniform configurations inside the limits."""
    gen = torch.Generator().manual_seed(seed)
    lim = robot.qlim.clamp(-math.pi, math.pi)
    u = torch.rand(batch, robot.n, generator=gen, dtype=torch.float64)
    return robot.fk(lim[:, 0] + u * (lim[:, 1] - lim[:, 0]))


def rtb_ur5_per_target(T: torch.Tensor, n: int) -> tuple[float, float]:
    """Seconds per target of rtb's symbolic UR5 closed form (all solutions), over n poses,
    and the seconds its one-off derivation took."""
    import roboticstoolbox as rtb

    ref = rtb.models.DH.UR5()
    ref.links[0].d = 0.089159  # the manufacturer's d1, as in ur5.yaml
    t0 = time.perf_counter()
    ik = ref.analytic_ik()
    derive = time.perf_counter() - t0
    poses = T[:n].numpy()
    for P in poses[:5]:  # warm-up
        ik.solve(P)
    t0 = time.perf_counter()
    found = sum(len(ik.solve(P).q) > 0 for P in poses)
    dt = time.perf_counter() - t0
    assert found == n  # reachable targets
    return dt / n, derive


def rtb_per_target(T: torch.Tensor, n: int) -> float:
    """Seconds per target of rtb's ikine_a (one branch), over n poses."""
    import roboticstoolbox as rtb

    ref = rtb.models.DH.Puma560()
    poses = T[:n].numpy()
    ref.ikine_a(poses[:5], config="lun")  # warm-up
    t0 = time.perf_counter()
    sol = ref.ikine_a(poses, config="lun")
    dt = time.perf_counter() - t0
    assert sol.q.shape == (n, 6)
    return dt / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=100_000)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--rtb-poses", type=int, default=300)
    parser.add_argument("--no-rtb-ur5", action="store_true", help="skip rtb's UR5 (~30 s setup)")
    args = parser.parse_args()
    B, repeats = args.batch, 3 if args.quick else 7
    threads = torch.get_num_threads()
    print(
        f"torch {torch.__version__}, device cpu, {threads} threads (default), batch {B}, "
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    )
    T_rtb = targets(puma560_corke(False), args.rtb_poses, seed=1)
    rtb_s = rtb_per_target(T_rtb, args.rtb_poses)
    print(f"rtb Puma560.ikine_a(config='lun'): {rtb_s * 1e6:.1f} us per target (one branch)")
    ur5 = dhkin.load_robot("ur5")
    rtb_ur5: float | None = None
    if not args.no_rtb_ur5:
        rtb_ur5, derive = rtb_ur5_per_target(targets(ur5, args.rtb_poses, seed=1), args.rtb_poses)
        print(
            f"rtb UR5.analytic_ik().solve: {rtb_ur5 * 1e6:.1f} us per target (all solutions; "
            f"derived once in {derive:.1f} s, not counted)"
        )
    else:
        print("rtb UR5: skipped (--no-rtb-ur5)")
    print()
    head = (
        f"{'robot':<28} {'dtype':<8} {'thr':>3} {'us/target':>10} {'cpu us':>7} {'FK share':>9} "
        f"{'rigid':>6} {'valid':>6} {'vs rtb/target':>14} {'vs rtb/branch':>14}"
    )
    print(head)
    print("-" * len(head))
    worst = 0.0
    # (robot, rtb seconds per target, branches rtb solves per target)
    cases: list[tuple[dhkin.DHRobot, float | None, int]] = [
        (puma560_corke(True), rtb_s, 1),
        (puma560_corke(False), rtb_s, 1),
        (ur5, rtb_ur5, 8),
    ]
    for robot, peer, peer_branches in cases:
        T64 = targets(robot, B)
        for dtype in (torch.float64, torch.float32):
            T = T64.to(dtype)
            for nt in sorted({threads, 1}, reverse=True):
                torch.set_num_threads(nt)
                t, cpu = median_time(functools.partial(analytic, robot, T), repeats)
                sols = analytic(robot, T)
                q = torch.nan_to_num(sols.q).reshape(-1, 6)
                t_fk, _ = median_time(functools.partial(robot.fk, q, check=False), repeats)
                t_rigid, _ = median_time(functools.partial(check_rigid, T, "T_goal"), repeats)
                us = t / B * 1e6
                if nt == threads:
                    worst = max(worst, us)
                if peer is None:
                    ratios = f"{'-':>14} {'-':>14}"
                else:
                    r = peer / (t / B)
                    ratios = f"{r:>13.0f}x {r * 8 / peer_branches:>13.0f}x"
                print(
                    f"{robot.name:<28} {str(dtype)[6:]:<8} {nt:>3} {us:>10.2f} "
                    f"{cpu / B * 1e6:>7.2f} "
                    f"{t_fk / t:>8.0%} {t_rigid / t:>6.0%} "
                    f"{float(sols.valid.float().mean()):>6.2f} {ratios}"
                )
            torch.set_num_threads(threads)
    verdict = "meets" if worst <= BUDGET_US else "MISSES"
    print(
        f"\nslowest at {threads} threads: {worst:.2f} us per target, {verdict} the budget of "
        f"{BUDGET_US} us (FK share: robot.fk of the (B*8, 6) solutions, for scale, over the "
        "whole solve, whose own validation is a cheaper fused FK residual; "
        "rigid: the goal's rigid-transform check, part of the solve; "
        "valid: fraction of valid branches; cpu: process CPU time, all threads)"
    )


if __name__ == "__main__":
    main()
