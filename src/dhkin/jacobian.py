"""The geometric Jacobian of a D-H robot's tool point, in closed form.

``J`` maps joint rates to the tool's twist ``(v, w)``: ``v`` the velocity of the origin of
``fk(q)`` (tool applied) and ``w`` the angular velocity, both in the world frame of ``fk`` (base
applied), as Robotics Toolbox's ``jacob0``. Joint i's axis is ``z`` of ``fk_all`` frame ``i - 1``
(standard D-H) or frame ``i`` (modified D-H), through that frame's origin ``p_axis``:

- revolute column: ``(z × (p_tool - p_axis), z)``;
- prismatic column: ``(z, 0)``.

With ``frame="tool"`` the same twist is expressed in the tool frame (``jacobe``): both halves are
rotated by ``R_toolᵀ``.

The evaluation paths (Python floats for one configuration, generated structure-of-arrays code,
a matrix path for small batches) are in :mod:`dhkin._engine.jacobian`; they give the same result,
differentiable in q and in tensor D-H parameters, base and tool.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import torch

from ._engine import jacobian as _jac

if TYPE_CHECKING:
    from .dh import DHRobot

__all__ = ["Frame", "jacobian", "jacobian_batch_last", "jacobian_pose_batch_last"]

Frame = Literal["base", "tool"]


def jacobian(
    robot: DHRobot, q: torch.Tensor, *, frame: Frame = "base", check: bool = True
) -> torch.Tensor:
    """Geometric Jacobian of the tool point.

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m, float32 or float64.
        frame: ``"base"``: world frame of ``fk`` (Robotics Toolbox ``jacob0``); ``"tool"``: the
            tool frame (``jacobe``).
        check: Check q for NaN and Inf (skipped under ``torch.compile``).

    Returns:
        (..., 6, n): rows ``(v, w)``, in m/s and rad/s per unit joint rate (rad/s or m/s). The
        batch is the broadcast of q's leading dimensions and those of batched parameters; dtype
        and device of q. Differentiable in q and in tensor parameters, base and tool. One
        configuration on the CPU without grad (constant parameters) is computed in float64 on
        Python floats and rounded to q's dtype.

    Example:
        >>> import dhkin, torch
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=1.0), dhkin.Revolute(a=1.0)])
        >>> arm.jacobian(torch.zeros(2))[:2]
        tensor([[0., 0.],
                [2., 1.]])
    """
    return robot.jacobian(q, frame=frame, check=check)


def jacobian_batch_last(robot: DHRobot, qT: torch.Tensor) -> torch.Tensor:
    """World-frame Jacobian in batch-last layout, for inner loops (no grad, no checks).

    Args:
        robot: The robot.
        qT: Joint values, (n, B) contiguous.

    Returns:
        (6, n, B) contiguous: ``J[r, i, b]`` is row r, joint i of configuration b.
    """
    return _jac.jacobian_batch_last(robot._chain, qT)


def jacobian_pose_batch_last(
    robot: DHRobot, qT: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """World-frame Jacobian and tool pose in batch-last layout, from one recursion.

    Args:
        robot: The robot.
        qT: Joint values, (n, B).

    Returns:
        ``J`` (6, n, B) as :func:`jacobian_batch_last`, the tool position (3, B) and rotation
        (3, 3, B) (``R[r, c]`` is entry (r, c)) of ``robot.fk``. No grad, no checks.
    """
    return _jac.jacobian_pose_batch_last(robot._chain, qT)
