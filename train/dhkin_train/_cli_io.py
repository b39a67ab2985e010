"""What the ``dhkin`` subcommands share: values from the command line or a file, and output.

Values. A numeric argument (``Q...``, ``--pose``, ``--start``) takes either the numbers
themselves, or one token naming where they are:

- ``-``: read them from standard input;
- a named configuration of the robot (``qz``, ``shown``; joint values only);
- a file: numbers separated by spaces, commas or newlines, ``#`` starting a comment, or a JSON
  list. One row per line (or a JSON list of lists) gives a batch of rows.

Output. Each subcommand prints a human-readable text by default, and with ``--json`` one JSON
document (an object, or a list of objects for a batch) for scripts.

Errors. A bad value raises a :class:`~dhkin.errors.DHKinError` subclass whose message starts
with the argument (``Q: expected 6 joint values for puma560, got 5``); ``dhkin``'s ``main``
prints it as one line on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from dhkin.dh import DHRobot
from dhkin.errors import DHKinError, InputShapeError, InputValueError

__all__ = [
    "add_json",
    "add_parser",
    "emit",
    "fmt",
    "load_robot_arg",
    "named",
    "read_rows",
    "read_text",
]

_SPLIT = re.compile(r"[\s,]+")


class _OneLineParser(argparse.ArgumentParser):
    """A parser whose usage errors are one line (``dhkin fk: error: argument --deg: ...``)."""

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line on stderr and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_parser(
    sub: Any, name: str, help_text: str, example: str, note: str | None = None
) -> argparse.ArgumentParser:
    """A subcommand parser whose ``--help`` ends with ``example`` (kept as written).

    Args:
        sub: argparse's subparsers.
        name: The subcommand.
        help_text: One line for ``dhkin --help`` and the parser's description.
        example: Example command lines, shown under "example:".
        note: A line shown after the examples (such as the exit statuses), or None.

    Returns:
        The parser; its usage errors (a missing or malformed option) are one line on stderr,
        status 2.
    """
    parser: argparse.ArgumentParser = sub.add_parser(
        name,
        help=help_text,
        description=help_text,
        epilog="example:\n"
        + "\n".join(f"  {line}" for line in example.strip().splitlines())
        + (f"\n\n{note}" if note else ""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.__class__ = _OneLineParser  # the same parser; only its error() differs
    return parser


def add_json(parser: argparse.ArgumentParser) -> None:
    """Add ``--json`` (one JSON document on stdout instead of text)."""
    parser.add_argument("--json", action="store_true", help="print JSON for scripts")


def named(err: DHKinError, argument: str) -> DHKinError:
    """The same kind of error with its message prefixed by ``argument`` (``'ROBOT: ...'``)."""
    return type(err)(f"{argument}: {err}")


def load_robot_arg(text: str) -> DHRobot:
    """Load the ``ROBOT`` argument: a built-in name or a YAML path.

    Raises:
        UnknownRobotError, RobotTableError: Prefixed with ``ROBOT``.
    """
    import dhkin

    try:
        return dhkin.load_robot(text)
    except DHKinError as err:
        msg = str(err).removeprefix("name_or_path: ")
        raise type(err)(f"ROBOT: {msg}") from None


def read_text(source: str, argument: str) -> str:
    """The text of a file, or of standard input for ``-``.

    Raises:
        InputValueError: The file cannot be read (the message names ``argument``).
    """
    if source == "-":
        return sys.stdin.read()
    try:
        return Path(source).read_text()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or type(err).__name__
        raise InputValueError(f"{argument}: cannot read {source!r} ({reason})") from None


def _number(token: str, argument: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise InputValueError(f"{argument}: expected a number, got {token!r}") from None
    if not math.isfinite(value):
        raise InputValueError(f"{argument}: expected a finite number, got {token!r}")
    return value


def _rows_of_text(text: str, argument: str) -> list[list[float]]:
    stripped = text.strip()
    if stripped.startswith("["):
        try:
            data = json.loads(stripped)
        except json.JSONDecodeError as err:
            raise InputValueError(
                f"{argument}: invalid JSON ({err.msg}, line {err.lineno})"
            ) from None
        rows = data if data and all(isinstance(r, list) for r in data) else [data]
        out = []
        for row in rows:
            if not isinstance(row, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in row
            ):
                raise InputValueError(f"{argument}: expected a JSON list of numbers or of lists")
            out.append([_number(str(v), argument) for v in row])
        return out
    out = []
    for line in text.splitlines():
        tokens = [t for t in _SPLIT.split(line.split("#", 1)[0]) if t]
        if tokens:
            out.append([_number(t, argument) for t in tokens])
    return out


def read_rows(
    tokens: Sequence[str],
    argument: str,
    width: int | Sequence[int],
    *,
    what: str = "values",
    configs: dict[str, Sequence[float]] | None = None,
) -> tuple[np.ndarray, bool]:
    """Rows of numbers from the command line, a named configuration, a file or stdin.

    Args:
        tokens: The argument's tokens: numbers, or one of ``-``, a configuration name, a path.
        argument: The argument's name for errors (``Q``, ``--pose``).
        width: The number of values per row expected (or the allowed numbers).
        what: What the values are, for errors (``"joint values for puma560"``).
        configs: Named configurations allowed as a single token (rad or m, not scaled by
            ``--deg``), or None.

    Returns:
        ``(rows, batch)``: (B, k) float64 and whether they came as a batch (a file or stdin),
        so that output keeps one row as one object.

    Raises:
        InputValueError: Not a number, an unreadable file, no values.
        InputShapeError: The wrong number of values in a row.
    """
    widths = (width,) if isinstance(width, int) else tuple(width)
    batch = False
    if len(tokens) == 1 and configs is not None and tokens[0] in configs:
        rows = [list(configs[tokens[0]])]
    elif len(tokens) == 1 and not _is_number(tokens[0]):
        rows = _rows_of_text(read_text(tokens[0], argument), argument)
        batch = True
        if not rows:
            raise InputValueError(f"{argument}: no values in {tokens[0]!r}")
    else:
        rows = [[_number(t, argument) for t in tokens]]
    for i, row in enumerate(rows):
        if len(row) not in widths:
            expected = " or ".join(str(w) for w in widths)
            where = f" (row {i + 1})" if batch else ""
            raise InputShapeError(f"{argument}: expected {expected} {what}, got {len(row)}{where}")
    if len({len(r) for r in rows}) > 1:
        raise InputShapeError(f"{argument}: expected rows of one length, got {len(rows)} rows")
    return np.asarray(rows, dtype=np.float64), batch


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def fmt(values: Any, digits: int = 6) -> str:
    """Numbers as a fixed-point text row (``'0.431800  0.000000'``), -0 written as 0."""
    flat = np.round(np.atleast_1d(np.asarray(values, dtype=np.float64)), digits) + 0.0
    return "  ".join(f"{v: .{digits}f}" for v in flat)


def emit(args: argparse.Namespace, data: Any, text: Callable[[], str]) -> None:
    """Print ``data`` as JSON when ``args.json``, else ``text()``."""
    if getattr(args, "json", False):
        print(json.dumps(data, indent=2, allow_nan=False))
    else:
        print(text())
