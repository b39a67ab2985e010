"""Pictures of an arm: its link capsules at one configuration or along a path, with obstacles.

Planar robots (every joint axis parallel to the world z axis) are drawn in the x-y plane,
others in 3D. matplotlib is imported inside the functions. :func:`plot_arm` draws into the
axes it is given, or into a new figure made without pyplot (no display needed), and returns the
figure and the axes; saving a file is optional.
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from .._checks import as_float_tensor
from ..dh import DHRobot
from ..errors import InputShapeError, InputValueError

__all__ = ["is_planar", "plot_arm"]


def _numpy(x: object) -> np.ndarray:
    t = as_float_tensor(x, "q")
    return t.detach().cpu().to(torch.float64).numpy()


def is_planar(robot: DHRobot) -> bool:
    """Whether every joint axis is parallel to the world z axis (at q = 0).

    Args:
        robot: The robot.

    Returns:
        True for arms such as the planar 2R and 3R (all twists 0 or pi, base rotation about z).
    """
    T = robot.fk_all(torch.zeros(robot.n, dtype=torch.float64)).detach()
    return bool((T[:, 2, 2].abs() > 1.0 - 1e-9).all())


def _is_3d(ax: Any) -> bool:
    return getattr(ax, "name", "") == "3d"


def _figure(three_d: bool, title: str | None, ax: Any | None = None) -> tuple[Any, Any]:
    """The figure and axes to draw on: ``ax`` and its figure, or a new 6 x 6 in figure."""
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.0, 6.0), layout="constrained")
        if three_d:
            importlib.import_module("mpl_toolkits.mplot3d")  # registers the 3d projection

            ax = fig.add_subplot(projection="3d")
        else:
            ax = fig.add_subplot()
    else:
        if three_d and not _is_3d(ax):
            raise InputValueError(
                "ax: expected 3D axes (add_subplot(projection='3d')) for a spatial robot or a "
                f"view angle, got {type(ax).__name__}"
            )
        fig = ax.get_figure()
    if not three_d:
        ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return fig, ax


def _capsule_outline(p0: np.ndarray, p1: np.ndarray, r: float, k: int = 16) -> np.ndarray:
    """Outline (2k + 2, 2) of a 2D capsule."""
    d = p1 - p0
    ang = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-12 else 0.0
    a1 = ang + np.linspace(-math.pi / 2, math.pi / 2, k + 1)
    a0 = ang + np.linspace(math.pi / 2, 3 * math.pi / 2, k + 1)
    arc1 = p1 + r * np.stack((np.cos(a1), np.sin(a1)), axis=1)
    arc0 = p0 + r * np.stack((np.cos(a0), np.sin(a0)), axis=1)
    return np.concatenate((arc1, arc0))


def _box_corners(box: Any) -> np.ndarray:
    c = box.center.detach().to(torch.float64).numpy()
    h = box.half_extents.detach().to(torch.float64).numpy()
    R = box.rotation.detach().to(torch.float64).numpy()
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return c + (signs * h) @ R.T


_BOX_FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]


def _hull2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull (monotone chain) of 2D points, counter-clockwise."""
    P = sorted({(float(x), float(y)) for x, y in pts})
    if len(P) < 3:
        return np.array(P)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in P:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(P):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _draw_obstacles_2d(ax: Any, obstacles: Sequence[Any], lim: np.ndarray) -> None:
    from matplotlib.patches import Circle, Polygon

    from ..planning.geometry import Box, HalfSpace, Sphere

    style = {"facecolor": "0.55", "edgecolor": "0.25", "alpha": 0.6, "zorder": 1}
    for ob in obstacles:
        if isinstance(ob, Sphere):
            c = ob.center.detach().to(torch.float64).numpy()
            ax.add_patch(Circle((c[0], c[1]), float(ob.radius), **style))
        elif isinstance(ob, Box):
            ax.add_patch(Polygon(_hull2d(_box_corners(ob)[:, :2]), closed=True, **style))
        elif isinstance(ob, HalfSpace):
            n = ob.normal.detach().to(torch.float64).numpy()
            off = float(ob.offset)
            corners = np.array(
                [[lim[0][i], lim[1][j]] for i, j in ((0, 0), (1, 0), (1, 1), (0, 1))]
            )
            # clip the view rectangle to the solid side n.x <= offset (z = 0 plane)
            poly = _clip(corners, n[:2], off)
            if len(poly) >= 3:
                ax.add_patch(Polygon(poly, closed=True, **style))


