"""``dhkin demo``: the main job (train, compare, gate)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["register"]

_EXAMPLE = """example:
  dhkin demo                          # train, compare, gate at 95% (README's main job)
  dhkin demo --budget tiny --gate off # the whole pipeline in seconds, no gate
"""


def _gate(text: str) -> float | None:
    if text.lower() in ("off", "none"):
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a rate in [0, 1] or 'off', got {text!r}"
        ) from None


def register(sub: Any) -> None:
    """Add the ``demo`` subcommand to ``sub`` (argparse's subparsers)."""
    demo = sub.add_parser(
        "demo",
        help="train RL policies and compare them with analytic and numeric IK",
        description="Train PPO on PlanarReach and Grind, compare with IK on the same episodes.",
        epilog=_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    demo.add_argument("--out", help="the demo's folder (default runs/demo/<time>)")
    demo.add_argument(
        "--budget", default="full", choices=("full", "tiny"), help="how much to train"
    )
    demo.add_argument(
        "--gate", type=_gate, default=0.95, help="least PlanarReach success within 5 cm, or off"
    )
    demo.add_argument("--setup-seconds", type=float, help="setup's wall time (make demo passes it)")
    demo.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from .demo import run_demo

    res = run_demo(
        args.out,
        args.budget,
        args.gate,
        args.setup_seconds,
        progress_bar=sys.stdout.isatty(),
    )
    return res.status
