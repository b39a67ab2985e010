"""The ``dhkin`` command line."""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dhkin`` command.

    Args:
        argv: Arguments (defaults to ``sys.argv[1:]``).

    Returns:
        The process exit status.
    """
    parser = argparse.ArgumentParser(prog="dhkin", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="PUMA 560 FK at its named configurations and a timed batch")
    demo.add_argument("--robot", default="puma560", help="built-in name or YAML path")
    demo.add_argument(
        "--batch", type=int, default=100_000, help="configurations in the timed batch"
    )
    args = parser.parse_args(argv)
    if args.command == "demo":
        from .demo import run

        run(args.robot, args.batch)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
