"""``dhkin train`` (and ``train --resume``) and ``dhkin export``."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]

_TRAIN_EXAMPLE = """example:
  dhkin train configs/train/planar_reach_ppo.yaml --run-dir runs/planar_ppo
  dhkin train configs/train/planar_reach_ppo.yaml --set n_timesteps=200000 --set seed=1
  dhkin train --resume runs/planar_ppo        # from its last complete checkpoint
"""

_EXPORT_EXAMPLE = """example:
  dhkin export runs/planar_ppo --out planar_ppo.pt2
  dhkin export runs/planar_ppo --out planar_ppo_last.pt2 --which last
"""


def register(sub: Any) -> None:
    """Add the ``train`` and ``export`` subcommands to ``sub`` (argparse's subparsers)."""
    tr = sub.add_parser(
        "train",
        help="train from a YAML config, or resume a run folder",
        epilog=_TRAIN_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tr.add_argument("config", nargs="?", help="the config file (configs/train/*.yaml)")
    tr.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key (dotted for nested keys; the value is YAML); repeatable",
    )
    tr.add_argument("--run-dir", help="the run folder (default runs/<config>-seed<seed>)")
    tr.add_argument("--resume", metavar="RUN_DIR", help="continue this run folder")
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.set_defaults(handler=_train, parser=tr)
    ex = sub.add_parser(
        "export",
        help="write a run's deterministic policy (torch.export)",
        epilog=_EXPORT_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ex.add_argument("run_dir", help="the run folder")
    ex.add_argument("--out", required=True, help="output file (.pt2, or .onnx with onnx)")
    ex.add_argument("--which", choices=("best", "last"), default="best", help="which model")
    ex.set_defaults(handler=_export)


def _train(args: argparse.Namespace) -> int:
    from .train import resume, train_file

    progress = not args.no_progress
    if args.resume:
        if args.config or args.overrides or args.run_dir:
            args.parser.error("--resume RUN_DIR takes no config, --set or --run-dir")
        folder = resume(args.resume, progress_bar=progress)
    else:
        if not args.config:
            args.parser.error("train needs a CONFIG.yaml (or --resume RUN_DIR)")
        folder = train_file(args.config, args.overrides, args.run_dir, progress_bar=progress)
    print(f"run folder: {folder.path}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from .export import export_policy

    out = export_policy(args.run_dir, args.out, args.which)
    print(f"exported: {out}")
    return 0
