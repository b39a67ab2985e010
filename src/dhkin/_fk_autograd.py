"""Joint-space gradient of the tool pose in closed form, for robots with constant parameters.

The vector-Jacobian product of FK is the transposed geometric Jacobian applied to the pose
gradient: for ``T = [[R, p], [0, 1]]`` and an upstream gradient ``G = dL/dT``,

``dL/dq = Jᵀ (G_p, w)``, with ``w = (N₂₃ − N₃₂, N₃₁ − N₁₃, N₁₂ − N₂₁)`` and ``N = R G_Rᵀ``,

because a revolute joint moves the pose by ``dR = [z]× R dq``, ``dp = z × (p − o) dq``, and
``tr(N [z]×) = z · w``. A prismatic joint gives ``dp = z dq`` (its J column is ``(z, 0)``). The
backward pass is therefore one Jacobian evaluation instead of replaying ~40 elementwise kernels,
and it is itself differentiable (double backward works), since the Jacobian is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import torch

from .fk import CHUNK

if TYPE_CHECKING:
    from .dh import DHRobot

__all__ = ["fk_closed_form_grad"]


class _FK(torch.autograd.Function):
    @staticmethod
    def forward(ctx: Any, q: torch.Tensor, robot: DHRobot) -> torch.Tensor:
        with torch.no_grad():
            T = robot._chain.frames(q, all_frames=False)
        ctx.robot = robot
        ctx.save_for_backward(q, T)
        return T

    @staticmethod
    def backward(ctx: Any, G: torch.Tensor) -> tuple[torch.Tensor, None]:
        q, T = ctx.saved_tensors
        robot = ctx.robot
        n = q.shape[-1]
        B = q.numel() // n
        if B <= CHUNK or torch.is_grad_enabled():  # small, or double backward: Jᵀ g
            from .jacobian import jacobian

            # w = vee-part of R G_Rᵀ = sum over columns k of R[:, k] × G_R[:, k]
            w = torch.linalg.cross(T[..., :3, :3], G[..., :3, :3], dim=-2).sum(dim=-1)

            J = jacobian(robot, q, check=False)  # (..., 6, n)
            g = torch.cat((G[..., :3, 3], w), dim=-1)  # (..., 6)
            return (J * g.unsqueeze(-1)).sum(dim=-2), None
        # large first-order backward: the generated VJP, chunk by chunk, no (B, 6, n) Jacobian;
        # everything in (rows, B) layout, w by components (see the module docstring)
        fn = robot._chain.vjp_program().fn
        qT = q.reshape(B, n).t().contiguous()
        RT = T.reshape(B, 16).t()[:12].contiguous()  # rows 4 i + j of the top 3x4 block
        GT = G.reshape(B, 16).t()[:12].contiguous()
        R = [RT[4 * i : 4 * i + 3] for i in range(3)]  # row i of R: (3, B)
        Gr = [GT[4 * i : 4 * i + 3] for i in range(3)]
        GW = torch.stack(
            [
                (torch.addcmul(R[i] * Gr[j], R[j], Gr[i], value=-1.0)).sum(dim=0)
                for i, j in ((1, 2), (2, 0), (0, 1))
            ]
        )
        GV = GT[3::4].contiguous()  # (3, B): the translation column
        consts = robot._chain._consts(qT)[:6]
        C, S = qT.cos(), qT.sin()
        out = torch.empty((B, n), dtype=q.dtype, device=q.device)
        for k in range(0, B, CHUNK):
            sl = slice(k, min(B, k + CHUNK))
            m = sl.stop - k
            cs = (C[:, sl], S[:, sl])
            out[sl] = fn(qT[:, sl], [], None, None, consts, m, GV[:, sl], GW[:, sl], cs)
        return out.reshape(q.shape), None


def fk_closed_form_grad(robot: DHRobot, q: torch.Tensor) -> torch.Tensor:
    """Tool pose ``robot.fk(q)`` whose gradient in q comes from the geometric Jacobian.

    Args:
        robot: A robot whose parameters, base and tool are constants.
        q: Joint values, (..., n), requiring grad.

    Returns:
        (..., 4, 4) tool poses.
    """
    out = _FK.apply(q, robot)
    assert isinstance(out, torch.Tensor)
    return out
