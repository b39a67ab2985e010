"""The ``dhkin`` command line: ``demo``, ``train``, ``train --resume`` and ``export``.

``dhkin train CONFIG.yaml [--set key=value ...] [--run-dir DIR]`` trains a config into a run
folder; ``dhkin train --resume RUN_DIR`` continues one from its last complete checkpoint;
``dhkin export RUN_DIR --out FILE`` writes its deterministic policy. A config that cannot load
exits with status 2 and one line naming the file and the key, before any run folder is written.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from dhkin.errors import DHKinError

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dhkin", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="PUMA 560 FK at its named configurations and a timed batch")
    demo.add_argument("--robot", default="puma560", help="built-in name or YAML path")
    demo.add_argument(
        "--batch", type=int, default=100_000, help="configurations in the timed batch"
    )
    tr = sub.add_parser("train", help="train from a YAML config, or resume a run folder")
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
    ex = sub.add_parser("export", help="write a run's deterministic policy (torch.export)")
    ex.add_argument("run_dir", help="the run folder")
    ex.add_argument("--out", required=True, help="output file (.pt2, or .onnx with onnx)")
    ex.add_argument("--which", choices=("best", "last"), default="best", help="which model")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dhkin`` command.

    Args:
        argv: Arguments (defaults to ``sys.argv[1:]``).

    Returns:
        The process exit status (2 for a config or run folder that cannot load).
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command == "demo":
        from .demo import run

        run(args.robot, args.batch)
        return 0
    try:
        if args.command == "train":
            from .train import resume, train_file

            progress = not args.no_progress
            if args.resume:
                if args.config or args.overrides or args.run_dir:
                    parser.error("--resume RUN_DIR takes no config, --set or --run-dir")
                folder = resume(args.resume, progress_bar=progress)
            else:
                if not args.config:
                    parser.error("train needs a CONFIG.yaml (or --resume RUN_DIR)")
                folder = train_file(
                    args.config, args.overrides, args.run_dir, progress_bar=progress
                )
            print(f"run folder: {folder.path}")
        elif args.command == "export":
            from .export import export_policy

            out = export_policy(args.run_dir, args.out, args.which)
            print(f"exported: {out}")
    except DHKinError as err:
        print(f"dhkin {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
