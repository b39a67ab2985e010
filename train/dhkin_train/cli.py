"""The ``dhkin`` command line: one subcommand per job.

``dhkin train CONFIG.yaml [--set key=value ...] [--run-dir DIR]`` trains a config into a run
folder; ``dhkin train --resume RUN_DIR`` continues one from its last complete checkpoint;
``dhkin export RUN_DIR --out FILE`` writes its deterministic policy; ``dhkin compare`` runs
policies and IK controllers on the same episodes; ``dhkin demo`` runs the main job (train,
compare, gate). ``robots``, ``fk``, ``jacobian``, ``ik``, ``plan`` and ``render`` reach the
library and the envs from the shell (docs/cli.md). A config that cannot load exits with
status 2 and one line naming the file and the key, before any run folder is written.

Each subcommand lives in a module of its own that provides ``register(subparsers)``: it adds
its parser and sets ``handler``, a function of the parsed arguments returning the exit status.
:func:`main` turns a :class:`~dhkin.errors.DHKinError` from a handler into one line on stderr
and status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from dhkin.errors import DHKinError

__all__ = ["main"]

_COMMANDS = (
    "._cmd_demo",
    "._cmd_train",
    "._cmd_compare",
    "._cmd_robots",
    "._cmd_kinematics",
    "._cmd_plan",
    "._cmd_render",
    "._cmd_sweep",
    "._cmd_train_ik",
)
"""The modules that register subcommands, in the order ``dhkin --help`` lists them."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dhkin",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for name in _COMMANDS:
        importlib.import_module(name, __package__).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dhkin`` command.

    Args:
        argv: Arguments (defaults to ``sys.argv[1:]``).

    Returns:
        The process exit status (2 for bad input, such as a config or run folder that
        cannot load).
    """
    args = _parser().parse_args(argv)
    try:
        status: int = args.handler(args)
    except DHKinError as err:
        print(f"dhkin {args.command}: error: {err}", file=sys.stderr)
        return 2
    return status


if __name__ == "__main__":
    raise SystemExit(main())
