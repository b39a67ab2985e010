"""``dhkin sweep``: seeds x a hyperparameter grid of training runs on Ray Tune."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]

_EXAMPLE = """example:
  dhkin sweep configs/sweeps/planar_reach_ppo_lr.yaml
  dhkin sweep configs/sweeps/planar_reach_ppo_lr.yaml --address ray://head:10001 \
      --out /shared/sweeps/lr
"""


def register(sub: Any) -> None:
    """Add the ``sweep`` subcommand to ``sub`` (argparse's subparsers)."""
    sw = sub.add_parser(
        "sweep",
        help="run seeds x a hyperparameter grid of training runs as Ray Tune trials",
        description="Run every trial of a sweep config on Ray Tune, then measure each trial's\n"
        "best policy on held-out episodes and write report.md and results.csv.",
        epilog=_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sw.add_argument("config", help="the sweep config (configs/sweeps/*.yaml)")
    sw.add_argument("--out", help="the sweep folder (default runs/sweeps/<name>)")
    sw.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a training-config key in every trial, after the sweep's own set: "
        "(dotted keys, YAML values); repeatable",
    )
    sw.add_argument(
        "--address",
        help="join this Ray cluster (ray://HOST:PORT, HOST:PORT or auto) instead of starting "
        "Ray here",
    )
    sw.add_argument(
        "--storage", help="Tune's storage_path (default: the sweep folder; s3://... on a cluster)"
    )
    sw.add_argument("--quiet", action="store_true", help="no Tune status updates")
    sw.set_defaults(handler=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import run_sweep

    res = run_sweep(
        args.config,
        args.out,
        args.address,
        args.storage,
        verbose=0 if args.quiet else 1,
        overrides=args.overrides,
    )
    print(res.table, end="")
    if res.failed:
        print(f"failed trials: {', '.join(res.failed)}")
    print(f"report: {res.report}")
    return 1 if res.failed else 0
