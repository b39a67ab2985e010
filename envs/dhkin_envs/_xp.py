"""Array namespaces: one task definition on NumPy (single env) and on torch (vector env).

A task's rules are written once against an :class:`ArrayNamespace` ``xp``: ``xp.cos(q)``,
``xp.clip(x, lo, hi)``, ``xp.fk(robot, q)``. :data:`NUMPY` runs them on float64 NumPy arrays
(the single env at batch 1, where eager torch costs ~4 µs per operation); :class:`TorchNamespace`
runs them on torch tensors of any dtype and device, keeping the autograd graph (no ``.item()``,
no in-place writes, no NumPy detour), for the batched, differentiable vector env.

Kinematics is never re-derived here: :meth:`ArrayNamespace.fk`, :meth:`~ArrayNamespace.fk_all`
and :meth:`~ArrayNamespace.jacobian` call dhkin (on NumPy input through a zero-copy
``torch.from_numpy`` and ``.numpy()`` back; one configuration takes dhkin's float path).

Arrays are typed :data:`Array` (``np.ndarray`` or ``torch.Tensor``); batches lead, ``(B, ...)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np
import torch

from dhkin import DHRobot
from dhkin.errors import InputValueError

__all__ = ["NUMPY", "Array", "ArrayNamespace", "NumpyNamespace", "TorchNamespace"]

Array: TypeAlias = Any
"""An ``np.ndarray`` (:data:`NUMPY`) or a ``torch.Tensor`` (:class:`TorchNamespace`)."""

_YZX, _ZXY = np.array([1, 2, 0]), np.array([2, 0, 1])
_add = np.add.reduce  # ufunc reductions skip np.sum's dispatch (~2 µs at this size)


class ArrayNamespace:
    """The operations a task may use; both namespaces implement every one.

    Attributes:
        name: ``"numpy"`` or ``"torch"``.
        obs_dtype: The dtype observations are handed out in (what :meth:`obs_cast` gives).
    """

    name: str
    obs_dtype: Any

    # -- creation and conversion -------------------------------------------------------
    def asarray(self, x: object) -> Array:
        """A float array of this namespace's dtype from numbers or a NumPy array (copied)."""
        raise NotImplementedError

    def zeros(self, shape: Sequence[int]) -> Array:
        """Float zeros of ``shape``."""
        raise NotImplementedError

    def zeros_bool(self, shape: Sequence[int]) -> Array:
        """Boolean ``False`` of ``shape``."""
        raise NotImplementedError

    def obs_cast(self, x: Array) -> Array:
        """``x`` rounded to :attr:`obs_dtype`, as observations carry it (a new array)."""
        raise NotImplementedError

    def to_numpy(self, x: Array) -> np.ndarray:
        """A NumPy copy of ``x`` (detached; for infos, rendering and checks, never rules)."""
        raise NotImplementedError

    def all_finite(self, x: Array) -> bool:
        """Whether every entry of ``x`` is finite (a Python bool; validation only)."""
        raise NotImplementedError

    def as_param(self, x: np.ndarray) -> torch.Tensor:
        """A D-H parameter tensor for ``robot.replace`` from float64 NumPy values."""
        raise NotImplementedError

    # -- elementwise ----------------------------------------------------------------------
    def cos(self, x: Array) -> Array:
        """Elementwise cosine."""
        raise NotImplementedError

    def sin(self, x: Array) -> Array:
        """Elementwise sine."""
        raise NotImplementedError

    def sqrt(self, x: Array) -> Array:
        """Elementwise square root."""
        raise NotImplementedError

    def abs(self, x: Array) -> Array:
        """Elementwise absolute value."""
        raise NotImplementedError

    def arctan2(self, y: Array, x: Array) -> Array:
        """Elementwise ``atan2(y, x)``."""
        raise NotImplementedError

    def minimum(self, a: Array, b: Array) -> Array:
        """Elementwise minimum (broadcast)."""
        raise NotImplementedError

    def maximum(self, a: Array, b: Array) -> Array:
        """Elementwise maximum (broadcast)."""
        raise NotImplementedError

    def clip(self, x: Array, lo: Array | float, hi: Array | float) -> Array:
        """``x`` clipped to ``[lo, hi]`` (broadcast); the gradient is that of the clamp."""
        raise NotImplementedError

    def clip_joints(self, x: Array, lo: Array, hi: Array) -> Array:
        """Joints clipped to their limits (the dynamics' one joint clip; :meth:`clip` here).

        :class:`TorchNamespace` with ``clip_gradient="straight_through"`` gives it the
        gradient of the identity instead of the clamp's.
        """
        return self.clip(x, lo, hi)

    def where(self, cond: Array, a: Array, b: Array) -> Array:
        """``a`` where ``cond`` else ``b`` (broadcast)."""
        raise NotImplementedError

    # -- shape and reductions -------------------------------------------------------------
    def stack(self, xs: Sequence[Array], axis: int = -1) -> Array:
        """Stack arrays of one shape along a new ``axis``."""
        raise NotImplementedError

    def concat(self, xs: Sequence[Array], axis: int = -1) -> Array:
        """Concatenate arrays along an existing ``axis``."""
        raise NotImplementedError

    def sum(self, x: Array, axis: int = -1) -> Array:
        """Sum over ``axis``."""
        raise NotImplementedError

    def norm(self, x: Array, axis: int = -1) -> Array:
        """Euclidean norm over ``axis`` (gradient 0 at the zero vector in torch)."""
        raise NotImplementedError

    def cross(self, a: Array, b: Array) -> Array:
        """Cross product of (..., 3) vectors."""
        raise NotImplementedError

    def matmul(self, a: Array, b: Array) -> Array:
        """Matrix product over the last two axes (batched, broadcast)."""
        raise NotImplementedError

    def mT(self, x: Array) -> Array:
        """The last two axes swapped (a view where the namespace allows)."""
        raise NotImplementedError

    # -- kinematics (dhkin) ---------------------------------------------------------------
    def fk(self, robot: DHRobot, q: Array) -> Array:
        """Tool poses ``robot.fk(q)``: q (B, n) -> (B, 4, 4)."""
        raise NotImplementedError

    def fk_all(self, robot: DHRobot, q: Array) -> Array:
        """Link frames ``robot.fk_all(q)``: q (B, n) -> (B, n + 1, 4, 4) (no tool)."""
        raise NotImplementedError

    def jacobian(self, robot: DHRobot, q: Array) -> Array:
        """Geometric Jacobian ``robot.jacobian(q)`` in the world frame: (B, n) -> (B, 6, n)."""
        raise NotImplementedError

    def episode_robot(self, robot: DHRobot) -> DHRobot:
        """The robot the episodes of a batch step with (after per-episode randomisation).

        The torch namespace keeps the batched tensor parameters (and their graph). NumPy at
        batch 1 rebuilds the robot on Python floats (~3 ms, once per reset), so each step takes
        dhkin's float path (~10 µs) instead of the tensor path (~200 µs).
        """
        return robot


