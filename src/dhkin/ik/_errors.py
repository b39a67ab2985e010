"""The errors every iterative IK result reports (:class:`~dhkin.ik.IKResult`).

``pos_err`` is ``‖p − p_goal‖`` in metres and ``rot_err`` the geodesic angle of ``Rᵀ R_goal`` in
radians, both measured with FK of the returned joints. (The solvers' own step errors live with
them: the structure-of-arrays LM error in :mod:`dhkin.ik._solve`, the differentiable loss
terms in :mod:`dhkin.ik._losses`.)
"""

from __future__ import annotations

import torch

from ..rotation import geodesic_angle

__all__ = ["reported_errors"]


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
