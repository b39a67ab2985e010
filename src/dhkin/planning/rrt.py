"""RRT-Connect (Kuffner and LaValle, 2000) with batched edge checks.

Two trees grow from the start and the goal. Each round draws a batch of uniform samples; for
every sample the active tree takes one step of at most ``step`` toward it from its nearest
node (*extend*), and the other tree greedily runs toward the new node (*connect*). All extend
edges and all connect lines of a round are checked together, in one batched certified edge
query (:mod:`dhkin.planning._edges`): the connect line of a sample is checked speculatively,
before its extend edge is known to be free, and discarded if that edge is blocked. The valid
prefix of a connect line is added to the other tree as a chain of nodes ``step`` apart, as
repeated RRT-Connect extensions would. The trees then swap roles.

Round 0 checks the straight edge from start to goal. The batch grows from ``batch_min`` to
``batch`` samples per round as rounds pass, so easy queries stay cheap and hard ones get more
samples per batched query.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ._edges import EdgeChecker
from ._space import JointSpace

__all__ = ["RRTOutcome", "rrt_connect"]


class _Tree:
    """Nodes (N, n) and parent indices in growable NumPy arrays."""

    def __init__(self, root: np.ndarray, cap: int = 256) -> None:
        self.nodes = np.empty((cap, root.shape[0]))
        self.parent = np.empty(cap, dtype=np.int64)
        self.nodes[0] = root
        self.parent[0] = -1
        self.size = 1

    def add(self, points: np.ndarray, parents: np.ndarray) -> np.ndarray:
        k = len(points)
        need = self.size + k
        if need > len(self.nodes):
            cap = max(need, 2 * len(self.nodes))
            self.nodes = np.concatenate(
                (self.nodes, np.empty((cap - len(self.nodes), self.nodes.shape[1])))
            )
            self.parent = np.concatenate(
                (self.parent, np.empty(cap - len(self.parent), dtype=np.int64))
            )
        idx = np.arange(self.size, need)
        self.nodes[idx] = points
        self.parent[idx] = parents
        self.size = need
        return idx

    def nearest(self, x: np.ndarray, space: JointSpace) -> np.ndarray:
        d = space.diff(self.nodes[None, : self.size], x[:, None])
        return np.einsum("kij,kij->ki", d, d).argmin(axis=1)

    def branch(self, i: int) -> np.ndarray:
        """Nodes from the root to node i, (K, n)."""
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parent[i])
        return self.nodes[out[::-1]]


@dataclass(frozen=True)
class RRTOutcome:
    """What :func:`rrt_connect` found.

    Attributes:
        path: Waypoints (K, n) from start to goal (continuous joints in [-pi, pi)), or None.
        samples: Random samples drawn (the iterations).
        rounds: Batched rounds run (round 0 is the direct start-goal edge).
        nodes: Tree nodes in both trees.
        reason: Why no path was found ("" on success).
    """

    path: np.ndarray | None
    samples: int
    rounds: int
    nodes: int
    reason: str


def _chain(
    space: JointSpace,
    tree: _Tree,
    parent: int,
    q0: np.ndarray,
    dq: np.ndarray,
    frac: float,
    step: float,
) -> int:
    """Add the free prefix ``q0 + t dq, t <= frac`` to the tree as nodes ``step`` apart."""
    length = float(np.sqrt(dq @ dq)) * frac
    if length <= 1e-12:
        return parent
    k = int(np.ceil(length / step - 1e-9))
    t = frac * np.arange(1, k + 1) / k
    pts = space.canon(q0 + t[:, None] * dq)
    idx = tree.add(pts, np.concatenate(([parent], np.arange(tree.size, tree.size + k - 1))))
    return int(idx[-1])


def rrt_connect(
    space: JointSpace,
    checker: EdgeChecker,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    rng: np.random.Generator,
    step: float,
    batch: int = 32,
    batch_min: int = 4,
    deadline: float,
    max_samples: int,
    direct: float | None = None,
) -> RRTOutcome:
    """Plan a path between two free configurations with batched RRT-Connect.

    Args:
        space: The joint space.
        checker: Certified edge checks of the scene.
        start: Start configuration, (n,), free and inside the limits.
        goal: Goal configuration, (n,), free and inside the limits.
        rng: Random generator (the only source of randomness).
        step: Largest joint-space step of an extension (rad / m).
        batch: Largest number of samples per round.
        batch_min: Samples in round 1; doubled every two rounds up to ``batch``.
        deadline: ``time.perf_counter()`` value at which to give up.
        max_samples: Largest number of samples to draw.
        direct: The certified free fraction of the straight start-goal edge, if already known.

    Returns:
        The outcome; ``path`` is None when the budget ran out.
    """
    start, goal = space.canon(start), space.canon(goal)
    ta, tb = _Tree(start), _Tree(goal)
    # round 0: the straight edge
    dq = space.diff(start, goal)
    frac = float(checker.check(start[None], dq[None])[0]) if direct is None else direct
    if frac >= 1.0:
        return RRTOutcome(np.stack((start, goal)), 0, 0, 2, "")
    _chain(space, ta, 0, start, dq, frac, step)
    a_is_start = True
    samples = 0
    rounds = 0
    while True:
        if time.perf_counter() >= deadline:
            reason = f"time budget exhausted after {samples} iterations"
            break
        if samples >= max_samples:
            reason = f"iteration limit reached after {samples} iterations"
            break
        rounds += 1
        k = min(batch, batch_min << ((rounds - 1) // 2), max_samples - samples)
        samples += k
        x = space.sample(rng, k)
        ia = ta.nearest(x, space)
        base = ta.nodes[ia]
        d = space.diff(base, x)
        dist = np.sqrt((d * d).sum(axis=1))
        scale = np.minimum(1.0, step / np.maximum(dist, 1e-300))
        d1 = d * scale[:, None]
        y = space.canon(base + d1)
        ib = tb.nearest(y, space)
        other = tb.nodes[ib]
        d2 = space.diff(other, y)
        fr = checker.check(np.concatenate((base, other)), np.concatenate((d1, d2)))
        ok1 = (fr[:k] >= 1.0) & (dist > 1e-12)
        if not ok1.any():
            ta, tb, a_is_start = tb, ta, not a_is_start
            continue
        sel = np.flatnonzero(ok1)
        new = ta.add(y[sel], ia[sel])
        f2 = fr[k:][sel]
        hit = np.flatnonzero(f2 >= 1.0)
        if hit.size:
            j = int(hit[0])
            pa = ta.branch(int(new[j]))
            pb = tb.branch(int(ib[sel[j]]))[::-1]
            path = np.concatenate((pa, pb))
            if not a_is_start:
                path = path[::-1]
            return RRTOutcome(_dedupe(path), samples, rounds, ta.size + tb.size, "")
        for jj in np.flatnonzero(f2 > 0.0).tolist():
            i = int(sel[jj])
            _chain(space, tb, int(ib[i]), other[i], d2[i], float(f2[jj]), step)
        ta, tb, a_is_start = tb, ta, not a_is_start
    return RRTOutcome(None, samples, rounds, ta.size + tb.size, reason)


def _dedupe(path: np.ndarray) -> np.ndarray:
    """Drop consecutive duplicate waypoints."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.abs(np.diff(path, axis=0)).max(axis=1) > 1e-12
    return path[keep]
