"""The first-order step rule of :func:`dhkin.ik.gradient` (``optimizer="adam"``).

Adam on ``Σ_b √loss_b`` (the same minimiser per problem, with gradients that stay finite-sized
near it) with a learning rate that decays exponentially. Adam is elementwise and the gradient
of the sum with respect to one problem's q is that problem's gradient, so the problems do not
interact; a problem that is finished (within tolerance, and ``stop_when_solved``) is frozen, so
that it does not depend on how long the rest of the batch runs. After every step q is
projected into the joint box.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import torch

from ._losses import LossTerm
from ._solve import _Box

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["adam"]

_TINY = 1e-30  # inside the square root of the objective


def adam(
    robot: DHRobot,
    batch: torch.Size,
    q_init: torch.Tensor,
    terms: Sequence[tuple[float, LossTerm]],
    within: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    box: _Box,
    steps: int,
    lr: float,
    lr_decay: float,
    stop_when_solved: bool,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Adam from ``q_init`` (M, n) for ``steps`` steps.

    Args:
        robot: The robot.
        batch: Batch shape (``M = prod(batch)``); terms see q as (*batch, n).
        q_init: Seeds, (M, n), inside the box.
        terms: Loss terms with their weights (the goal term among them).
        within: ``within(T, q) -> (M,)``: pose within tolerance (False without a goal).
        box: The joint box.
        steps: Optimiser steps.
        lr: Learning rate, rad or m per step.
        lr_decay: Factor by which the rate decays over the ``steps`` steps.
        stop_when_solved: Freeze each problem once it is within tolerance.

    Returns:
        The best rows (M, n) (within tolerance first, then lowest loss) and the step at which
        each was found (M,).
    """
    M, n = q_init.shape
    dt, dev = q_init.dtype, q_init.device
    q = q_init.detach().clone().contiguous().requires_grad_(True)
    opt = torch.optim.Adam([q], lr=lr, betas=(0.9, 0.99))
    gamma = lr_decay ** (1.0 / max(steps, 1))
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=gamma)

    def total(qq: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        qb = qq.view(*batch, n)
        T = robot.fk(qb, check=False)
        per = torch.zeros(batch, dtype=dt, device=dev)
        for w, term in terms:
            per = per + w * term(qb, T)
        return per.reshape(M), T.reshape(M, 4, 4)

    best_q = q.detach().clone()
    best_loss = torch.full((M,), math.inf, dtype=dt, device=dev)
    best_ok = torch.zeros(M, dtype=torch.bool, device=dev)
    best_it = torch.zeros(M, dtype=torch.long, device=dev)
    frozen = torch.zeros(M, dtype=torch.bool, device=dev)
    for it in range(steps + 1):
        with torch.no_grad():
            per, T = total(q)
            ok = within(T, q.detach()) & ~frozen
            better = ~frozen & ((ok & ~best_ok) | ((ok == best_ok) & (per < best_loss)))
            best_q = torch.where(better[:, None], q.detach(), best_q)
            best_loss = torch.where(better, per, best_loss)
            best_it = torch.where(better, torch.full_like(best_it, it), best_it)
            best_ok = best_ok | ok
            if stop_when_solved:
                frozen |= best_ok
        if it == steps or bool(frozen.all()):
            break
        opt.zero_grad()
        per, _ = total(q)
        # (for a negative loss the loss itself: the transform stays increasing per problem)
        obj = torch.where(per >= 0.0, per.clamp_min(0.0).add(_TINY).sqrt(), per).sum()
        obj.backward()
        held = q.detach()[frozen].clone()
        opt.step()
        sched.step()
        with torch.no_grad():
            q.copy_(box.project(q.t()).t())
            q[frozen] = held
    return best_q, best_it
