"""Record episodes of an env, driven by a policy, to a GIF (Pillow) or an MP4 (imageio-ffmpeg).

The file is written atomically: to a temporary file beside the target, renamed over it only once
complete, so an error (in the env, the policy or the writer) never leaves a partial file behind.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import os
import tempfile
from collections.abc import Callable, Generator
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from dhkin.errors import InputShapeError, InputValueError

__all__ = ["record"]

_FORMATS = (".gif", ".mp4")


def _fps(env: Any, fps: float | None) -> float:
    if fps is None:
        fps = getattr(env, "metadata", {}).get("render_fps")
        if fps is None:
            raise InputValueError(
                "fps: not given, and the env's metadata has no 'render_fps' to default to"
            )
    value = float(fps)
    if not math.isfinite(value) or value <= 0.0:
        raise InputValueError(f"fps: expected a finite number > 0, got {fps!r}")
    return value


def _actor(policy: Any, deterministic: bool) -> Callable[[Any, Any, np.ndarray], tuple[Any, Any]]:
    """``(obs, state, episode_start) -> (action, state)`` for SB3-style or plain policies."""
    predict = getattr(policy, "predict", None)
    if callable(predict):

        def act(obs: Any, state: Any, episode_start: np.ndarray) -> tuple[Any, Any]:
            action, state = predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )
            return action, state

        return act
    if callable(policy):
        return lambda obs, state, episode_start: (policy(obs), None)
    raise InputValueError(
        f"policy: expected an object with SB3's predict(obs, state, episode_start, "
        f"deterministic) or a callable obs -> action, got {type(policy).__name__}"
    )


def _check_frame(frame: object, shape: tuple[int, ...] | None) -> np.ndarray:
    arr = np.asarray(frame)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise InputShapeError(
            f"env.render(): expected an (H, W, 3) uint8 frame, got shape {arr.shape} "
            f"dtype {arr.dtype}"
        )
    if shape is not None and arr.shape != shape:
        raise InputShapeError(
            f"env.render(): expected every frame of shape {shape}, got {arr.shape}"
        )
    return arr


def _frames(
    env: Any,
    policy: Any,
    *,
    seed: int | None,
    episodes: int,
    deterministic: bool,
    max_steps: int | None,
) -> Generator[np.ndarray, None, None]:
    """Frames of ``episodes`` episodes: one after each reset and one after each step."""
    act = _actor(policy, deterministic)
    shape: tuple[int, ...] | None = None
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        frame = _check_frame(env.render(), shape)
        shape = frame.shape
        yield frame
        state: Any = None
        start = np.ones((1,), dtype=bool)
        steps = 0
        done = False
        while not done and (max_steps is None or steps < max_steps):
            action, state = act(obs, state, start)
            start = np.zeros((1,), dtype=bool)
            obs, _, terminated, truncated, _ = env.step(action)
            done = bool(terminated) or bool(truncated)
            steps += 1
            yield _check_frame(env.render(), shape)


def _write_gif(frames: Generator[np.ndarray, None, None], path: str, fps: float) -> None:
    # Palette images as they come (what Pillow's GIF writer does to RGB frames anyway), so a
    # long episode holds one byte per pixel, not three.
    images = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE) for f in frames]
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=max(10, round(1000.0 / fps)),
        loop=0,
    )


def _write_mp4(frames: Generator[np.ndarray, None, None], path: str, fps: float) -> None:
    imageio_ffmpeg = importlib.import_module("imageio_ffmpeg")  # the optional 'video' extra
    first = next(frames)
    h, w, _ = first.shape
    writer = imageio_ffmpeg.write_frames(
        path,
        (w, h),
        fps=fps,
        pix_fmt_in="rgb24",
        macro_block_size=2,
        ffmpeg_log_level="error",
    )
    writer.send(None)
    try:
        writer.send(np.ascontiguousarray(first).tobytes())
        for frame in frames:
            writer.send(np.ascontiguousarray(frame).tobytes())
    finally:
        writer.close()


def record(
    env: Any,
    policy: Any,
    path: str | os.PathLike[str],
    *,
    seed: int | None = None,
    episodes: int = 1,
    fps: float | None = None,
    deterministic: bool = True,
    max_steps: int | None = None,
) -> Path:
    """Run a policy in an env and write what ``env.render()`` shows to a GIF or an MP4.

    Each episode gives one frame after ``reset`` and one after every step, until the episode
    terminates or is truncated (or after ``max_steps`` steps). The first episode is reset with
    ``seed``, the next ones continue the env's random stream (Gymnasium's convention). The env
    is left open.

    A ``.gif`` is written with Pillow (frame times are kept in hundredths of a second, and
    Pillow merges identical consecutive frames into one longer frame). A ``.mp4`` needs the
    optional ``video`` extra (imageio-ffmpeg): ``pip install 'dhkin[video]'``.

    Args:
        env: A Gymnasium env made with ``render_mode="rgb_array"``.
        policy: An object with SB3's ``predict(obs, state=None, episode_start=None,
            deterministic=False) -> (action, state)`` (SB3 models, the IK controllers), or a
            callable ``obs -> action``.
        path: Output file, ending in ``.gif`` or ``.mp4``; missing folders are created.
        seed: Seed of the first reset (None: unseeded).
        episodes: Number of episodes recorded one after another, at least 1.
        fps: Frames per second of the file; by default the env's ``metadata["render_fps"]``.
        deterministic: Passed to ``predict``.
        max_steps: Most steps per episode (None: until the episode ends, for example by the
            time limit registered with the env).

    Returns:
        The path written.

    Raises:
        InputValueError: If the env does not render RGB arrays, the policy has no ``predict``
            and is not callable, the path's suffix is neither ``.gif`` nor ``.mp4``, or
            ``episodes``, ``fps`` or ``max_steps`` is out of range.
        InputShapeError: If a frame is not ``(H, W, 3)`` uint8, or frames change shape.
        ImportError: For an ``.mp4`` without the ``video`` extra.
    """
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in _FORMATS:
        raise InputValueError(f"path: expected a file ending in .gif or .mp4, got {str(out)!r}")
    if getattr(env, "render_mode", None) != "rgb_array":
        raise InputValueError(
            f"env: expected render_mode='rgb_array', got {getattr(env, 'render_mode', None)!r}"
        )
    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 1:
        raise InputValueError(f"episodes: expected an integer >= 1, got {episodes!r}")
    if max_steps is not None and (int(max_steps) != max_steps or max_steps < 1):
        raise InputValueError(f"max_steps: expected None or an integer >= 1, got {max_steps!r}")
    rate = _fps(env, fps)
    _actor(policy, deterministic)  # fail before the first reset
    if suffix == ".mp4":
        try:
            importlib.import_module("imageio_ffmpeg")
        except ImportError as exc:
            raise ImportError(
                "record: writing an .mp4 needs the optional 'video' extra (imageio-ffmpeg): "
                "pip install 'dhkin[video]', or write a .gif"
            ) from exc
    frames = _frames(
        env, policy, seed=seed, episodes=int(episodes), deterministic=deterministic,
        max_steps=None if max_steps is None else int(max_steps),
    )  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=f".tmp{suffix}")
    os.close(fd)
    try:
        (_write_gif if suffix == ".gif" else _write_mp4)(frames, tmp, rate)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would outlive the rename
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    finally:
        frames.close()
    return out
