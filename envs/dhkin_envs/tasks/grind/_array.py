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

__all__ = [
    "Array",
    "clip",
    "dot",
    "gather_last",
    "namespace",
    "safe_div",
    "safe_sqrt",
    "total",
]

_TINY = 1e-30
"""Floor under square roots: sqrt(_TINY) = 1e-15 m, far below any length here."""

Array = Any
"""A NumPy array or a torch tensor (the rules accept either, never a mix)."""


def namespace(*arrays: Array) -> Any:
    """The array module of the arguments: :mod:`torch` if any is a tensor, else :mod:`numpy`.

    The rules never mix the two, so the first argument that is an array decides.
    """
    for a in arrays:
        if isinstance(a, np.ndarray):
            return np
        if isinstance(a, torch.Tensor):
            return torch
    return np


def dot(a: Array, b: Array) -> Array:
    """Dot products of planar vectors (..., 2) -> (...) (no reduction call: fast at batch 1)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def total(x: Array) -> Array:
    """Sum over the last axis."""
    if isinstance(x, np.ndarray):
        return np.add.reduce(x, axis=-1)
    return x.sum(-1)


def safe_sqrt(x: Array) -> Array:
    """``sqrt(max(x, 1e-30))``: 1e-15 where ``x <= 0``, with gradient 0 there (no NaN)."""
    if isinstance(x, np.ndarray):
        return np.sqrt(np.maximum(x, _TINY))
    return torch.sqrt(torch.clamp(x, min=_TINY))


def clip(x: Array, lo: float, hi: float) -> Array:
    """``x`` clipped to ``[lo, hi]`` (NumPy's ``np.clip`` wrapper costs ~5 µs at batch 1)."""
    if isinstance(x, np.ndarray):
        return np.minimum(np.maximum(x, lo), hi)
    return torch.clamp(x, lo, hi)


def safe_div(num: Array, den: Array) -> Array:
    """``num / den`` for ``den >= 0``, with ``den`` floored at 1e-30 (0 / 0 gives 0)."""
    if isinstance(den, np.ndarray):
        return num / np.maximum(den, _TINY)
    return num / torch.clamp(den, min=_TINY)


def gather_last(a: Array, index: Array) -> Array:
    """``a[b, index[b, k]]`` for a (B, C) array and a (B, K) integer index."""
    if isinstance(a, torch.Tensor):
        return torch.gather(a, -1, index)
    return a[np.arange(a.shape[0])[:, None], index]
