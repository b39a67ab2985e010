"""Closed-form IK speed of dhkin against Robotics Toolbox, measured in one process.

dhkin solves all eight PUMA branches of a batch and validates each of them (reality, joint
limits, and the FK residual of every branch, by a generated recursion fused with the residual
test). Large batches run in blocks with one intra-op thread each (``dhkin._engine.parallel``).
The peer is Robotics Toolbox's ``Puma560.ikine_a``, a per-pose Python solver of one branch
(``config="lun"``) that also checks its answer by forward kinematics; it is timed on a few
hundred poses and extrapolated per target. Ratios are rtb's time over dhkin's: per target
(rtb solving one branch, dhkin eight) and per branch (rtb's per-target time times eight).

Run: ``.venv/bin/python benchmarks/ik_analytic.py`` (``--quick`` for fewer repeats, ``--batch``
to change the batch). Needs the ``dev`` extra (roboticstoolbox-python).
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
    args = parser.parse_args()
    B, repeats = args.batch, 3 if args.quick else 7
    threads = torch.get_num_threads()
    print(
        f"torch {torch.__version__}, device cpu, {threads} threads (default), batch {B}, "
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    )
    T_rtb = targets(puma560_corke(False), args.rtb_poses, seed=1)
    rtb_s = rtb_per_target(T_rtb, args.rtb_poses)
    print(f"rtb Puma560.ikine_a(config='lun'): {rtb_s * 1e6:.1f} us per target (one branch)\n")
    head = (
        f"{'robot':<28} {'dtype':<8} {'thr':>3} {'us/target':>10} {'cpu us':>7} {'FK share':>9} "
        f"{'valid':>6} {'vs rtb/target':>14} {'vs rtb/branch':>14}"
    )
    print(head)
    print("-" * len(head))
    worst = 0.0
    for limits in (True, False):
        robot = puma560_corke(limits)
        T64 = targets(robot, B)
        for dtype in (torch.float64, torch.float32):
            T = T64.to(dtype)
            for nt in sorted({threads, 1}, reverse=True):
                torch.set_num_threads(nt)
                t, cpu = median_time(functools.partial(analytic, robot, T), repeats)
                sols = analytic(robot, T)
                q = torch.nan_to_num(sols.q).reshape(-1, 6)
                t_fk, _ = median_time(functools.partial(robot.fk, q, check=False), repeats)
                us = t / B * 1e6
                if nt == threads:
                    worst = max(worst, us)
                print(
                    f"{robot.name:<28} {str(dtype)[6:]:<8} {nt:>3} {us:>10.2f} "
                    f"{cpu / B * 1e6:>7.2f} "
                    f"{t_fk / t:>8.0%} {float(sols.valid.float().mean()):>6.2f} "
                    f"{rtb_s / (t / B):>13.0f}x {8 * rtb_s / (t / B):>13.0f}x"
                )
            torch.set_num_threads(threads)
    verdict = "meets" if worst <= BUDGET_US else "MISSES"
    print(
        f"\nslowest at {threads} threads: {worst:.2f} us per target, {verdict} the budget of "
        f"{BUDGET_US} us (FK share: robot.fk of the (B*8, 6) solutions, for scale, over the "
        "whole solve, whose own validation is a cheaper fused FK residual; "
        "valid: fraction of valid branches; cpu: process CPU time, all threads)"
    )


if __name__ == "__main__":
    main()
