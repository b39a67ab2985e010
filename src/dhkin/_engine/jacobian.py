"""The geometric Jacobian of a chain's tool point: the paths behind ``DHRobot.jacobian``.

The definition and its frames are documented in :mod:`dhkin.jacobian`.

Three paths give the same result:

- one configuration on the CPU of a chain with constant parameters, without grad: generated
  code on Python floats (:mod:`dhkin._engine.soa_scalar`), for control loops;

and two that are differentiable in q and in tensor D-H parameters, base and tool:

- code generated once per chain (:mod:`dhkin._engine.soa_jac`) in the structure-of-arrays
  layout of FK: a forward recursion and cross products for the world frame, a backward recursion
  from the tool for the tool frame; large no-grad batches run it in cache-sized chunks;
- at most ``SMALL_BATCH`` configurations of a chain with constant parameters: FK's matrix path
  for all frames, then one batched cross product (fewest kernels, which dominate at batch 1).
"""

from __future__ import annotations

import math
import weakref

import numpy as np
import torch

from .._checks import is_compiling, recording
from .chain import Chain, block_inputs, joint_rows
from .soa import SoAProgram, cached
from .soa_jac import generate_jacobian

__all__ = ["jacobian", "jacobian_batch_last", "jacobian_pose_batch_last"]

CHUNK = 8192  # configurations per cache-sized block of the no-grad path
SMALL_BATCH = 128  # at most this many configurations of a constant robot take the matrix path

_programs: weakref.WeakKeyDictionary[Chain, dict[tuple[bool, bool, bool], SoAProgram]] = (
    weakref.WeakKeyDictionary()
)


def _program(
    chain: Chain, tool_frame: bool, batch_last: bool = False, with_pose: bool = False
) -> SoAProgram:
    progs = _programs.setdefault(chain, {})
    prog = progs.get((tool_frame, batch_last, with_pose))
    if prog is None:
        base_z = _base_z(chain)
        base_at_origin = chain.base_at_origin
        prog = cached(
            (
                "jacobian",
                chain.structure,
                base_z,
                base_at_origin,
                tool_frame,
                batch_last,
                with_pose,
            ),
            lambda: generate_jacobian(
                chain.table,
                base_entries=chain._base_entries,
                tool_entries=chain._tool_entries,
                tool_frame=tool_frame,
                batch_last=batch_last,
                base_z=base_z,
                base_at_origin=base_at_origin,
                with_pose=with_pose,
            ),
        )
        progs[(tool_frame, batch_last, with_pose)] = prog
    return prog


_tool_rows: weakref.WeakKeyDictionary[
    Chain, dict[tuple[torch.dtype, torch.device], tuple[torch.Tensor, ...]]
] = weakref.WeakKeyDictionary()


