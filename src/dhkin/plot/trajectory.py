"""Pictures of trajectories: joint positions, velocities and accelerations over time.

matplotlib is imported inside the functions, and figures are drawn on matplotlib's Agg canvas
(no pyplot, no display needed).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from ..errors import InputShapeError
from ..trajectory._types import CartesianTrajectory, JointPathResult, Trajectory

__all__ = ["plot_cartesian_trajectory", "plot_joint_trajectory"]


def _numpy(x: torch.Tensor) -> Any:
    return x.detach().cpu().to(torch.float64).numpy()


def _figure(rows: int, title: str | None) -> tuple[Any, Any]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 2.2 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    if title:
        fig.suptitle(title)
    return fig, axes


def _shade(ax: Any, t: Any, mask: Any, color: str, label: str) -> None:
    """Shade the time spans where ``mask`` holds."""
    if not mask.any():
        return
    ax.fill_between(
        t,
        0,
        1,
        where=mask,
        color=color,
        alpha=0.25,
        step="mid",
        transform=ax.get_xaxis_transform(),
        label=label,
        linewidth=0,
    )


def plot_joint_trajectory(
    traj: Trajectory | JointPathResult,
    path: str | os.PathLike[str],
    *,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    dpi: int = 100,
) -> Path:
    """Plot ``q``, ``qd`` and ``qdd`` against time in three panels and save the figure.

    Args:
        traj: An unbatched trajectory (``q`` (T, n)), or a :class:`JointPathResult` whose
            unreached and singular samples are shaded (red and orange).
        path: Output file; the format follows the suffix (``.png``, ``.pdf``, ``.svg``).
        labels: Joint names, n of them (default ``q1`` .. ``qn``).
        title: Figure title.
        dpi: Resolution of raster formats.

    Returns:
        The path written, as a :class:`~pathlib.Path`.

    Raises:
        InputShapeError: ``traj`` is batched (plot ``traj[i]``), or ``labels`` has the wrong
            length.
    """
    result = traj if isinstance(traj, JointPathResult) else None
    tr = traj.trajectory if isinstance(traj, JointPathResult) else traj
    if tr.q.dim() != 2:
        raise InputShapeError(
            f"traj: expected an unbatched trajectory, q (T, n), got {tuple(tr.q.shape)}; "
            "plot one problem, traj[i]"
        )
    n = tr.q.shape[-1]
    names = list(labels) if labels is not None else [f"q{i + 1}" for i in range(n)]
    if len(names) != n:
        raise InputShapeError(f"labels: expected {n} joint names, got {len(names)}")
    t = _numpy(tr.t)
    fig, axes = _figure(3, title)
    rows = ((tr.q, "position"), (tr.qd, "velocity"), (tr.qdd, "acceleration"))
    for ax, (data, what) in zip(axes, rows, strict=True):
        values = _numpy(data)
        for j in range(n):
            ax.plot(t, values[:, j], label=names[j], linewidth=1.2)
        ax.set_ylabel(what)
        ax.grid(True, alpha=0.3)
        if result is not None:
            _shade(ax, t, _numpy(~result.reached).astype(bool), "red", "not reached")
            _shade(ax, t, _numpy(result.singular).astype(bool), "orange", "singular")
    axes[0].legend(loc="best", fontsize="small", ncols=min(n, 4))
    axes[-1].set_xlabel("time (s)")
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out


def plot_cartesian_trajectory(
    traj: CartesianTrajectory,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    dpi: int = 100,
) -> Path:
    """Plot the tool position, its speed and its angular speed against time, and save.

    Args:
        traj: An unbatched Cartesian trajectory (``pose`` (T, 4, 4)).
        path: Output file; the format follows the suffix.
        title: Figure title.
        dpi: Resolution of raster formats.

    Returns:
        The path written.
    """
    if traj.pose.dim() != 3:
        raise InputShapeError(
            f"traj: expected an unbatched trajectory, pose (T, 4, 4), got "
            f"{tuple(traj.pose.shape)}; plot one problem, traj[i]"
        )
    t = _numpy(traj.t)
    fig, axes = _figure(3, title)
    p = _numpy(traj.pose[:, :3, 3])
    for j, name in enumerate("xyz"):
        axes[0].plot(t, p[:, j], label=name, linewidth=1.2)
    axes[0].set_ylabel("position (m)")
    axes[0].legend(loc="best", fontsize="small", ncols=3)
    axes[1].plot(t, _numpy(traj.speed), linewidth=1.2)
    axes[1].set_ylabel("speed (m/s)")
    w = _numpy(torch.linalg.vector_norm(traj.twist[:, 3:], dim=-1))
    axes[2].plot(t, w, linewidth=1.2)
    axes[2].set_ylabel("angular speed (rad/s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out
