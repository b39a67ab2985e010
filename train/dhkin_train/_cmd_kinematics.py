"""``dhkin fk``, ``dhkin jacobian`` and ``dhkin ik``: one robot, joint values or a target pose.

Joint values are radians (metres for prismatic joints), or degrees for the revolute joints with
``--deg``; they come from the command line, a named configuration, a file or stdin (see
:mod:`dhkin_train._cli_io`). A file of several rows is a batch, printed row by row (a JSON list).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
import torch

from dhkin.dh import DHRobot
from dhkin.errors import DHKinError, InputShapeError

from ._cli_io import add_json, add_parser, emit, fmt, load_robot_arg, named, read_rows

__all__ = ["joints", "register"]

_FK_EXAMPLE = """\
dhkin fk puma560 0 -0.5 1.2 0 0.3 0
dhkin fk puma560 90 0 90 0 0 0 --deg --json
dhkin fk puma560 shown                # a named configuration of the table
dhkin fk ur5 q.txt                    # one configuration per line: a batch
echo 0.3 0.2 | dhkin fk planar2r -    # from stdin"""

_JAC_EXAMPLE = """\
dhkin jacobian puma560 0 -0.5 1.2 0 0.3 0
dhkin jacobian planar2r 0.3 0.2 --frame tool --json"""

_IK_EXAMPLE = """\
dhkin ik puma560 --pose 0.4 0.2 0.3 3.1416 0 0          # position and rotation vector
dhkin ik puma560 --pose 0.4 0.2 0.3 3.1416 0 0 --analytic
dhkin ik planar2r --pose 0.6 0.3 0 --analytic           # position only
dhkin ik ur5 --matrix 1 0 0 0.4  0 -1 0 0.1  0 0 -1 0.3  0 0 0 1 --json
dhkin ik puma560 --pose targets.txt                     # one target per line: a batch"""
_IK_NOTE = "exit status: 0 when every target is solved, 1 when one is not, 2 for bad input"


def register(sub: Any) -> None:
    """Add ``fk``, ``jacobian`` and ``ik`` to ``sub`` (argparse's subparsers)."""
    fk = add_parser(sub, "fk", "forward kinematics: the tool pose at joint values", _FK_EXAMPLE)
    _joint_args(fk)
    fk.set_defaults(handler=_fk)

    jac = add_parser(
        sub, "jacobian", "the geometric Jacobian (6 x n) at joint values", _JAC_EXAMPLE
    )
    _joint_args(jac)
    jac.add_argument(
        "--frame",
        choices=("base", "tool"),
        default="base",
        help="express the twist in the world frame of fk (base, default) or the tool frame",
    )
    jac.set_defaults(handler=_jacobian)

    ik = add_parser(
        sub, "ik", "inverse kinematics: joint values for a tool pose", _IK_EXAMPLE, _IK_NOTE
    )
    ik.add_argument("robot", metavar="ROBOT", help="built-in name or YAML path")
    target = ik.add_mutually_exclusive_group(required=True)
    target.add_argument(
        "--pose",
        nargs="+",
        metavar="V",
        help="X Y Z (m, position only) or X Y Z RX RY RZ (rotation vector, rad), a file, or -",
    )
    target.add_argument(
        "--matrix",
        nargs="+",
        metavar="V",
        help="the 4x4 tool pose as 16 numbers, row by row; or a file, - for stdin",
    )
    ik.add_argument(
        "--analytic", action="store_true", help="every closed-form branch (dhkin.ik.analytic)"
    )
    ik.add_argument("--q0", nargs="+", metavar="Q", help="warm start for numeric IK (rad)")
    ik.add_argument("--seeds", type=int, default=8, help="numeric IK seeds per target (8)")
    ik.add_argument("--seed", type=int, default=0, help="random seed of numeric IK (0)")
    ik.add_argument(
        "--deg", action="store_true", help="revolute joint values (--q0, answers) in degrees"
    )
    add_json(ik)
    ik.set_defaults(handler=_ik)


