"""The material layer: a height field along the path, cut by the disc.

A layer of :data:`LAYER` (2 mm) lies on the target profile between A and B, on the side of the
outward normal. It is held as one height per cell: the profile's arc length [0, L] is split into
``ceil(L / CELL)`` equal cells of about 1 mm, padded to :data:`MAX_CELLS` so that a batch of
profiles of different lengths shares one array (padding cells are masked and hold 0). A cell's
height ``h`` is measured along the profile's normal at the cell's centre: ``h = LAYER`` is
untouched, ``0`` is cut down to the profile, ``< 0`` is cut below it.

Cutting. A cell whose normal line meets the disc (centre ``c``, radius ``r``) is cut down to
the disc's lower edge on that line: with ``a`` and ``b`` the tangential and normal coordinates
of ``c`` from the cell's profile point, the edge is at ``b - sqrt(r² - a²)`` for ``|a| < r``,
and the height becomes the smaller of the two. The cut is applied at the disc's position after
every step (at 0.1 m/s and dt = 0.02 s the disc moves 2 mm per step, leaving scallops of
``r - sqrt(r² - (1 mm)²) = 0.05 mm``).

Areas. Between heights 0 and h, a cell of width w holds the area ``w (h + k h² / 2)`` (the
annular sector of an arc with curvature k; ``w h`` for a line). The removed fraction is the
removed area over the layer's area ``sum w (T + k T² / 2)``, heights clipped to [0, T]; cutting
below the profile removes no layer. The torch path is differentiable where the disc is the
active cut (the new height is a minimum over the old height and the disc's edge).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from ._array import Array, clip, dot, gather_last, namespace, safe_sqrt, total
from .profile import Profile, frame_at

__all__ = [
    "CELL",
    "LAYER",
    "MAX_CELLS",
    "MAX_LENGTH",
    "Cells",
    "cut",
    "full_area",
    "layer_area",
    "make_cells",
    "removed_fraction",
    "sample_heights",
]

LAYER = 0.002
"""Thickness of the material layer, m."""
CELL = 0.001
"""Nominal cell width along the path, m."""
MAX_LENGTH = 0.20
"""Longest path the height field holds, m."""
MAX_CELLS = round(MAX_LENGTH / CELL)
"""Cells per episode in the padded height field (200)."""


class Cells(NamedTuple):
    """The cells of a batch of profiles (padded to ``C = MAX_CELLS``).

    Attributes:
        point: Profile point at each cell's centre, (B, C, 2) m.
        tangent: Unit tangent there, (B, C, 2).
        normal: Outward unit normal there, (B, C, 2).
        mask: Whether the cell lies on the path (not padding), (B, C) bool.
        width: Cell width ``L / ceil(L / CELL)``, (B,) m.
        curvature: The profile's curvature, (B,) 1/m.
    """

    point: Array
    tangent: Array
    normal: Array
    mask: Array
    width: Array
    curvature: Array


def make_cells(prof: Profile) -> tuple[Cells, Array]:
    """The cells of NumPy profiles and the untouched height field.

    Args:
        prof: Profiles of NumPy float arrays, batch (B,), lengths in (0, MAX_LENGTH].

    Returns:
        ``(cells, heights)``: the :class:`Cells` and the heights (B, C) m (``LAYER`` on the
        path, 0 in the padding).
    """
    length = np.asarray(prof.length, dtype=np.float64)
    count = np.ceil(length / CELL - 1e-9).astype(np.int64)
    width = length / count
    k = np.arange(MAX_CELLS)
    mask = k[None, :] < count[:, None]
    u = np.where(mask, (k[None, :] + 0.5) * width[:, None], 0.0)
    p, t, n = frame_at(prof, u)
    heights = np.where(mask, LAYER, 0.0)
    return Cells(p, t, n, mask, width, np.asarray(prof.curvature, dtype=np.float64)), heights


def cut(heights: Array, cells: Cells, centre: Array, radius: float) -> Array:
    """Heights after the disc has cut every cell under it.

    Args:
        heights: Heights, (B, C) m.
        cells: The cells.
        centre: Disc centres, (B, 2) m.
        radius: Disc radius, m.

    Returns:
        New heights, (B, C) m (a new array; padding cells unchanged).
    """
    xp = namespace(heights, centre)
    d = centre[:, None, :] - cells.point
    a = dot(d, cells.tangent)
    b = dot(d, cells.normal)
    room = radius * radius - a * a
    edge = b - safe_sqrt(room)
    under = (room > 0.0) & cells.mask
    return xp.where(under, xp.minimum(heights, edge), heights)


def layer_area(heights: Array, cells: Cells) -> Array:
    """Area of the layer still standing, (B,) m² (heights clipped to [0, LAYER])."""
    xp = namespace(heights)
    h = clip(heights, 0.0, LAYER)
    k = cells.curvature[:, None]
    area = (h + 0.5 * k * h * h) * cells.width[:, None]
    return total(xp.where(cells.mask, area, 0.0 * area))


def full_area(cells: Cells) -> Array:
    """Area of the untouched layer, (B,) m²: ``L (T + k T² / 2)``."""
    count = total(cells.mask)
    return count * cells.width * (LAYER + 0.5 * cells.curvature * LAYER * LAYER)


def removed_fraction(heights: Array, cells: Cells) -> Array:
    """Removed area over the layer's area, (B,) in [0, 1]."""
    total = full_area(cells)
    return 1.0 - layer_area(heights, cells) / total


def sample_heights(
    heights: Array, cells: Cells, u: Array, spacing: float, count: int, length: Array
) -> Array:
    """Heights ahead of a point of the path, linearly interpolated between cell centres.

    Args:
        heights: Heights, (B, C) m.
        cells: The cells.
        u: Arc length coordinates of the tool's foot on the profile, (B,) m.
        spacing: Distance between samples, m.
        count: Number of samples K; sample j lies ``(j + 1) * spacing`` ahead of ``u``.
        length: Path lengths, (B,) m.

    Returns:
        Heights (B, K) m; 0 outside [0, L] (no material beyond A and B).
    """
    xp = namespace(heights, u)
    offs = (np.arange(count) + 1.0) * spacing
    us = u[:, None] + (offs if xp is np else torch.from_numpy(offs).to(u))[None, :]
    inside = (us >= 0.0) & (us <= length[:, None])
    x = us / cells.width[:, None] - 0.5
    ncell = total(cells.mask)[:, None]
    top = ncell - 1
    x = xp.minimum(xp.maximum(x, 0.0 * x), top + 0.0 * x)
    i0 = xp.floor(x)
    frac = x - i0
    j0 = i0.astype(np.int64) if xp is np else i0.long()
    j1 = xp.minimum(j0 + 1, top)
    h0, h1 = gather_last(heights, j0), gather_last(heights, j1)
    h = h0 + frac * (h1 - h0)
    return xp.where(inside, h, 0.0 * h)
