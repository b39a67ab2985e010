"""Certified, batched validity of straight joint-space edges.

An edge ``q0 -> q0 + dq`` is sampled so that no capsule point moves more than ``resolution``
metres between neighbouring samples (the bound of :meth:`CollisionModel.motion_bound`). Since the
clearance ``c`` changes by at most the motion bound ``s`` of an interval, an interval whose end
clearances satisfy ``c_a > 0``, ``c_b > 0`` and ``c_a + c_b > s`` is collision free along its
whole length, not only at its samples. Intervals that fail this test although both ends are
free are bisected (all of them, over all edges, in one batched query per level) up to
``max_depth`` times; one still uncertain is treated as blocked. Edge checks are therefore
conservative: a reported free edge is free everywhere (up to rounding), but an edge that grazes
an obstacle within about ``resolution / 2**max_depth`` may be rejected.
"""

from __future__ import annotations

import numpy as np
import torch

from .model import CollisionModel

__all__ = ["EdgeChecker"]


class EdgeChecker:
    """Batched certified edge checks against one :class:`CollisionModel`.

    Args:
        model: The robot and scene.
        resolution: Largest capsule-point motion between neighbouring samples (m).
        max_depth: Bisection levels of uncertain intervals.

    Attributes:
        calls: Batched clearance queries made so far.
        evaluations: Configurations evaluated so far.
        last_ends: (E, 2) clearance of the start and end of each edge of the last :meth:`check`.
    """

    def __init__(self, model: CollisionModel, resolution: float, max_depth: int = 8) -> None:
        self.model = model
        self.resolution = float(resolution)
        self.max_depth = int(max_depth)
        self.calls = 0
        self.evaluations = 0
        self.last_ends = np.zeros((0, 2))

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """Clearance (m) of configurations (S, n), exact below ``resolution``."""
        self.calls += 1
        self.evaluations += len(q)
        qt = torch.from_numpy(np.ascontiguousarray(q)).to(self.model.dtype)
        c = self.model.clearance(qt, exact_below=self.resolution)
        return c.to(torch.float64).numpy()

    def valid(self, q: np.ndarray) -> np.ndarray:
        """Whether configurations (S, n) are free, (S,) bool."""
        return self.clearance(q) > 0

    def check(self, q0: np.ndarray, dq: np.ndarray, *, max_depth: int | None = None) -> np.ndarray:
        """Certified free fraction of each edge ``q0 + t dq``, t in [0, 1].

        Args:
            q0: Edge starts, (E, n).
            dq: Edge displacements, (E, n) (continuous joints already the short way).
            max_depth: Bisection levels for this call (default: the checker's); fewer make
                the check cheaper and more conservative.

        Returns:
            (E,) the largest ``t`` such that ``[0, t]`` is certified free (1.0 for a free edge,
            0.0 if the start itself is blocked or its first interval cannot be certified).
        """
        E = len(q0)
        if E == 0:
            return np.zeros(0)
        bound = self.model.motion_bound(dq)  # (E,) m over the whole edge
        m = np.maximum(1, np.ceil(bound / self.resolution)).astype(np.int64)  # intervals
        counts = m + 1
        starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
        eid = np.repeat(np.arange(E), counts)
        k = np.arange(len(eid)) - starts[eid]
        t = k / m[eid]
        c = self.clearance(q0[eid] + t[:, None] * dq[eid])
        self.last_ends = np.stack((c[starts], c[starts + m]), axis=1)
        left = np.flatnonzero(k < m[eid])  # sample index of each interval's left end
        ie = eid[left]
        lo, hi = t[left], t[left + 1]
        cl, cr = c[left], c[left + 1]
        s = bound[ie] / m[ie]
        # An edge with a blocked interval is not refined further: its free fraction ends at its
        # first interval that is not certified. Only edges that may still be entirely free are
        # refined, so refinement never chases the contact point of a blocked edge.
        first_bad = np.full(E, np.inf)
        levels = self.max_depth if max_depth is None else int(max_depth)
        for depth in range(levels + 1):
            bad = (cl <= 0) | (cr <= 0)
            uncertain = ~bad & (cl + cr <= s)
            if depth == levels:
                bad |= uncertain
            blocked = np.zeros(E, dtype=bool)
            blocked[ie[bad]] = True
            blocked |= np.isfinite(first_bad)
            open_ = uncertain & ~blocked[ie]
            stop = (bad | uncertain) & blocked[ie]
            np.minimum.at(first_bad, ie[stop], lo[stop])
            if not open_.any():
                break
            ie, lo, hi, cl, cr, s = ie[open_], lo[open_], hi[open_], cl[open_], cr[open_], s[open_]
            mid = 0.5 * (lo + hi)
            cm = self.clearance(q0[ie] + mid[:, None] * dq[ie])
            ie = np.concatenate((ie, ie))
            lo, hi = np.concatenate((lo, mid)), np.concatenate((mid, hi))
            cl, cr = np.concatenate((cl, cm)), np.concatenate((cm, cr))
            s = np.concatenate((s, s)) * 0.5
        return np.minimum(first_bad, 1.0)