def _clip(poly: np.ndarray, n: np.ndarray, off: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon to the half-plane n.x <= off."""
    out = []
    k = len(poly)
    for i in range(k):
        a, b = poly[i], poly[(i + 1) % k]
        fa, fb = float(n @ a) - off, float(n @ b) - off
        if fa <= 0:
            out.append(a)
        if fa * fb < 0:
            out.append(a + (b - a) * fa / (fa - fb))
    return np.array(out)


def _draw_obstacles_3d(ax: Any, obstacles: Sequence[Any], lim: np.ndarray) -> None:
    Poly3DCollection = importlib.import_module("mpl_toolkits.mplot3d.art3d").Poly3DCollection

    from ..planning.geometry import Box, HalfSpace, Sphere

    for ob in obstacles:
        if isinstance(ob, Sphere):
            c = ob.center.detach().to(torch.float64).numpy()
            r = float(ob.radius)
            u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 24), np.linspace(0, math.pi, 12))
            ax.plot_surface(
                c[0] + r * np.cos(u) * np.sin(v),
                c[1] + r * np.sin(u) * np.sin(v),
                c[2] + r * np.cos(v),
                color="0.55",
                alpha=0.35,
                linewidth=0,
            )
        elif isinstance(ob, Box):
            V = _box_corners(ob)
            faces = [[V[i] for i in f] for f in _BOX_FACES]
            ax.add_collection3d(
                Poly3DCollection(faces, facecolor="0.55", edgecolor="0.3", alpha=0.35)
            )
        elif isinstance(ob, HalfSpace):
            n = ob.normal.detach().to(torch.float64).numpy()
            p0 = n * float(ob.offset)
            e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(n, e1)
            s = float(np.abs(lim).max()) * 1.2
            quad = [p0 + s * (a * e1 + b * e2) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            ax.add_collection3d(Poly3DCollection([quad], facecolor="0.6", alpha=0.25))


def plot_arm(
    robot: DHRobot,
    q_or_path: object,
    obstacles: Sequence[Any] | Any | None = None,
    *,
    ax: Any | None = None,
    elev: float | None = None,
    azim: float | None = None,
    path: str | os.PathLike[str] | None = None,
    tool_radius: float | None = None,
    frames: int = 8,
    title: str | None = None,
    dpi: int = 100,
) -> tuple[Any, Any]:
    """Draw the arm's link capsules at a configuration, or along a path.

    Planar arms (see :func:`is_planar`) are drawn in the x-y plane with their capsules to
    scale, unless a view angle or 3D axes are given; other arms in 3D, links as thick lines.
    A path is followed along its straight joint-space segments; ``frames`` configurations
    spread over it are drawn (fading from light to dark) with the trace of the tool point.

    Args:
        robot: The robot.
        q_or_path: A configuration (n,) or a path (K, n), rad or m.
        obstacles: Obstacles of :mod:`dhkin.planning` to draw, or None.
        ax: matplotlib axes to draw into (3D axes, ``projection="3d"``, for a spatial robot or
            a view angle); default a new figure of 6 x 6 inches made without pyplot.
        elev: Elevation of the 3D view, degrees (matplotlib's ``view_init``); default the
            axes' own (30 for new axes). Giving a view angle draws a planar arm in 3D too.
        azim: Azimuth of the 3D view, degrees; default the axes' own (-60 for new axes).
        path: Optional file to save the figure to; the format follows the suffix (``.png``,
            ``.pdf``, ``.svg``).
        tool_radius: Also draw the tool capsule of this radius (the robot needs a tool).
        frames: Largest number of configurations drawn along a path.
        title: Axes title.
        dpi: Resolution of raster formats when saving.

    Returns:
        ``(fig, ax)``: the matplotlib ``Figure`` and the axes drawn on.

    Raises:
        InputShapeError: ``q_or_path`` is not (n,) or (K, n).
        InputValueError: ``ax`` is 2D where 3D axes are needed.

    Example:
        >>> import dhkin, torch
        >>> from dhkin.plot import plot_arm
        >>> fig, ax = plot_arm(dhkin.load_robot("puma560"), torch.zeros(6), elev=20, azim=45)
        >>> ax.name, ax.elev, ax.azim
        ('3d', 20, 45)
    """
    from ..planning.collision import _obstacle_list, link_capsules

    Q = _numpy(q_or_path)
    if Q.ndim == 1:
        Q = Q[None]
    if Q.ndim != 2 or Q.shape[-1] != robot.n or len(Q) == 0:
        raise InputShapeError(
            f"q_or_path: expected shape ({robot.n},) or (K, {robot.n}), got {tuple(Q.shape)}"
        )
    obs = _obstacle_list(obstacles)
    if len(Q) > 1:  # joint-space straight segments between the waypoints, densely
        seg = np.linalg.norm(np.diff(Q, axis=0), axis=1)
        s = np.concatenate(([0.0], np.cumsum(seg)))
        if s[-1] > 0:
            grid = np.unique(np.concatenate((np.linspace(0.0, s[-1], 200), s)))
            Q = np.stack([np.interp(grid, s, Q[:, j]) for j in range(Q.shape[1])], axis=1)
    qt = torch.from_numpy(Q)
    p0, p1, rad = (x.detach().numpy() for x in link_capsules(robot, qt, tool_radius=tool_radius))
    tip = robot.fk(qt).detach()[:, :3, 3].numpy()
    pick = np.unique(np.linspace(0, len(Q) - 1, min(frames, len(Q))).round().astype(int))
    planar = is_planar(robot)
    pts = np.concatenate((p0.reshape(-1, 3), p1.reshape(-1, 3), tip))
    span = float(np.abs(pts).max()) + float(rad.max(initial=0.0)) + 0.05
    lim = np.array([[-span, span]] * 3)
    three_d = not planar or elev is not None or azim is not None or _is_3d(ax)
    fig, ax = _figure(three_d, title, ax)
    shades = np.linspace(0.35, 1.0, len(pick))
    if not three_d:
        from matplotlib.patches import Polygon

        _draw_obstacles_2d(ax, obs, lim)
        for alpha, k in zip(shades, pick, strict=True):
            for i in range(p0.shape[1]):
                outline = _capsule_outline(p0[k, i, :2], p1[k, i, :2], max(float(rad[i]), 1e-3))
                ax.add_patch(
                    Polygon(
                        outline,
                        closed=True,
                        facecolor="tab:blue",
                        alpha=0.25 * alpha,
                        edgecolor="tab:blue",
                        linewidth=0.8,
                        zorder=2,
                    )
                )
            chain = np.concatenate((p0[k, :, :2], p1[k, -1:, :2]))
            ax.plot(chain[:, 0], chain[:, 1], "-o", color="tab:blue", alpha=alpha, ms=3, zorder=3)
        if len(Q) > 1:
            ax.plot(tip[:, 0], tip[:, 1], "--", color="tab:orange", label="tool path", zorder=4)
            ax.legend(loc="upper right")
        ax.set_xlim(*lim[0])
        ax.set_ylim(*lim[1])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, alpha=0.3)
    else:
        _draw_obstacles_3d(ax, obs, lim)
        for alpha, k in zip(shades, pick, strict=True):
            chain = np.concatenate((p0[k], p1[k, -1:]))
            ax.plot(
                chain[:, 0],
                chain[:, 1],
                chain[:, 2],
                "-o",
                color="tab:blue",
                alpha=alpha,
                linewidth=4,
                ms=4,
            )
        if len(Q) > 1:
            ax.plot(tip[:, 0], tip[:, 1], tip[:, 2], "--", color="tab:orange", label="tool path")
            ax.legend(loc="upper right")
        ax.set_xlim(*lim[0])
        ax.set_ylim(*lim[1])
        ax.set_zlim(*lim[2])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.view_init(elev=ax.elev if elev is None else elev, azim=ax.azim if azim is None else azim)
    if path is not None:
        fig.savefig(Path(path), dpi=dpi)
    return fig, ax
