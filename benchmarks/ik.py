"""Numeric IK speed and success of dhkin against its peers, measured in one process.

One PUMA 560 table (``dhkin.load_robot("puma560")``), one set of reachable targets (FK of
uniform random joints inside the limits), float64, tolerances 1e-4 m / 1e-3 rad. Every answer
is checked the same way: FK (dhkin's) of the returned q within both tolerances *and* q inside
the joint limits.

- ``dhkin.ik.solve``: batched damped least squares on all targets at once;
- ``dhkin.ik.gradient`` with default arguments (per-problem Levenberg-Marquardt with seed-table
  restarts, the pose error rows only), on the first ``--peer-targets`` targets;
- ``dhkin.ik.analytic`` (if present): closed form, all eight branches, success when one is valid;
- pytorch-kinematics ``PseudoInverseIK`` on the chain of ``robot.to_pk()`` (10 retries,
  50 iterations, batched);
- Robotics Toolbox ``ets().ik_LM`` (C++ Levenberg-Marquardt), one target at a time, 100
  restarts allowed (``slimit=100``);
- Robotics Toolbox ``Puma560().ikine_a`` on its own Puma560 model (its table differs, so it gets
  its own targets), one branch (``config="lun"``).

The slow peers run on the first ``--peer-targets`` targets; all figures are per target, and
ratios are the peer's time per target over dhkin's.

A second table scores learned IK (``dhkin_train.learned_ik``) on the same 10,000 PUMA
targets and on 10,000 Panda targets (FK of uniform joints, seed 0), with ``ik.solve`` and
Robotics Toolbox ``ik_LM`` beside it on the Panda: success at 1 cm, 1 mm and 1e-4 m (with
0.1, 0.01 and 1e-3 rad, and inside the limits), median position and rotation errors, and
microseconds per target, for the network alone and refined by ``--refine`` iterations of
``ik.solve``. The models are trained here for ``--train-steps`` steps (the training time is
printed), or loaded from ``--puma-model`` / ``--panda-model`` folders (``dhkin train-ik``);
``--train-steps 0`` without folders skips the table.

Run: ``.venv/bin/python benchmarks/ik.py`` (``--quick`` for fewer repeats and peer targets).
Needs the ``dev`` extra (roboticstoolbox-python) and pytorch-kinematics.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
import warnings
from collections.abc import Callable

import numpy as np
import torch

import dhkin
from _robots import random_q, rtb_robot
from dhkin.ik import gradient, solve

warnings.filterwarnings("ignore")

POS_TOL, ROT_TOL = 1e-4, 1e-3


def puma() -> dhkin.DHRobot:
    """The seed course's PUMA 560 (``dhkin.load_robot("puma560")``)."""
    return dhkin.load_robot("puma560")


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Median wall seconds of ``repeats`` calls (after one warm-up) and the last result."""
    out = fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples), out


def check(robot: dhkin.DHRobot, q: torch.Tensor, T_goal: torch.Tensor) -> torch.Tensor:
    """Success per target: FK of q within both tolerances and q inside the limits."""
    T = robot.fk(q)
    pos = (T[:, :3, 3] - T_goal[:, :3, 3]).norm(dim=-1)
    rot = dhkin.geodesic_angle(T[:, :3, :3], T_goal[:, :3, :3])
    return (pos <= POS_TOL) & (rot <= ROT_TOL) & robot.within_limits(q)


def run_dhkin(robot: dhkin.DHRobot, T: torch.Tensor, repeats: int) -> tuple[float, float]:
    sec, res = timed(lambda: solve(robot, T, generator=torch.Generator().manual_seed(1)), repeats)
    ok = check(robot, res.q, T)  # type: ignore[attr-defined]
    assert bool((ok == res.success).all()), "IKResult.success disagrees with the check"  # type: ignore[attr-defined]
    return sec / T.shape[0], float(ok.double().mean())


def run_gradient(robot: dhkin.DHRobot, T: torch.Tensor, repeats: int) -> tuple[float, float]:
    sec, res = timed(
        lambda: gradient(robot, T, generator=torch.Generator().manual_seed(1)), repeats
    )
    ok = check(robot, res.q, T)  # type: ignore[attr-defined]
    assert bool((ok == res.success).all()), "IKResult.success disagrees with the check"  # type: ignore[attr-defined]
    return sec / T.shape[0], float(ok.double().mean())


def run_analytic(robot: dhkin.DHRobot, T: torch.Tensor, repeats: int) -> tuple[float, float] | None:
    try:
        from dhkin.ik._analytic import analytic
    except ImportError:
        return None
    sec, sols = timed(lambda: analytic(robot, T), repeats)
    valid = sols.valid  # type: ignore[attr-defined]
    first = valid.double().argmax(dim=-1)
    q = sols.q[torch.arange(T.shape[0]), first]  # type: ignore[attr-defined]
    q = torch.where(valid.any(dim=-1, keepdim=True), q, torch.zeros_like(q))
    ok = check(robot, q, T) & valid.any(dim=-1)
    return sec / T.shape[0], float(ok.double().mean())


def run_pk(robot: dhkin.DHRobot, T: torch.Tensor) -> tuple[float, float] | None:
    try:
        import pytorch_kinematics as pk
    except ImportError:
        return None
    chain = robot.to_pk(dtype=torch.float64)
    ik = pk.PseudoInverseIK(
        chain,
        max_iterations=50,
        num_retries=10,
        joint_limits=robot.qlim.to(torch.float64),
        early_stopping_any_converged=True,
        pos_tolerance=POS_TOL,
        rot_tolerance=ROT_TOL,
    )
    target = pk.Transform3d(matrix=T)
    torch.manual_seed(0)
    t0 = time.perf_counter()
    sol = ik.solve(target)
    sec = time.perf_counter() - t0
    err = sol.err_pos + sol.err_rot  # (M, retries): the converged or best retry per problem
    pick = torch.where(sol.converged, torch.zeros_like(err), err).argmin(dim=-1)
    pick = torch.where(sol.converged.any(dim=-1), sol.converged.double().argmax(dim=-1), pick)
    q = sol.solutions[torch.arange(T.shape[0]), pick]
    return sec / T.shape[0], float(check(robot, q, T).double().mean())


def run_rtb_lm(robot: dhkin.DHRobot, T: torch.Tensor) -> tuple[float, float] | None:
    try:
        ets = rtb_robot(robot).ets()  # type: ignore[attr-defined]
    except ImportError:
        return None
    Tn = T.numpy()
    qs = np.zeros((T.shape[0], robot.n))
    samples = []
    for _ in range(3):  # cheap enough to time like dhkin: median of passes
        t0 = time.perf_counter()
        for i in range(T.shape[0]):
            # tol is on E = ½ eᵀ e: 1e-9 keeps the position error well below 1e-4 m
            qs[i] = ets.ik_LM(Tn[i], ilimit=30, slimit=100, tol=1e-9, joint_limits=True)[0]
        samples.append(time.perf_counter() - t0)
    sec = statistics.median(samples)
    return sec / T.shape[0], float(check(robot, torch.from_numpy(qs), T).double().mean())


def run_rtb_analytic(k: int) -> tuple[float, float] | None:
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    ref = rtb.models.DH.Puma560()
    rng = np.random.default_rng(0)
    lo, hi = ref.qlim[0], ref.qlim[1]
    qs = lo + (hi - lo) * rng.random((k, 6))
    Ts = [ref.fkine(q) for q in qs]
    t0 = time.perf_counter()
    sols = [ref.ikine_a(Tg, config="lun") for Tg in Ts]
    sec = time.perf_counter() - t0
    ok = 0
    for s, Tg in zip(sols, Ts, strict=True):
        if not s.success:
            continue
        Tq = ref.fkine(s.q).A
        pos = float(np.linalg.norm(Tq[:3, 3] - Tg.A[:3, 3]))
        c = (float(np.trace(Tq[:3, :3].T @ Tg.A[:3, :3])) - 1.0) / 2.0
        inside = bool(np.all(s.q >= lo - 1e-9) and np.all(s.q <= hi + 1e-9))
        ok += pos <= POS_TOL and math.acos(max(-1.0, min(1.0, c))) <= ROT_TOL and inside
    return sec / k, ok / k


TOLS = (1e-2, 1e-3, 1e-4)  # m; with 10x the value in rad, as dhkin_train.learned_ik scores


def scores(robot: dhkin.DHRobot, q: torch.Tensor, T_goal: torch.Tensor) -> tuple[float, ...]:
    """Success at :data:`TOLS`, median position error (m) and rotation error (rad) of q."""
    T = robot.fk(q)
    pos = (T[:, :3, 3] - T_goal[:, :3, 3]).norm(dim=-1)
    rot = dhkin.geodesic_angle(T[:, :3, :3], T_goal[:, :3, :3])
    inside = robot.within_limits(q)
    rates = [float(((pos <= t) & (rot <= 10 * t) & inside).double().mean()) for t in TOLS]
    return (*rates, float(pos.median()), float(rot.median()))


def learned_rows(
    robot: dhkin.DHRobot, T: torch.Tensor, args: argparse.Namespace, folder: str | None
) -> list[tuple[str, int, tuple[float, ...], float, str]]:
    """Rows of the learned-IK table for one robot: the network, refined, and the peers."""
    from dhkin_train.learned_ik import load_learned_ik, train_ik

    rows: list[tuple[str, int, tuple[float, ...], float, str]] = []
    if folder:
        model = load_learned_ik(folder)
        trained = f"{float(model.info.get('train_seconds', float('nan'))):.0f} s (loaded)"
    else:
        model = train_ik(robot, steps=args.train_steps, seed=0, threads=args.threads)
        trained = f"{model.info['train_seconds']:.0f} s"
    for refine in (0, args.refine):
        sec, res = timed(lambda r=refine: model.solve(T, refine=r), args.repeats)  # type: ignore[misc]
        name = "learned IK (network, best of K)" if refine == 0 else f"learned IK + {refine} it."
        q = res.q  # type: ignore[attr-defined]
        rows.append((name, T.shape[0], scores(robot, q, T), sec / T.shape[0], trained))
    return rows


def solve_rows(
    robot: dhkin.DHRobot, T: torch.Tensor, args: argparse.Namespace
) -> list[tuple[str, int, tuple[float, ...], float, str]]:
    """``ik.solve`` with its defaults, and with as many iterations as the refinement."""
    rows = []
    for iters in (100, args.refine):
        sec, res = timed(
            # the short budget in one block for all targets, as learned IK refines: with more
            # targets than the default block (4096) queued behind it, 10 iterations succeed
            # less often
            lambda i=iters: solve(  # type: ignore[misc]
                robot,
                T,
                max_iters=i,
                block=4096 if i == 100 else max(4096, T.shape[0]),
                generator=torch.Generator().manual_seed(1),
            ),
            args.repeats,
        )
        name = "dhkin.ik.solve" if iters == 100 else f"dhkin.ik.solve, {iters} it. (no network)"
        rows.append((name, T.shape[0], scores(robot, res.q, T), sec / T.shape[0], "-"))  # type: ignore[attr-defined]
    return rows


def learned_table(args: argparse.Namespace, T_puma: torch.Tensor) -> None:
    """The learned-IK table: PUMA on the main targets, Panda on its own 10,000."""
    if args.train_steps <= 0 and not (args.puma_model or args.panda_model):
        return
    hdr = (
        f"{'robot':7s} {'solver':38s} {'targets':>7s} {'1cm':>7s} {'1mm':>7s} {'1e-4m':>7s} "
        f"{'med mm':>8s} {'med deg':>8s} {'us/tgt':>8s}  training"
    )
    lines = [hdr, "-" * len(hdr)]

    def add(robot_name: str, rows: list[tuple[str, int, tuple[float, ...], float, str]]) -> None:
        for name, k, sc, sec, trained in rows:
            lines.append(
                f"{robot_name:7s} {name:38s} {k:7d} {sc[0]:7.2%} {sc[1]:7.2%} {sc[2]:7.2%} "
                f"{sc[3] * 1e3:8.3f} {math.degrees(sc[4]):8.3f} {sec * 1e6:8.1f}  {trained}"
            )

    robot = puma()
    if args.train_steps > 0 or args.puma_model:
        add("puma560", solve_rows(robot, T_puma, args))
        add("puma560", learned_rows(robot, T_puma, args, args.puma_model))
    if args.train_steps > 0 or args.panda_model:
        panda = dhkin.load_robot("panda")
        Tp = panda.fk(random_q(panda, args.targets, seed=0))
        rows = solve_rows(panda, Tp, args)
        lm = run_rtb_lm_q(panda, Tp[: args.peer_targets].contiguous())
        if lm is not None:
            sc = scores(panda, lm[1], Tp[: args.peer_targets])
            rows.append(("rtb ets().ik_LM (C++)", args.peer_targets, sc, lm[0], "-"))
        add("panda", rows + learned_rows(panda, Tp, args, args.panda_model))
    print()
    print(
        "learned IK beside numeric IK; success within 1 cm / 1 mm / 1e-4 m (and 0.1 / 0.01 / "
        "1e-3 rad, inside the limits); training on this machine, 1 torch thread"
    )
    print("\n".join(lines))


def run_rtb_lm_q(robot: dhkin.DHRobot, T: torch.Tensor) -> tuple[float, torch.Tensor] | None:
    """Robotics Toolbox ``ik_LM`` per target (as :func:`run_rtb_lm`), one pass: (s/target, q)."""
    try:
        ets = rtb_robot(robot).ets()  # type: ignore[attr-defined]
    except ImportError:
        return None
    Tn = T.numpy()
    qs = np.zeros((T.shape[0], robot.n))
    t0 = time.perf_counter()
    for i in range(T.shape[0]):
        qs[i] = ets.ik_LM(Tn[i], ilimit=30, slimit=100, tol=1e-9, joint_limits=True)[0]
    return (time.perf_counter() - t0) / T.shape[0], torch.from_numpy(qs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=10_000)
    ap.add_argument("--peer-targets", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1, help="torch intra-op threads for all")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--train-steps", type=int, default=0, help="learned IK: steps to train")
    ap.add_argument("--puma-model", help="learned IK: a saved PUMA model folder (train-ik)")
    ap.add_argument("--panda-model", help="learned IK: a saved Panda model folder (train-ik)")
    ap.add_argument("--refine", type=int, default=10, help="learned IK: ik.solve iterations")
    ap.add_argument("--learned-only", action="store_true", help="only the learned-IK table")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    if args.quick:
        args.repeats, args.peer_targets = 2, 200

    robot = puma()
    q_true = random_q(robot, args.targets, seed=0)
    T = robot.fk(q_true)
    Tp = T[: args.peer_targets].contiguous()
    if args.learned_only:
        learned_table(args, T)
        return

    print(
        f"PUMA 560 ({robot.name}), float64, {args.targets} targets ({args.peer_targets} for the "
        f"slow peers), tolerances {POS_TOL:g} m / {ROT_TOL:g} rad, torch {torch.__version__}, "
        f"torch threads {torch.get_num_threads()} for every torch solver, cpu"
    )
    base_us, base_ok = run_dhkin(robot, T, args.repeats)
    rows: list[tuple[str, int, float, float]] = [
        ("dhkin.ik.solve (LM, batched)", args.targets, base_ok, base_us)
    ]
    ana = run_analytic(robot, T, args.repeats)
    if ana is not None:
        rows.append(("dhkin.ik.analytic (8 branches)", args.targets, ana[1], ana[0]))
    solve_p = run_dhkin(robot, Tp, args.repeats)
    rows.append(
        ("dhkin.ik.solve (same targets as below)", args.peer_targets, solve_p[1], solve_p[0])
    )
    grad = run_gradient(robot, Tp, max(1, args.repeats // 2))
    rows.append(("dhkin.ik.gradient (LM, per problem)", args.peer_targets, grad[1], grad[0]))
    for name, res in [
        ("pytorch-kinematics PseudoInverseIK", run_pk(robot, Tp)),
        ("rtb ets().ik_LM (C++, slimit=100)", run_rtb_lm(robot, Tp)),
        ("rtb Puma560.ikine_a (1 branch)", run_rtb_analytic(args.peer_targets)),
    ]:
        if res is not None:
            rows.append((name, args.peer_targets, res[1], res[0]))

    hdr = f"{'solver':38s} {'targets':>8s} {'success':>9s} {'us/target':>10s} {'peer/dhkin':>11s}"
    print(hdr)
    print("-" * len(hdr))
    for name, k, ok, sec in rows:
        ratio = sec / base_us
        print(f"{name:38s} {k:8d} {ok:9.2%} {sec * 1e6:10.1f} {ratio:11.2f}")
    print(
        "(timings, wall clock: median of repeats for dhkin (half as many for ik.gradient), "
        "median of 3 passes for rtb ik_LM, "
        "one pass for pytorch-kinematics and ikine_a)"
    )
    learned_table(args, T)


if __name__ == "__main__":
    main()
