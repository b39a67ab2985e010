"""Shared input handling of the trajectory generators: tensors, time grids, limits."""

from __future__ import annotations

import math

import torch

from .._checks import as_float_tensor, check_finite, check_float_dtype
from ..errors import InputDTypeError, InputShapeError, InputValueError

__all__ = [
    "as_like",
    "as_limit",
    "as_vec",
    "check_duration",
    "fixed_time",
    "grid_from_duration",
    "safe_div",
    "time_samples",
]

Tensor = torch.Tensor
Limit = Tensor | float | None


def as_like(x: object, name: str, *, like: Tensor, check: bool = True) -> Tensor:
    """``x`` as a tensor in the dtype and device of ``like``.

    Python numbers and sequences are converted straight to that dtype (not through the default
    dtype, which would round a float64 value to float32 first).
    """
    if isinstance(x, torch.Tensor):
        check_float_dtype(x.dtype, name)  # the one dtype rule (float32 or float64)
        t = x.to(dtype=like.dtype, device=like.device)
    else:
        try:
            t = torch.as_tensor(x, dtype=like.dtype, device=like.device)
        except (TypeError, ValueError, RuntimeError) as exc:
            raise InputDTypeError(
                f"{name}: expected a number or numeric array, got {type(x).__name__}"
            ) from exc
    if check:
        check_finite(t, name)
    return t


def as_vec(x: object, name: str, *, like: Tensor | None = None, check: bool = True) -> Tensor:
    """A floating tensor with at least one dimension (a joint or coordinate axis)."""
    if like is None:
        t = as_float_tensor(x, name, check=check)
    else:
        t = as_like(x, name, like=like, check=check)
    if t.dim() == 0:
        raise InputShapeError(f"{name}: expected shape (..., n), got a scalar")
    return t


def as_limit(
    x: object, name: str, *, like: Tensor, allow_inf: bool = False, allow_zero: bool = False
) -> Tensor:
    """A limit tensor (scalar, (n,) or (..., n)): positive, finite unless ``allow_inf``."""
    t = as_like(x, name, like=like, check=False)
    if bool(torch.isnan(t).any()):
        raise InputValueError(f"{name}: expected positive limits, found NaN")
    if not allow_inf and not bool(torch.isfinite(t).all()):
        raise InputValueError(f"{name}: expected finite positive limits, found Inf")
    bad = (t < 0) if allow_zero else (t <= 0)
    if bool(bad.any()):
        what = "non-negative" if allow_zero else "positive"
        raise InputValueError(f"{name}: expected {what} limits, got {t.detach().tolist()}")
    return t


def check_duration(duration: object, name: str, *, like: Tensor) -> Tensor:
    """A duration tensor (scalar or (...)), finite and > 0."""
    d = as_like(duration, name, like=like)
    if bool((d <= 0).any()):
        raise InputValueError(f"{name}: expected durations > 0 s, got {d.detach().tolist()}")
    return d


def time_samples(t: object, name: str, *, like: Tensor) -> Tensor:
    """A (T,) non-decreasing time tensor with T >= 2 (dtype and device of ``like``)."""
    tt = as_like(t, name, like=like)
    if tt.dim() != 1 or tt.shape[0] < 2:
        raise InputShapeError(
            f"{name}: expected a (T,) time tensor with T >= 2, got {tuple(tt.shape)}"
        )
    if bool((tt[1:] < tt[:-1]).any()):
        raise InputValueError(f"{name}: expected non-decreasing times")
    return tt


def grid_from_duration(
    t: object, dt: float | None, duration: Tensor, *, like: Tensor, name: str = "t"
) -> Tensor:
    """The sample times of a motion whose duration is known: from ``t`` or ``dt``.

    Args:
        t: A (T,) time tensor (returned as is), an int number of samples spread over
            ``[0, max(duration)]``, or None to use ``dt``.
        dt: Sample period in s when ``t`` is None: ``0, dt, 2 dt, ...`` up to the first sample
            at or after the end.
        duration: Durations, (...) s.
        like: Dtype and device.
        name: Argument name for errors.

    Returns:
        (T,) times.
    """
    if t is not None and not isinstance(t, bool) and isinstance(t, int):
        if t < 2:
            raise InputValueError(f"{name}: expected at least 2 samples, got {t}")
        end = float(duration.detach().max()) if duration.numel() else 0.0
        return torch.linspace(0.0, end, t, dtype=like.dtype, device=like.device)
    if t is not None:
        return time_samples(t, name, like=like)
    if dt is None:
        raise InputValueError(
            f"{name}: give sample times t (a tensor or a number of samples) or dt"
        )
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputValueError(f"dt: expected a sample period > 0 s, got {dt!r}")
    end = float(duration.detach().max()) if duration.numel() else 0.0
    steps = max(math.ceil(end / dt - 1e-9), 1)
    return torch.arange(steps + 1, dtype=like.dtype, device=like.device) * dt


def safe_div(num: Tensor, den: Tensor) -> Tensor:
    """``num / den`` where ``den != 0``, else 0, with finite gradients on both branches."""
    ok = den != 0
    return torch.where(ok, num / torch.where(ok, den, torch.ones_like(den)), torch.zeros_like(num))


def fixed_time(t: object, duration: object, *, like: Tensor) -> tuple[Tensor, Tensor]:
    """Sample times and durations of a motion of given duration.

    Args:
        t: A (T,) time tensor (the motion starts at ``t[0]``; its duration defaults to
            ``t[-1] - t[0]``), or an int number of samples spread over ``[0, max(duration)]``.
        duration: Duration(s) in s, float or (...) tensor; required when ``t`` is an int.
        like: Dtype and device.

    Returns:
        ``(t, duration)``: (T,) times and (...) durations > 0.
    """
    if isinstance(t, bool) or t is None:
        raise InputValueError(f"t: expected a (T,) time tensor or a number of samples, got {t!r}")
    if isinstance(t, int):
        if duration is None:
            raise InputValueError("duration: required when t is a number of samples")
        dur = check_duration(duration, "duration", like=like)
        return grid_from_duration(t, None, dur, like=like), dur
    tt = time_samples(t, "t", like=like)
    if duration is None:
        dur = tt[-1] - tt[0]
        if not bool(dur > 0):
            raise InputValueError("t: expected t[-1] > t[0] (a motion of positive duration)")
        return tt, dur
    return tt, check_duration(duration, "duration", like=like)
