"""The planner's joint space: a box of limited joints times circles of continuous joints.

Limited joints are never wrapped: samples and interpolation stay inside the box, and a path never
crosses from one limit to the other. Continuous revolute joints (``qlim=None``) live on the
circle: differences are taken the short way round, in ``[-pi, pi)``, and tree nodes are stored
with those angles in ``[-pi, pi)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..dh import DHRobot
from ..errors import InputShapeError, InputValueError

__all__ = ["JointSpace"]

TWO_PI = 2.0 * math.pi


class JointSpace:
    """Sampling, differences and distances in a robot's joint space (NumPy, float64).

    Args:
        robot: The robot.
        qlim: Optional (n, 2) limits replacing ``robot.qlim``; needed for prismatic joints
            without limits. Infinite rows mark continuous revolute joints.
    """

    def __init__(self, robot: DHRobot, qlim: object = None) -> None:
        lim = robot.qlim.numpy().copy() if qlim is None else np.asarray(qlim, dtype=np.float64)
        if lim.shape != (robot.n, 2):
            raise InputShapeError(f"qlim: expected shape ({robot.n}, 2), got {lim.shape}")
        rev = np.asarray(robot.revolute, dtype=bool)
        cont = ~np.isfinite(lim).all(axis=1)
        bad = cont & ~rev
        if bad.any():
            raise InputValueError(
                f"qlim: prismatic joint(s) {np.flatnonzero(bad).tolist()} have no limits; "
                "pass finite qlim rows to plan in them"
            )
        if (lim[~cont, 0] >= lim[~cont, 1]).any():
            raise InputValueError("qlim: expected lower < upper in every finite row")
        self.n = robot.n
        self.continuous = cont
        self.lo = np.where(cont, -math.pi, lim[:, 0])
        self.hi = np.where(cont, math.pi, lim[:, 1])
        self.any_continuous = bool(cont.any())

    def within(self, q: np.ndarray) -> np.ndarray:
        """Whether (..., n) configurations lie inside the limits (continuous joints always)."""
        ok = (q >= self.lo) & (q <= self.hi)
        return (ok | self.continuous).all(axis=-1)

    def canon(self, q: np.ndarray) -> np.ndarray:
        """Configurations with continuous angles wrapped into [-pi, pi)."""
        if not self.any_continuous:
            return q
        w = np.mod(q + math.pi, TWO_PI) - math.pi
        return np.where(self.continuous, w, q)

    def diff(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``b - a``, continuous joints the short way round, (..., n)."""
        d = b - a
        if not self.any_continuous:
            return d
        w = np.mod(d + math.pi, TWO_PI) - math.pi
        return np.where(self.continuous, w, d)

    def diff_sub(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`diff` restricted to the continuous joints' columns."""
        return np.mod(b - a + math.pi, TWO_PI) - math.pi

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Euclidean joint-space distance, (...)."""
        d = self.diff(a, b)
        return np.sqrt((d * d).sum(axis=-1))

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """K uniform samples, (k, n)."""
        return self.lo + rng.random((k, self.n)) * (self.hi - self.lo)

    def unwrap(self, path: np.ndarray) -> np.ndarray:
        """A path (K, n) made continuous: each step replaced by its short-way difference."""
        if not self.any_continuous or len(path) < 2:
            return path
        c = self.continuous
        steps = self.diff_sub(path[:-1, c], path[1:, c])
        out = path.copy()
        out[1:, c] = path[0, c] + np.cumsum(steps, axis=0)
        return out

    @property
    def extent(self) -> float:
        """Length of the space's diagonal (as OMPL's ``getMaximumExtent``)."""
        return float(np.sqrt(((self.hi - self.lo) ** 2).sum()))
