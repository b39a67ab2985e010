"""Input validation shared by the public functions.

Value checks (NaN, Inf) are skipped under ``torch.compile`` and when ``check=False``; under
torch.func transforms they check the values underneath the transform's wrapping.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch

from .errors import InputDTypeError, InputShapeError, InputValueError


def is_compiling() -> bool:
    """Return True while torch.compile / dynamo is tracing."""
    try:
        return bool(torch.compiler.is_compiling())
    except AttributeError:  # pragma: no cover - very old torch
        return False


# functorch transforms (vmap, grad, jvp) wrap their tensors; if torch cannot say: assume wrapped
is_functorch_wrapped: Callable[[torch.Tensor], bool] = getattr(
    torch._C._functorch, "is_functorch_wrapped_tensor", lambda t: True
)
_unwrap: Callable[[torch.Tensor], torch.Tensor] | None = getattr(
    torch._C._functorch, "get_unwrapped", None
)


def as_float_tensor(
    x: object, name: str, *, like: torch.Tensor | None = None, check: bool = True
) -> torch.Tensor:
    """Convert ``x`` to a floating tensor, raising a named error for integer or bool input.

    Args:
        x: Array-like input.
        name: Argument name used in error messages.
        like: If given and ``x`` is not a tensor, the dtype and device to use.
        check: Whether to check for NaN and Inf.

    Returns:
        A floating-point tensor.
    """
    if isinstance(x, torch.Tensor):
        t = x
    else:
        if isinstance(x, np.ndarray) and x.dtype.kind != "f":
            raise InputDTypeError(
                f"{name}: expected a floating-point array (float32 or float64), got {x.dtype}"
            )
        try:
            if like is not None:  # straight to like's dtype: no detour through float32
                t = torch.as_tensor(x, dtype=like.dtype, device=like.device)
            else:
                t = torch.as_tensor(x)
        except (TypeError, ValueError, RuntimeError) as exc:
            raise InputDTypeError(
                f"{name}: expected a numeric array, got {type(x).__name__}"
            ) from exc
        if not t.is_floating_point():
            t = t.to(torch.get_default_dtype())
    if not t.is_floating_point():
        raise InputDTypeError(
            f"{name}: expected a floating-point tensor (float32 or float64), got {t.dtype}"
        )
    if check:
        check_finite(t, name)
    return t


def check_finite(t: torch.Tensor, name: str) -> None:
    """Raise :class:`InputValueError` if ``t`` holds NaN or Inf (skipped under compilation)."""
    if is_compiling():
        return
    if t.numel() == 0:
        return
    x = t.detach()
    while is_functorch_wrapped(x):  # under vmap or grad: the values underneath
        if _unwrap is None:  # pragma: no cover - a torch without the unwrapping hook
            return
        x = _unwrap(x)
    lo, hi = torch.aminmax(x)  # one pass; NaN propagates into both
    check_finite_floats([lo.item(), hi.item()], name)


def check_finite_floats(values: list[float], name: str) -> None:
    """Raise :class:`InputValueError` if a list of Python floats holds NaN or Inf."""
    if not all(map(math.isfinite, values)):
        raise InputValueError(f"{name}: expected finite values, found NaN or Inf")


def check_last_dims(t: torch.Tensor, name: str, dims: tuple[int, ...], what: str) -> None:
    """Raise :class:`InputShapeError` unless the trailing dimensions of ``t`` equal ``dims``."""
    k = len(dims)
    if t.dim() < k or tuple(t.shape[t.dim() - k :]) != dims:
        raise InputShapeError(
            f"{name}: expected shape (..., {', '.join(map(str, dims))}) {what}, "
            f"got {tuple(t.shape)}"
        )
