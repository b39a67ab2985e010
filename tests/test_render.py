"""Frames drawn by dhkin_envs.render and episodes recorded by dhkin_envs.record.

Pixel positions are computed here by hand from the documented view (``extent`` metres from the
centre to the shorter side, u right, v down), never through the renderer's own projection; the
PUMA's wrist centre comes from the textbook closed form, not from dhkin's FK.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from PIL import Image, ImageSequence

import dhkin
from dhkin.errors import InputShapeError, InputValueError
from dhkin_envs._render_planar import COLORS as PLANAR
from dhkin_envs._render_spatial import COLORS as SPATIAL
from dhkin_envs._render_view import BACKGROUND, frame_array
from dhkin_envs.render import PlanarScene, SpatialScene, record, render_frame

A1 = A2 = 0.5


def arm(q1: float, q2: float) -> np.ndarray:
    """Link frame origins (3, 2) of a 2R arm with a1 = a2 = 0.5 m, by hand."""
    p1 = np.array([A1 * math.cos(q1), A1 * math.sin(q1)])
    p2 = p1 + np.array([A2 * math.cos(q1 + q2), A2 * math.sin(q1 + q2)])
    return np.stack((np.zeros(2), p1, p2))


def pixel(img: np.ndarray, uv: tuple[float, float]) -> tuple[int, ...]:
    assert 0 <= uv[0] < img.shape[1] and 0 <= uv[1] < img.shape[0], uv
    return tuple(int(c) for c in img[math.floor(uv[1]), math.floor(uv[0])])


def planar_uv(p: np.ndarray, extent: float = 1.1, size=(480, 480), center=(0.0, 0.0)):
    s = min(size) / (2 * extent)
    return (size[1] / 2 + (p[0] - center[0]) * s, size[0] / 2 - (p[1] - center[1]) * s)


# ---------------------------------------------------------------------- planar frames
@pytest.mark.parametrize("size", [(480, 480), (200, 320), (321, 97)])
def test_frame_shape_dtype_and_fresh(size) -> None:
    scene = PlanarScene(origins=arm(0.3, 0.8), goal=[0.2, -0.5], size=size)
    a, b = render_frame(scene), render_frame(scene)
    assert a.shape == (*size, 3) and a.dtype == np.uint8
    assert a.flags.writeable and a.flags.c_contiguous
    assert a is not b and not np.shares_memory(a, b)
    a[:] = 0  # writing into one frame changes no later one
    np.testing.assert_array_equal(render_frame(scene), b)
    spatial = SpatialScene(origins=np.array([[0, 0, 0], [0, 0, 0.3], [0.3, 0, 0.3]]), size=size)
    f = render_frame(spatial)
    assert f.shape == (*size, 3) and f.dtype == np.uint8 and f.flags.writeable


@pytest.mark.parametrize("size", [(480, 480), (17, 5000), (3000, 23), (1, 1)])
def test_frame_array_is_the_image(size) -> None:
    rng = np.random.default_rng(sum(size))
    pixels = rng.integers(0, 256, (*size, 3), dtype=np.uint8)
    out = frame_array(Image.fromarray(pixels))
    assert out.dtype == np.uint8 and out.flags.writeable and out.flags.c_contiguous
    np.testing.assert_array_equal(out, pixels)


def test_arm_and_goal_pixels() -> None:
    origins = arm(0.9, -1.6)
    goal = np.array([-0.6, -0.4])
    img = render_frame(PlanarScene(origins=origins, goal=goal))
    assert pixel(img, planar_uv(goal)) == PLANAR["goal"]
    for i in range(2):  # link midpoints
        assert pixel(img, planar_uv(0.5 * (origins[i] + origins[i + 1]))) == PLANAR["link"]
    assert pixel(img, planar_uv(origins[1])) == PLANAR["joint"]  # the elbow
    # A point of the view far from everything is background.
    assert pixel(img, planar_uv(np.array([-1.03, 1.03]))) == BACKGROUND


@settings(max_examples=40, deadline=None)
@given(
    gx=st.floats(-1.0, 1.0),
    gy=st.floats(-1.0, 1.0),
    cx=st.floats(-0.5, 0.5),
    extent=st.floats(0.8, 2.0),
    h=st.integers(120, 600),
    w=st.integers(120, 600),
)
def test_goal_lands_on_its_pixel(gx, gy, cx, extent, h, w) -> None:
    goal = np.array([gx, gy])
    center = (cx, 0.1)
    uv = planar_uv(goal, extent, (h, w), center)
    assume(1 <= uv[0] < w - 1 and 1 <= uv[1] < h - 1)  # inside the view
    scene = PlanarScene(origins=arm(0.4, 0.4), goal=goal, extent=extent, size=(h, w), center=center)
    assert pixel(render_frame(scene), uv) == PLANAR["goal"]
    np.testing.assert_allclose(scene.to_pixels(goal), uv, atol=1e-9)


def test_workpiece_material_and_gouge() -> None:
    # A flat workpiece at y = 0.6 from x = 0.3 to 0.5, its outward normal towards the base (-y).
    x = np.linspace(0.3, 0.5, 201)  # 1 mm cells
    work = np.stack((x, np.full_like(x, 0.6)), axis=1)
    material = np.where(x < 0.4, 0.0, 0.002)  # first half removed, second half untouched
    material[(x > 0.34) & (x < 0.36)] = -0.001  # gouged 1 mm below the profile
    extent, layer_px = 1.1, 8.0
    scene = PlanarScene(
        origins=arm(-0.5, 0.3), workpiece=work, material=material, extent=extent, layer_px=layer_px
    )
    img = render_frame(scene)
    shown = layer_px * (2 * extent / 480)  # the 2 mm layer is drawn layer_px pixels thick
    assert shown > 0.002  # exaggerated
    down = np.array([0.0, -1.0])
    at = lambda xx, depth: planar_uv(np.array([xx, 0.6]) + depth * down)  # noqa: E731
    assert pixel(img, at(0.45, 0.5 * shown)) == PLANAR["material"]
    assert pixel(img, at(0.38, 0.5 * shown)) == PLANAR["removed"]
    assert pixel(img, at(0.35, -0.25 * shown)) == PLANAR["gouge"]
    assert pixel(img, at(0.45, -0.02)) == PLANAR["workpiece"]  # the body, beyond the profile
    assert pixel(img, at(0.45, 1.5 * shown)) == BACKGROUND  # above the layer


def test_default_normals_face_the_base() -> None:
    x = np.linspace(0.3, 0.5, 50)
    work = np.stack((x, np.full_like(x, 0.6)), axis=1)
    material = np.full(50, 0.002)
    explicit = PlanarScene(
        origins=arm(-0.5, 0.3),
        workpiece=work,
        normals=np.tile([0.0, -1.0], (50, 1)),
        material=material,
    )
    implicit = PlanarScene(origins=arm(-0.5, 0.3), workpiece=work[::-1], material=material)
    np.testing.assert_array_equal(render_frame(explicit), render_frame(implicit))


def test_trail_tool_and_disc() -> None:
    origins = arm(0.2, 0.9)
    d = origins[2] - origins[1]
    tool = origins[2] + 0.1 * d / np.linalg.norm(d)
    trail = np.stack((np.linspace(-0.8, -0.2, 20), np.full(20, -0.7)), axis=1)
    img = render_frame(
        PlanarScene(origins=origins, tool=tool, disc_radius=0.01, trail=trail, extent=1.2)
    )
    assert pixel(img, planar_uv(tool, 1.2)) == PLANAR["disc"]
    assert pixel(img, planar_uv(origins[2] + 0.05 * d / np.linalg.norm(d), 1.2)) == PLANAR["shank"]
    assert pixel(img, planar_uv(np.array([-0.5, -0.7]), 1.2)) == PLANAR["trail"]


def test_scene_errors_name_the_field() -> None:
    with pytest.raises(InputShapeError, match="origins"):
        PlanarScene(origins=np.zeros((3, 3)))
    with pytest.raises(InputValueError, match="origins"):
        PlanarScene(origins=[[0.0, 0.0], [np.nan, 0.0]])
    with pytest.raises(InputValueError, match="material"):
        PlanarScene(origins=arm(0, 0), material=np.zeros(3))
    with pytest.raises(InputShapeError, match="material"):
        PlanarScene(origins=arm(0, 0), workpiece=np.zeros((4, 2)), material=np.zeros(3))
    with pytest.raises(InputValueError, match="size"):
        PlanarScene(origins=arm(0, 0), size=(4, 4))
    with pytest.raises(InputValueError, match="extent"):
        PlanarScene(origins=arm(0, 0), extent=0.0)
    with pytest.raises(InputShapeError, match="goal_axes"):
        SpatialScene(origins=np.zeros((2, 3)), goal=np.zeros(3), goal_axes=np.eye(4))
    with pytest.raises(InputValueError, match="scene"):
        render_frame("not a scene")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- spatial frames
@pytest.mark.parametrize(
    ("elev", "azim", "point", "uv"),
    [
        (0.0, 0.0, (0.0, 0.3, 0.2), (240 + 72, 240 - 48)),  # from +x: y right, z up
        (0.0, -90.0, (0.3, 0.7, 0.2), (240 + 72, 240 - 48)),  # from -y: x right, z up
        (0.0, 90.0, (0.3, 0.0, -0.2), (240 - 72, 240 + 48)),  # from +y: -x right
        (90.0, -90.0, (0.5, 0.25, 0.7), (240 + 120, 240 - 60)),  # from above: x right, y up
        (45.0, 0.0, (0.0, 0.0, 0.5), (240, 240 - 120 / math.sqrt(2))),  # z foreshortened
    ],
)
def test_spatial_projection_of_known_points(elev, azim, point, uv) -> None:
    scene = SpatialScene(
        origins=np.zeros((2, 3)), elev=elev, azim=azim, extent=1.0, center=np.zeros(3)
    )
    np.testing.assert_allclose(scene.to_pixels(np.array(point)), uv, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(elev=st.floats(-90, 90), azim=st.floats(-360, 360), shift=st.floats(-2, 2))
def test_spatial_view_is_orthographic(elev, azim, shift) -> None:
    scene = SpatialScene(origins=np.zeros((2, 3)), elev=elev, azim=azim)
    basis = scene.view_basis()
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(basis[0], basis[1]), basis[2], atol=1e-12)  # right-handed
    p = np.array([0.1, -0.4, 0.3])
    # Moving along the view direction does not move the pixel; moving across it moves it 1:1.
    np.testing.assert_allclose(scene.to_pixels(p + shift * basis[2]), scene.to_pixels(p), atol=1e-9)
    d = scene.to_pixels(p + shift * basis[0]) - scene.to_pixels(p)
    np.testing.assert_allclose(d, [shift / scene.metres_per_pixel, 0.0], atol=1e-9)


def test_puma_wrist_centre_and_goal_pixels() -> None:
    """Front view (elev 0, azim -90: x right, z up) of the PUMA; the wrist centre by hand."""
    q1, q2, q3 = 0.0, -0.4, 0.9
    d2, a2, d4 = 0.14909, 0.4318, 0.43307
    r = a2 * math.cos(q2) + d4 * math.sin(q2 + q3)
    wrist = np.array(
        [math.cos(q1) * r - d2 * math.sin(q1), math.sin(q1) * r + d2 * math.cos(q1),
         -a2 * math.sin(q2) + d4 * math.cos(q2 + q3)]
    )  # fmt: skip
    puma = dhkin.load_robot("puma560")
    q = torch.tensor([q1, q2, q3, 0.3, -0.5, 0.2], dtype=torch.float64)
    origins = puma.fk_all(q)[:, :3, 3].numpy()
    goal = np.array([-0.5, 0.0, 0.4])
    scene = SpatialScene(
        origins=origins, goal=goal, elev=0.0, azim=-90.0, center=np.zeros(3), extent=1.0
    )
    img = render_frame(scene)
    to_uv = lambda p: (240 + p[0] * 240, 240 - p[2] * 240)  # noqa: E731
    assert max(pixel(img, to_uv(wrist))) < 60  # a joint dot (dark, shaded by depth)
    assert pixel(img, to_uv(goal)) == SPATIAL["goal"]
    # The upper arm's midpoint is drawn in the link colour (shaded by depth: same hue).
    mid = pixel(img, to_uv(0.5 * (origins[2] + origins[1])))
    ratio = np.array(mid) / np.array(SPATIAL["link"])
    assert np.ptp(ratio) < 0.05 and 0.65 < ratio.mean() <= 1.0
    assert pixel(img, (5, 5)) == BACKGROUND


# ---------------------------------------------------------------------- record
class FakeArmEnv(gym.Env):
    """A 2R arm moved by joint velocity, rendered through PlanarScene (independent of the envs)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self, render_mode: str | None = "rgb_array", steps: int = 7, bad_frame_at: int = -1
    ):
        self.render_mode = render_mode
        self.steps = steps
        self.bad_frame_at = bad_frame_at
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.concatenate((self.q, self.goal)).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.q = self.np_random.uniform(-math.pi, math.pi, 2)
        self.goal = self.np_random.uniform(-0.7, 0.7, 2)
        self.t = 0
        self.trail = [arm(*self.q)[-1]]
        return self._obs(), {}

    def step(self, action):
        self.q = self.q + 0.2 * np.asarray(action, dtype=np.float64)
        self.t += 1
        self.trail.append(arm(*self.q)[-1])
        return self._obs(), 0.0, False, self.t >= self.steps, {}

    def render(self) -> np.ndarray:
        if self.t == self.bad_frame_at:
            return np.zeros((10, 10), np.uint8)
        scene = PlanarScene(origins=arm(*self.q), goal=self.goal, trail=np.array(self.trail))
        return render_frame(scene)