def _consts(chain: Chain, like: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """FK's constants (base columns, 0, 1) and the constant tool's rotation rows, (3, 1) each."""
    cache = _tool_rows.setdefault(chain, {})
    key = (like.dtype, like.device)
    rows = cache.get(key)
    if rows is None:
        R = np.eye(3) if chain.tool_c is None else chain.tool_c[:3, :3]
        rows = tuple(
            torch.tensor(R[r][:, None], dtype=like.dtype, device=like.device) for r in range(3)
        )
        cache[key] = rows
    return (*chain._consts(like)[:6], *rows)


def _base_z(chain: Chain) -> tuple[float, float, float] | None:
    """The z column of a constant base, or None for a tensor base."""
    if chain.base_t is not None:
        return None
    if chain.base_c is None:
        return (0.0, 0.0, 1.0)
    z = chain.base_c[:3, 2]
    return (float(z[0]), float(z[1]), float(z[2]))


def jacobian(chain: Chain, q: torch.Tensor, *, tool_frame: bool, check: bool) -> torch.Tensor:
    """Geometric Jacobian of the tool point (see :meth:`dhkin.DHRobot.jacobian`).

    Args:
        chain: The robot's chain.
        q: Joint values, (..., n) rad or m, already shape- and dtype-checked.
        tool_frame: Express it in the tool frame instead of the world frame.
        check: Check q for NaN and Inf (skipped under ``torch.compile``).

    Returns:
        (..., 6, n): rows ``(v, w)``; the batch is the broadcast of q's leading dimensions and
        those of batched parameters.
    """
    n = chain.n
    part = "jacobian tool" if tool_frame else "jacobian"
    J = chain.floats_or_check(part, q, (*q.shape[:-1], 6, n), check=check)
    if J is not None:  # one configuration, on Python floats
        return J
    if chain.constant:
        batch = q.shape[:-1]
        B = math.prod(batch)
        if B <= SMALL_BATCH:
            return _jacobian_small(chain, q.reshape(B, n), tool_frame).reshape(*batch, 6, n)
    else:
        batch = torch.broadcast_shapes(q.shape[:-1], chain.param_batch_shape())
    if is_compiling() and (tool_frame, False, False) not in _programs.get(chain, {}):
        # code generation (exec) cannot be traced: the frames path, until a first eager call
        return _jacobian_frames(chain, q, tool_frame)
    B = math.prod(batch)
    qf, P, BT, TT = chain.flat_inputs(q, batch)
    fn = _program(chain, tool_frame).fn
    consts = _consts(chain, qf)
    shape = (*batch, 6, n)
    grad = torch.is_grad_enabled() and any(
        t is not None and t.requires_grad for t in (qf, *P, BT, TT)
    )
    if B <= CHUNK or grad or is_compiling() or recording():  # (chunks write in place)
        return fn(joint_rows(qf), P, BT, TT, consts, B).reshape(shape)
    # Inference on a large batch: chunks that stay in cache, written into one output. The
    # transcendental kernels run once on the whole batch: torch parallelises them even when
    # small, and each parallel region is a synchronisation (costly on a loaded machine).
    out = torch.empty((B, 6 * n), dtype=qf.dtype, device=qf.device)
    qT = joint_rows(qf)
    cq, sq = qT.cos(), qT.sin()
    for k in range(0, B, CHUNK):
        m = min(CHUNK, B - k)
        Pk, BTk, TTk = block_inputs(P, BT, TT, slice(k, k + m))
        cs = (cq[:, k : k + m], sq[:, k : k + m])
        fn(qT[:, k : k + m], Pk, BTk, TTk, consts, m, out=out[k : k + m], CS=cs)
    return out.reshape(shape)


def jacobian_batch_last(chain: Chain, qT: torch.Tensor) -> torch.Tensor:
    """World-frame Jacobian in batch-last layout, for inner loops (no grad, no checks).

    Args:
        chain: The robot's chain.
        qT: Joint values, (n, B) contiguous.

    Returns:
        (6, n, B) contiguous: ``J[r, i, b]`` is row r, joint i of configuration b.
    """
    n, B = qT.shape
    if not chain.constant:  # tensor parameters: the general path
        J = jacobian(chain, qT.t(), tool_frame=False, check=False)
        return J.permute(1, 2, 0).contiguous()
    qT = qT.contiguous()
    if B <= SMALL_BATCH:
        J = _jacobian_small(chain, qT.t(), False)  # (B, 6, n)
        return J.permute(1, 2, 0).contiguous()
    fn = _program(chain, False, batch_last=True).fn
    out = fn(qT, [], None, None, _consts(chain, qT), B)
    return out.view(6, n, B)


def jacobian_pose_batch_last(
    chain: Chain, qT: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """World-frame Jacobian and tool pose in batch-last layout, from one recursion.

    Args:
        chain: The robot's chain.
        qT: Joint values, (n, B).

    Returns:
        ``J`` (6, n, B) as :func:`jacobian_batch_last`, the tool position (3, B) and rotation
        (3, 3, B) (``R[r, c]`` is entry (r, c)) of ``robot.fk``. No grad, no checks.
    """
    n, B = qT.shape
    if not chain.constant or B <= SMALL_BATCH:  # the general paths, one after the other
        J = jacobian_batch_last(chain, qT)
        Tc = chain.frames(qT.t(), all_frames=False).reshape(B, 16).t()
        return J, Tc[3:12:4].contiguous(), Tc[:12].reshape(3, 4, B)[:, :3].contiguous()
    fn = _program(chain, False, batch_last=True, with_pose=True).fn
    out = fn(qT.contiguous(), [], None, None, _consts(chain, qT), B)
    return out[: 6 * n].view(6, n, B), out[6 * n : 6 * n + 3], out[6 * n + 3 :].view(3, 3, B)


def _jacobian_small(chain: Chain, q: torch.Tensor, tool_frame: bool) -> torch.Tensor:
    """Few batched kernels for (B, n) q and constant parameters: (B, 6, n)."""
    frames = chain._frames_small(q, True)  # (B, n + 1, 4, 4)
    tool = None if chain.tool_c is None else chain._consts(q)[-1]
    return _from_frames(chain, frames, tool, tool_frame)


def _jacobian_frames(chain: Chain, q: torch.Tensor, tool_frame: bool) -> torch.Tensor:
    """Any chain, from all its frames: (..., 6, n)."""
    frames = chain.frames(q, all_frames=True)  # (..., n + 1, 4, 4)
    tool = chain.tool_tensor(frames)
    return _from_frames(chain, frames, tool, tool_frame)


def _from_frames(
    chain: Chain, frames: torch.Tensor, tool: torch.Tensor | None, tool_frame: bool
) -> torch.Tensor:
    """The columns from all frames (..., n + 1, 4, 4) and the tool (..., 4, 4) or None."""
    n = chain.n
    axes = frames[..., 1:, :, :] if chain.modified else frames[..., :n, :, :]
    z, origin = axes[..., :3, 2], axes[..., :3, 3]  # (..., n, 3)
    end = frames[..., n, :, :]
    if tool is not None:
        end = torch.matmul(end, tool)
    v = torch.linalg.cross(z, end[..., None, :3, 3] - origin, dim=-1)
    w = z
    if not all(chain.revolute):
        rev = torch.tensor(chain.revolute, device=z.device)[:, None]
        v, w = torch.where(rev, v, z), torch.where(rev, z, 0.0)
    J = torch.stack((v, w), dim=-3)  # (..., 2, n, 3)
    if tool_frame:
        J = torch.matmul(J, end[..., None, :3, :3])  # rows u^T R = (R^T u)^T
    return J.transpose(-1, -2).reshape(*J.shape[:-3], 6, n)
