"""Input validation shared by the public functions.

Dtypes. Every public function of dhkin accepts and computes in **float32 and float64 only**
(:data:`FLOAT_DTYPES`). Tensors and NumPy arrays of any other dtype (float16, bfloat16,
integer, bool, complex) raise :class:`~dhkin.errors.InputDTypeError` with one message,
``"<name>: expected float32 or float64 (float16 and bfloat16 are not supported: cast with
.float()), got <dtype>"`` (:func:`check_float_dtype`). Half precision puts FK off by
millimetres and leaves IK short of its tolerances, so it is refused rather than computed
silently in another dtype. Python numbers and sequences are not tensors yet: they become the
dtype of the other inputs, or the default dtype. Outputs follow the dtype of the inputs.

Value checks (NaN, Inf) are skipped under ``torch.compile`` and when ``check=False``; under
torch.func transforms they check the values underneath the transform's wrapping.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch
from torch.autograd import forward_ad

from .errors import InputDTypeError, InputShapeError, InputValueError

FLOAT_DTYPES: tuple[torch.dtype, ...] = (torch.float32, torch.float64)
"""The dtypes every public function accepts and computes in."""


def dtype_message(name: str, dtype: object) -> str:
    """The one message for an unsupported dtype (see the module docstring)."""
    return (
        f"{name}: expected float32 or float64 (float16 and bfloat16 are not supported: cast "
        f"with .float()), got {dtype}"
    )


def check_float_dtype(dtype: torch.dtype, name: str) -> torch.dtype:
    """Return ``dtype`` if it is float32 or float64, else raise :class:`InputDTypeError`.

    Args:
        dtype: The dtype of an input, or a ``dtype=`` argument.
        name: Argument name used in the error message.

    Returns:
        ``dtype``.
    """
    if dtype not in FLOAT_DTYPES:
        raise InputDTypeError(dtype_message(name, dtype))
    return dtype


def is_compiling() -> bool:
    """Return True while torch.compile / dynamo is tracing."""
    try:
        return bool(torch.compiler.is_compiling())
    except AttributeError:  # pragma: no cover - very old torch
        return False


# functorch transforms (vmap, grad, jvp) wrap their tensors
is_functorch_wrapped: Callable[[torch.Tensor], bool] = getattr(
    torch._C._functorch, "is_functorch_wrapped_tensor", lambda t: False
)
_unwrap: Callable[[torch.Tensor], torch.Tensor] = getattr(
    torch._C._functorch, "get_unwrapped", lambda t: t
)
# a torch.func transform is running; if torch cannot say, assume one is (the plain tensor
# paths work everywhere)
_transforms_active: Callable[[], bool] = getattr(
    torch._C, "_are_functorch_transforms_active", lambda: True
)


def recording() -> bool:
    """Whether something other than reverse-mode autograd records tensor operations.

    True under a torch.func transform (vmap, grad, jvp, ...) and inside a forward-mode AD
    dual level (``torch.autograd.forward_ad``). Python floats, ``out=`` and in-place writes
    into fresh tensors would escape them, so the paths that use those are skipped. Not
    traceable by torch.compile: callers test :func:`is_compiling` first.
    """
    return _transforms_active() or getattr(forward_ad, "_current_level", 0) >= 0


def unwrapped(t: torch.Tensor) -> torch.Tensor:
    """The values under a torch.func transform's wrapping (vmap: the whole batch), detached."""
    x = t.detach()
    while is_functorch_wrapped(x):
        x = _unwrap(x)
    return x


def as_float_tensor(
    x: object, name: str, *, like: torch.Tensor | None = None, check: bool = True
) -> torch.Tensor:
    """Convert ``x`` to a float32 or float64 tensor (the dtype rule of the module docstring).

    Tensors keep their dtype, which must be float32 or float64, as must that of NumPy arrays.
    Python numbers and sequences become ``like``'s dtype and device, or the default dtype.

    Args:
        x: Array-like input.
        name: Argument name used in error messages.
        like: If given and ``x`` is not a tensor, the dtype and device to use.
        check: Whether to check for NaN and Inf.

    Returns:
        A float32 or float64 tensor.

    Raises:
        InputDTypeError: Any other dtype (float16, bfloat16, integer, bool, complex).
    """
    if isinstance(x, torch.Tensor):
        t = x
    else:
        if isinstance(x, np.ndarray) and x.dtype not in (np.float32, np.float64):
            raise InputDTypeError(dtype_message(name, x.dtype))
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
    check_float_dtype(t.dtype, name)
    if check:
        check_finite(t, name)
    return t


def check_finite(t: torch.Tensor, name: str) -> None:
    """Raise :class:`InputValueError` if ``t`` holds NaN or Inf (skipped under compilation)."""
    if is_compiling():
        return
    if t.numel() == 0:
        return
    lo, hi = torch.aminmax(unwrapped(t))  # one pass; NaN propagates into both (vmap: all)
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


def rigid_tolerance(dtype: torch.dtype) -> float:
    """Entry-wise tolerance on ``R^T R - I`` and the bottom row for :func:`check_rigid`.

    1e-6 for float64, 1e-4 for float32 (a float32 FK output is orthonormal to about 1e-6).
    """
    return 1e-6 if dtype == torch.float64 else 1e-4


def check_rigid(
    t: torch.Tensor,
    name: str,
    *,
    error: type[ValueError] = InputValueError,
) -> None:
    """Raise ``error`` unless every (4, 4) matrix of ``t`` is a rigid transform.

    A rigid transform has a rotation block in SO(3) (``R^T R = I``, ``det R = +1``) and the
    bottom row ``[0, 0, 0, 1]``, each entry within :func:`rigid_tolerance` of ``t``'s dtype.
    Skipped under compilation; under torch.func transforms the values underneath are checked.

    Args:
        t: Transforms, (..., 4, 4), already shape-checked.
        name: Argument name used in error messages.
        error: The :class:`~dhkin.errors.DHKinError` subclass to raise.
    """
    if is_compiling() or t.numel() == 0:
        return
    # entries as contiguous rows (16, N): elementwise kernels, ~10x cheaper than batched
    # 3x3 matmul and det on a large batch of goals
    e = unwrapped(t).double().reshape(-1, 16).t().contiguous()
    tol = rigid_tolerance(t.dtype)
    bottom = torch.tensor([[0.0], [0.0], [0.0], [1.0]], dtype=torch.float64, device=e.device)
    if bool(((e[12:] - bottom).abs() > tol).any()):
        raise error(f"{name}: expected a homogeneous transform with last row [0, 0, 0, 1]")
    c = (e[0:12:4], e[1:12:4], e[2:12:4])  # the rotation's columns, (3, N) each

    def dot(i: int, j: int) -> torch.Tensor:
        return (c[i] * c[j]).sum(0)

    # R^T R - I entrywise, and det R = c0 . (c1 x c2)
    gram = torch.stack(
        [dot(0, 0) - 1.0, dot(1, 1) - 1.0, dot(2, 2) - 1.0, dot(0, 1), dot(0, 2), dot(1, 2)]
    )
    det = (c[0] * torch.linalg.cross(c[1], c[2], dim=0)).sum(0)
    if not (bool((gram.abs() <= tol).all()) and bool((det > 0).all())):
        raise error(
            f"{name}: expected a rotation (orthonormal, det +1, to {tol:g} per entry) "
            "in the top-left 3x3"
        )
