"""Robot-versus-scene collision queries, batched over configurations and differentiable.

The robot is modelled as one capsule per link: capsule ``i`` (1-based, as the links) spans the
origins of ``fk_all`` frames ``i - 1`` and ``i`` with radius ``robot.radius[i - 1]``. The
segment between consecutive D-H frame origins already contains both the ``d`` offset (along
``z_{i-1}``) and the length ``a`` (along ``x_i``), so a link with ``d`` and ``a`` both non-zero is
the straight segment across the corner, and a link with ``a = d = 0`` is a ball at the joint. An
optional tool capsule (``tool_radius``) spans the origin of frame ``n`` and the tool point
(origin of ``fk(q)``).

Distances are signed (m): positive when separated, ``<= 0`` on contact or overlap, as defined
in :mod:`dhkin.planning.geometry`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch

from ..dh import DHRobot
from ..errors import InputValueError
from .geometry import (
    Box,
    HalfSpace,
    Obstacle,
    Sphere,
    segment_box_distance,
    segment_halfspace_distance,
    segment_segment_distance,
    segment_sphere_distance,
)

__all__ = [
    "distance",
    "in_collision",
    "link_capsules",
    "self_collision_pairs",
    "self_distance",
]

Tensor = torch.Tensor
Obstacles = Obstacle | Sequence[Obstacle]


def _obstacle_list(obstacles: Obstacles | None) -> list[Obstacle]:
    if obstacles is None:
        return []
    obs: list[Obstacle] = [obstacles] if isinstance(obstacles, Obstacle) else list(obstacles)
    for i, o in enumerate(obs):
        if not isinstance(o, (Sphere, Box, HalfSpace)):
            raise InputValueError(
                f"obstacles[{i}]: expected a Sphere, Box or HalfSpace, got {type(o).__name__}"
            )
    return obs


def link_capsules(
    robot: DHRobot, q: Tensor, *, tool_radius: float | None = None, check: bool = True
) -> tuple[Tensor, Tensor, Tensor]:
    """The robot's collision capsules at configurations ``q``.

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m.
        tool_radius: If given, add a tool capsule of this radius (m) from frame ``n`` to the
            tool point; the robot must have a tool.
        check: Check q for NaN and Inf.

    Returns:
        ``(p0, p1, radius)``: segment start and end points, (..., m, 3) m, and radii, (m,) m,
        with ``m = n`` links, or ``n + 1`` with the tool capsule; dtype and device of q.
    """
    T = robot.fk_all(q, check=check)
    o = T[..., :3, 3]
    p0, p1 = o[..., :-1, :], o[..., 1:, :]
    r = robot.radius.to(dtype=o.dtype, device=o.device)
    if tool_radius is not None:
        if robot.tool is None:
            raise InputValueError("tool_radius: the robot has no tool, so no tool capsule")
        if not tool_radius >= 0:
            raise InputValueError(f"tool_radius: expected a value >= 0, got {tool_radius}")
        tp = robot.tool[..., :3, 3].to(o)
        tip = (T[..., -1, :3, :3] @ tp.unsqueeze(-1)).squeeze(-1) + o[..., -1, :]
        tip = tip.unsqueeze(-2)
        p0 = torch.cat((p0, o[..., -1:, :].expand_as(tip)), dim=-2)
        p1 = torch.cat((p1, tip), dim=-2)
        r = torch.cat((r, r.new_tensor([float(tool_radius)])))
    return p0, p1, r


class _Grouped:
    """Obstacles stacked by type, in one dtype and device (each group's params as (O, ...))."""

    def __init__(self, obstacles: list[Obstacle], like: Tensor, detach: bool) -> None:
        def cvt(t: Tensor) -> Tensor:
            t = t.detach() if detach else t
            return t.to(dtype=like.dtype, device=like.device)

        sph = [i for i, o in enumerate(obstacles) if isinstance(o, Sphere)]
        box = [i for i, o in enumerate(obstacles) if isinstance(o, Box)]
        hs = [i for i, o in enumerate(obstacles) if isinstance(o, HalfSpace)]
        self.order = sph + box + hs
        spheres = [o for o in obstacles if isinstance(o, Sphere)]
        boxes = [o for o in obstacles if isinstance(o, Box)]
        halves = [o for o in obstacles if isinstance(o, HalfSpace)]
        self.sphere: tuple[Tensor, Tensor] | None = None
        self.box: tuple[Tensor, Tensor, Tensor] | None = None
        self.half: tuple[Tensor, Tensor] | None = None
        if spheres:
            self.sphere = (
                torch.stack([cvt(o.center) for o in spheres]),
                torch.stack([cvt(o.radius) for o in spheres]),
            )
        if boxes:
            self.box = (
                torch.stack([cvt(o.center) for o in boxes]),
                torch.stack([cvt(o.half_extents) for o in boxes]),
                torch.stack([cvt(o.rotation) for o in boxes]),
            )
        if halves:
            self.half = (
                torch.stack([cvt(o.normal) for o in halves]),
                torch.stack([cvt(o.offset) for o in halves]),
            )
        n = len(obstacles)
        self.identity = self.order == list(range(n))
        inv = [0] * n
        for k, i in enumerate(self.order):
            inv[i] = k
        self.inverse = torch.tensor(inv, dtype=torch.long, device=like.device)

    def segment_distances(self, p0: Tensor, p1: Tensor) -> list[Tensor]:
        """Per type, segment-part distances (..., m, O_type) for segments (..., m, 3)."""
        a, b = p0.unsqueeze(-2), p1.unsqueeze(-2)
        out = []
        if self.sphere is not None:
            out.append(segment_sphere_distance(a, b, *self.sphere))
        if self.box is not None:
            out.append(segment_box_distance(a, b, *self.box))
        if self.half is not None:
            out.append(segment_halfspace_distance(a, b, *self.half))
        return out


def distance(
    robot: DHRobot,
    q: Tensor,
    obstacles: Obstacles,
    *,
    tool_radius: float | None = None,
    check: bool = True,
) -> Tensor:
    """Signed distance of every link capsule to every obstacle (differentiable).

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m.
        obstacles: An obstacle or a sequence of them.
        tool_radius: Radius of an optional tool capsule (m); see :func:`link_capsules`.
        check: Check q for NaN and Inf.

    Returns:
        (..., m, n_obstacles) signed distances in m, columns in the order of ``obstacles``;
        ``m = n`` (or ``n + 1`` with the tool capsule).

    Example:
        >>> import dhkin, torch
        >>> from dhkin.planning import Sphere, distance
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=0.5, radius=0.03)] * 2)
        >>> distance(arm, torch.zeros(2), [Sphere([1.5, 0.0, 0.0], 0.2)]).round(decimals=3)
        tensor([[0.7700],
                [0.2700]])
    """
    obs = _obstacle_list(obstacles)
    p0, p1, r = link_capsules(robot, q, tool_radius=tool_radius, check=check)
    if not obs:
        return p0.new_zeros((*p0.shape[:-1], 0))
    groups = _Grouped(obs, p0, detach=False)
    d = torch.cat(groups.segment_distances(p0, p1), dim=-1)
    if not groups.identity:
        d = d.index_select(-1, groups.inverse)
    return d - r.unsqueeze(-1)


def _scalar(value: object, name: str) -> float:
    if isinstance(value, torch.Tensor):
        if value.numel() != 1:
            raise InputValueError(f"robot: expected unbatched D-H parameters, {name} is batched")
        return float(value.detach())
    return float(value)  # type: ignore[arg-type]


def _link_lengths(robot: DHRobot, qlim: object = None) -> list[float]:
    """Largest possible length of each link segment (m) over the joint range.

    Args:
        robot: The robot (unbatched parameters).
        qlim: Optional (n, 2) limits replacing ``robot.qlim`` (for prismatic joints).
    """
    lim = robot.qlim.tolist() if qlim is None else torch.as_tensor(qlim).tolist()
    out = []
    for i, link in enumerate(robot.links):
        a, d = _scalar(link.a, "a"), _scalar(link.d, "d")
        if link.revolute:
            dd = abs(d)
        else:
            off = _scalar(link.offset, "offset")
            dd = max(abs(d + off + lim[i][0]), abs(d + off + lim[i][1]))
        out.append(math.hypot(a, dd))
    return out


def self_collision_pairs(
    robot: DHRobot, *, tool_radius: float | None = None
) -> list[tuple[int, int]]:
    """Capsule pairs that are checked for self-collision (0-based capsule indices).

    Two capsules are *adjacent*, and skipped, when they are consecutive or when every capsule
    between them has zero length (a ball at a joint): they then share an end point and always
    touch. All other pairs are returned.

    Args:
        robot: The robot.
        tool_radius: Whether a tool capsule (index ``n``) is part of the model.

    Returns:
        Pairs ``(i, j)`` with ``i < j``.
    """
    lengths = _link_lengths(robot)
    if tool_radius is not None:
        tp = robot.tool[..., :3, 3] if robot.tool is not None else torch.zeros(3)
        lengths.append(float(tp.detach().norm()))
    m = len(lengths)
    pairs = []
    for i in range(m):
        for j in range(i + 2, m):
            if any(lengths[k] > 1e-9 for k in range(i + 1, j)):
                pairs.append((i, j))
    return pairs


def self_distance(
    robot: DHRobot,
    q: Tensor,
    *,
    pairs: Sequence[tuple[int, int]] | None = None,
    tool_radius: float | None = None,
    check: bool = True,
) -> Tensor:
    """Signed distance between pairs of the robot's own capsules (differentiable).

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m.
        pairs: Capsule index pairs; default :func:`self_collision_pairs`.
        tool_radius: Radius of an optional tool capsule (m).
        check: Check q for NaN and Inf.

    Returns:
        (..., n_pairs) signed distances in m (segment distance minus both radii).
    """
    prs = list(self_collision_pairs(robot, tool_radius=tool_radius) if pairs is None else pairs)
    p0, p1, r = link_capsules(robot, q, tool_radius=tool_radius, check=check)
    if not prs:
        return p0.new_zeros((*p0.shape[:-2], 0))
    i = torch.tensor([p[0] for p in prs], device=p0.device)
    j = torch.tensor([p[1] for p in prs], device=p0.device)
    d = segment_segment_distance(
        p0.index_select(-2, i),
        p1.index_select(-2, i),
        p0.index_select(-2, j),
        p1.index_select(-2, j),
    )
    return d - r[i] - r[j]


def in_collision(
    robot: DHRobot,
    q: Tensor,
    obstacles: Obstacles,
    *,
    margin: float = 0.0,
    self_collision: bool = False,
    tool_radius: float | None = None,
    check: bool = True,
) -> Tensor:
    """Whether each configuration collides (a capsule within ``margin`` of an obstacle).

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m.
        obstacles: An obstacle or a sequence of them.
        margin: Required clearance in m: a distance ``<= margin`` counts as a collision.
        self_collision: Also check the non-adjacent capsule pairs of
            :func:`self_collision_pairs` against each other.
        tool_radius: Radius of an optional tool capsule (m).
        check: Check q for NaN and Inf.

    Returns:
        Bool tensor (...).
    """
    with torch.no_grad():
        d = distance(robot, q, obstacles, tool_radius=tool_radius, check=check)
        hit = (d <= margin).flatten(-2).any(dim=-1)
        if self_collision:
            ds = self_distance(robot, q, tool_radius=tool_radius, check=False)
            hit = hit | (ds <= margin).any(dim=-1)
    return hit