class RecordingPolicy:
    """SB3-style predict that remembers the episode_start flags it was given."""

    def __init__(self) -> None:
        self.starts: list[bool] = []

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        assert deterministic is True and obs.shape == (4,)
        self.starts.append(bool(np.asarray(episode_start)[0]))
        return np.array([1.0, -0.5], np.float32), state


def read_gif(path: Path) -> list[np.ndarray]:
    with Image.open(path) as im:
        return [np.array(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


def test_record_gif_frames_and_episode_starts(tmp_path: Path) -> None:
    env = FakeArmEnv(steps=7)
    policy = RecordingPolicy()
    out = record(env, policy, tmp_path / "sub" / "run.gif", seed=3, episodes=2)
    assert out == tmp_path / "sub" / "run.gif"
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask  # as open() would make it, not 0600
    frames = read_gif(out)
    assert len(frames) == 2 * (1 + 7)  # one frame after each reset and each step
    assert policy.starts == ([True] + [False] * 6) * 2
    with Image.open(out) as im:
        assert im.info["duration"] == 100  # metadata render_fps = 10
    # The first frame is the seeded reset's, exactly (the palette holds every colour drawn).
    env.reset(seed=3)
    np.testing.assert_array_equal(frames[0], env.render())
    assert list(tmp_path.rglob(".*")) == []  # no temporary file left


def test_record_callable_policy_fps_and_determinism(tmp_path: Path) -> None:
    a = record(FakeArmEnv(steps=4), lambda obs: -obs[:2] / 4, tmp_path / "a.gif", seed=1, fps=25)
    b = record(FakeArmEnv(steps=4), lambda obs: -obs[:2] / 4, tmp_path / "b.gif", seed=1, fps=25)
    assert a.read_bytes() == b.read_bytes()
    assert len(read_gif(a)) == 5
    with Image.open(a) as im:
        assert im.info["duration"] == 40
    assert (
        len(
            read_gif(
                record(
                    FakeArmEnv(steps=4),
                    lambda o: np.zeros(2),
                    tmp_path / "c.gif",
                    max_steps=2,
                    seed=0,
                )
            )
        )
        <= 3
    )


def test_record_is_atomic(tmp_path: Path) -> None:
    target = tmp_path / "run.gif"
    target.write_bytes(b"old")

    def failing(obs):
        failing.calls += 1  # type: ignore[attr-defined]
        if failing.calls == 3:  # type: ignore[attr-defined]
            raise RuntimeError("policy broke")
        return np.zeros(2, np.float32)

    failing.calls = 0  # type: ignore[attr-defined]
    with pytest.raises(RuntimeError, match="policy broke"):
        record(FakeArmEnv(), failing, target, seed=0)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]
    with pytest.raises(InputShapeError, match="render"):
        record(FakeArmEnv(bad_frame_at=2), RecordingPolicy(), tmp_path / "new.gif", seed=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]


def test_record_errors(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    policy = RecordingPolicy()
    with pytest.raises(InputValueError, match="render_mode"):
        record(FakeArmEnv(render_mode=None), policy, tmp_path / "x.gif")
    with pytest.raises(InputValueError, match="path"):
        record(FakeArmEnv(), policy, tmp_path / "x.png")
    with pytest.raises(InputValueError, match="episodes"):
        record(FakeArmEnv(), policy, tmp_path / "x.gif", episodes=0)
    with pytest.raises(InputValueError, match="policy"):
        record(FakeArmEnv(), object(), tmp_path / "x.gif")
    env = FakeArmEnv()
    env.metadata = {"render_modes": ["rgb_array"]}
    with pytest.raises(InputValueError, match="render_fps"):
        record(env, policy, tmp_path / "x.gif")
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # the extra is not installed
    with pytest.raises(ImportError, match="video"):
        record(FakeArmEnv(), policy, tmp_path / "x.mp4")
    assert list(tmp_path.iterdir()) == []


def test_record_mp4(tmp_path: Path) -> None:
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = record(FakeArmEnv(steps=9), RecordingPolicy(), tmp_path / "run.mp4", seed=0)
    frames, _ = ffmpeg.count_frames_and_secs(str(out))
    assert frames == 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mp4"]
