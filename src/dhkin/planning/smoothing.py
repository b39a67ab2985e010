"""Path shortening by batched shortcuts.

Two passes, both with certified edge checks (:mod:`dhkin.planning._edges`), so the result is as
collision free as the input:

1. *Vertex shortcuts*: for a path of at most ``max_vertex_pairs`` candidate pairs, every pair
   of waypoints is tried in one batched query and the shortest path through the free pairs is
   taken (a shortest path in the visibility DAG of the waypoints).
2. *Random shortcuts*: each round draws ``candidates`` random pairs of points along the path
   (by arc length), checks all their straight connections at once, and splices in the ones
   that shorten the path most without overlapping. It stops after ``rounds`` rounds, two rounds
   without improvement, or the deadline.
"""

from __future__ import annotations

import time

import numpy as np

from ._edges import EdgeChecker
from ._space import JointSpace

__all__ = ["shortcut"]


def _lengths(space: JointSpace, path: np.ndarray) -> np.ndarray:
    return space.distance(path[:-1], path[1:])


def _vertex_pass(
    space: JointSpace, checker: EdgeChecker, path: np.ndarray, depth: int
) -> np.ndarray:
    K = len(path)
    ii, jj = np.triu_indices(K, k=2)
    frac = checker.check(path[ii], space.diff(path[ii], path[jj]), max_depth=depth)
    free = frac >= 1.0
    cost = np.full((K, K), np.inf)
    cost[ii[free], jj[free]] = space.distance(path[ii[free]], path[jj[free]])
    seg = np.arange(K - 1)
    cost[seg, seg + 1] = _lengths(space, path)
    best = np.full(K, np.inf)
    prev = np.full(K, -1)
    best[0] = 0.0
    for j in range(1, K):  # the DAG is ordered: shortest path by one sweep
        tot = best[:j] + cost[:j, j]
        i = int(np.argmin(tot))
        best[j], prev[j] = tot[i], i
    order = [K - 1]
    while order[-1] != 0:
        order.append(int(prev[order[-1]]))
    return path[order[::-1]]


def _point_at(path: np.ndarray, cum: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc lengths s (m,) and the index of the segment holding each."""
    seg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2)
    span = cum[seg + 1] - cum[seg]
    t = np.where(span > 0, (s - cum[seg]) / np.where(span > 0, span, 1.0), 0.0)
    return path[seg] + t[:, None] * (path[seg + 1] - path[seg]), seg


def shortcut(
    path: np.ndarray,
    space: JointSpace,
    checker: EdgeChecker,
    *,
    rng: np.random.Generator,
    rounds: int = 4,
    candidates: int = 32,
    max_vertex_pairs: int = 128,
    depth: int = 2,
    deadline: float = np.inf,
) -> np.ndarray:
    """Shorten a free path by batched shortcuts (see the module docstring).

    Args:
        path: Waypoints (K, n), continuous joints unwrapped (each step the short way).
        space: The joint space.
        checker: Certified edge checks of the scene.
        rng: Random generator.
        rounds: Largest number of random-shortcut rounds.
        candidates: Random shortcut candidates per round.
        max_vertex_pairs: Do the all-pairs vertex pass when it needs at most this many edges
            (before and after the random rounds).
        depth: Bisection levels of the shortcut checks (see ``EdgeChecker.check``): a shortcut
            that cannot be certified quickly, one grazing an obstacle, is simply not taken.
        deadline: ``time.perf_counter()`` value after which no new round starts.

    Returns:
        The shortened path (K', n), same start and end, continuous joints unwrapped.
    """
    path = space.unwrap(path)
    K = len(path)
    if K <= 2:
        return path
    if max_vertex_pairs >= (K - 1) * (K - 2) // 2:
        path = space.unwrap(_vertex_pass(space, checker, path, depth))
    stale = 0
    changed = False
    for _ in range(rounds):
        if len(path) <= 2 or stale >= 2 or time.perf_counter() >= deadline:
            break
        cum = np.concatenate(([0.0], np.cumsum(_lengths(space, path))))
        total = cum[-1]
        s = np.sort(rng.random((candidates, 2)) * total, axis=1)
        pa, sa = _point_at(path, cum, s[:, 0])
        pb, sb = _point_at(path, cum, s[:, 1])
        dq = space.diff(pa, pb)
        gain = (s[:, 1] - s[:, 0]) - np.sqrt((dq * dq).sum(axis=1))
        use = (gain > 1e-9 * max(total, 1.0)) & (sb > sa)  # same segment: nothing to gain
        if not use.any():
            stale += 1
            continue
        idx = np.flatnonzero(use)
        frac = checker.check(pa[idx], dq[idx], max_depth=depth)
        ok = idx[frac >= 1.0]
        if ok.size == 0:
            stale += 1
            continue
        stale = 0
        changed = True
        chosen: list[int] = []
        for i in ok[np.argsort(-gain[ok], kind="stable")]:  # best first, no overlaps
            if all(s[i, 1] <= s[j, 0] or s[i, 0] >= s[j, 1] for j in chosen):
                chosen.append(int(i))
        chosen.sort(key=lambda i: s[i, 0])
        pieces = []
        last = 0  # next original vertex to copy
        for i in chosen:
            pieces.append(path[last : sa[i] + 1])
            pieces.append(pa[i : i + 1])
            pieces.append(pa[i : i + 1] + dq[i : i + 1])
            last = sb[i] + 1
        pieces.append(path[last:])
        path = _dedupe(space.unwrap(np.concatenate(pieces)))
    K = len(path)
    if changed and K > 2 and max_vertex_pairs >= (K - 1) * (K - 2) // 2:
        path = space.unwrap(_vertex_pass(space, checker, path, depth))
    return path


def _dedupe(path: np.ndarray) -> np.ndarray:
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.abs(np.diff(path, axis=0)).max(axis=1) > 1e-12
    return path[keep]
