"""Code generation of the FK vector-Jacobian product for one robot (constant parameters).

For an upstream gradient of the tool pose reduced to ``(g_v, g_w)`` (see
:mod:`dhkin._fk_autograd`), joint i receives ``z_i · (g_w + p × g_v − o_i × g_v)`` if revolute and
``z_i · g_v`` if prismatic, where ``z_i``, ``o_i`` are its axis and a point on it and ``p`` the tool
point. This is ``Jᵀ (g_v, g_w)`` without materialising the (B, 6, n) Jacobian: one D-H recursion
(the emitter shared with FK) plus five kernels per joint.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from ._soa import Coef, Col, SoAProgram, _Gen, build, recurse

__all__ = ["cross_rows", "generate_vjp"]


def cross_rows(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Cross product of (3, B) columns (or (3, 1) constants), by components.

    ``torch.linalg.cross`` along the leading axis runs a slow generic kernel; six multiplies on
    contiguous rows are several times faster.
    """
    a0, a1, a2 = a.unbind(0)
    b0, b1, b2 = b.unbind(0)
    return torch.stack(
        (
            torch.addcmul(a1 * b2, a2, b1, value=-1.0),
            torch.addcmul(a2 * b0, a0, b2, value=-1.0),
            torch.addcmul(a0 * b1, a1, b0, value=-1.0),
        )
    )


def generate_vjp(
    *,
    modified: bool,
    revolute: Sequence[bool],
    theta: Sequence[Coef],
    d: Sequence[Coef],
    a: Sequence[Coef],
    alpha: Sequence[Coef],
    offset: Sequence[Coef],
    tool_entries: Sequence[Sequence[Coef]] | None,
) -> SoAProgram:
    """Generate ``fn(qT, P, BT, TT, consts, B, GV, GW, CS=None) -> (B, n)`` for a constant base.

    Args:
        modified, revolute, theta, d, a, alpha, offset: The table, as for
            :func:`dhkin._soa.generate` (floats only: constant parameters).
        tool_entries: None for no tool, else the tool's 3x4 entries as floats.

    Returns:
        The program; ``GV`` and ``GW`` are (3, B) and the result is dL/dq, (B, n).
    """
    g = _Gen()
    frames, _ = recurse(g, modified, revolute, theta, d, a, alpha, offset, None)
    x, y, z, p = frames[-1]
    if tool_entries is not None:
        te = tool_entries
        p = g.comb([(1.0, p), (te[0][3], x), (te[1][3], y), (te[2][3], z)])

    def value(col: Col) -> str:
        t, s = col
        return t if s == 1.0 else g.let(f"{t} * {s!r}")

    h = g.let(f"GW + _cross({value(p)}, GV)")
    grads: list[str] = []
    for i, rev in enumerate(revolute):
        k = i + 1 if modified else i
        (zt, zs), origin = frames[k][2], frames[k][3]
        u = g.let(f"{h} - _cross({value(origin)}, GV)") if rev else "GV"
        gi = g.let(f"({zt} * {u}).sum(dim=0)")
        grads.append(gi if zs == 1.0 else g.let(f"{gi} * {zs!r}"))
    ret = f"    return torch.stack(({', '.join(grads)},), dim=-1)"
    return build(
        "vjp_soa(qT, P, BT, TT, consts, B, GV, GW, CS=None)",
        ["X0, Y0, Z0, O0, ZERO, ONE = consts"],
        g.lines,
        ret,
        f"fk vjp n={len(revolute)}",
        {"_cross": cross_rows},
    )
