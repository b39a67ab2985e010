"""Exceptions raised by dhkin.

Every error is a :class:`DHKinError`, which is a :class:`ValueError`, and its message names the
field (argument, file, link, key) and what was expected.
"""

from __future__ import annotations

__all__ = [
    "DHKinError",
    "InputDTypeError",
    "InputShapeError",
    "InputValueError",
    "NoClosedFormError",
    "RobotTableError",
    "UnknownRobotError",
]


class DHKinError(ValueError):
    """Base class of all dhkin errors."""


class InputShapeError(DHKinError):
    """A tensor argument has the wrong shape."""


class InputDTypeError(DHKinError):
    """A tensor argument has the wrong dtype (for example an integer joint vector)."""


class InputValueError(DHKinError):
    """An argument holds a bad value: NaN, Inf, out of range, or an unknown option."""


class RobotTableError(DHKinError):
    """A robot table (YAML file or constructor arguments) is malformed."""


class UnknownRobotError(DHKinError):
    """A built-in robot name is not known."""


class NoClosedFormError(DHKinError):
    """No closed-form inverse kinematics applies to this robot."""
