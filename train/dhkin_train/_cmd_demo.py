"""``dhkin demo``: the main job."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``demo`` subcommand to ``sub`` (argparse's subparsers)."""
    demo = sub.add_parser("demo", help="PUMA 560 FK at its named configurations and a timed batch")
    demo.add_argument("--robot", default="puma560", help="built-in name or YAML path")
    demo.add_argument(
        "--batch", type=int, default=100_000, help="configurations in the timed batch"
    )
    demo.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from .demo import run

    run(args.robot, args.batch)
    return 0