class NumpyNamespace(ArrayNamespace):
    """float64 NumPy arrays; observations in float32."""

    name = "numpy"
    obs_dtype = np.float32

    def asarray(self, x: object) -> Array:
        return np.array(x, dtype=np.float64)

    def zeros(self, shape: Sequence[int]) -> Array:
        return np.zeros(tuple(shape))

    def zeros_bool(self, shape: Sequence[int]) -> Array:
        return np.zeros(tuple(shape), dtype=bool)

    def obs_cast(self, x: Array) -> Array:
        return np.asarray(x).astype(np.float32)

    def to_numpy(self, x: Array) -> np.ndarray:
        return np.array(x)

    def all_finite(self, x: Array) -> bool:
        return bool(np.isfinite(x).all())

    def as_param(self, x: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.array(x, dtype=np.float64))

    cos = staticmethod(np.cos)  # type: ignore[assignment]
    sin = staticmethod(np.sin)  # type: ignore[assignment]
    sqrt = staticmethod(np.sqrt)  # type: ignore[assignment]
    abs = staticmethod(np.abs)  # type: ignore[assignment]
    arctan2 = staticmethod(np.arctan2)  # type: ignore[assignment]
    minimum = staticmethod(np.minimum)  # type: ignore[assignment]
    maximum = staticmethod(np.maximum)  # type: ignore[assignment]
    where = staticmethod(np.where)  # type: ignore[assignment]

    def clip(self, x: Array, lo: Array | float, hi: Array | float) -> Array:
        return np.minimum(np.maximum(x, lo), hi)  # np.clip's wrapper costs ~5 µs

    def stack(self, xs: Sequence[Array], axis: int = -1) -> Array:
        return np.stack(xs, axis=axis)

    def concat(self, xs: Sequence[Array], axis: int = -1) -> Array:
        return np.concatenate(xs, axis=axis)

    def sum(self, x: Array, axis: int = -1) -> Array:
        return _add(x, axis=axis)

    def norm(self, x: Array, axis: int = -1) -> Array:
        return np.sqrt(_add(x * x, axis=axis))

    def cross(self, a: Array, b: Array) -> Array:
        # 5 operations on whole arrays; np.cross costs ~10 µs at this size
        return a[..., _YZX] * b[..., _ZXY] - a[..., _ZXY] * b[..., _YZX]

    matmul = staticmethod(np.matmul)  # type: ignore[assignment]

    def mT(self, x: Array) -> Array:
        return np.swapaxes(x, -1, -2)

    def fk(self, robot: DHRobot, q: Array) -> Array:
        T = _on_floats(robot, "fk", q, (1, 4, 4))
        return robot.fk(torch.from_numpy(q), check=False).numpy() if T is None else T

    def fk_all(self, robot: DHRobot, q: Array) -> Array:
        Ts = _on_floats(robot, "fk all", q, (1, robot.n + 1, 4, 4))
        return robot.fk_all(torch.from_numpy(q), check=False).numpy() if Ts is None else Ts

    def jacobian(self, robot: DHRobot, q: Array) -> Array:
        J = _on_floats(robot, "jacobian", q, (1, 6, robot.n))
        return robot.jacobian(torch.from_numpy(q), check=False).numpy() if J is None else J

    def episode_robot(self, robot: DHRobot) -> DHRobot:
        if all(isinstance(getattr(link, f), float) for link in robot.links for f in _FIELDS):
            return robot
        params = [getattr(link, f) for link in robot.links for f in _FIELDS]
        sizes = [math.prod(p.shape) for p in params if isinstance(p, torch.Tensor)]
        if any(size != 1 for size in sizes):
            return robot  # batched parameters: the tensor path is the batched one
        return robot_on_floats(robot)


