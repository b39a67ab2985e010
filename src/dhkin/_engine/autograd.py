"""Joint-space gradient of the tool pose in closed form, for robots with constant parameters.

The vector-Jacobian product of FK is the transposed geometric Jacobian applied to the pose
gradient: for ``T = [[R, p], [0, 1]]`` and an upstream gradient ``G = dL/dT``,

``dL/dq = Jᵀ (G_p, w)``, with ``w = (N₂₃ − N₃₂, N₃₁ − N₁₃, N₁₂ − N₂₁)`` and ``N = R G_Rᵀ``,

because a revolute joint moves the pose by ``dR = [z]× R dq``, ``dp = z × (p − o) dq``, and
``tr(N [z]×) = z · w``. A prismatic joint gives ``dp = z dq`` (its J column is ``(z, 0)``). The
backward pass is therefore one Jacobian evaluation instead of replaying ~40 elementwise kernels,
and it is itself differentiable (double backward works), since the Jacobian is.

First-order backward passes take faster routes. One configuration on the CPU runs FK and its
backward on Python floats (:mod:`dhkin._engine.soa_scalar`). Up to ``SMALL_BATCH``
configurations the forward keeps the link frames of FK's matrix path and the backward is a few
batched kernels; up to ``CHUNK`` the generated forward keeps the columns of its recursion that
the generated backward reads (:func:`dhkin._engine.soa_vjp.generate_fk_saving`); larger batches
run the generated VJP, which replays the recursion in cache-sized chunks instead of holding
those columns.
"""

from __future__ import annotations

from typing import Any

import torch

from .._checks import is_compiling
from .chain import CHUNK, SMALL_BATCH, Chain, finite_floats, from_floats, joint_rows
from .jacobian import jacobian

__all__ = ["fk_closed_form_grad"]

# Up to this many configurations the saved route's backward works on whole (3, B) columns
# (a fifth of the kernels); above, on (B,) rows, whose fused multiply-adds are faster there.
COLUMNS_UP_TO = 1024


class _FK(torch.autograd.Function):
    @staticmethod
    def forward(ctx: Any, q: torch.Tensor, chain: Chain, scalar: bool, check: bool) -> torch.Tensor:
        # (autograd runs forward without grad)
        T = _forward_floats(ctx, chain, q, check) if scalar else None
        kept: tuple[torch.Tensor, ...] = ()
        if T is None:
            T, kept = _forward_tensors(ctx, chain, q)
        ctx.chain = chain
        ctx.save_for_backward(q, T, *kept)
        return T

    @staticmethod
    def backward(ctx: Any, G: torch.Tensor) -> tuple[torch.Tensor, None, None, None]:
        q, T, *kept = ctx.saved_tensors
        chain = ctx.chain
        n = q.shape[-1]
        B = q.numel() // n
        if torch.is_grad_enabled() or ctx.route == "jacobian":  # Jᵀ g, differentiable in q
            # w = vee-part of R G_Rᵀ = sum over columns k of R[:, k] × G_R[:, k]
            w = torch.linalg.cross(T[..., :3, :3], G[..., :3, :3], dim=-2).sum(dim=-1)

            J = jacobian(chain, q, tool_frame=False, check=False)  # (..., 6, n)
            g = torch.cat((G[..., :3, 3], w), dim=-1)  # (..., 6)
            return (J * g.unsqueeze(-1)).sum(dim=-2), None, None, None
        if ctx.route == "scalar":
            grad = chain.scalar_program("backward").fn(ctx.floats, ctx.pose, G.reshape(16).tolist())
            return from_floats(grad, q, q.shape), None, None, None
        if ctx.route == "frames":
            (frames,) = kept
            Tb = T.reshape(B, 4, 4)
            return (
                _vjp_frames(chain, frames, Tb, G.reshape(B, 4, 4)).reshape(q.shape),
                None,
                None,
                None,
            )
        if ctx.route == "saved":
            _, bwd = chain.saving_programs(ctx.columns)
            G2 = G.reshape(B, 16)
            grad = bwd.fn(tuple(kept), chain._consts(q)[:6], B, G2 if ctx.columns else _rows(G2))
            return grad.reshape(q.shape), None, None, None
        # the generated VJP, chunk by chunk: no (B, 6, n) Jacobian, G's rows made contiguous
        fn = chain.vjp_program().fn
        G2 = G.reshape(B, 16)
        qT = joint_rows(q.reshape(B, n))
        consts = chain._consts(qT)[:6]
        C, S = qT.cos(), qT.sin()
        out = torch.empty((B, n), dtype=q.dtype, device=q.device)
        for k in range(0, B, CHUNK):
            sl = slice(k, min(B, k + CHUNK))
            m = sl.stop - k
            fn(qT[:, sl], [], None, None, consts, m, _rows(G2[sl]), (C[:, sl], S[:, sl]), out[sl])
        return out.reshape(q.shape), None, None, None


