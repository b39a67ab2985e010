"""Pictures of arms and workspaces: the files are written and are valid PNG images."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import seed_tables
import torch

import dhkin
from dhkin.errors import InputShapeError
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
    out = plot_arm(planar2r(), path, obs, path=tmp_path / "arm2d.png", title="2R")
    assert out == tmp_path / "arm2d.png"
    assert_png(out)
    assert_png(plot_arm(planar2r(), torch.zeros(2), path=tmp_path / "one.png"))


def test_plot_spatial_arm(tmp_path: Path) -> None:
    q = torch.linspace(0, 1, 5, dtype=torch.float64)[:, None] * torch.tensor(
        [0.5, -0.4, 0.8, 0.2, 0.3, 0.1]
    )
    obs = [
        Sphere([0.35, 0.0, 0.15], 0.2),
        Box([-0.4, 0.3, 0.0], [0.1, 0.1, 0.2]),
        HalfSpace([0, 0, 1.0], -0.6),
    ]
    assert_png(plot_arm(seed_puma(), q, obs, path=tmp_path / "arm3d.png"))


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
