"""The seed course's PUMA 560 table, written out once for the tests.

It is kept independent of the YAML table in ``src/dhkin/robots`` (tests check the built-in
robot against it): alpha -90/0/90/-90/90/0 deg, a2 = 431.8 mm, d2 = 149.09 mm,
d4 = 433.07 mm, d6 = 56.25 mm, and the seed's joint ranges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import dhkin

DEG = math.pi / 180.0
ALPHA_DEG = (-90.0, 0.0, 90.0, -90.0, 90.0, 0.0)
A = (0.0, 0.4318, 0.0, 0.0, 0.0, 0.0)
D = (0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625)
LIMITS_DEG = ((-160, 160), (-225, 45), (-45, 225), (-110, 170), (-100, 100), (-266, 266))
SEED_QLIM = tuple((lo * DEG, hi * DEG) for lo, hi in LIMITS_DEG)  # rad


def seed_puma(
    *,
    qlim: Sequence[tuple[float, float]] | None = None,
    radius: float | None = None,
    d: Sequence[float] = D,
    a: Sequence[float] = A,
    **robot: Any,
) -> dhkin.DHRobot:
    """The seed PUMA 560 (standard D-H, m and rad).

    Args:
        qlim: Joint limits (rad) per joint; None for continuous joints (``SEED_QLIM``: the
            seed's ranges).
        radius: Collision radius of every link, m (None: the default).
        d, a: Replacement ``d`` and ``a`` columns.
        **robot: Further :class:`dhkin.DHRobot` arguments (base, tool, name, ...).
    """
    links = []
    for i in range(6):
        kw: dict[str, Any] = {}
        if qlim is not None:
            kw["qlim"] = qlim[i]
        if radius is not None:
            kw["radius"] = radius
        links.append(dhkin.Revolute(d=d[i], a=a[i], alpha=ALPHA_DEG[i] * DEG, **kw))
    robot.setdefault("name", "puma560")
    return dhkin.DHRobot(links, **robot)
