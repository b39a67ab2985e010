"""Projections and cached backgrounds shared by the planar and spatial renderers (private).

Pixel coordinates are ``(u, v)``: u to the right, v downwards, the point ``(u, v)`` lying in the
pixel ``image[floor(v), floor(u)]``. A view is square in metres: ``extent`` metres from its
centre to the shorter image side.
"""

from __future__ import annotations

import functools
import math
import threading

import numpy as np
from PIL import Image, ImageDraw

__all__ = [
    "BACKGROUND",
    "canvas",
    "disc",
    "frame_array",
    "planar_background",
    "planar_to_pixels",
    "polyline2",
    "spatial_background",
    "spatial_basis",
    "spatial_to_pixels",
]

BACKGROUND = (247, 247, 244)
_GRID = (226, 226, 222)
_AXIS = (196, 196, 192)
_GROUND = (236, 238, 232)


_local = threading.local()
_SHIFTS = (np.array([0.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0]))


def canvas(background: Image.Image) -> Image.Image:
    """A working image holding a copy of ``background``, reused by this thread's next frames.

    Pasting into a kept image costs a copy but no allocation; each thread has its own, so
    frames drawn in parallel threads do not share one.
    """
    kept: dict[int, tuple[Image.Image, Image.Image]] | None = getattr(_local, "canvases", None)
    if kept is None:
        kept = _local.canvases = {}
    entry = kept.get(id(background))
    if entry is None or entry[0] is not background:
        if len(kept) >= 16:
            kept.clear()
        entry = kept[id(background)] = (background, background.copy())
        return entry[1]
    entry[1].paste(background)
    return entry[1]


def frame_array(img: Image.Image) -> np.ndarray:
    """A fresh, writable ``(H, W, 3)`` uint8 array of an RGB image.

    Pillow's raw encoder fills the array block by block (what ``Image.tobytes`` does, without
    its one big ``bytes`` object and the copy out of it). Besides saving a copy this keeps the
    frame's cost steady: once a process has freed a large buffer (a matplotlib figure, a torch
    tensor), glibc serves and trims megabyte-sized temporaries from the heap, and ``np.array(img)``
    then page-faults its two temporaries in at every frame, about 4x slower. Falls back to
    ``np.array(img)`` where the encoder is not available.
    """
    w, h = img.size
    out = np.empty((h, w, 3), dtype=np.uint8)
    flat = out.reshape(-1)
    try:
        img.load()
        encoder = Image._getencoder("RGB", "raw", "RGB")
    except (AttributeError, TypeError, OSError):  # pragma: no cover - other Pillow versions
        return np.array(img, dtype=np.uint8)
    try:
        encoder.setimage(img.im, (0, 0, w, h))
        pos, code = 0, 0
        block = max(65536, 4 * w)
        while not code:
            _, code, data = encoder.encode(block)
            flat[pos : pos + len(data)] = np.frombuffer(data, dtype=np.uint8)
            pos += len(data)
    finally:
        encoder.cleanup()
    if code < 0 or pos != flat.size:  # pragma: no cover - an encoder error
        return np.array(img, dtype=np.uint8)
    return out


def disc(draw: ImageDraw.ImageDraw, uv: np.ndarray, r: float, fill: tuple[int, int, int]) -> None:
    """A filled disc of radius ``r`` pixels centred on the pixel coordinates ``uv`` (2,)."""
    u, v = float(uv[0]), float(uv[1])
    draw.ellipse((u - r, v - r, u + r, v + r), fill=fill)


def polyline2(draw: ImageDraw.ImageDraw, uv: np.ndarray, fill: tuple[int, int, int]) -> None:
    """A polyline two pixels wide, from ``(m, 2)`` pixel coordinates.

    Drawn as three one-pixel polylines shifted by a pixel: Pillow draws wide lines as one
    polygon per segment, which costs tens of times more for a long path.
    """
    for shift in _SHIFTS:
        pts: list[float] = (uv + shift).ravel().tolist()
        draw.line(pts, fill=fill, width=1)


def _scale(extent: float, size: tuple[int, int]) -> float:
    """Pixels per metre."""
    return min(size) / (2.0 * extent)


def planar_to_pixels(
    points: np.ndarray, center: np.ndarray, extent: float, size: tuple[int, int]
) -> np.ndarray:
    """``(..., 2)`` points in metres -> ``(..., 2)`` pixel coordinates of a planar view."""
    h, w = size
    s = _scale(extent, size)
    out = np.empty(points.shape, np.float64)
    out[..., 0] = 0.5 * w + (points[..., 0] - center[0]) * s
    out[..., 1] = 0.5 * h - (points[..., 1] - center[1]) * s
    return out