class TorchNamespace(ArrayNamespace):
    """torch tensors of one dtype and device, differentiable throughout.

    Args:
        dtype: Floating dtype of states (and of observations).
        device: Device of every tensor.
        clip_gradient: Gradient of the joint clip (:meth:`clip_joints`): ``"clamp"``, the true
            derivative (0 for a joint pushed against its limit), or ``"straight_through"``,
            as if unclipped (the forward values are clipped either way).
    """

    name = "torch"

    def __init__(
        self,
        dtype: torch.dtype = torch.float32,
        device: torch.device | str = "cpu",
        clip_gradient: str = "clamp",
    ) -> None:
        if clip_gradient not in ("clamp", "straight_through"):
            raise InputValueError(
                f"clip_gradient: expected 'clamp' or 'straight_through', got {clip_gradient!r}"
            )
        self.dtype = dtype
        self.device = torch.device(device)
        self.obs_dtype = dtype
        self.clip_gradient = clip_gradient

    def __repr__(self) -> str:
        return (
            f"TorchNamespace(dtype={self.dtype}, device={self.device}, "
            f"clip_gradient={self.clip_gradient!r})"
        )

    def asarray(self, x: object) -> Array:
        if isinstance(x, torch.Tensor):
            return x.to(dtype=self.dtype, device=self.device)
        return torch.as_tensor(np.asarray(x, dtype=np.float64), device=self.device).to(self.dtype)

    def zeros(self, shape: Sequence[int]) -> Array:
        return torch.zeros(tuple(shape), dtype=self.dtype, device=self.device)

    def zeros_bool(self, shape: Sequence[int]) -> Array:
        return torch.zeros(tuple(shape), dtype=torch.bool, device=self.device)

    def obs_cast(self, x: Array) -> Array:
        return x.to(self.obs_dtype).clone()

    def to_numpy(self, x: Array) -> np.ndarray:
        return np.array(x.detach().cpu().numpy())

    def all_finite(self, x: Array) -> bool:
        return bool(torch.isfinite(x).all())

    def as_param(self, x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x, dtype=np.float64), device=self.device).to(self.dtype)

    cos = staticmethod(torch.cos)  # type: ignore[assignment]
    sin = staticmethod(torch.sin)  # type: ignore[assignment]
    sqrt = staticmethod(torch.sqrt)  # type: ignore[assignment]
    abs = staticmethod(torch.abs)  # type: ignore[assignment]
    arctan2 = staticmethod(torch.atan2)  # type: ignore[assignment]

    def minimum(self, a: Array, b: Array) -> Array:
        return torch.minimum(torch.as_tensor(a, device=self.device), b)

    def maximum(self, a: Array, b: Array) -> Array:
        return torch.maximum(torch.as_tensor(a, device=self.device), b)

    def clip(self, x: Array, lo: Array | float, hi: Array | float) -> Array:
        if isinstance(lo, torch.Tensor) or isinstance(hi, torch.Tensor):
            lo_t = torch.as_tensor(lo, dtype=x.dtype, device=x.device)
            hi_t = torch.as_tensor(hi, dtype=x.dtype, device=x.device)
            return torch.clamp(x, lo_t, hi_t)
        return torch.clamp(x, lo, hi)

    def clip_joints(self, x: Array, lo: Array, hi: Array) -> Array:
        y = self.clip(x, lo, hi)
        if self.clip_gradient == "clamp" or not x.requires_grad:
            return y
        return y.detach() + (x - x.detach())  # the clipped values, the identity's gradient

    def where(self, cond: Array, a: Array, b: Array) -> Array:
        return torch.where(cond, a, b)

    def stack(self, xs: Sequence[Array], axis: int = -1) -> Array:
        return torch.stack(list(xs), dim=axis)

    def concat(self, xs: Sequence[Array], axis: int = -1) -> Array:
        return torch.cat(list(xs), dim=axis)

    def sum(self, x: Array, axis: int = -1) -> Array:
        return torch.sum(x, dim=axis)

    def norm(self, x: Array, axis: int = -1) -> Array:
        return torch.linalg.vector_norm(x, dim=axis)

    def cross(self, a: Array, b: Array) -> Array:
        return torch.linalg.cross(a, b, dim=-1)

    matmul = staticmethod(torch.matmul)  # type: ignore[assignment]

    def mT(self, x: Array) -> Array:
        return x.transpose(-1, -2)

    def fk(self, robot: DHRobot, q: Array) -> Array:
        return robot.fk(q, check=False)

    def fk_all(self, robot: DHRobot, q: Array) -> Array:
        return robot.fk_all(q, check=False)

    def jacobian(self, robot: DHRobot, q: Array) -> Array:
        return robot.jacobian(q, check=False)


