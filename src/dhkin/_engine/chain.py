"""The chain as the generated programs consume it: :class:`Chain`, built once per robot.

It holds the table's columns in the generators' form (:class:`~dhkin._engine.soa.Table`),
the constant or tensor base and tool, the programs generated for them (cached per robot and per
structure), and the small-batch matrix path. It knows links only through their five fields and
their joint type (:class:`LinkFields`), never the robot class.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol, cast

import numpy as np
import torch

from .._checks import check_finite, check_finite_floats, is_compiling, recording
from .soa import Coef, SoAProgram, Table, cached, cos_sin_const, generate

__all__ = [
    "CHUNK",
    "SMALL_BATCH",
    "Chain",
    "LinkFields",
    "block_inputs",
    "finite_floats",
    "from_floats",
    "joint_rows",
]

SMALL_BATCH = 16  # at most this many configurations take the matrix path
CHUNK = 16384  # configurations per cache-sized block of the no-grad path

_NP_DTYPES = {torch.float32: np.float32, torch.float64: np.float64}  # FK on Python floats

Param = float | torch.Tensor


class LinkFields(Protocol):
    """What the chain reads of a link (:class:`dhkin.links.Link` satisfies it)."""

    @property
    def theta(self) -> Param: ...
    @property
    def d(self) -> Param: ...
    @property
    def a(self) -> Param: ...
    @property
    def alpha(self) -> Param: ...
    @property
    def offset(self) -> Param: ...
    @property
    def revolute(self) -> bool: ...


def _link_np(modified: bool, ct: float, st: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Top 3x4 block of one link transform, in float64."""
    ca, sa = cos_sin_const(alpha)
    if modified:
        rows = [[ct, -st, 0.0, a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d]]
    else:
        rows = [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0.0, sa, ca, d]]
    return np.array(rows, dtype=np.float64)


Transform = torch.Tensor | None
Entries = tuple[tuple[Coef, ...], ...] | None  # a 3x4 block as floats or tensor names


