"""Training targets and the FK loss of learned IK: no IK labels, only ``robot.fk``.

Targets are FK of joints drawn uniformly inside the joint box (:func:`sample_targets`), fresh
for every batch. A hypothesis q is scored by its pose error through the differentiable FK,
a smooth norm of the position error over the robot's reach plus the geodesic rotation error
(the rotation vector of ``R_goal Rᵀ`` of :func:`dhkin.ik.losses.pose`, finite-gradient at 0 and
π), plus a small joint-limit barrier (:func:`dhkin.ik.losses.joint_limits`) that keeps q off
the saturated ends of the tanh output. The network is trained on its best hypothesis per
target (*min over hypotheses*, a winner-takes-all loss), with a small weight on the mean
over hypotheses so that no hypothesis stops receiving gradient (relaxed winner-takes-all,
Rupprecht et al., 2017).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from dhkin import DHRobot
from dhkin.ik import losses

from .model import Target, joint_box

__all__ = ["LossWeights", "hypothesis_errors", "ik_loss", "reach", "sample_targets"]


def reach(robot: DHRobot) -> float:
    """A length scale of the robot, m: the sum of its |a| and |d| (1 m if both are zero)."""
    return float((robot.a.abs().sum() + robot.d.abs().sum()).detach()) or 1.0


def sample_targets(
    robot: DHRobot,
    batch: int,
    *,
    generator: torch.Generator | None = None,
    dtype: torch.dtype = torch.float32,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Joints uniform in the joint box and their tool poses.

    Args:
        robot: The robot.
        batch: Targets to draw.
        generator: Source of the draw (reproducible with it).
        dtype: dtype of the outputs.

    Returns:
        ``(q, T)``: joints (batch, n) inside the limits and poses ``robot.fk(q)`` (batch, 4, 4).
    """
    lo, hi = joint_box(robot)
    u = torch.rand(batch, robot.n, generator=generator, dtype=torch.float64)
    q = (lo + u * (hi - lo)).to(dtype)
    return q, robot.fk(q)


@dataclass(frozen=True)
class LossWeights:
    """Weights of the learned-IK loss.

    Attributes:
        rotation: Weight of the rotation error, per rad, beside the position error per reach.
        limits: Weight of the joint-limit barrier.
        limit_margin: Its margin, rad or m.
        mean: Weight of the mean over hypotheses beside their minimum.
        eps: Smoothing of the error norm (dimensionless), so its gradient is finite at 0.
    """

    rotation: float = 0.3
    limits: float = 1e-3
    limit_margin: float = 0.02
    mean: float = 0.02
    eps: float = 1e-6


def hypothesis_errors(
    robot: DHRobot, q: torch.Tensor, T_goal: torch.Tensor, target: Target
) -> tuple[torch.Tensor, torch.Tensor]:
    """Position and rotation errors of hypotheses.

    Args:
        robot: The robot.
        q: Hypotheses (..., K, n).
        T_goal: Target poses (..., 4, 4).
        target: ``"pose"`` or ``"position"`` (the rotation error is then zeros).

    Returns:
        ``(pos, rot)``: the residuals ``p_goal − p`` (..., K, 3) m and the rotation vectors
        ``log(R_goal Rᵀ)`` (..., K, 3) rad.
    """
    T = robot.fk(q)
    rows = losses.pose(T_goal[..., None, :, :].to(T)).rows(q, T)
    pos, rot = rows[..., :3], rows[..., 3:]
    if target == "position":
        rot = torch.zeros_like(rot)
    return pos, rot


def ik_loss(
    robot: DHRobot,
    q: torch.Tensor,
    T_goal: torch.Tensor,
    target: Target,
    weights: LossWeights | None = None,
) -> torch.Tensor:
    """The learned-IK loss of hypotheses, one value per target.

    Args:
        robot: The robot.
        q: Hypotheses (..., K, n).
        T_goal: Target poses (..., 4, 4).
        target: ``"pose"`` or ``"position"``.
        weights: The loss weights (defaults of :class:`LossWeights`).

    Returns:
        ``min_k L_k + w_mean · mean_k L_k`` (...), with per hypothesis
        ``L = sqrt((‖Δp‖ / reach)² + (w_rot ‖Δθ‖)² + eps²) + w_lim · barrier`` (dimensionless).
    """
    w = weights or LossWeights()
    pos, rot = hypothesis_errors(robot, q, T_goal, target)
    scale = reach(robot)
    err2 = (pos / scale).square().sum(-1) + (w.rotation**2) * rot.square().sum(-1)
    per = torch.sqrt(err2 + w.eps**2)
    if w.limits > 0:
        per = per + w.limits * losses.joint_limits(robot, margin=w.limit_margin)(q, q)
    return per.min(dim=-1).values + w.mean * per.mean(dim=-1)
