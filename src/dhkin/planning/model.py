"""``CollisionModel``: a robot and a fixed scene, prepared for many fast validity queries.

It computes the same capsule model and distances as :func:`dhkin.planning.distance`, without
gradients, reduced to one *clearance* per configuration, and with the geometry in
structure-of-arrays form (:mod:`dhkin.planning._kernels`) so that thousands of configurations
cost a few dozen tensor operations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

from ..dh import DHRobot
from . import _kernels as kern
from .collision import (
    Obstacles,
    _check_pairs,
    _check_tool_radius,
    _link_lengths,
    _obstacle_list,
)
from .collision import self_collision_pairs as _default_pairs
from .geometry import Box, HalfSpace, Sphere

__all__ = ["CollisionModel"]

Tensor = torch.Tensor


def _cols(rows: list[Tensor], dtype: torch.dtype) -> Tensor:
    """(3, O) coordinates-first stack of (3,) vectors."""
    return torch.stack([r.detach().to(dtype) for r in rows], dim=1).contiguous()


def _view(t: Tensor) -> Tensor:
    """(..., O) obstacle parameters viewed as (..., 1, 1, O) against (…, S, m, 1) segments."""
    return t.unsqueeze(-2).unsqueeze(-2)


class CollisionModel:
    """A robot and a fixed scene, prepared for many fast validity queries (no gradients).

    The *clearance* of a configuration is ``min(d_env - margin, (d_self - margin) / 2)`` over
    all capsule-obstacle distances ``d_env`` (and self-collision pairs ``d_self`` if enabled),
    in m; the configuration is valid exactly when it is positive. (A self pair's distance is
    halved because both of its capsules move: the bound of :meth:`motion_bound` then holds for
    it too.) :meth:`closest` reports the unhalved signed distance and what it is between.
    :meth:`motion_bound` bounds how far any capsule point moves along a straight joint motion,
    hence how much the clearance can change: this is what certifies whole edges in the planner.

    Args:
        robot: The robot (unbatched D-H parameters).
        obstacles: An obstacle or a sequence of them.
        margin: Required clearance (m).
        self_collision: Include the pairs of :func:`~dhkin.planning.self_collision_pairs`
            (for this ``margin`` and ``qlim``).
        self_collision_pairs: Capsule index pairs (0-based) to check instead; giving them turns
            the self-collision check on (``[]``: none).
        tool_radius: Radius of an optional tool capsule (m).
        dtype: Dtype of the computation.
        qlim: Optional (n, 2) joint limits replacing ``robot.qlim`` for the motion bound
            (prismatic joints need finite ones).

    Attributes:
        pairs: The self-collision pairs checked, 0-based capsule indices (``[]`` if none).
        lipschitz: (n,) m per rad or m, the bound of :meth:`motion_bound`.

    Example:
        >>> import dhkin, torch
        >>> from dhkin.planning import CollisionModel, Sphere
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=0.5, radius=0.03)] * 2)
        >>> model = CollisionModel(arm, [Sphere([1.5, 0.0, 0.0], 0.2)])
        >>> model.clearance(torch.zeros(3, 2, dtype=torch.float64))
        tensor([0.2700, 0.2700, 0.2700], dtype=torch.float64)
    """

    def __init__(
        self,
        robot: DHRobot,
        obstacles: Obstacles | None,
        *,
        margin: float = 0.0,
        self_collision: bool = False,
        self_collision_pairs: Sequence[tuple[int, int]] | None = None,
        tool_radius: float | None = None,
        dtype: torch.dtype = torch.float64,
        qlim: object = None,
    ) -> None:
        self.robot = robot
        self.obstacles = _obstacle_list(obstacles)
        self.margin = float(margin)
        self.tool_radius = tool_radius
        self.dtype = dtype
        obs = self.obstacles
        sph = [o for o in obs if isinstance(o, Sphere)]
        box = [o for o in obs if isinstance(o, Box)]
        hs = [o for o in obs if isinstance(o, HalfSpace)]
        # obstacle index of each distance column of clearance (spheres, half-spaces, boxes)
        self._columns = [
            i for kind in (Sphere, HalfSpace, Box) for i, o in enumerate(obs) if isinstance(o, kind)
        ]
        self._sphere: tuple[Tensor, Tensor] | None = None
        if sph:
            radii = torch.stack([o.radius.detach().to(dtype) for o in sph])
            self._sphere = (_view(_cols([o.center for o in sph], dtype)), radii)
        self._box: tuple[Tensor, Tensor | None, Tensor, Tensor] | None = None
        if box:
            rot = torch.stack([o.rotation.detach().to(dtype) for o in box], dim=-1)
            eye = torch.eye(3, dtype=dtype).unsqueeze(-1)
            R = None if bool((rot == eye).all()) else rot.contiguous()  # (3, 3, O)
            h = _cols([o.half_extents for o in box], dtype)
            self._box = (_cols([o.center for o in box], dtype), R, h, h.norm(dim=0))
        self._half: tuple[Tensor, Tensor] | None = None
        if hs:
            offs = torch.stack([o.offset.detach().to(dtype) for o in hs])
            self._half = (_view(_cols([o.normal for o in hs], dtype)), offs)
        if tool_radius is not None:
            _check_tool_radius(robot, tool_radius)
        r = torch.tensor([link.radius for link in robot.links], dtype=dtype)
        if tool_radius is not None:
            r = torch.cat((r, r.new_tensor([float(tool_radius)])))
        self._radius = r
        self._r = (r + self.margin).unsqueeze(-1)  # (m, 1)
        if self_collision_pairs is not None:
            m = robot.n + (tool_radius is not None)
            self.pairs = _check_pairs(self_collision_pairs, m, "self_collision_pairs")
        elif self_collision:
            self.pairs = _default_pairs(
                robot, tool_radius=tool_radius, margin=self.margin, qlim=qlim
            )
        else:
            self.pairs = []
        if self.pairs:
            self._pi = torch.tensor([p[0] for p in self.pairs])
            self._pj = torch.tensor([p[1] for p in self.pairs])
            self._pr = r[self._pi] + r[self._pj] + self.margin
        lengths = _link_lengths(robot, qlim)
        if tool_radius is not None:
            assert robot.tool is not None  # checked above
            lengths.append(float(robot.tool[..., :3, 3].detach().norm(dim=-1).max()))
        tail = np.cumsum(np.asarray(lengths[::-1]))[::-1]  # reach beyond joint j
        self.lipschitz = np.where(np.asarray(robot.revolute), tail[: robot.n], 1.0)
        """(n,) m per rad (revolute) or 1 (prismatic): the bound of :meth:`motion_bound`."""

    def motion_bound(self, dq: np.ndarray) -> np.ndarray:
        """Upper bound on any capsule point's displacement along straight joint motions.

        A revolute joint moves a point by at most its distance from the joint axis times the
        angle, and that distance is at most the summed lengths of the links beyond the joint.

        Args:
            dq: Joint displacements, (..., n) rad or m.

        Returns:
            (...) bound in m: ``sum_j L_j |dq_j|``.
        """
        return np.abs(dq) @ self.lipschitz

    def _segments(self, q: Tensor) -> tuple[Tensor, Tensor]:
        """Capsule segments of (S, n) configurations as (3, S, m) start and end points."""
        T = self.robot.fk_all(q, check=False)  # (S, n + 1, 4, 4)
        o = T[..., :3, 3].movedim(-1, 0)  # (3, S, n + 1)
        p0, p1 = o[..., :-1], o[..., 1:]
        if self.tool_radius is not None:
            assert self.robot.tool is not None
            tp = self.robot.tool[..., :3, 3].to(T)
            tip = (T[:, -1, :3, :3] @ tp.unsqueeze(-1)).squeeze(-1).movedim(-1, 0) + o[..., -1]
            p0 = torch.cat((p0, o[..., -1:]), dim=-1)
            p1 = torch.cat((p1, tip.unsqueeze(-1)), dim=-1)
        return p0, p1

    def clearance(self, q: Tensor, *, exact_below: float = math.inf) -> Tensor:
        """Clearance of each configuration (see the class docstring), no gradients.

        Args:
            q: Joint values, (..., n), in the model's dtype.
            exact_below: Capsule-box distances are computed exactly only where a cheap lower
                bound (the bounding sphere, or the box field at the segment's midpoint minus
                half its length) is below this value (m); elsewhere the bound is used. The
                result is then a lower bound on the clearance, exact wherever it is below
                ``exact_below`` -- all that certified edge checks need. Penetration depths of
                boxes are not exact here (any value <= 0 marks a collision).

        Returns:
            (...) clearance in m; ``+inf`` for an empty scene without self pairs.
        """
        batch = q.shape[:-1]
        with torch.no_grad():
            p0, p1 = self._segments(q.reshape(-1, self.robot.n))
            best = torch.full(p0.shape[1:2], math.inf, dtype=q.dtype, device=q.device)
            if self._sphere is not None or self._box is not None or self._half is not None:
                d = self._obstacle_distances(p0, p1, exact_below)
                best = (d - self._r).flatten(-2).amin(dim=-1)
            if self.pairs:
                i, j = self._pi, self._pj
                ds = kern.seg_seg(p0[..., i], p1[..., i], p0[..., j], p1[..., j])
                best = torch.minimum(best, 0.5 * (ds - self._pr).amin(dim=-1))
        return best.reshape(batch)

    def _obstacle_distances(self, p0: Tensor, p1: Tensor, exact_below: float) -> Tensor:
        """Segment-axis distances (S, m, O) of segments (3, S, m) to every obstacle, in order."""
        a, b = p0.unsqueeze(-1), p1.unsqueeze(-1)  # (3, S, m, 1) against (3, 1, 1, O)
        parts = []
        if self._sphere is not None:
            parts.append(kern.seg_sphere(a, b, *self._sphere))
        if self._half is not None:
            parts.append(kern.seg_halfspace(a, b, *self._half))
        if self._box is not None:
            parts.append(self._box_distance(a, b, exact_below))
        return parts[0] if len(parts) == 1 else torch.cat(parts, dim=-1)

    def closest(self, q: Tensor) -> tuple[float, str]:
        """The smallest signed distance at one configuration, and what it is between.

        Args:
            q: Joint values, (n,) in the model's dtype.

        Returns:
            ``(d, what)``: the smallest capsule-obstacle or self-pair distance in m (without the
            margin, as :func:`~dhkin.planning.distance` and
            :func:`~dhkin.planning.self_distance` give it), and a description such as
            ``"link 2 and obstacle 0"`` or ``"self-collision of links 3 and 5"`` (links
            1-based, the tool capsule ``"tool"``; obstacles 0-based in the given order);
            ``(inf, "nothing")`` for an empty model.
        """

        def link(k: int) -> str:
            return "tool" if k == self.robot.n else f"link {k + 1}"

        best, what = math.inf, "nothing"
        with torch.no_grad():
            p0, p1 = self._segments(q.reshape(1, self.robot.n))
            if self._columns:
                d = self._obstacle_distances(p0, p1, math.inf)
                d = (d - self._radius.unsqueeze(-1))[0]  # (m, O)
                k = int(d.argmin())
                ci, co = divmod(k, d.shape[-1])
                best, what = float(d[ci, co]), f"{link(ci)} and obstacle {self._columns[co]}"
            if self.pairs:
                i, j = self._pi, self._pj
                ds = kern.seg_seg(p0[..., i], p1[..., i], p0[..., j], p1[..., j])[0]
                ds = ds - (self._radius[i] + self._radius[j])
                k = int(ds.argmin())
                if float(ds[k]) < best:
                    pi, pj = self.pairs[k]
                    best = float(ds[k])
                    names = sorted((pi + 1, pj + 1))
                    what = (
                        f"self-collision of link {names[0]} and the tool"
                        if names[1] > self.robot.n
                        else f"self-collision of links {names[0]} and {names[1]}"
                    )
        return best, what

    def _box_distance(self, a: Tensor, b: Tensor, exact_below: float) -> Tensor:
        """Segment-box distances (S, m, O): exact where the lower bound minus r is small."""
        assert self._box is not None
        c, R, h, hn = self._box
        cv, hv = _view(c), _view(h)
        Rv = None if R is None else _view(R)
        S, m = a.shape[1], a.shape[2]
        O = c.shape[-1]
        if math.isinf(exact_below) or S * m * O <= 256:
            return kern.seg_box(a, b, cv, Rv, hv, inside=False)
        u = b - a
        lb = kern.box_sdf(kern.to_frame(0.5 * (a + b), cv, Rv), hv) - 0.5 * torch.sqrt(
            kern.dot(u, u)
        )
        lb = torch.maximum(lb, kern.seg_sphere(a, b, cv, hn))
        idx = ((lb - self._r) < exact_below).flatten().nonzero().squeeze(-1)
        if idx.numel() == 0:
            return lb
        k = idx % O
        A = a.expand(3, S, m, O).reshape(3, -1)[:, idx]
        B = b.expand(3, S, m, O).reshape(3, -1)[:, idx]
        Rk = None if R is None else R[..., k]
        exact = kern.seg_box(A, B, c[:, k], Rk, h[:, k], inside=False)
        return lb.flatten().index_copy(0, idx, exact).reshape(lb.shape)

    def clearance_np(self, q: np.ndarray, *, exact_below: float = math.inf) -> np.ndarray:
        """:meth:`clearance` of a NumPy batch (..., n) -> (...) float64."""
        qt = torch.from_numpy(np.ascontiguousarray(q, dtype=np.float64)).to(self.dtype)
        return self.clearance(qt, exact_below=exact_below).to(torch.float64).numpy()

    def valid(self, q: Tensor) -> Tensor:
        """Whether each configuration is collision free with the margin, (...) bool."""
        return self.clearance(q) > 0
