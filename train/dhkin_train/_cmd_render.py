"""``dhkin render``: record an episode of an env driven by a trained run or an IK controller.

The policy is a run folder (:func:`dhkin_train.load_policy`, with the run's ``env_kwargs``) or
one of the controllers of :mod:`dhkin_envs`: ``analytic``
(:class:`~dhkin_envs.AnalyticIKController`), ``numeric`` (:class:`~dhkin_envs.NumericIKController`)
and ``resolved-rate``
(:class:`~dhkin_envs.ResolvedRateController`, for ``dhkin/Grind-v0``). The file's suffix picks
the format: ``.gif`` (Pillow) or ``.mp4`` (the ``video`` extra) through
:func:`dhkin_envs.render.record`, or ``.png`` for the episode's last frame.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from dhkin.errors import DHKinError, InputValueError

from ._cli_io import add_json, add_parser, emit, named

__all__ = ["register"]

_CONTROLLERS = ("analytic", "numeric", "resolved-rate")
_SUFFIXES = (".gif", ".mp4", ".png")

_EXAMPLE = """\
dhkin render dhkin/PlanarReach-v0 --policy analytic --out reach.gif
dhkin render PumaReach-v0 --policy numeric --out puma.png --steps 40 --seed 3
dhkin render dhkin/Grind-v0 --policy resolved-rate --out grind.mp4 --steps 200
dhkin render dhkin/PlanarReach-v0 --policy runs/planar-ppo-seed0 --out ppo.gif"""


def register(sub: Any) -> None:
    """Add the ``render`` subcommand to ``sub`` (argparse's subparsers)."""
    p = add_parser(sub, "render", "record an episode of an env to a GIF, MP4 or PNG", _EXAMPLE)
    p.add_argument("env_id", metavar="ENV_ID", help="a dhkin env id (the dhkin/ prefix optional)")
    p.add_argument(
        "--policy",
        required=True,
        metavar="RUN_DIR|analytic|numeric|resolved-rate",
        help="a run folder of dhkin train, or an IK controller",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="output .gif, .mp4 or .png")
    p.add_argument("--steps", type=int, default=50, help="most steps of the episode (50)")
    p.add_argument("--seed", type=int, default=0, help="seed of the episode's reset (0)")
    p.add_argument("--episodes", type=int, default=1, help="episodes one after another (1)")
    p.add_argument("--fps", type=float, help="frames per second (default: the env's)")
    add_json(p)
    p.set_defaults(handler=_run)


def _env_id(text: str) -> str:
    import dhkin_envs

    env_id = text if text.startswith("dhkin/") else f"dhkin/{text}"
    if env_id not in dhkin_envs.ENV_IDS:
        raise InputValueError(
            f"ENV_ID: unknown env {text!r}; expected one of {', '.join(dhkin_envs.ENV_IDS)}"
        )
    return env_id


def _policy(text: str, env_id: str) -> tuple[Any, dict[str, Any]]:
    """``(policy or controller class, env kwargs)`` for ``--policy``."""
    import dhkin_envs

    if text in _CONTROLLERS:
        cls = {
            "analytic": dhkin_envs.AnalyticIKController,
            "numeric": dhkin_envs.NumericIKController,
            "resolved-rate": dhkin_envs.ResolvedRateController,
        }[text]
        return cls, {}
    if not Path(text).is_dir():
        raise InputValueError(
            f"--policy: expected {', '.join(_CONTROLLERS)} or a run folder, got {text!r}"
        )
    from .policy import load_policy
    from .run import RunDir

    try:
        config = RunDir(text).read_config()
        if config.get("env_id") != env_id:
            raise InputValueError(
                f"ENV_ID: the run {text!r} was trained on {config.get('env_id')!r}, not {env_id!r}"
            )
        policy = load_policy(text)
    except InputValueError:
        raise
    except DHKinError as err:
        raise named(err, "--policy") from None
    return policy, dict(config.get("env_kwargs") or {})


def _png(env: Any, policy: Any, out: Path, *, seed: int, episodes: int, steps: int) -> None:
    from PIL import Image

    from dhkin_envs._record import _frames

    frames = _frames(env, policy, seed=seed, episodes=episodes, deterministic=True, max_steps=steps)
    try:
        last = next(frames)  # the frame after the reset: there is always one
        for frame in frames:
            last = frame
    finally:
        frames.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp.png")
    os.close(fd)
    try:
        Image.fromarray(last).save(tmp, format="PNG")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 is not what a user's file should get
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _run(args: argparse.Namespace) -> int:
    import gymnasium as gym

    from dhkin_envs.render import record

    env_id = _env_id(args.env_id)
    out = Path(args.out)
    if out.suffix.lower() not in _SUFFIXES:
        raise InputValueError(
            f"--out: expected a file ending in .gif, .mp4 or .png, got {args.out!r}"
        )
    for option, value in (("--steps", args.steps), ("--episodes", args.episodes)):
        if value < 1:
            raise InputValueError(f"{option}: expected an integer >= 1, got {value}")
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise InputValueError(f"--fps: expected a finite number > 0, got {args.fps}")
    policy, kwargs = _policy(args.policy, env_id)
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    try:
        if isinstance(policy, type):
            try:
                policy = policy(env)
            except DHKinError as err:
                raise named(err, f"--policy {args.policy}") from None
        if out.suffix.lower() == ".png":
            _png(env, policy, out, seed=args.seed, episodes=args.episodes, steps=args.steps)
        else:
            try:
                record(env, policy, out, seed=args.seed, episodes=args.episodes, fps=args.fps,
                       max_steps=args.steps)  # fmt: skip
            except ImportError as err:
                raise InputValueError(f"--out: {err}") from None
    finally:
        env.close()
    data = {
        "env_id": env_id,
        "policy": args.policy,
        "out": str(out),
        "seed": args.seed,
        "steps": args.steps,
        "episodes": args.episodes,
    }
    emit(args, data, lambda: f"wrote {out} ({env_id}, policy {args.policy}, seed {args.seed})")
    return 0
