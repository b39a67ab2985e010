"""Training a learned-IK network by backpropagating the FK error through ``robot.fk``.

One clear loop: every step draws a fresh batch of targets (FK of uniform joints in the box,
:func:`~.loss.sample_targets`), runs the network, and descends :func:`~.loss.ik_loss` with
Adam under a cosine learning-rate decay. No IK labels and no solver are used; the targets'
own joints are drawn only to make reachable poses and never reach the loss.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import torch

from dhkin import DHRobot
from dhkin.errors import InputValueError

from .loss import LossWeights, ik_loss, sample_targets
from .model import IKNet, IKNetConfig, Target, encode_target, joint_box
from .solver import LearnedIK

__all__ = ["default_target", "train_ik"]

_NORM_SAMPLES = 65536  # targets drawn once for the feature statistics


def default_target(robot: DHRobot) -> Target:
    """The default target of a robot: ``"position"`` below 3 joints, else ``"pose"``.

    A 2R cannot choose its orientation (its position fixes it up to the branch).
    """
    return "position" if robot.n < 3 else "pose"


def train_ik(
    robot: DHRobot,
    *,
    steps: int = 2000,
    batch: int = 256,
    hypotheses: int = 16,
    hidden: int = 256,
    layers: int = 4,
    lr: float = 2e-3,
    target: Target | None = None,
    weights: LossWeights | None = None,
    seed: int = 0,
    time_limit: float | None = None,
    threads: int | None = 1,
    callback: Callable[[int, float], None] | None = None,
) -> LearnedIK:
    """Train a learned-IK network for ``robot``.

    Args:
        robot: The robot.
        steps: Optimiser steps, each on a fresh batch.
        batch: Targets per step.
        hypotheses: K, joint hypotheses per target (min-over-hypotheses loss).
        hidden: Width of the hidden layers.
        layers: Hidden layers.
        lr: Peak Adam learning rate, decayed on a cosine to 1% of it over the run.
        target: ``"pose"`` or ``"position"`` (default :func:`default_target`).
        weights: Loss weights (defaults of :class:`~.loss.LossWeights`).
        seed: Seed of the initialisation and of every target drawn.
        time_limit: Wall-clock budget, s: training stops at ``steps`` or when it is spent,
            whichever comes first, and the learning rate follows the further along of the
            two (so a budget-limited run still ends its decay).
        threads: torch intra-op threads during training (restored afterwards); None keeps
            the current setting.
        callback: Called as ``callback(step, loss)`` after every step.

    Returns:
        The trained :class:`~.solver.LearnedIK`; its ``info`` holds the steps, batch, seed and
        the training wall-clock seconds.
    """
    if steps < 0 or batch < 1:
        raise InputValueError(f"steps, batch: expected >= 0 and >= 1, got {steps}, {batch}")
    before = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        return _train(
            robot,
            steps,
            batch,
            hypotheses,
            hidden,
            layers,
            lr,
            target,
            weights,
            seed,
            time_limit,
            callback,
        )
    finally:
        torch.set_num_threads(before)


def _train(
    robot: DHRobot,
    steps: int,
    batch: int,
    hypotheses: int,
    hidden: int,
    layers: int,
    lr: float,
    target: Target | None,
    weights: LossWeights | None,
    seed: int,
    time_limit: float | None,
    callback: Callable[[int, float], None] | None,
) -> LearnedIK:
    t0 = time.perf_counter()
    target = target or default_target(robot)
    config = IKNetConfig(
        n=robot.n, target=target, hypotheses=hypotheses, hidden=hidden, layers=layers
    )
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)  # the initialisation of the layers
    _, T_norm = sample_targets(robot, _NORM_SAMPLES, generator=gen, dtype=torch.float64)
    x = encode_target(T_norm, target)
    std = x.std(dim=0)
    std = torch.where(std > 1e-6, std, torch.ones_like(std))  # planar arms: constant z, ...
    lo, hi = joint_box(robot)
    net = IKNet(config, lo, hi, x.mean(dim=0), std)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    last, done = float("nan"), 0
    for step in range(steps):
        progress = step / steps
        if time_limit is not None:
            progress = max(progress, (time.perf_counter() - t0) / time_limit)
            if progress >= 1.0:
                break
        for group in opt.param_groups:
            group["lr"] = lr * (0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * progress)))
        _, T = sample_targets(robot, batch, generator=gen)
        q = net(encode_target(T, target))
        loss = ik_loss(robot, q, T, target, weights).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        last, done = float(loss.detach()), step + 1
        if callback is not None:
            callback(step, last)
    net.eval()
    info: dict[str, object] = {
        "steps": done,
        "batch": batch,
        "lr": lr,
        "seed": seed,
        "final_loss": last,
        "train_seconds": time.perf_counter() - t0,
        "threads": torch.get_num_threads(),
    }
    return LearnedIK(robot, net, info)
