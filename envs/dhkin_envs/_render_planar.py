"""Drawing of a :class:`~dhkin_envs.render.PlanarScene` with Pillow (private)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from PIL import ImageDraw

from ._render_view import canvas, disc, frame_array, planar_background, polyline2

if TYPE_CHECKING:
    from .render import PlanarScene

__all__ = ["COLORS", "draw_planar"]

RGB = tuple[int, int, int]
COLORS: dict[str, RGB] = {
    "link": (58, 92, 150),
    "joint": (32, 34, 44),
    "base": (80, 82, 92),
    "shank": (96, 96, 104),
    "disc": (232, 150, 48),
    "goal": (36, 168, 72),
    "trail": (120, 160, 230),
    "workpiece": (150, 152, 160),
    "removed": (240, 214, 168),
    "material": (196, 112, 38),
    "gouge": (222, 30, 40),
}
_BODY_DEPTH = 0.05  # metres of workpiece drawn below the profile


def _flat(uv: np.ndarray) -> list[float]:
    out: list[float] = uv.ravel().tolist()
    return out


def _profile_normals(work: np.ndarray, base: np.ndarray) -> np.ndarray:
    """Unit normals of a polyline, all on the side of ``base``."""
    t = np.gradient(work, axis=0)
    n = np.stack((-t[:, 1], t[:, 0]), axis=1)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    if float(np.sum(n * (base - work))) < 0.0:
        n = -n
    return n


def _band(
    draw: ImageDraw.ImageDraw,
    scene: PlanarScene,
    bottom: np.ndarray,
    top: np.ndarray,
    fill: RGB,
) -> None:
    """Fill the band between two polylines of the same length."""
    ring = np.concatenate((top, bottom[::-1]))
    draw.polygon(_flat(scene.to_pixels(ring)), fill=fill)


def _draw_workpiece(draw: ImageDraw.ImageDraw, scene: PlanarScene) -> None:
    work = scene.workpiece
    assert work is not None
    normals = (
        scene.normals if scene.normals is not None else _profile_normals(work, scene.origins[0])
    )
    _band(draw, scene, work - _BODY_DEPTH * normals, work, COLORS["workpiece"])
    if scene.material is None:
        return
    # Exaggerate the layer to at least layer_px pixels; heights keep their proportion.
    gain = max(1.0, scene.layer_px * scene.metres_per_pixel / scene.layer)
    _band(draw, scene, work, work + (gain * scene.layer) * normals, COLORS["removed"])
    height = gain * scene.material[:, None]
    if (scene.material > 0.0).any():
        _band(draw, scene, work, work + np.maximum(height, 0.0) * normals, COLORS["material"])
    if (scene.material < 0.0).any():
        _band(draw, scene, work + np.minimum(height, 0.0) * normals, work, COLORS["gouge"])


def draw_planar(scene: PlanarScene) -> np.ndarray:
    """Draw a planar scene (see :class:`~dhkin_envs.render.PlanarScene`).

    Args:
        scene: The scene.

    Returns:
        ``(H, W, 3)`` uint8 RGB image.
    """
    c = scene.center
    img = canvas(
        planar_background(scene.size, scene.extent, (float(c[0]), float(c[1])), scene.grid)
    )
    draw = ImageDraw.Draw(img)
    ppm = 1.0 / scene.metres_per_pixel

    if scene.workpiece is not None:
        _draw_workpiece(draw, scene)
    if scene.trail is not None and scene.trail.shape[0] >= 2:
        polyline2(draw, scene.to_pixels(scene.trail), COLORS["trail"])

    joints = scene.to_pixels(scene.origins)
    width = max(4, round(2.0 * scene.link_radius * ppm))
    joint_r = 0.5 * width + 2.0
    base = joints[0]
    r = joint_r + 3.0
    draw.rectangle((base[0] - r, base[1] - r, base[0] + r, base[1] + r), fill=COLORS["base"])
    if scene.tool is not None:
        tip = scene.to_pixels(scene.tool)
        draw.line(
            _flat(np.stack((joints[-1], tip))), fill=COLORS["shank"], width=max(2, width // 2)
        )
    else:
        tip = joints[-1]
    draw.line(_flat(joints), fill=COLORS["link"], width=width)  # joints are dots
    for uv in joints:
        disc(draw, uv, joint_r, COLORS["joint"])
    if scene.disc_radius > 0.0:
        disc(draw, tip, max(3.0, scene.disc_radius * ppm), COLORS["disc"])
    else:
        disc(draw, tip, 0.5 * joint_r, COLORS["disc"])

    if scene.goal is not None:
        g = scene.to_pixels(scene.goal)
        ring = 10.0
        draw.ellipse(
            (g[0] - ring, g[1] - ring, g[0] + ring, g[1] + ring), outline=COLORS["goal"], width=2
        )
        disc(draw, g, 5.0, COLORS["goal"])
    return frame_array(img)
