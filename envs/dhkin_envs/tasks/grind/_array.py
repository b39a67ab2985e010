"""The few array helpers the grinding rules need on both NumPy and torch.

The per-step rules of :mod:`dhkin_envs.tasks.grind` are written once over an array namespace
``xp`` (the :mod:`numpy` or :mod:`torch` module), using only operations that both spell alike
(``xp.where``, ``xp.sqrt``, ``xp.minimum``, ``xp.atan2``, ``xp.stack(arrays, axis)``, methods
such as ``.sum(-1)``). The helpers here cover the rest. On torch everything stays
differentiable: no ``.item()``, no in-place writes, no NumPy detours.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

__all__ = ["Array", "gather_last", "namespace", "safe_div", "safe_sqrt"]

Array = Any
"""A NumPy array or a torch tensor (the rules accept either, never a mix)."""


def namespace(*arrays: Array) -> Any:
    """The array module of the arguments: :mod:`torch` if any is a tensor, else :mod:`numpy`."""
    return torch if any(isinstance(a, torch.Tensor) for a in arrays) else np


def safe_sqrt(x: Array) -> Array:
    """``sqrt(max(x, 0))`` with value and gradient 0 where ``x <= 0`` (no NaN gradients)."""
    xp = namespace(x)
    ok = x > 0.0
    return xp.where(ok, xp.sqrt(xp.where(ok, x, 1.0)), 0.0 * x)


def safe_div(num: Array, den: Array) -> Array:
    """``num / den`` where ``den != 0``, else 0 (no NaN, no gradient trouble)."""
    xp = namespace(num, den)
    ok = den != 0.0
    return xp.where(ok, num / xp.where(ok, den, 1.0), 0.0 * num)


def gather_last(a: Array, index: Array) -> Array:
    """``a[..., index]`` along the last axis with a batched integer index (..., K)."""
    if isinstance(a, torch.Tensor):
        return torch.take_along_dim(a, index, dim=-1)
    return np.take_along_axis(a, index, axis=-1)
