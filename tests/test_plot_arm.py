"""Pictures of arms and workspaces: the files are written and are valid PNG images."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin.planning import Box, HalfSpace, Sphere
from dhkin.plot.arm import is_planar, plot_arm
from dhkin.plot.workspace import plot_workspace, sample_workspace

PI = math.pi
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def planar2r() -> dhkin.DHRobot:
    return dhkin.DHRobot([dhkin.Revolute(a=0.5, qlim=(-PI, PI), radius=0.03) for _ in range(2)])


def seed_puma() -> dhkin.DHRobot:
    return seed_tables.seed_puma(qlim=[(-2.5, 2.5)] * 6, radius=0.05, name="robot")


def assert_png(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    assert path.is_file() and path.read_bytes()[:8] == PNG_MAGIC
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100 and img.shape[2] in (3, 4)
    return img


def test_planarity() -> None:
    assert is_planar(planar2r())
    assert not is_planar(seed_puma())


def test_plot_planar_arm_along_path(tmp_path: Path) -> None:
    path = torch.tensor([[1.29, -2.82], [1.7, -2.4], [1.13, -0.83]], dtype=torch.float64)
    obs = [
        Box.from_bounds([0.35, -0.15, -0.15], [0.65, 0.15, 0.15]),
        Sphere([-0.5, 0.5, 0.0], 0.1),
        HalfSpace([0.0, 1.0, 0.0], -0.8),
    ]
    out = tmp_path / "arm2d.png"
    fig, ax = plot_arm(planar2r(), path, obs, path=out, title="2R")
    assert ax.figure is fig and ax.get_title() == "2R"
    assert_png(out)
    plot_arm(planar2r(), torch.zeros(2), path=tmp_path / "one.png")
    assert_png(tmp_path / "one.png")


def test_plot_spatial_arm(tmp_path: Path) -> None:
    q = torch.linspace(0, 1, 5, dtype=torch.float64)[:, None] * torch.tensor(
        [0.5, -0.4, 0.8, 0.2, 0.3, 0.1]
    )
    obs = [
        Sphere([0.35, 0.0, 0.15], 0.2),
        Box([-0.4, 0.3, 0.0], [0.1, 0.1, 0.2]),
        HalfSpace([0, 0, 1.0], -0.6),
    ]
    plot_arm(seed_puma(), q, obs, path=tmp_path / "arm3d.png")
    assert_png(tmp_path / "arm3d.png")


def test_plot_arm_returns_figure_and_saves_only_when_asked(tmp_path: Path) -> None:
    """A new figure (no pyplot) holds the drawing: one capsule outline per link and frame,
    the links' chain ending at the tool point of FK."""
    from matplotlib.figure import Figure

    robot, q = planar2r(), torch.tensor([0.4, -1.1], dtype=torch.float64)
    fig, ax = plot_arm(robot, q)
    assert isinstance(fig, Figure) and ax in fig.axes and ax.name != "3d"
    assert list(tmp_path.iterdir()) == []
    assert len(ax.patches) == robot.n  # one capsule per link, one configuration
    (line,) = ax.lines
    np.testing.assert_allclose(line.get_xydata()[-1], robot.fk(q)[:2, 3].numpy(), atol=1e-12)
    fig.savefig(tmp_path / "later.png")  # the caller saves when it wants to
    assert_png(tmp_path / "later.png")


def test_plot_arm_into_given_axes() -> None:
    """``ax=`` draws into the caller's axes (2D for a planar arm, 3D for a spatial one)."""
    from matplotlib.figure import Figure

    fig = Figure()
    ax2d = fig.add_subplot(1, 2, 1)
    ax3d = fig.add_subplot(1, 2, 2, projection="3d")
    f1, a1 = plot_arm(planar2r(), torch.zeros(2), ax=ax2d, title="left")
    f2, a2 = plot_arm(seed_puma(), torch.zeros(6), ax=ax3d)
    assert f1 is fig and f2 is fig and a1 is ax2d and a2 is ax3d
    assert len(ax2d.patches) == 2 and ax2d.get_title() == "left"
    (chain,) = ax3d.lines  # base, 6 link ends: 7 points, the last at the tool point
    x, y, z = chain.get_data_3d()
    np.testing.assert_allclose(
        [x[-1], y[-1], z[-1]], seed_puma().fk(torch.zeros(6, dtype=torch.float64))[:3, 3].numpy()
    )
    with pytest.raises(InputValueError, match="ax: expected 3D axes"):
        plot_arm(seed_puma(), torch.zeros(6), ax=Figure().add_subplot())


def test_plot_arm_view_angle() -> None:
    from matplotlib.figure import Figure

    _, ax = plot_arm(seed_puma(), torch.zeros(6), elev=15.0, azim=120.0)
    assert (ax.elev, ax.azim) == (15.0, 120.0)
    _, ax = plot_arm(seed_puma(), torch.zeros(6))
    assert (ax.elev, ax.azim) == (30.0, -60.0)  # matplotlib's default view
    mine = Figure().add_subplot(projection="3d")
    mine.view_init(elev=5.0, azim=10.0)
    _, ax = plot_arm(seed_puma(), torch.zeros(6), ax=mine, azim=50.0)
    assert (ax.elev, ax.azim) == (5.0, 50.0)  # only the angle given changes
    _, ax = plot_arm(planar2r(), torch.zeros(2), elev=90.0)  # a view angle: planar arm in 3D
    assert ax.name == "3d" and ax.elev == 90.0


def test_plot_arm_rejects_bad_shapes(tmp_path: Path) -> None:
    with pytest.raises(InputShapeError, match="q_or_path"):
        plot_arm(planar2r(), torch.zeros(3), path=tmp_path / "bad.png")


def test_workspace(tmp_path: Path) -> None:
    g = torch.Generator().manual_seed(0)
    q, p = sample_workspace(planar2r(), 500, generator=g)
    assert q.shape == (500, 2) and p.shape == (500, 3)
    assert bool(planar2r().within_limits(q).all()) and (p.norm(dim=-1) <= 1.0 + 1e-9).all()
    q2, _ = sample_workspace(planar2r(), 500, generator=torch.Generator().manual_seed(0))
    assert torch.equal(q, q2)
    assert_png(plot_workspace(planar2r(), n=800, path=tmp_path / "ws2d.png", generator=g))
    assert_png(plot_workspace(seed_puma(), n=800, path=tmp_path / "ws3d.png", generator=g))