def _joint_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", metavar="ROBOT", help="built-in name or YAML path")
    p.add_argument(
        "q",
        nargs="+",
        metavar="Q",
        help="joint values (rad, m), a named configuration, a file, or - for stdin",
    )
    p.add_argument("--deg", action="store_true", help="revolute joint values in degrees")
    add_json(p)


def joints(
    robot: DHRobot, tokens: list[str], argument: str, deg: bool
) -> tuple[torch.Tensor, bool]:
    """Joint values from an argument's tokens (see :func:`~dhkin_train._cli_io.read_rows`).

    Args:
        robot: The robot, for n, its joint types and its named configurations.
        tokens: Numbers, or one of ``-``, a configuration name, a file.
        argument: The argument's name for errors (``Q``, ``--start``).
        deg: The numbers' revolute columns are degrees (named configurations are not scaled).

    Returns:
        ``(q, batch)``: (B, n) float64 rad and m, and whether the values came as a batch.
    """
    configs = dict(robot.configs)
    rows, batch = read_rows(
        tokens, argument, robot.n, what=f"joint values for {robot.name}", configs=configs
    )
    is_config = len(tokens) == 1 and tokens[0] in configs
    if deg and not is_config:
        rev = np.asarray(robot.revolute)
        rows[:, rev] = np.radians(rows[:, rev])
    return torch.from_numpy(rows), batch


def _rows(data: list[dict[str, Any]], batch: bool) -> Any:
    return data if batch else data[0]


def _fk(args: argparse.Namespace) -> int:
    import dhkin

    robot = load_robot_arg(args.robot)
    q, batch = joints(robot, args.q, "Q", args.deg)
    with torch.no_grad():
        T = robot.fk(q)
    rv = dhkin.rotation.matrix_to_rotvec(T[:, :3, :3])
    data = [
        {
            "robot": robot.name,
            "q": q[i].tolist(),
            "T": T[i].tolist(),
            "position": T[i, :3, 3].tolist(),
            "rotation_vector": rv[i].tolist(),
        }
        for i in range(len(q))
    ]

    def text() -> str:
        out = []
        for d in data:
            out += [
                f"{robot.name} at q = [{fmt(d['q'], 4)}] (rad, m)",
                "T =",
                *(f"  {fmt(row)}" for row in d["T"]),
                f"position (m):          {fmt(d['position'])}",
                f"rotation vector (rad): {fmt(d['rotation_vector'])}",
            ]
        return "\n".join(out)

    emit(args, _rows(data, batch), text)
    return 0


def _jacobian(args: argparse.Namespace) -> int:
    robot = load_robot_arg(args.robot)
    q, batch = joints(robot, args.q, "Q", args.deg)
    with torch.no_grad():
        J = robot.jacobian(q, frame=args.frame)
    data = [
        {"robot": robot.name, "q": q[i].tolist(), "frame": args.frame, "J": J[i].tolist()}
        for i in range(len(q))
    ]
    labels = ("vx", "vy", "vz", "wx", "wy", "wz")

    def text() -> str:
        out = []
        for d in data:
            out.append(f"{robot.name} at q = [{fmt(d['q'], 4)}], {args.frame} frame")
            out += [f"  {lab}  {fmt(row)}" for lab, row in zip(labels, d["J"], strict=True)]
        return "\n".join(out)

    emit(args, _rows(data, batch), text)
    return 0


def _targets(args: argparse.Namespace) -> tuple[torch.Tensor | None, torch.Tensor | None, bool]:
    """``(T_goal (B, 4, 4) or None, position (B, 3) or None, batch)`` from --pose/--matrix."""
    import dhkin

    if args.matrix is not None:
        widths = (16, 4) if len(args.matrix) == 1 else 16  # a file may hold 4 lines of 4
        rows, batch = read_rows(args.matrix, "--matrix", widths, what="numbers (a 4x4 by rows)")
        if rows.shape[1] == 4:
            if len(rows) % 4:
                raise InputShapeError(
                    f"--matrix: expected 16 numbers (a 4x4 by rows), got {rows.size}"
                )
            rows = rows.reshape(-1, 16)
        return torch.from_numpy(rows).reshape(-1, 4, 4), None, batch
    rows, batch = read_rows(args.pose, "--pose", (3, 6), what="numbers (X Y Z [RX RY RZ])")
    t = torch.from_numpy(rows)
    if t.shape[-1] == 3:
        return None, t, batch
    T = torch.eye(4, dtype=torch.float64).repeat(len(t), 1, 1)
    T[:, :3, :3] = dhkin.rotation.rotvec_to_matrix(t[:, 3:])
    T[:, :3, 3] = t[:, :3]
    return T, None, batch


