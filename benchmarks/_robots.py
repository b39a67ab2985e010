"""Setup shared by the benchmarks: random joints inside the limits, and a peer's copy of a table."""

from __future__ import annotations

import math
from typing import Any

import torch

import dhkin


def random_q(
    robot: dhkin.DHRobot, batch: int, *, seed: int, dtype: torch.dtype = torch.float64
) -> torch.Tensor:
    """Joints uniform inside the limits, (batch, n), drawn in float64 from ``seed``.

    Continuous revolute joints draw from [-pi, pi], prismatic joints without limits from
    [-1, 1] m.
    """
    lim = robot.qlim.clone()
    for i, revolute in enumerate(robot.revolute):
        if not bool(torch.isfinite(lim[i]).all()):
            lim[i] = torch.tensor([-math.pi, math.pi] if revolute else [-1.0, 1.0])
    g = torch.Generator().manual_seed(seed)
    u = torch.rand(batch, robot.n, generator=g, dtype=torch.float64)
    return (lim[:, 0] + u * (lim[:, 1] - lim[:, 0])).to(dtype)


def rtb_robot(robot: dhkin.DHRobot) -> Any:
    """The same D-H table in Robotics Toolbox for Python: joint types, convention, offsets,
    limits, base and tool (constant parameters only)."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    modified = robot.convention == "modified"
    links = []
    for i, revolute in enumerate(robot.revolute):
        # the joint variable is added to theta (revolute) or d (prismatic), plus offset
        base = robot.theta[i] if revolute else robot.d[i]
        kw: dict[str, Any] = {
            "a": float(robot.a[i]),
            "alpha": float(robot.alpha[i]),
            "offset": float(base + robot.offset[i]),
        }
        lim = robot.qlim[i]
        if bool(torch.isfinite(lim).all()):
            kw["qlim"] = lim.tolist()
        if revolute:
            cls = rtb.RevoluteMDH if modified else rtb.RevoluteDH
            links.append(cls(d=float(robot.d[i]), **kw))
        else:
            cls = rtb.PrismaticMDH if modified else rtb.PrismaticDH
            links.append(cls(theta=float(robot.theta[i]), **kw))
    extra: dict[str, Any] = {}
    if robot.base is not None:
        extra["base"] = SE3(robot.base.detach().double().numpy(), check=False)
    if robot.tool is not None:
        extra["tool"] = SE3(robot.tool.detach().double().numpy(), check=False)
    return rtb.DHRobot(links, name=robot.name, **extra)
