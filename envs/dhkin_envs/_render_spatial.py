"""Drawing of a :class:`~dhkin_envs.render.SpatialScene` with Pillow (private)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from PIL import ImageDraw

from ._render_view import (
    canvas,
    disc,
    frame_array,
    polyline2,
    spatial_background,
    spatial_basis,
    spatial_to_pixels,
)

if TYPE_CHECKING:
    from .render import SpatialScene

__all__ = ["AXES", "COLORS", "draw_spatial"]

RGB = tuple[int, int, int]
COLORS: dict[str, RGB] = {
    "link": (58, 92, 150),
    "joint": (32, 34, 44),
    "base": (80, 82, 92),
    "shank": (96, 96, 104),
    "shadow": (208, 210, 204),
    "goal": (36, 168, 72),
    "trail": (120, 160, 230),
    "tool": (232, 150, 48),
}
AXES: tuple[RGB, RGB, RGB] = ((220, 40, 40), (30, 160, 50), (40, 80, 230))


def _flat(uv: np.ndarray) -> list[float]:
    out: list[float] = uv.ravel().tolist()
    return out


def _shade(color: RGB, t: float) -> RGB:
    """``color`` darkened for far points (t = 0) and kept for near ones (t = 1)."""
    k = 0.7 + 0.3 * min(max(t, 0.0), 1.0)
    return (int(color[0] * k), int(color[1] * k), int(color[2] * k))


def draw_spatial(scene: SpatialScene) -> np.ndarray:
    """Draw a spatial scene (see :class:`~dhkin_envs.render.SpatialScene`).

    Args:
        scene: The scene.

    Returns:
        ``(H, W, 3)`` uint8 RGB image.
    """
    c = scene.center
    img = canvas(
        spatial_background(
            scene.size,
            scene.elev,
            scene.azim,
            scene.extent,
            (float(c[0]), float(c[1]), float(c[2])),
            scene.ground,
            scene.grid,
            scene.grid_extent,
        )
    )
    draw = ImageDraw.Draw(img)
    basis = spatial_basis(scene.elev, scene.azim)

    def px(points: np.ndarray) -> np.ndarray:
        return spatial_to_pixels(points, basis, c, scene.extent, scene.size)

    pts = scene.origins if scene.tool is None else np.concatenate((scene.origins, scene.tool[None]))
    n_links = scene.origins.shape[0] - 1
    width = scene.link_width

    # Shadow on the ground and the pedestal under the base.
    shadow = pts.copy()
    shadow[:, 2] = scene.ground
    draw.line(_flat(px(shadow)), fill=COLORS["shadow"], width=max(2, width // 2))
    uv = px(pts)
    if pts[0, 2] > scene.ground:
        draw.line(_flat(np.stack((px(shadow[0]), uv[0]))), fill=COLORS["base"], width=width + 4)
    r_base = 0.5 * width + 5.0
    disc(draw, px(shadow[0]), r_base, COLORS["base"])

    if scene.trail is not None and scene.trail.shape[0] >= 2:
        polyline2(draw, px(scene.trail), COLORS["trail"])

    # Links far to near (painter's order), shaded by depth.
    depth = (pts - c) @ basis[2]
    span = max(scene.extent, 1e-9)
    seg_depth = 0.5 * (depth[:-1] + depth[1:])
    for i in np.argsort(seg_depth, kind="stable"):
        if np.abs(uv[i + 1] - uv[i]).max() < 0.5 and i < n_links:
            continue  # coincident origins (a spherical wrist), nothing to draw
        t = 0.5 + 0.5 * float(seg_depth[i]) / span
        if i < n_links:
            fill, w = _shade(COLORS["link"], t), width
        else:
            fill, w = _shade(COLORS["shank"], t), max(2, width // 2)
        draw.line(_flat(uv[i : i + 2]), fill=fill, width=w)
        disc(draw, uv[i], 0.5 * w, fill)  # round the segment's ends
        disc(draw, uv[i + 1], 0.5 * w, fill)
    joint_r = 0.5 * width + 1.5
    for i in np.argsort(depth[: n_links + 1], kind="stable"):
        disc(draw, uv[i], joint_r, _shade(COLORS["joint"], 0.5 + 0.5 * float(depth[i]) / span))
    disc(draw, uv[-1], 0.5 * joint_r, COLORS["tool"])

    if scene.tool_axes is not None:
        _axes(draw, px, pts[-1], scene.tool_axes, scene.axis_length)
    if scene.goal is not None:
        g = px(scene.goal)
        if scene.goal_axes is not None:
            _axes(draw, px, scene.goal, scene.goal_axes, scene.axis_length)
        ring = 10.0
        draw.ellipse(
            (g[0] - ring, g[1] - ring, g[0] + ring, g[1] + ring), outline=COLORS["goal"], width=2
        )
        disc(draw, g, 5.0, COLORS["goal"])
    return frame_array(img)


def _axes(
    draw: ImageDraw.ImageDraw,
    px: Callable[[np.ndarray], np.ndarray],
    origin: np.ndarray,
    axes: np.ndarray,
    length: float,
) -> None:
    """Red, green and blue lines along the columns of ``axes`` from ``origin``."""
    ends = px(np.concatenate((origin[None], origin[None] + length * axes.T)))
    for k in range(3):
        draw.line(_flat(ends[[0, k + 1]]), fill=AXES[k], width=3)