@functools.lru_cache(maxsize=64)
def _basis(elev: float, azim: float) -> np.ndarray:
    e, a = math.radians(elev), math.radians(azim)
    ce, se, ca, sa = math.cos(e), math.sin(e), math.cos(a), math.sin(a)
    basis = np.array(
        [
            [-sa, ca, 0.0],  # right
            [-se * ca, -se * sa, ce],  # up
            [ce * ca, ce * sa, se],  # towards the viewer
        ]
    )
    basis.setflags(write=False)
    return basis


def spatial_basis(elev: float, azim: float) -> np.ndarray:
    """Rows right, up and towards the viewer of an orthographic view (degrees, read-only)."""
    return _basis(float(elev), float(azim))


def spatial_to_pixels(
    points: np.ndarray,
    basis: np.ndarray,
    center: np.ndarray,
    extent: float,
    size: tuple[int, int],
) -> np.ndarray:
    """``(..., 3)`` world points in metres -> ``(..., 2)`` pixel coordinates (orthographic)."""
    h, w = size
    s = _scale(extent, size)
    rel = points - center
    out = np.empty((*points.shape[:-1], 2), np.float64)
    out[..., 0] = 0.5 * w + (rel @ basis[0]) * s
    out[..., 1] = 0.5 * h - (rel @ basis[1]) * s
    return out


@functools.lru_cache(maxsize=16)
def planar_background(
    size: tuple[int, int], extent: float, center: tuple[float, float], grid: float
) -> Image.Image:
    """The static part of a planar frame: grid lines every ``grid`` metres and the two axes."""
    h, w = size
    img = Image.new("RGB", (w, h), BACKGROUND)
    draw = ImageDraw.Draw(img)
    c = np.asarray(center)
    half_w = 0.5 * w / _scale(extent, size)
    half_h = 0.5 * h / _scale(extent, size)
    if grid > 0.0 and min(half_w, half_h) / grid < 200:
        for x in np.arange(math.ceil((c[0] - half_w) / grid), (c[0] + half_w) / grid + 1) * grid:
            u = planar_to_pixels(np.array([x, 0.0]), c, extent, size)[0]
            draw.line([(u, 0), (u, h)], fill=_GRID, width=1)
        for y in np.arange(math.ceil((c[1] - half_h) / grid), (c[1] + half_h) / grid + 1) * grid:
            v = planar_to_pixels(np.array([0.0, y]), c, extent, size)[1]
            draw.line([(0, v), (w, v)], fill=_GRID, width=1)
    o = planar_to_pixels(np.zeros(2), c, extent, size)
    draw.line([(o[0], 0), (o[0], h)], fill=_AXIS, width=1)
    draw.line([(0, o[1]), (w, o[1])], fill=_AXIS, width=1)
    return img


@functools.lru_cache(maxsize=16)
def spatial_background(
    size: tuple[int, int],
    elev: float,
    azim: float,
    extent: float,
    center: tuple[float, float, float],
    ground: float,
    grid: float,
    grid_extent: float,
) -> Image.Image:
    """The static part of a spatial frame: the ground grid and the world x and y axes."""
    h, w = size
    img = Image.new("RGB", (w, h), BACKGROUND)
    draw = ImageDraw.Draw(img)
    basis = spatial_basis(elev, azim)
    c = np.asarray(center)

    def px(p: list[float]) -> tuple[float, float]:
        uv = spatial_to_pixels(np.asarray(p, np.float64), basis, c, extent, size)
        return (float(uv[0]), float(uv[1]))

    g = grid_extent
    if g > 0.0:
        corners = [
            px([-g, -g, ground]),
            px([g, -g, ground]),
            px([g, g, ground]),
            px([-g, g, ground]),
        ]
        draw.polygon(corners, fill=_GROUND)
        if grid > 0.0 and g / grid < 200:
            for t in np.arange(-math.floor(g / grid), math.floor(g / grid) + 1) * grid:
                draw.line([px([t, -g, ground]), px([t, g, ground])], fill=_GRID, width=1)
                draw.line([px([-g, t, ground]), px([g, t, ground])], fill=_GRID, width=1)
    axis = max(g, 0.3)
    draw.line([px([0.0, 0.0, ground]), px([axis, 0.0, ground])], fill=(222, 170, 170), width=2)
    draw.line([px([0.0, 0.0, ground]), px([0.0, axis, ground])], fill=(160, 205, 160), width=2)
    return img