def _angles(robot: DHRobot, q: torch.Tensor, deg: bool) -> list[float]:
    vals = q.tolist()
    if deg:
        vals = [math.degrees(v) if rev else v for v, rev in zip(vals, robot.revolute, strict=True)]
    return vals


def _ik(args: argparse.Namespace) -> int:
    import dhkin

    robot = load_robot_arg(args.robot)
    T, pos, batch = _targets(args)
    argument = "--matrix" if args.matrix is not None else "--pose"
    unit = "deg, m" if args.deg else "rad, m"
    data: list[dict[str, Any]]
    if args.analytic:
        if args.q0 is not None:
            raise dhkin.errors.InputValueError("--q0: numeric IK only; drop it with --analytic")
        try:
            sols = dhkin.ik.analytic(robot, T, position=pos)
        except dhkin.errors.NoClosedFormError as err:
            raise named(err, "--analytic") from None
        except DHKinError as err:
            raise named(err, argument) from None
        data = [
            {
                "robot": robot.name,
                "method": "analytic",
                "infinite": bool(sols.infinite[i]),
                "branches": [
                    {
                        "branch": label,
                        "valid": bool(sols.valid[i, k]),
                        "q": _angles(robot, sols.q[i, k], args.deg) if sols.valid[i, k] else None,
                    }
                    for k, label in enumerate(sols.branch)
                ],
            }
            for i in range(sols.q.shape[0])
        ]
        solved = bool(sols.valid.any(dim=-1).all())

        def text() -> str:
            out = []
            for d in data:
                ok = sum(b["valid"] for b in d["branches"])
                k = len(d["branches"])
                out.append(f"{robot.name}: {ok} of {k} closed-form branches valid ({unit})")
                out += [
                    f"  {b['branch']:<14} " + (fmt(b["q"]) if b["valid"] else "invalid")
                    for b in d["branches"]
                ]
            return "\n".join(out)

    else:
        q0 = None
        if args.q0 is not None:
            q0, _ = joints(robot, args.q0, "--q0", args.deg)
        if args.seeds < 1:
            raise dhkin.errors.InputValueError(f"--seeds: expected at least 1, got {args.seeds}")
        gen = torch.Generator().manual_seed(args.seed)
        try:
            res = dhkin.ik.solve(robot, T, position=pos, q0=q0, seeds=args.seeds, generator=gen)
        except DHKinError as err:
            raise named(err, argument) from None
        data = [
            {
                "robot": robot.name,
                "method": "numeric",
                "q": _angles(robot, res.q[i], args.deg),
                "success": bool(res.success[i]),
                "pos_err": float(res.pos_err[i]),
                "rot_err": float(res.rot_err[i]),
                "iterations": int(res.iterations[i]),
            }
            for i in range(res.q.shape[0])
        ]
        solved = bool(res.success.all())

        def text() -> str:
            out = []
            for d in data:
                status = "solved" if d["success"] else "NOT solved"
                out += [
                    f"{robot.name}: {status} in {d['iterations']} iterations",
                    f"  q ({unit}): {fmt(d['q'])}",
                    f"  position error {d['pos_err']:.3g} m, "
                    + (
                        "position-only target"
                        if pos is not None
                        else f"rotation error {d['rot_err']:.3g} rad"
                    ),
                ]
            return "\n".join(out)

    emit(args, _rows(data, batch), text)
    return 0 if solved else 1
