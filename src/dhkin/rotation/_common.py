"""Validation and small helpers shared by the rotation modules."""

from __future__ import annotations

import math

import torch

from .._checks import as_float_tensor, check_last_dims
from ..errors import InputDTypeError

__all__: list[str] = []

Tensor = torch.Tensor

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


# Below this squared angle (rad^2) the exp/log maps use their Taylor series.
_EXP_SERIES_BELOW = 1e-4
_LOG_SERIES_BELOW = 1e-6


# --------------------------------------------------------------------------------------------
# validation and small helpers
# --------------------------------------------------------------------------------------------


def _tensor(
    x: object,
    name: str,
    dims: tuple[int, ...],
    what: str,
    check: bool,
    like: Tensor | None = None,
) -> Tensor:
    """Floating tensor with trailing dimensions ``dims``, or a named error."""
    t = as_float_tensor(x, name, like=like, check=check)
    if dims:
        check_last_dims(t, name, dims, what)
    return t


def _same_dtype(a: Tensor, a_name: str, b: Tensor, b_name: str) -> None:
    if a.dtype != b.dtype:
        raise InputDTypeError(
            f"{b_name}: expected the dtype of {a_name} ({a.dtype}), got {b.dtype}"
        )


def _mat(rows: tuple[tuple[Tensor, ...], ...]) -> Tensor:
    """Stack equally shaped entries, row-major, into (..., r, c) matrices."""
    n_rows, n_cols = len(rows), len(rows[0])
    flat = torch.stack([e for row in rows for e in row], dim=-1)
    return flat.unflatten(-1, (n_rows, n_cols))


def _safe_norm(sq: Tensor) -> Tensor:
    """``sqrt(sq)`` with zero value and zero gradient where ``sq`` is (numerically) zero."""
    ok = sq > torch.finfo(sq.dtype).tiny
    return torch.where(
        ok, torch.sqrt(torch.where(ok, sq, torch.ones_like(sq))), torch.zeros_like(sq)
    )


def _wrap(angle: Tensor) -> Tensor:
    """Wrap angles into [-pi, pi)."""
    return torch.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


def _parity(i: int, j: int, k: int) -> float:
    """+1 if (i, j, k) is a cyclic permutation of (0, 1, 2), else -1 (i, j, k distinct)."""
    return 1.0 if (j - i) % 3 == 1 else -1.0


def _cross(a: Tensor, b: Tensor) -> Tensor:
    """Cross product over the last dimension, leading dimensions broadcast."""
    a, b = torch.broadcast_tensors(a, b)
    return torch.linalg.cross(a, b, dim=-1)


def _axis_rotation(axis: int, theta: Tensor) -> Tensor:
    c, s = torch.cos(theta), torch.sin(theta)
    o, z = torch.ones_like(theta), torch.zeros_like(theta)
    if axis == 0:
        return _mat(((o, z, z), (z, c, -s), (z, s, c)))
    if axis == 1:
        return _mat(((c, z, s), (z, o, z), (-s, z, c)))
    return _mat(((c, -s, z), (s, c, z), (z, z, o)))


def _eye3(like: Tensor) -> Tensor:
    return torch.eye(3, dtype=like.dtype, device=like.device)


def _skew(v: Tensor) -> Tensor:
    x, y, z = v.unbind(-1)
    o = torch.zeros_like(x)
    return _mat(((o, -z, y), (z, o, -x), (-y, x, o)))


def _vee(S: Tensor) -> Tensor:
    return 0.5 * torch.stack(
        (
            S[..., 2, 1] - S[..., 1, 2],
            S[..., 0, 2] - S[..., 2, 0],
            S[..., 1, 0] - S[..., 0, 1],
        ),
        dim=-1,
    )
