"""Deprecated aliases of renamed keywords and functions: one wording for all of them.

An old name keeps working for one release: it emits a :class:`DeprecationWarning` that names its
replacement, and passing both the old and the new keyword is an error (docs/names.md lists them).
"""

from __future__ import annotations

import warnings
from typing import TypeVar

from .errors import InputValueError

__all__ = ["renamed_keyword", "warn_renamed"]

T = TypeVar("T")


def warn_renamed(where: str, old: str, new: str, *, stacklevel: int = 3) -> None:
    """Warn that ``old`` (a keyword of ``where`` as ``"name="``, or a function) became ``new``."""
    warnings.warn(
        f"{where}: {old} is deprecated and will be removed in the next release; use {new}",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def renamed_keyword(where: str, new_name: str, new: T, old_name: str, old: T | None) -> T:
    """The value of a renamed keyword: ``new``, or the deprecated ``old`` with a warning.

    Args:
        where: The function's name, for the messages.
        new_name: The keyword's current name.
        new: Its value (None when not given).
        old_name: The deprecated name.
        old: The deprecated keyword's value (None when not given).

    Raises:
        InputValueError: If both were given.
    """
    if old is None:
        return new
    if new is not None:
        raise InputValueError(
            f"{where}: give only {new_name}= ({old_name}= is its deprecated name), not both"
        )
    warn_renamed(where, f"{old_name}=", f"{new_name}=", stacklevel=4)
    return old