def _forward_floats(ctx: Any, chain: Chain, q: torch.Tensor, check: bool) -> torch.Tensor | None:
    """The pose of one configuration on Python floats; what the backward reads goes in ctx.

    Returns None for NaN or Inf in q with checks off (see :meth:`Chain.run_scalar`).
    """
    v = finite_floats(q, check=check)
    if v is None:
        return None
    values, ctx.floats = chain.scalar_program("forward").fn(v, chain.base_floats)
    ctx.pose = values
    ctx.route = "scalar"
    return from_floats(values, q, (*q.shape[:-1], 4, 4))


def _forward_tensors(
    ctx: Any, chain: Chain, q: torch.Tensor
) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
    """The pose (..., 4, 4) and the tensors the backward route chosen here (ctx.route) reads."""
    n = chain.n
    B = q.numel() // n
    kept: tuple[torch.Tensor, ...] = ()
    if is_compiling():  # nothing kept: the traced backward is the differentiable Jᵀ g
        T = chain.frames(q, all_frames=False)
        ctx.route = "jacobian"
    elif B <= SMALL_BATCH:  # keep the frames: the backward is then a few kernels
        T, frames = chain.small(q.reshape(B, n), keep_frames=True)
        ctx.route = "frames"
        assert frames is not None
        kept = (frames,)
    elif B <= CHUNK:  # keep the recursion's columns that the backward reads
        ctx.columns = B <= COLUMNS_UP_TO
        fwd, _ = chain.saving_programs(ctx.columns)
        qT = joint_rows(q.reshape(B, n))
        out, kept = fwd.fn(qT, [], None, None, chain._consts(qT)[:6], B)
        T = out.view(B, 4, 4)
        ctx.route = "saved"
    else:  # replayed by the generated VJP, block by block
        T = chain.frames(q, all_frames=False)
        ctx.route = "replay"
    return T.reshape(*q.shape[:-1], 4, 4), kept


def _rows(G2: torch.Tensor) -> torch.Tensor:
    """G (B, 16) with each top-block entry a contiguous row (a view of one transposing copy).

    The generated backward reads each entry of G as a (B,) row several times. Strided reads of
    a dense G touch every cache line of it each time; one copy is cheaper. A G broadcast over
    the batch (stride 0, as from ``fk(q).sum()``) is read as it is.
    """
    if G2.stride(0) == 0:
        return G2
    return G2[:, :12].t().contiguous().t()


def _vjp_frames(
    chain: Chain, frames: torch.Tensor, T: torch.Tensor, G: torch.Tensor
) -> torch.Tensor:
    """dL/dq (B, n) from the saved frames (B, n + 1, 4, 4), tool poses and G (B, 4, 4)."""
    n = chain.n
    axes = frames[:, 1:] if chain.modified else frames[:, :n]
    z, origin = axes[..., :3, 2], axes[..., :3, 3]  # (B, n, 3)
    gv = G[:, None, :3, 3]  # (B, 1, 3)
    h = torch.linalg.cross(T[:, :3, :], G[:, :3, :], dim=1).sum(dim=-1)  # (B, 3)
    u = torch.linalg.cross(gv, origin, dim=-1).add_(h[:, None])  # h - origin × g_v
    grad = (z * u).sum(dim=-1)
    if not all(chain.revolute):
        rev = torch.tensor(chain.revolute, device=z.device)
        grad = torch.where(rev, grad, (z * gv).sum(dim=-1))
    return grad


def fk_closed_form_grad(
    chain: Chain, q: torch.Tensor, *, scalar: bool = False, check: bool = False
) -> torch.Tensor:
    """Tool pose ``robot.fk(q)`` whose gradient in q comes from the geometric Jacobian.

    Args:
        chain: The chain of a robot whose parameters, base and tool are constants.
        q: Joint values, (..., n), requiring grad.
        scalar: q is one configuration for Python floats (``Chain.takes_scalar``).
        check: With ``scalar``, check q's floats for NaN and Inf (the caller checks others).

    Returns:
        (..., 4, 4) tool poses.
    """
    out = _FK.apply(q, chain, scalar, check)
    assert isinstance(out, torch.Tensor)
    return out
