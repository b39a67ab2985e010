"""``dhkin plan``: a collision-free joint path (:func:`dhkin.planning.plan`) around obstacles.

The obstacle file is a YAML list; each item is a one-key mapping from the obstacle's kind to the
keyword arguments of its :mod:`dhkin.planning` class::

    - sphere: {center: [0.5, 0.0, 0.3], radius: 0.1}            # Sphere(center, radius)
    - box: {center: [0.0, 0.5, 0.2], half_extents: [0.1, 0.1, 0.2]}   # Box(..., rotation=None)
    - box: {lower: [0.3, -0.1, 0.0], upper: [0.5, 0.1, 0.4]}      # Box.from_bounds(lower, upper)
    - halfspace: {normal: [0, 0, 1], offset: 0.0}                 # HalfSpace: the floor z <= 0

Lengths are metres. A bad kind or field is an error naming the item and the field.
"""

from __future__ import annotations

import argparse
import inspect
import math
from typing import Any

import torch
import yaml

from dhkin.errors import DHKinError, InputValueError

from ._cli_io import add_json, add_parser, emit, fmt, load_robot_arg, named, read_text
from ._cmd_kinematics import joints

__all__ = ["read_obstacles", "register"]

_EXAMPLE = """\
dhkin plan planar2r --start 0.8 -1.2 --goal 2.0 0.5 --obstacles obstacles.yaml
dhkin plan puma560 --start qz --goal 90 -30 120 0 45 0 --deg --obstacles - --json < obs.yaml"""
_NOTE = "exit status: 0 when a path is found, 1 when not (the reason is printed), 2 for bad input"


def register(sub: Any) -> None:
    """Add the ``plan`` subcommand to ``sub`` (argparse's subparsers)."""
    p = add_parser(sub, "plan", "a collision-free joint-space path (RRT-Connect)", _EXAMPLE, _NOTE)
    p.add_argument("robot", metavar="ROBOT", help="built-in name or YAML path")
    for name in ("start", "goal"):
        p.add_argument(
            f"--{name}",
            nargs="+",
            required=True,
            metavar="Q",
            help=f"{name} joint values (rad, m), a named configuration, a file, or - for stdin",
        )
    p.add_argument("--obstacles", metavar="FILE", help="YAML list of obstacles (- for stdin)")
    p.add_argument("--deg", action="store_true", help="revolute joint values in degrees")
    p.add_argument("--margin", type=float, default=0.0, help="clearance required (m)")
    p.add_argument("--time-limit", type=float, default=5.0, help="search budget (s, 5)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the planner (0)")
    add_json(p)
    p.set_defaults(handler=_run)


def _kinds() -> dict[str, Any]:
    from dhkin.planning import Box, HalfSpace, Sphere

    return {"sphere": Sphere, "box": Box, "halfspace": HalfSpace}


def read_obstacles(text: str, argument: str = "--obstacles") -> list[Any]:
    """Obstacles of :mod:`dhkin.planning` from the YAML text of an obstacle file.

    Args:
        text: A YAML list of one-key mappings ``{kind: {field: value, ...}}``.
        argument: The argument's name for errors.

    Returns:
        The :class:`~dhkin.planning.Sphere`, :class:`~dhkin.planning.Box` and
        :class:`~dhkin.planning.HalfSpace` obstacles, in order.

    Raises:
        InputValueError: Malformed YAML, an unknown kind, a missing or unknown field, or a
            value the class rejects; the message names the item (``obstacles[1].box``) and
            the field.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputValueError(f"{argument}: invalid YAML{where}") from None
    if data is None:
        return []
    if not isinstance(data, list):
        raise InputValueError(f"{argument}: expected a YAML list of obstacles")
    kinds = _kinds()
    out = []
    for i, item in enumerate(data):
        where = f"{argument}: obstacles[{i}]"
        if not (isinstance(item, dict) and len(item) == 1):
            raise InputValueError(f"{where}: expected one of {{{', '.join(kinds)}: {{...}}}}")
        ((kind, fields),) = item.items()
        if kind not in kinds:
            raise InputValueError(f"{where}: unknown kind {kind!r}; expected {', '.join(kinds)}")
        if not isinstance(fields, dict):
            raise InputValueError(f"{where}.{kind}: expected a mapping of fields")
        cls = kinds[kind]
        make = cls.from_bounds if kind == "box" and "lower" in fields else cls
        params = inspect.signature(make).parameters
        for key in fields:
            if key not in params:
                raise InputValueError(
                    f"{where}.{kind}.{key}: unknown field; expected {', '.join(params)}"
                )
        for key, param in params.items():
            if param.default is inspect.Parameter.empty and key not in fields:
                raise InputValueError(f"{where}.{kind}.{key}: missing")
        try:
            out.append(make(**{k: _value(v, f"{where}.{kind}.{k}") for k, v in fields.items()}))
        except DHKinError as err:
            raise InputValueError(f"{where}.{kind}.{err}") from None
    return out


def _value(value: object, where: str) -> Any:
    def ok(v: object) -> bool:
        if isinstance(v, list):
            return all(ok(x) for x in v)
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    if value is None:
        return None
    if not ok(value):
        raise InputValueError(f"{where}: expected numbers, got {value!r}")
    return torch.tensor(value, dtype=torch.float64)


def _run(args: argparse.Namespace) -> int:
    import dhkin

    robot = load_robot_arg(args.robot)
    stdin = [args.start == ["-"], args.goal == ["-"], args.obstacles == "-"]
    if sum(stdin) > 1:
        raise InputValueError("--start, --goal, --obstacles: at most one of them can read stdin")
    for option, value in (("--time-limit", args.time_limit), ("--margin", args.margin)):
        if not (math.isfinite(value) and (value > 0 or (option == "--margin" and value == 0))):
            raise InputValueError(f"{option}: expected a finite number > 0, got {value}")
    q = {}
    for name in ("start", "goal"):
        rows, batch = joints(robot, getattr(args, name), f"--{name}", args.deg)
        if batch and len(rows) != 1:
            raise InputValueError(f"--{name}: expected one configuration, got {len(rows)} rows")
        q[name] = rows[0]
    obstacles = (
        [] if args.obstacles is None else read_obstacles(read_text(args.obstacles, "--obstacles"))
    )
    try:
        res = dhkin.planning.plan(
            robot,
            q["start"],
            q["goal"],
            obstacles,
            margin=args.margin,
            time_limit=args.time_limit,
            seed=args.seed,
        )
    except DHKinError as err:
        raise named(err, "plan") from None
    traj = res.trajectory
    data = {
        "robot": robot.name,
        "success": res.success,
        "reason": res.reason,
        "obstacles": len(obstacles),
        "path": res.path.tolist(),
        "path_length": res.path_length if res.success else None,
        "duration_s": float(traj.t[-1]) if traj is not None else None,
        "iterations": res.iterations,
        "planning_time_s": res.planning_time,
    }

    def text() -> str:
        head = f"{robot.name}: {res.reason} ({len(obstacles)} obstacles, {res.iterations} samples)"
        if not res.success:
            return head
        return "\n".join(
            [
                head,
                f"path: {len(res.path)} waypoints (rad, m), length {res.path_length:.4f},"
                f" timed at {data['duration_s']:.3f} s",
                *(f"  {fmt(row, 4)}" for row in res.path.tolist()),
            ]
        )

    emit(args, data, text)
    return 0 if res.success else 1
