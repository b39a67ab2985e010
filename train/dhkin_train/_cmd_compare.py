"""``dhkin compare``: trained policies against IK controllers on the same episodes."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]

_EXAMPLE = """example:
  dhkin train configs/train/planar_reach_ppo.yaml
  dhkin compare configs/compare/planar_reach.yaml --out runs/compare/planar
  dhkin compare configs/compare/planar_reach.yaml --set episodes=200 --set gif=false
"""


def register(sub: Any) -> None:
    """Add the ``compare`` subcommand to ``sub`` (argparse's subparsers)."""
    p = sub.add_parser(
        "compare",
        help="run trained policies and IK controllers on the same seeded episodes",
        description="Compare methods on the same episodes; write report.md, results.csv, plots.",
        epilog=_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", help="the comparison config (configs/compare/*.yaml)")
    p.add_argument("--out", help="output folder (default runs/compare/<config>-<time>)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key (dotted; the value is YAML); repeatable",
    )
    p.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from .compare import compare, load_compare_config

    cfg = load_compare_config(args.config, args.overrides)
    res = compare(cfg, args.out)
    print(f"\n{res.table}\n\nreport: {res.out / 'report.md'}")
    return 0
