"""Result types shared by the IK solvers."""

from __future__ import annotations

from dataclasses import dataclass

import torch

__all__ = ["IKResult", "IKSolutions"]


@dataclass(frozen=True, eq=False)
class IKResult:
    """Result of an iterative IK solve (:func:`dhkin.ik.solve`, :func:`dhkin.ik.gradient`).

    Attributes:
        q: Best joint values found, (..., n) rad or m; inside the joint limits.
        success: (...) bool: within both tolerances *and* inside the limits (position only
            for position-only targets).
        pos_err: (...) ‖p − p_goal‖ in m.
        rot_err: (...) geodesic angle of Rᵀ R_goal in rad (always reported).
        iterations: (...) int64, iterations spent on each problem.
    """

    q: torch.Tensor
    success: torch.Tensor
    pos_err: torch.Tensor
    rot_err: torch.Tensor
    iterations: torch.Tensor


@dataclass(frozen=True, eq=False)
class IKSolutions:
    """All closed-form branches of an IK problem (:func:`dhkin.ik.analytic`).

    Attributes:
        q: (..., k, n) joint values per branch, NaN where the branch is invalid.
        valid: (..., k) bool: a real solution whose FK residual is within tolerance and which
            lies inside the joint limits.
        infinite: (...) bool: the target has infinitely many solutions (a valid representative
            is still returned).
        branch: k labels naming the branches, in order.
    """

    q: torch.Tensor
    valid: torch.Tensor
    infinite: torch.Tensor
    branch: tuple[str, ...]

    @property
    def count(self) -> torch.Tensor:
        """(...) number of valid branches (int64)."""
        return self.valid.sum(dim=-1)
