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

Self-collision. Capsules ``i < j`` are *adjacent*, and not checked against each other, when the
links between them, each at its shortest over its joint range, add up to no more than
``r_i + r_j + margin``: their facing end points are then within the sum of the radii (and the
margin) of each other in some or every configuration *by construction*, so a check would only
report the joint that connects them. Consecutive capsules (which share a joint) are the case of
no link between. A short link counts as a joint: the Panda's 0.0825 m elbow offset joins its
upper arm and forearm. A prismatic link counts at its shortest extension, as a quill that slides
through the link before it (the SCARA). Every other pair is checked
(:func:`self_collision_pairs`); ``pairs=`` / ``self_collision_pairs=`` replace that list.
"""

from __future__ import annotations

import math
import operator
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


def _check_tool_radius(robot: DHRobot, tool_radius: float) -> None:
    """A tool capsule needs a tool and a radius >= 0."""
    if robot.tool is None:
        raise InputValueError("tool_radius: the robot has no tool, so no tool capsule")
    try:
        r = float(tool_radius)
    except (TypeError, ValueError):
        r = math.nan
    if not (math.isfinite(r) and r >= 0):
        raise InputValueError(f"tool_radius: expected a finite number >= 0, got {tool_radius!r}")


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
        _check_tool_radius(robot, tool_radius)
        assert robot.tool is not None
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


def _limits(robot: DHRobot, qlim: object) -> list[list[float]]:
    return robot.qlim.tolist() if qlim is None else torch.as_tensor(qlim).tolist()


def _link_lengths(robot: DHRobot, qlim: object = None, *, shortest: bool = False) -> list[float]:
    """Largest (or, with ``shortest``, smallest) length of each link segment (m) over the range.

    A revolute link has one length; a prismatic link is longest at the end of its limits
    farthest from ``d + offset + q = 0``, and shortest where that is nearest zero.

    Args:
        robot: The robot (unbatched parameters).
        qlim: Optional (n, 2) limits replacing ``robot.qlim`` (for prismatic joints).
        shortest: Return the smallest lengths instead of the largest.
    """
    lim = _limits(robot, qlim)
    out = []
    for i, link in enumerate(robot.links):
        a, d = _scalar(link.a, "a"), _scalar(link.d, "d")
        if link.revolute:
            dd = abs(d)
        else:
            off = _scalar(link.offset, "offset")
            lo, hi = d + off + lim[i][0], d + off + lim[i][1]
            if shortest:
                dd = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
            else:
                dd = max(abs(lo), abs(hi))
        out.append(math.hypot(a, dd))
    return out


def self_collision_pairs(
    robot: DHRobot,
    *,
    tool_radius: float | None = None,
    margin: float = 0.0,
    qlim: object = None,
) -> list[tuple[int, int]]:
    """Capsule pairs that are checked for self-collision (0-based capsule indices).

    Capsules ``i < j`` are *adjacent*, and skipped, when the links between them, each at its
    shortest, add up to at most ``r_i + r_j + margin``: their facing end points are then that
    close by construction (consecutive capsules share a joint; a short link such as the
    Panda's 0.0825 m elbow offset acts as a joint; a prismatic link counts at its shortest
    extension). All other pairs are returned. Links folded onto each other across a longer link
    are checked. See :mod:`dhkin.planning.collision`.

    Args:
        robot: The robot (unbatched D-H parameters).
        tool_radius: Radius of the tool capsule (index ``n``) if it is part of the model (m).
        margin: The clearance that will be required (m); it widens the adjacency test as it
            widens the capsules.
        qlim: Optional (n, 2) limits replacing ``robot.qlim`` (for prismatic joints).

    Returns:
        Pairs ``(i, j)`` with ``i < j``.

    Example:
        >>> import dhkin
        >>> from dhkin.planning import self_collision_pairs
        >>> self_collision_pairs(dhkin.load_robot("panda"))[:4]
        [(0, 3), (0, 4), (0, 5), (0, 6)]
    """
    lengths = _link_lengths(robot, qlim, shortest=True)
    radii = robot.radius.tolist()
    if tool_radius is not None:
        _check_tool_radius(robot, tool_radius)
        assert robot.tool is not None
        tp = robot.tool[..., :3, 3]
        lengths.append(float(tp.detach().norm(dim=-1).min()))
        radii.append(float(tool_radius))
    m = len(lengths)
    pairs = []
    for i in range(m):
        for j in range(i + 2, m):
            if math.fsum(lengths[i + 1 : j]) > radii[i] + radii[j] + margin:
                pairs.append((i, j))
    return pairs


def _check_pairs(pairs: object, m: int, name: str) -> list[tuple[int, int]]:
    """Validate a capsule pair list: pairs of distinct indices in ``[0, m)``.

    Args:
        pairs: A sequence of index pairs (or an (k, 2) integer array or tensor).
        m: Number of capsules.
        name: Argument name used in error messages.

    Returns:
        The pairs as a list of ``(int, int)`` tuples.
    """
    if isinstance(pairs, torch.Tensor):
        pairs = pairs.tolist()
    try:
        items = list(pairs)  # type: ignore[call-overload]
    except TypeError:
        raise InputValueError(
            f"{name}: expected a sequence of capsule index pairs, got {type(pairs).__name__}"
        ) from None
    out = []
    for k, p in enumerate(items):
        try:
            i, j = (operator.index(v) for v in p)
        except (TypeError, ValueError):
            raise InputValueError(
                f"{name}[{k}]: expected a pair of integer capsule indices, got {p!r}"
            ) from None
        if not (0 <= i < m and 0 <= j < m) or i == j:
            raise InputValueError(
                f"{name}[{k}]: expected two different capsule indices in [0, {m}), got ({i}, {j})"
            )
        out.append((i, j))
    return out


_default_pairs = self_collision_pairs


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
        pairs: Capsule index pairs (0-based); default :func:`self_collision_pairs`.
        tool_radius: Radius of an optional tool capsule (m).
        check: Check q for NaN and Inf.

    Returns:
        (..., n_pairs) signed distances in m (segment distance minus both radii).

    Example:
        >>> import dhkin
        >>> from dhkin.planning import self_distance
        >>> panda = dhkin.load_robot("panda")
        >>> round(float(self_distance(panda, panda.config("qr")).min()), 3)
        0.166
    """
    m = robot.n + (tool_radius is not None)
    if pairs is None:
        prs = _default_pairs(robot, tool_radius=tool_radius)
    else:
        prs = _check_pairs(pairs, m, "pairs")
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
    self_collision_pairs: Sequence[tuple[int, int]] | None = None,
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
            :func:`self_collision_pairs` (with this ``margin``) against each other.
        self_collision_pairs: Capsule index pairs (0-based) to check instead of the default
            ones; giving them turns the self-collision check on (``[]``: no pairs).
        tool_radius: Radius of an optional tool capsule (m).
        check: Check q for NaN and Inf.

    Returns:
        Bool tensor (...).
    """
    with torch.no_grad():
        d = distance(robot, q, obstacles, tool_radius=tool_radius, check=check)
        hit = (d <= margin).flatten(-2).any(dim=-1)
        if self_collision or self_collision_pairs is not None:
            if self_collision_pairs is None:
                prs = _default_pairs(robot, tool_radius=tool_radius, margin=margin)
            else:
                m = robot.n + (tool_radius is not None)
                prs = _check_pairs(self_collision_pairs, m, "self_collision_pairs")
            ds = self_distance(robot, q, pairs=prs, tool_radius=tool_radius, check=False)
            hit = hit | (ds <= margin).any(dim=-1)
    return hit
