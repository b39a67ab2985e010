"""The grinding tool: a straight shank along the last link carrying a disc at its end.

The shank continues the last link of the planar arm by :data:`SHANK_LENGTH` (the robot's tool
transform ``Tx(SHANK_LENGTH)``), so the tool point, the origin of ``fk(q)``, is the disc's
centre. The disc is a circle of radius :data:`DISC_RADIUS` in the arm's plane; only it may
touch the workpiece. The collision capsules are the links (the table's ``radius``) and the
shank (radius :data:`SHANK_RADIUS`), from frame ``n`` to the tool point.
"""

from __future__ import annotations

import torch

from dhkin import DHRobot
from dhkin.errors import InputValueError

from ._array import Array, namespace

__all__ = [
    "DISC_RADIUS",
    "SHANK_LENGTH",
    "SHANK_RADIUS",
    "capsule_radii",
    "capsules",
    "with_tool",
]

SHANK_LENGTH = 0.10
"""Length of the shank beyond the last link, m."""
SHANK_RADIUS = 0.005
"""Collision radius of the shank, m."""
DISC_RADIUS = 0.01
"""Radius of the grinding disc, centred at the tool point, m."""


def with_tool(robot: DHRobot) -> DHRobot:
    """The arm with the shank as its tool transform ``Tx(SHANK_LENGTH)``.

    Args:
        robot: A planar arm without a tool (``planar2r``), unbatched or batched parameters.

    Returns:
        The same arm with ``tool = Tx(SHANK_LENGTH)`` in its parameters' dtype.

    Raises:
        InputValueError: The robot already has a tool.
    """
    if robot.tool is not None:
        raise InputValueError(
            f"robot: {robot.name!r} already has a tool; the grinding shank is its tool"
        )
    tool = torch.eye(4, dtype=robot.a.dtype)
    tool[0, 3] = SHANK_LENGTH
    return robot.replace(tool=tool)


def capsule_radii(robot: DHRobot) -> list[float]:
    """Capsule radii, links first, then the shank: ``n + 1`` floats in m."""
    return [float(r) for r in robot.radius.reshape(-1)[: robot.n]] + [SHANK_RADIUS]


def capsules(origins: Array, tool_point: Array) -> tuple[Array, Array]:
    """Capsule core segments from the frame origins and the tool point.

    Args:
        origins: Origins of ``fk_all`` frames 0..n, (B, n + 1, 2) m (planar).
        tool_point: The disc centre, (B, 2) m.

    Returns:
        ``(p0, p1)``, each (B, n + 1, 2): link i spans origins i-1 -> i; the last row is the
        shank, from origin n to the tool point.
    """
    xp = namespace(origins, tool_point)
    p0 = origins
    p1 = xp.concat((origins[:, 1:], tool_point[:, None, :]), 1)
    return p0, p1
