"""Pictures of a robot's workspace: a cloud of tool points reached at random configurations.

matplotlib is imported inside the function and the figure is drawn on matplotlib's Agg canvas.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import torch

from ..dh import DHRobot
from ..errors import InputValueError
from .arm import _figure, is_planar

__all__ = ["plot_workspace", "sample_workspace"]


def sample_workspace(
    robot: DHRobot,
    n: int = 5000,
    *,
    generator: torch.Generator | None = None,
    qlim: object = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Uniform random configurations inside the joint limits and their tool points.

    Args:
        robot: The robot.
        n: Number of samples.
        generator: Source of the random numbers.
        qlim: Optional (n_joints, 2) limits replacing ``robot.qlim``; continuous revolute joints
            (infinite limits) are sampled in [-pi, pi).

    Returns:
        ``(q, p)``: configurations (n, n_joints) and tool positions (n, 3) m, float64.
    """
    if n < 1:
        raise InputValueError(f"n: expected at least 1 sample, got {n}")
    lim = robot.qlim if qlim is None else torch.as_tensor(qlim, dtype=torch.float64)
    lo, hi = lim[:, 0].clone(), lim[:, 1].clone()
    inf = ~torch.isfinite(lo) | ~torch.isfinite(hi)
    rev = torch.tensor(robot.revolute)
    if bool((inf & ~rev).any()):
        raise InputValueError("qlim: a prismatic joint has no limits; pass qlim to sample it")
    lo[inf], hi[inf] = -math.pi, math.pi
    u = torch.rand(n, robot.n, dtype=torch.float64, generator=generator)
    q = lo + u * (hi - lo)
    with torch.no_grad():
        p = robot.fk(q)[:, :3, 3]
    return q, p


def plot_workspace(
    robot: DHRobot,
    n: int = 5000,
    *,
    path: str | os.PathLike[str],
    generator: torch.Generator | None = None,
    qlim: object = None,
    title: str | None = None,
    dpi: int = 100,
) -> Path:
    """Scatter the tool points of ``n`` random configurations and save the figure.

    Planar robots are drawn in the x-y plane, others in 3D (coloured by height).

    Args:
        robot: The robot.
        n: Number of random configurations (uniform inside the joint limits).
        path: Output file; the format follows the suffix.
        generator: Source of the random numbers (for a reproducible picture).
        qlim: Optional (n_joints, 2) sampling limits (see :func:`sample_workspace`).
        title: Figure title.
        dpi: Resolution of raster formats.

    Returns:
        The path written, as a :class:`~pathlib.Path`.
    """
    _, p = sample_workspace(robot, n, generator=generator, qlim=qlim)
    P = p.numpy()
    planar = is_planar(robot)
    fig, ax = _figure(not planar, title or f"{robot.name}: {n} random tool points")
    if planar:
        ax.scatter(P[:, 0], P[:, 1], s=2, alpha=0.5, color="tab:blue", linewidths=0)
        base = robot.fk_all(torch.zeros(robot.n, dtype=torch.float64))[0, :3, 3].numpy()
        ax.plot(base[0], base[1], "k+", ms=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, alpha=0.3)
    else:
        sc = ax.scatter(P[:, 0], P[:, 1], P[:, 2], s=1, c=P[:, 2], cmap="viridis", alpha=0.6)
        fig.colorbar(sc, ax=ax, shrink=0.6, label="z (m)")
        span = float(np.abs(P).max()) * 1.05 + 1e-3
        ax.set_xlim(-span, span)
        ax.set_ylim(-span, span)
        ax.set_zlim(-span, span)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_box_aspect((1.0, 1.0, 1.0))
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out
