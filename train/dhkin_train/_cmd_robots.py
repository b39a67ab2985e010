"""``dhkin robots``: the built-in robot tables (or given ones) as a table.

Every column comes from the library, not from a list kept here: the joints and convention from
the loaded :class:`~dhkin.DHRobot`, the reach from its forward kinematics inside the joint
limits (:func:`reach`), the closed form from :func:`dhkin.ik.closed_form_family`, and the
source from the table's ``description`` (the YAML field that says where the numbers come from;
the tables have no separate ``source`` field).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import torch
import yaml

from dhkin.dh import DHRobot
from dhkin.errors import DHKinError, InputValueError

from ._cli_io import add_json, add_parser, emit, load_robot_arg

__all__ = ["reach", "register", "robot_row"]

_EXAMPLE = """\
dhkin robots
dhkin robots puma560 my_arm.yaml --json"""


def register(sub: Any) -> None:
    """Add the ``robots`` subcommand to ``sub`` (argparse's subparsers)."""
    p = add_parser(sub, "robots", "list the built-in robots as a table", _EXAMPLE)
    p.add_argument(
        "robots",
        nargs="*",
        metavar="ROBOT",
        help="built-in names or YAML paths to list (default: every built-in robot)",
    )
    add_json(p)
    p.set_defaults(handler=_run)


def reach(robot: DHRobot, *, samples: int = 4096, refine: int = 16, steps: int = 60) -> float:
    """The robot's reach: the largest distance of the tool point from the base origin, m.

    The largest over ``samples`` uniform configurations inside the joint limits (seeded, so the
    value is reproducible), and the named configurations, after ``steps`` of projected
    gradient ascent from the ``refine`` farthest of them. A lower bound that the ascent brings
    to the true maximum for the arms here (the planar 2R's is ``a1 + a2`` to 1e-9).

    Args:
        robot: A :class:`~dhkin.DHRobot` (unbatched parameters).
        samples: Random configurations drawn.
        refine: How many of the farthest ones climb further.
        steps: Gradient steps of the climb.

    Returns:
        The reach in metres, or ``inf`` for a prismatic joint without limits.
    """
    from dhkin.plot.workspace import sample_workspace

    gen = torch.Generator().manual_seed(0)
    try:
        q, _ = sample_workspace(robot, samples, generator=gen)
    except InputValueError:  # a prismatic joint without limits
        return math.inf
    lim = robot.qlim.to(torch.float64)
    lo, hi = lim[:, 0].clone(), lim[:, 1].clone()
    lo[~torch.isfinite(lo)], hi[~torch.isfinite(hi)] = -math.pi, math.pi
    if robot.configs:
        named = torch.tensor(list(robot.configs.values()), dtype=torch.float64)
        q = torch.cat((q, torch.minimum(torch.maximum(named, lo), hi)))
    origin = torch.zeros(3, dtype=torch.float64) if robot.base is None else robot.base[:3, 3]
    origin = origin.to(torch.float64).detach()
    with torch.no_grad():
        dist = (robot.fk(q)[:, :3, 3] - origin).norm(dim=-1)
    best = float(dist.max())
    x = q[dist.topk(min(refine, len(q))).indices].clone().requires_grad_(True)
    opt = torch.optim.Adam([x], lr=0.05)
    for _ in range(steps):
        d = (robot.fk(x)[:, :3, 3] - origin).norm(dim=-1)
        best = max(best, float(d.detach().max()))
        opt.zero_grad()
        (-d.sum()).backward()
        opt.step()
        with torch.no_grad():
            x.copy_(torch.minimum(torch.maximum(x, lo), hi))
    with torch.no_grad():
        best = max(best, float((robot.fk(x)[:, :3, 3] - origin).norm(dim=-1).max()))
    return best


def _description(name_or_path: str) -> str | None:
    from dhkin.robots import list_robots, robot_path

    path = robot_path(name_or_path) if name_or_path in list_robots() else Path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return None
    desc = data.get("description") if isinstance(data, dict) else None
    return desc if isinstance(desc, str) else None


def robot_row(name_or_path: str) -> dict[str, Any]:
    """One row of the table: name, joints, types, convention, reach_m, closed_form, source.

    Args:
        name_or_path: A built-in name or a YAML path.

    Returns:
        The row; ``closed_form`` is the family of :func:`dhkin.ik.closed_form_family`
        (``"2r"``, ``"3r"``, ``"puma"``, ``"ur"``) or None, ``source`` the table's description
        (None where it has none), ``reach_m`` None for an unbounded prismatic joint.
    """
    import dhkin

    robot = load_robot_arg(name_or_path)
    try:
        family: str | None = dhkin.ik.closed_form_family(robot)
    except DHKinError:
        family = None
    r = reach(robot)
    return {
        "name": robot.name,
        "joints": robot.n,
        "types": "".join("R" if rev else "P" for rev in robot.revolute),
        "convention": robot.convention,
        "reach_m": None if math.isinf(r) else round(r, 4),
        "closed_form": family,
        "source": _description(name_or_path),
    }


def _table(rows: list[dict[str, Any]]) -> str:
    head = ("name", "joints", "convention", "reach (m)", "closed-form IK", "source")
    cells = [
        (
            r["name"],
            f"{r['joints']} {r['types']}",
            r["convention"],
            "unbounded" if r["reach_m"] is None else f"{r['reach_m']:.3f}",
            f"yes ({r['closed_form']})" if r["closed_form"] else "no",
            r["source"] or "-",
        )
        for r in rows
    ]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(head)]
    lines = [head, tuple("-" * w for w in widths), *cells]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)).rstrip() for line in lines
    )


def _run(args: argparse.Namespace) -> int:
    from dhkin.robots import list_robots

    names = args.robots or list_robots()
    rows = [robot_row(name) for name in names]
    emit(args, rows, lambda: _table(rows))
    return 0