NUMPY = NumpyNamespace()
"""The NumPy namespace (float64 states, float32 observations)."""

_FIELDS = ("theta", "d", "a", "alpha", "offset")


def _on_floats(robot: DHRobot, part: str, q: np.ndarray, shape: tuple[int, ...]) -> Any:
    """Dhkin's own float program for one configuration (what ``robot.fk`` runs at batch 1).

    ``robot.fk`` at batch 1 spends ~15 µs of its ~20 deciding on and converting to this path;
    a NumPy step knows its case, so it calls the chain's generated program (the same code,
    float64, identical results) directly. None where it does not apply (B > 1, tensor
    parameters), and the caller takes ``robot.fk``.
    """
    chain = getattr(robot, "_chain", None)
    if q.shape[0] != 1 or chain is None or not getattr(chain, "constant", False):
        return None
    values = chain.scalar_program(part).fn(q[0].tolist(), chain.base_floats)
    return np.array(values).reshape(shape)


def robot_on_floats(robot: DHRobot) -> DHRobot:
    """The same robot with every one-element tensor parameter turned into a Python float."""
    import dataclasses

    def val(p: Any) -> Any:
        return float(p.reshape(()).item()) if isinstance(p, torch.Tensor) else p

    links = [
        dataclasses.replace(link, **{f: val(getattr(link, f)) for f in _FIELDS})
        for link in robot.links
    ]
    return robot.__class__(
        links,
        convention=robot.convention,
        base=robot.base,
        tool=robot.tool,
        name=robot.name,
        configs=robot.configs,
    )
