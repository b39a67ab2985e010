"""Frames of an env as plain NumPy images, drawn with Pillow (no matplotlib).

An env describes what it shows in a *scene*, a small frozen dataclass of NumPy arrays in metres,
and :func:`render_frame` turns the scene into an ``(H, W, 3)`` ``uint8`` RGB image:

- :class:`PlanarScene`: a planar arm seen from above its x-y plane, with the goal, the tool path,
  and for grinding the workpiece with its layer of material (what remains and what is removed).
- :class:`SpatialScene`: a spatial arm (the PUMA 560) as a wireframe in an orthographic view from
  elevation and azimuth angles, over a ground grid, with the goal and optional orientation axes.

The scenes know nothing of the envs: an env's ``render()`` builds one from its robot's
``fk_all`` frame origins and its task state. The static part of a frame (background, grid, axes)
is drawn once per view and reused, so a frame costs well under a millisecond at 480x480
(``benchmarks/render.py`` measures it).

Image coordinates: ``u`` to the right and ``v`` downwards in pixels; a point at ``(u, v)`` lies
in the pixel ``(floor(u), floor(v))``, that is ``image[floor(v), floor(u)]``.
:meth:`PlanarScene.to_pixels` and :meth:`SpatialScene.to_pixels` give the projection used.

:func:`record` (from the private ``_record`` module) runs a policy in an env and writes the frames
to a GIF or an MP4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dhkin.errors import InputShapeError, InputValueError

from ._record import record
from ._render_planar import draw_planar
from ._render_spatial import draw_spatial
from ._render_view import planar_to_pixels, spatial_basis, spatial_to_pixels

__all__ = ["PlanarScene", "SpatialScene", "record", "render_frame"]

_DEFAULT_SIZE = (480, 480)


def _points(value: object, name: str, dim: int, *, optional: bool = False) -> np.ndarray | None:
    """A finite float64 array of shape (k, dim), k >= 1 (or None where optional)."""
    if value is None:
        if optional:
            return None
        raise InputValueError(f"{name}: expected an array of shape (k, {dim}), got None")
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != dim or arr.shape[0] < 1:
        raise InputShapeError(f"{name}: expected shape (k, {dim}) with k >= 1, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputValueError(f"{name}: expected finite values (no NaN or Inf)")
    return arr


def _vector(value: object, name: str, dim: int) -> np.ndarray | None:
    """A finite float64 vector of shape (dim,), or None."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (dim,):
        raise InputShapeError(f"{name}: expected shape ({dim},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputValueError(f"{name}: expected finite values (no NaN or Inf)")
    return arr


def _axes(value: object, name: str) -> np.ndarray | None:
    """A finite (3, 3) rotation-like matrix whose columns are the x, y, z axes, or None."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3, 3):
        raise InputShapeError(f"{name}: expected shape (3, 3) (columns x, y, z), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputValueError(f"{name}: expected finite values (no NaN or Inf)")
    return arr


def _size(value: tuple[int, int]) -> tuple[int, int]:
    try:
        h, w = (int(v) for v in value)
    except (TypeError, ValueError):
        raise InputValueError(f"size: expected (height, width) in pixels, got {value!r}") from None
    if h < 16 or w < 16 or h > 8192 or w > 8192:
        raise InputValueError(f"size: expected (height, width) within 16..8192, got {value!r}")
    return (h, w)


def _positive(value: float, name: str, *, zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not zero):
        want = ">= 0" if zero else "> 0"
        raise InputValueError(f"{name}: expected a finite number {want}, got {value!r}")
    return v


@dataclass(frozen=True, eq=False)
class PlanarScene:
    """What one frame of a planar arm shows, in metres in the arm's x-y plane.

    The view is square in metres: ``extent`` is the half-width of the shorter image side, centred
    on ``center``; x points right and y up in the image.

    The material layer of grinding (2 mm) is far thinner than a pixel at a whole-arm view (about
    4.6 mm per pixel at the default 1.1 m extent and 480 pixels), so it is drawn exaggerated:
    the full layer is drawn at least ``layer_px`` pixels thick, and every height inside it (and
    every gouge below the profile) is scaled by the same factor. The arm, the disc and the
    workpiece itself are drawn to scale.

    Attributes:
        origins: ``(n + 1, 2)`` link frame origins, base first (``fk_all(q)[..., :2, 3]``).
        tool: ``(2,)`` tool point (origin of ``fk(q)``), drawn as a shank from the last origin,
            or None when the tool point is the last origin.
        goal: ``(2,)`` goal point, or None.
        trail: ``(m, 2)`` tool path so far, oldest first, or None.
        workpiece: ``(k, 2)`` target profile from A to B (an arc is given sampled, for example at
            the height field's cells), or None.
        normals: ``(k, 2)`` outward unit normals of the profile (towards the arm), or None to
            take the polyline's normals on the side of the base.
        material: ``(k,)`` remaining material height above the profile at each profile point,
            in metres (``layer`` where untouched, 0 where cut to the profile, negative where
            gouged), or None.
        layer: Thickness of the material layer in metres (2 mm).
        disc_radius: Radius of the grinding disc at the tool point in metres; 0 draws no disc.
        link_radius: Half-width of the drawn links in metres (at least 2 pixels).
        extent: Half-width of the view in metres (shorter image side).
        center: ``(2,)`` point at the image centre, in metres.
        size: Image ``(height, width)`` in pixels.
        grid: Spacing of the background grid in metres; 0 draws none.
        layer_px: Least drawn thickness of the full layer, in pixels.
    """

    origins: np.ndarray
    tool: np.ndarray | None = None
    goal: np.ndarray | None = None
    trail: np.ndarray | None = None
    workpiece: np.ndarray | None = None
    normals: np.ndarray | None = None
    material: np.ndarray | None = None
    layer: float = 0.002
    disc_radius: float = 0.0
    link_radius: float = 0.02
    extent: float = 1.1
    center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    size: tuple[int, int] = _DEFAULT_SIZE
    grid: float = 0.1
    layer_px: float = 8.0

    def __post_init__(self) -> None:
        setattr_ = object.__setattr__
        origins = _points(self.origins, "origins", 2)
        assert origins is not None
        if origins.shape[0] < 2:
            raise InputShapeError(f"origins: expected (n + 1, 2) with n >= 1, got {origins.shape}")
        setattr_(self, "origins", origins)
        setattr_(self, "tool", _vector(self.tool, "tool", 2))
        setattr_(self, "goal", _vector(self.goal, "goal", 2))
        setattr_(self, "trail", _points(self.trail, "trail", 2, optional=True))
        center = _vector(self.center, "center", 2)
        assert center is not None
        setattr_(self, "center", center)
        work = _points(self.workpiece, "workpiece", 2, optional=True)
        setattr_(self, "workpiece", work)
        for name in ("normals", "material"):
            if getattr(self, name) is not None and work is None:
                raise InputValueError(f"{name}: given without a workpiece")
        if work is not None:
            if work.shape[0] < 2:
                raise InputShapeError(f"workpiece: expected (k, 2) with k >= 2, got {work.shape}")
            k = work.shape[0]
            normals = _points(self.normals, "normals", 2, optional=True)
            if normals is not None and normals.shape[0] != k:
                raise InputShapeError(f"normals: expected shape ({k}, 2), got {normals.shape}")
            setattr_(self, "normals", normals)
            if self.material is not None:
                mat = np.asarray(self.material, dtype=np.float64)
                if mat.shape != (k,):
                    raise InputShapeError(f"material: expected shape ({k},), got {mat.shape}")
                if not np.isfinite(mat).all():
                    raise InputValueError("material: expected finite values (no NaN or Inf)")
                setattr_(self, "material", mat)
        setattr_(self, "layer", _positive(self.layer, "layer"))
        setattr_(self, "disc_radius", _positive(self.disc_radius, "disc_radius", zero=True))
        setattr_(self, "link_radius", _positive(self.link_radius, "link_radius", zero=True))
        setattr_(self, "extent", _positive(self.extent, "extent"))
        setattr_(self, "grid", _positive(self.grid, "grid", zero=True))
        setattr_(self, "layer_px", _positive(self.layer_px, "layer_px", zero=True))
        setattr_(self, "size", _size(self.size))

    @property
    def metres_per_pixel(self) -> float:
        """Metres per pixel of this view."""
        return 2.0 * self.extent / min(self.size)

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """Image coordinates of points in the arm's plane.

        Args:
            points: ``(..., 2)`` points in metres.

        Returns:
            ``(..., 2)`` float64 ``(u, v)`` pixel coordinates (u right, v down).
        """
        return planar_to_pixels(np.asarray(points, np.float64), self.center, self.extent, self.size)


@dataclass(frozen=True, eq=False)
class SpatialScene:
    """What one frame of a spatial arm shows, in metres in the world frame (z up).

    The view is orthographic from the direction given by ``elev`` and ``azim`` (degrees, the
    convention of matplotlib's 3D axes: azimuth about z from the x axis, elevation above the
    x-y plane), centred on ``center``, ``extent`` metres from the centre to the shorter image
    side. The arm is a wireframe (links as thick lines, joints as dots, its shadow on the ground)
    over a ground grid at ``ground`` height.

    Attributes:
        origins: ``(n + 1, 3)`` link frame origins, base first (``fk_all(q)[..., :3, 3]``).
        tool: ``(3,)`` tool point (origin of ``fk(q)``), drawn as a shank from the last origin,
            or None when the tool point is the last origin.
        tool_axes: ``(3, 3)`` tool orientation (columns x, y, z: ``fk(q)[..., :3, :3]``), drawn
            as red, green and blue axes at the tool point, or None.
        goal: ``(3,)`` goal position, or None.
        goal_axes: ``(3, 3)`` goal orientation (columns x, y, z), or None.
        trail: ``(m, 3)`` tool path so far, oldest first, or None.
        elev: Elevation of the view direction in degrees.
        azim: Azimuth of the view direction in degrees.
        extent: Half-width of the view in metres (shorter image side).
        center: ``(3,)`` point at the image centre, in metres.
        size: Image ``(height, width)`` in pixels.
        ground: Height of the ground plane in metres.
        grid: Spacing of the ground grid in metres; 0 draws none.
        grid_extent: Half-width of the ground grid in metres, around the world origin.
        link_width: Width of the drawn links in pixels.
        axis_length: Length of the drawn orientation axes in metres.
    """

    origins: np.ndarray
    tool: np.ndarray | None = None
    tool_axes: np.ndarray | None = None
    goal: np.ndarray | None = None
    goal_axes: np.ndarray | None = None
    trail: np.ndarray | None = None
    elev: float = 25.0
    azim: float = -60.0
    extent: float = 1.0
    center: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -0.15]))
    size: tuple[int, int] = _DEFAULT_SIZE
    ground: float = -0.65
    grid: float = 0.1
    grid_extent: float = 1.0
    link_width: int = 9
    axis_length: float = 0.12

    def __post_init__(self) -> None:
        setattr_ = object.__setattr__
        origins = _points(self.origins, "origins", 3)
        assert origins is not None
        if origins.shape[0] < 2:
            raise InputShapeError(f"origins: expected (n + 1, 3) with n >= 1, got {origins.shape}")
        setattr_(self, "origins", origins)
        setattr_(self, "tool", _vector(self.tool, "tool", 3))
        setattr_(self, "tool_axes", _axes(self.tool_axes, "tool_axes"))
        setattr_(self, "goal", _vector(self.goal, "goal", 3))
        setattr_(self, "goal_axes", _axes(self.goal_axes, "goal_axes"))
        if self.goal_axes is not None and self.goal is None:
            raise InputValueError("goal_axes: given without a goal position")
        setattr_(self, "trail", _points(self.trail, "trail", 3, optional=True))
        center = _vector(self.center, "center", 3)
        assert center is not None
        setattr_(self, "center", center)
        for name in ("elev", "azim", "ground"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise InputValueError(f"{name}: expected a finite number, got {v!r}")
            setattr_(self, name, v)
        setattr_(self, "extent", _positive(self.extent, "extent"))
        setattr_(self, "grid", _positive(self.grid, "grid", zero=True))
        setattr_(self, "grid_extent", _positive(self.grid_extent, "grid_extent", zero=True))
        setattr_(self, "axis_length", _positive(self.axis_length, "axis_length", zero=True))
        width = int(self.link_width)
        if width < 1:
            raise InputValueError(f"link_width: expected at least 1 pixel, got {self.link_width!r}")
        setattr_(self, "link_width", width)
        setattr_(self, "size", _size(self.size))

    @property
    def metres_per_pixel(self) -> float:
        """Metres per pixel of this view (in the image plane)."""
        return 2.0 * self.extent / min(self.size)

    def view_basis(self) -> np.ndarray:
        """The view's unit vectors as rows: right, up (in the image) and towards the viewer.

        Returns:
            ``(3, 3)`` float64, an orthonormal right-handed basis.
        """
        return spatial_basis(self.elev, self.azim).copy()

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """Image coordinates of world points (orthographic projection).

        Args:
            points: ``(..., 3)`` points in metres.

        Returns:
            ``(..., 2)`` float64 ``(u, v)`` pixel coordinates (u right, v down).
        """
        basis = spatial_basis(self.elev, self.azim)
        pts = np.asarray(points, np.float64)
        return spatial_to_pixels(pts, basis, self.center, self.extent, self.size)


def render_frame(scene: PlanarScene | SpatialScene) -> np.ndarray:
    """Draw one frame of a scene.

    Args:
        scene: A :class:`PlanarScene` or a :class:`SpatialScene`.

    Returns:
        ``(H, W, 3)`` uint8 RGB image, ``(H, W) = scene.size``; a fresh array at every call.

    Raises:
        InputValueError: If ``scene`` is neither kind of scene.
    """
    if isinstance(scene, PlanarScene):
        return draw_planar(scene)
    if isinstance(scene, SpatialScene):
        return draw_spatial(scene)
    raise InputValueError(
        f"scene: expected a PlanarScene or a SpatialScene, got {type(scene).__name__}"
    )
