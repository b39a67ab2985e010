"""The result type of :func:`dhkin.planning.plan`."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ..trajectory import Trajectory

__all__ = ["PlanResult"]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of a motion-planning query.

    Attributes:
        success: Whether a collision-free path was found.
        path: Waypoints (K, n) rad or m from start to goal after smoothing, dtype and device of
            ``q_start``; every straight segment is certified collision free. (0, n) on failure.
            Continuous joints are unwrapped (each step the short way round), so the last row
            equals ``q_goal`` modulo 2π on those joints.
        trajectory: The path timed with rest-to-rest quintic segments within the velocity and
            acceleration limits, a :class:`dhkin.trajectory.Trajectory` (``.t``, ``.q``,
            ``.qd``, ``.qdd``, ``.via_times`` at the waypoints), or None on failure.
        reason: ``"solved"`` on success, else why the query failed, e.g. ``"goal in
            collision"``, ``"goal outside joint limits"`` or ``"time budget exhausted after N
            iterations"``.
        raw_path: The planner's path before smoothing, (K0, n); (0, n) on failure.
        iterations: Random samples drawn by RRT-Connect.
        nodes: Nodes in both trees.
        planning_time: Wall time of the whole call (s).
        collision_checks: Configurations whose clearance was evaluated.
    """

    success: bool
    path: torch.Tensor
    trajectory: Trajectory | None
    reason: str
    raw_path: torch.Tensor
    iterations: int = 0
    nodes: int = 0
    planning_time: float = 0.0
    collision_checks: int = 0

    @property
    def path_length(self) -> float:
        """Joint-space length of :attr:`path` (rad or m); ``inf`` on failure."""
        if not self.success:
            return float("inf")
        return float((self.path[1:] - self.path[:-1]).norm(dim=-1).sum())
