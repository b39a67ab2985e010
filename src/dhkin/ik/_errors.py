"""The errors every iterative IK result reports (:class:`~dhkin.ik.IKResult`).

``pos_err`` is ``‖p − p_goal‖`` in metres and ``rot_err`` the geodesic angle of ``Rᵀ R_goal`` in
radians, both measured with FK of the returned joints. (The solvers' own step errors live with
them: the structure-of-arrays LM error in :mod:`dhkin.ik._solve`, the differentiable loss
terms in :mod:`dhkin.ik._losses`.)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from ..rotation import geodesic_angle
from ._result import IKResult

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["judged", "reported_errors", "within_tolerance"]


def reported_errors(
    T: torch.Tensor, p_goal: torch.Tensor, R_goal: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """The errors an :class:`~dhkin.ik.IKResult` reports.

    Args:
        T: Poses reached, (..., 4, 4).
        p_goal: Goal positions, (..., 3) m.
        R_goal: Goal rotations, (..., 3, 3) (for position-only targets, any rotation to
            measure against, such as the one reached).

    Returns:
        ``(pos_err, rot_err)``: ``‖p − p_goal‖`` (...) m and the geodesic angle of
        ``Rᵀ R_goal`` (...) rad in [0, π].
    """
    pos_err = torch.linalg.vector_norm(T[..., :3, 3] - p_goal, dim=-1)
    rot_err = geodesic_angle(T[..., :3, :3], R_goal, check=False)
    return pos_err, rot_err


def judged(
    robot: DHRobot,
    q: torch.Tensor,
    T: torch.Tensor,
    p_goal: torch.Tensor,
    R_goal: torch.Tensor | None,
    *,
    pos_tol: float,
    rot_tol: float,
    iterations: torch.Tensor,
    batch: tuple[int, ...] | torch.Size,
) -> IKResult:
    """The :class:`~dhkin.ik.IKResult` of joints q (M, n) whose FK is T (M, 4, 4).

    ``success`` is within ``pos_tol`` (and ``rot_tol`` for pose goals, ``R_goal`` not None)
    *and* inside the limits; position-only targets measure ``rot_err`` against the rotation
    reached. Every field is reshaped to ``batch``.
    """
    ok, pos_err, rot_err = within_tolerance(T, p_goal, R_goal, pos_tol=pos_tol, rot_tol=rot_tol)
    ok = ok & robot.within_limits(q)
    return IKResult(
        q=q.reshape(*batch, q.shape[-1]),
        success=ok.reshape(batch),
        pos_err=pos_err.reshape(batch),
        rot_err=rot_err.reshape(batch),
        iterations=iterations.reshape(batch),
    )


def within_tolerance(
    T: torch.Tensor,
    p_goal: torch.Tensor,
    R_goal: torch.Tensor | None,
    *,
    pos_tol: float,
    rot_tol: float,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Whether poses T (..., 4, 4) are within tolerance of their goals, and the errors.

    Args:
        T: Poses reached, (..., 4, 4).
        p_goal: Goal positions, (..., 3) m.
        R_goal: Goal rotations, (..., 3, 3), or None for position-only goals (``rot_err`` is
            then measured against the rotation reached, and not judged).
        pos_tol: Position tolerance (m).
        rot_tol: Rotation tolerance (rad).

    Returns:
        ``(ok, pos_err, rot_err)``, each (...).
    """
    pos_err, rot_err = reported_errors(T, p_goal, T[..., :3, :3] if R_goal is None else R_goal)
    ok = pos_err <= pos_tol
    if R_goal is not None:
        ok = ok & (rot_err <= rot_tol)
    return ok, pos_err, rot_err