class Chain:
    """The chain as FK consumes it, built once per robot.

    Args:
        links: The table's rows.
        modified: Whether the table is in modified (Craig) D-H.
        base: Base transform (4, 4) or (..., 4, 4), or None.
        tool: Tool transform (4, 4) or (..., 4, 4), or None.
    """

    def __init__(
        self, links: Sequence[LinkFields], modified: bool, base: Transform, tool: Transform
    ) -> None:
        self.n = len(links)
        self.modified = modified
        self.revolute = tuple(link.revolute for link in links)
        eye = torch.eye(4, dtype=torch.float64)

        def const(T: Transform) -> tuple[Transform, np.ndarray | None]:
            """(tensor transform or None, constant float64 matrix or None for identity)."""
            if T is None:
                return None, None
            if T.requires_grad or T.dim() > 2:
                return T, None
            if not is_compiling() and recording():  # built inside a transform: keep a tensor
                return T, None
            Td = T.detach().to(device="cpu", dtype=torch.float64)
            return None, (None if bool(torch.equal(Td, eye)) else Td.numpy().copy())

        self.base_t, self.base_c = const(base)
        self.tool_t, self.tool_c = const(tool)
        self.tensors: list[torch.Tensor] = []  # tensor parameters, in generator order

        def name(p: Param) -> Coef:
            if isinstance(p, torch.Tensor):
                self.tensors.append(p)
                return f"P[{len(self.tensors) - 1}]"
            return float(p)

        fields = {
            f: [name(getattr(link, f)) for link in links]
            for f in ("theta", "d", "a", "alpha", "offset")
        }
        self.table = Table(
            modified,
            self.revolute,
            *(tuple(fields[k]) for k in ("theta", "d", "a", "alpha", "offset")),
        )
        # the generators' view of base and tool: 3x4 entries as tensor names or floats
        self._base_entries: Entries = None
        if self.base_t is not None:
            self._base_entries = tuple(tuple(f"BT[{i}][{j}]" for j in range(4)) for i in range(3))
        self._tool_entries: Entries = None
        if self.tool_t is not None:
            self._tool_entries = tuple(tuple(f"TT[{i}][{j}]" for j in range(4)) for i in range(3))
        elif self.tool_c is not None:
            self._tool_entries = tuple(tuple(float(v) for v in row) for row in self.tool_c[:3])
        self.constant = not self.tensors and self.base_t is None and self.tool_t is None
        # a constant base without translation: O0 is zero, so lever arms from it are p itself
        self.base_at_origin = self.base_t is None and (
            self.base_c is None or not self.base_c[:3, 3].any()
        )
        # what generated code depends on: table floats, tensor names, tensor base/tool names
        self.structure: tuple[object, ...] = (*self.table, self._base_entries, self._tool_entries)
        self._programs: dict[tuple[object, ...], SoAProgram] = {}
        self._scalar: dict[str, SoAProgram] = {}
        self._saving: dict[bool, tuple[SoAProgram, SoAProgram]] = {}
        for all_frames in (False, True):  # generated eagerly: torch.compile can't trace exec
            self._program(all_frames)
        self._cache: dict[tuple[torch.dtype, torch.device], tuple[torch.Tensor, ...]] = {}
        if self.constant:
            self._affine = self._affine_np(links)
            top = np.eye(4) if self.base_c is None else self.base_c
            # the base's top block, column by column, for the programs on Python floats
            self.base_floats = tuple(float(top[k, j]) for j in range(4) for k in range(3))

    def _affine_np(self, links: Sequence[LinkFields]) -> tuple[np.ndarray, ...]:
        """K, P, Q, D (n, 4, 4) and the revolute angle constants (n, 1, 1)."""
        K, P, Q, D = (np.zeros((self.n, 4, 4)) for _ in range(4))
        K[:, 3, 3] = 1.0
        th0 = np.zeros((self.n, 1, 1))
        for i, link in enumerate(links):
            theta, d, a, alpha, off = (
                float(getattr(link, f)) for f in ("theta", "d", "a", "alpha", "offset")
            )
            if link.revolute:
                th0[i] = theta + off
                K[i, :3] = _link_np(self.modified, 0.0, 0.0, d, a, alpha)
                P[i, :3] = _link_np(self.modified, 1.0, 0.0, d, a, alpha) - K[i, :3]
                Q[i, :3] = _link_np(self.modified, 0.0, 1.0, d, a, alpha) - K[i, :3]
            else:
                ct, st = cos_sin_const(theta)
                K[i, :3] = _link_np(self.modified, ct, st, d + off, a, alpha)
                D[i, :3] = _link_np(self.modified, ct, st, d + off + 1.0, a, alpha) - K[i, :3]
        self._th0_zero = not th0.any()
        return K, P, Q, D, th0

    # ---------------------------------------------------------------------------------
    def _consts(self, like: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Constants in q's dtype and device, cached: base columns, 0, 1, and the affine terms."""
        key = (like.dtype, like.device)
        hit = self._cache.get(key)
        if hit is None:

            def tt(m: np.ndarray | float) -> torch.Tensor:
                return torch.tensor(m, dtype=like.dtype, device=like.device)

            base = self.base_c if self.base_c is not None else np.eye(4)
            hit = (*(tt(base[:3, j : j + 1]) for j in range(4)), tt(0.0), tt(1.0))
            if self.constant:
                tool = self.tool_c if self.tool_c is not None else np.eye(4)
                hit += (*(tt(m) for m in self._affine), tt(base), tt(tool))
            self._cache[key] = hit
        return hit

    def generated(
        self, kind: str, make: Callable[..., SoAProgram], **options: object
    ) -> SoAProgram:
        """A program generated from this table, memoised per robot and per structure.

        Args:
            kind: Name of the program family (part of the cache key).
            make: The generator; it receives :attr:`table` and then ``options`` as keywords.
            **options: Further keywords of ``make``, hashable (part of the cache key).
        """
        key = (kind, *options.items())  # each call site passes its options in one order
        prog = self._programs.get(key)
        if prog is None:
            prog = cached((*key, self.structure), lambda: make(self.table, **options))
            self._programs[key] = prog
        return prog

    def _program(self, all_frames: bool) -> SoAProgram:
        return self.generated(
            "fk",
            generate,
            base_entries=self._base_entries,
            tool_entries=self._tool_entries,
            all_frames=all_frames,
        )

    def saving_programs(self, columns: bool) -> tuple[SoAProgram, SoAProgram]:
        """FK that keeps the columns its backward needs, and that backward (see soa_vjp).

        Args:
            columns: The backward in whole (3, B) columns instead of (B,) rows.
        """
        pair = self._saving.get(columns)  # looked up twice per backward: kept apart
        if pair is None:
            from .soa_vjp import generate_fk_saving

            opts = {
                "tool_entries": self._tool_entries,
                "base_at_origin": self.base_at_origin,
                "columns": columns,
            }
            pair = (
                self.generated("fk saving", generate_fk_saving, **opts, part="forward"),
                self.generated("fk saving", generate_fk_saving, **opts, part="backward"),
            )
            self._saving[columns] = pair
        return pair

    def vjp_program(self) -> SoAProgram:
        """The generated FK vector-Jacobian product (constant parameters; see soa_vjp)."""
        from .soa_vjp import generate_vjp

        return self.generated(
            "vjp",
            generate_vjp,
            tool_entries=self._tool_entries,
            base_at_origin=self.base_at_origin,
        )

    def residual_program(self, pose: bool) -> SoAProgram:
        """The generated fused FK residual test (constant parameters; see soa_res)."""
        from .soa_res import generate_residual

        return self.generated(
            "residual", generate_residual, tool_entries=self._tool_entries, pose=pose
        )

    def scalar_program(self, part: str) -> SoAProgram:
        """Program ``part`` of :func:`dhkin._engine.soa_scalar.generate_scalar`, on Python floats.

        The parts: FK, ``fk_all``, FK's two autograd halves, and the Jacobian.
        """
        prog = self._scalar.get(part)  # looked up on every call at batch 1: kept apart
        if prog is None:
            from .soa_scalar import generate_scalar

            prog = self.generated(
                "scalar", generate_scalar, tool_entries=self._tool_entries, part=part
            )
            self._scalar[part] = prog
        return prog

    def takes_scalar(self, q: torch.Tensor) -> bool:
        """Whether FK of q runs on Python floats: constant parameters, one CPU configuration.

        Never while something records tensor operations that floats would escape: a
        torch.compile or torch.jit trace, a functorch transform, forward-mode AD.
        """
        return (
            self.constant
            and q.numel() == self.n
            and q.is_cpu
            and q.dtype in _NP_DTYPES
            and not is_compiling()
            and not torch.jit.is_tracing()
            and not recording()
        )

    def run_scalar(
        self, part: str, q: torch.Tensor, shape: tuple[int, ...], *, check: bool
    ) -> torch.Tensor | None:
        """Program ``part`` of :meth:`scalar_program` for one configuration q (..., n).

        The arithmetic is float64 whatever q's dtype; the result, a tensor of ``shape``, is
        rounded to it once. None for NaN or Inf in q with ``check`` off: the tensor paths then
        give what tensor arithmetic gives (``math.cos`` raises on an infinity).
        """
        v = finite_floats(q, check=check)
        if v is None:
            return None
        values = cast("list[float]", self.scalar_program(part).fn(v, self.base_floats))
        return from_floats(values, q, shape)

    def floats_or_check(
        self, part: str, q: torch.Tensor, shape: tuple[int, ...], *, check: bool
    ) -> torch.Tensor | None:
        """``part`` of :meth:`scalar_program` where Python floats apply, else None.

        They apply to one configuration (:meth:`takes_scalar`) whose result needs no graph.
        Where they do not, q is checked for NaN and Inf here (if ``check``), and the caller takes
        the tensor path.
        """
        if self.takes_scalar(q) and not (q.requires_grad and torch.is_grad_enabled()):
            return self.run_scalar(part, q, shape, check=check)
        if check:
            check_finite(q, "q")
        return None

    def tool_tensor(self, like: torch.Tensor) -> torch.Tensor | None:
        """The tool transform, (4, 4) or (..., 4, 4), in ``like``'s dtype and device, or None."""
        if self.tool_t is not None:
            return self.tool_t.to(like)
        if self.tool_c is None:
            return None
        if self.constant:
            return self._consts(like)[-1]
        return torch.tensor(self.tool_c, dtype=like.dtype, device=like.device)

    def param_batch_shape(self) -> torch.Size:
        """Broadcast batch shape of the tensor parameters (transforms without matrix dims)."""
        shapes = [t.shape for t in self.tensors]
        shapes += [T.shape[:-2] for T in (self.base_t, self.tool_t) if T is not None]
        return torch.broadcast_shapes(*shapes) if shapes else torch.Size()

    def flat_inputs(
        self, q: torch.Tensor, batch: torch.Size
    ) -> tuple[torch.Tensor, list[torch.Tensor], torch.Tensor | None, torch.Tensor | None]:
        """The generated programs' inputs for the flattened ``batch`` (B = its product).

        Returns:
            q as (B, n); the tensor parameters as 0-d or (B,) tensors; tensor base and tool
            transforms as ``[i][j]``-indexable entries, each a (B,) row (a constant-shape tool
            stays (4, 4)), or None.
        """
        n = self.n
        B = math.prod(batch)
        qf = q.expand(*batch, n).reshape(B, n)
        P = [_flat(t, batch, B, qf) for t in self.tensors]
        BT = TT = None
        if self.base_t is not None:  # entries as (B,) rows
            BT = self.base_t.to(qf).expand(*batch, 4, 4).reshape(B, 4, 4).permute(1, 2, 0)
        if self.tool_t is not None:  # entries as (B,) rows or 0-d
            TT = self.tool_t.to(qf)
            if TT.dim() > 2:
                TT = TT.expand(*batch, 4, 4).reshape(B, 4, 4).permute(1, 2, 0)
        return qf, P, BT, TT

    def frames(self, q: torch.Tensor, *, all_frames: bool) -> torch.Tensor:
        """Batched forward kinematics.

        Args:
            q: Joint values, (..., n) rad or m, floating point.
            all_frames: If False, return ``base @ A_1 ... A_n @ tool``; if True, the frames
                ``base @ A_1 ... A_i`` for i = 0..n (no tool).

        Returns:
            (..., 4, 4), or (..., n + 1, 4, 4) with ``all_frames``; the batch is the broadcast of
            q's leading dimensions and those of any batched parameter.
        """
        n = self.n
        if self.constant:
            batch = q.shape[:-1]
            B = math.prod(batch)
            if B <= SMALL_BATCH:
                return self._frames_small(q.reshape(B, n), all_frames).reshape(
                    *batch, *((n + 1, 4, 4) if all_frames else (4, 4))
                )
        else:
            batch = torch.broadcast_shapes(q.shape[:-1], self.param_batch_shape())
            B = math.prod(batch)
        qf, P, BT, TT = self.flat_inputs(q, batch)
        fn = self._program(all_frames).fn
        consts = self._consts(qf)[:6]
        shape = (*batch, *((n + 1, 4, 4) if all_frames else (4, 4)))
        grad = torch.is_grad_enabled() and (
            qf.requires_grad or bool(P) or BT is not None or TT is not None
        )
        if B <= CHUNK or grad or is_compiling() or recording():  # (chunks write in place)
            return fn(joint_rows(qf), P, BT, TT, consts, B).reshape(shape)
        # Inference on a large batch: chunks that stay in cache, written into one output.
        # Every temporary is a chunk's: batch-sized ones (q transposed, its cos and sin) would
        # be returned to the system when freed and cost page faults on the next call.
        out = torch.empty((B, n + 1 if all_frames else 1, 4, 4), dtype=qf.dtype, device=qf.device)
        for k in range(0, B, CHUNK):
            m = min(CHUNK, B - k)
            sl = slice(k, k + m)
            fn(joint_rows(qf[sl]), *block_inputs(P, BT, TT, sl), consts, m, None, out[sl])
        return out.reshape(shape)

    def _frames_small(self, q: torch.Tensor, all_frames: bool) -> torch.Tensor:
        """Matrix path for (B, n) q with constant parameters: (B, 4, 4) or (B, n + 1, 4, 4)."""
        T, frames = self.small(q, keep_frames=all_frames)
        return T if frames is None else frames

    def small(
        self, q: torch.Tensor, *, keep_frames: bool
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Matrix path for (B, n) q with constant parameters.

        Returns:
            The tool poses (B, 4, 4), and with ``keep_frames`` the frames ``base @ A_1 ... A_i``
            for i = 0..n, (B, n + 1, 4, 4) (no tool), else None.
        """
        c = self._consts(q)
        K, Pm, Qm, D, th0, base, tool = c[6:]
        B, n = q.shape
        q4 = q.view(B, n, 1, 1)
        A = K
        if any(self.revolute):
            th = q4 if self._th0_zero else q4 + th0
            A = torch.addcmul(torch.addcmul(A, th.cos(), Pm), th.sin(), Qm)
        if not all(self.revolute):
            A = torch.addcmul(A, q4, D)
        if B == 1:  # 2-D products are the cheapest kernels at batch 1
            M = A.view(n, 4, 4)
            if not keep_frames and n >= 4:  # pairs in one kernel, then half the products
                h = n // 2
                P = torch.bmm(M[0 : 2 * h : 2], M[1 : 2 * h : 2]).unbind(0)
                mats = P if n % 2 == 0 else (*P, M[n - 1])
                T = mats[0] if self.base_c is None else torch.mm(base, mats[0])
                for Mi in mats[1:]:
                    T = torch.mm(T, Mi)
                if self.tool_c is not None:
                    T = torch.mm(T, tool)
                return T.view(1, 4, 4), None
            mats = M.unbind(0)
            mul = torch.mm
        else:
            mats = A.unbind(1)
            mul = torch.bmm
            base, tool = base.expand(B, 4, 4), tool.expand(B, 4, 4)
        T = mats[0] if self.base_c is None else mul(base, mats[0])
        frames = [base, T]
        for i in range(1, n):
            T = mul(T, mats[i])
            frames.append(T)
        stacked = torch.stack(frames, dim=-3).view(B, n + 1, 4, 4) if keep_frames else None
        if self.tool_c is not None:
            T = mul(T, tool)
        return T.view(B, 4, 4), stacked  # T is its own tensor: stack copied the frames


def joint_rows(q: torch.Tensor) -> torch.Tensor:
    """Joint values (B, n) as contiguous (n, B) rows, the generated programs' layout.

    torch's transposing copy of a narrow matrix is slow: from about a thousand configurations
    on, stacking its n columns takes half the time or less (a third at 16,384).
    """
    if q.shape[0] >= 1024:
        return torch.stack(q.unbind(-1))
    return q.t().contiguous()


def floats(t: torch.Tensor) -> list[float]:
    """The entries of a CPU tensor whose dimensions are all 1 but the last, as a flat list."""
    v = t.tolist()
    for _ in range(t.dim() - 1):
        v = v[0]
    return cast("list[float]", v)


def finite_floats(q: torch.Tensor, *, check: bool) -> list[float] | None:
    """The entries of one configuration q as floats; None if one is NaN or Inf.

    Raises:
        InputValueError: If ``check`` and an entry is NaN or Inf.
    """
    v = floats(q)
    if all(map(math.isfinite, v)):
        return v
    if check:
        check_finite_floats(v, "q")
    return None


def from_floats(values: list[float], like: torch.Tensor, shape: tuple[int, ...]) -> torch.Tensor:
    """A CPU tensor of ``shape`` in ``like``'s dtype (float32 or float64) from flat values."""
    return torch.from_numpy(np.array(values, dtype=_NP_DTYPES[like.dtype]).reshape(shape))


def block_inputs(
    P: list[torch.Tensor], BT: torch.Tensor | None, TT: torch.Tensor | None, sl: slice
) -> tuple[list[torch.Tensor], torch.Tensor | None, torch.Tensor | None]:
    """The slice ``sl`` of a batch of :meth:`Chain.flat_inputs` (0-d and (4, 4) stay whole)."""
    Pk = [t if t.dim() == 0 else t[sl] for t in P]
    BTk = None if BT is None else BT[..., sl]
    TTk = TT if TT is None or TT.dim() == 2 else TT[..., sl]
    return Pk, BTk, TTk


def _flat(p: torch.Tensor, batch: torch.Size, B: int, like: torch.Tensor) -> torch.Tensor:
    """A tensor parameter as a 0-d tensor, or a (B,) tensor in the flattened batch."""
    p = p.to(dtype=like.dtype, device=like.device)
    return p if p.dim() == 0 else p.expand(batch).reshape(B)
