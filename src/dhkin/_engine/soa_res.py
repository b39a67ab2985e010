"""Code generation of a fused FK residual test for one robot (constant parameters).

Closed-form IK validates every branch by forward kinematics. Writing the ``(k B, 4, 4)`` poses
and comparing them afterwards costs more than the recursion itself (a transposing copy of the
output, then a pass over it). This program runs the same structure-of-arrays recursion as
:func:`dhkin._engine.soa.generate` (base and tool included) and compares each entry of the tool pose
with the target while it is still in registers' reach: ``(p - p_goal)²`` summed, and the
Frobenius ``‖R - R_goal‖²`` for pose targets, each against its threshold.
"""

from __future__ import annotations

from collections.abc import Sequence

from .soa import Coef, SoAProgram, Table, _Gen, build, recurse, tool_columns

__all__ = ["generate_residual"]


def generate_residual(
    table: Table,
    *,
    tool_entries: Sequence[Sequence[Coef]] | None,
    pose: bool,
) -> SoAProgram:
    """Generate ``fn(qT, P, BT, TT, consts, B, GR, K, TP, TR, CS=None)``.

    Args:
        table: The D-H table (floats only: constant parameters; the base is constant).
        tool_entries: None for no tool, else the tool's 3x4 entries as floats.
        pose: Test the rotation as well as the position.

    Returns:
        The program, returning (K, m) bool: which candidates pass both tests.

        - ``B`` is the shape of the candidates: leading dimensions that flatten to K, and the
          m targets last (for closed-form IK ``(2, 2, 2, m)``: shoulder, elbow, wrist).
          Candidate k of target j is entry ``(k, j)`` of that flattening.
        - ``qT[i]`` is joint i's row, of any shape that broadcasts to ``B``. A joint that takes
          fewer distinct values than there are branches (the PUMA's first three) is computed
          once per value, and so is a compared row that depends only on such joints (the
          PUMA's wrist centre).
        - ``CS`` holds the rows' cosines and sines (required when ``qT`` is a list of rows).
        - ``consts`` holds the constant base columns, shaped ``(3, 1, ...)`` with a trailing 1
          per dimension of ``B``, and the 0-d zero and one.
        - ``GR`` holds the targets' top 3x4 blocks as (m, 12), row-major, any strides.
        - ``TP`` and ``TR`` are the thresholds of the squared position and rotation residuals.
    """
    g = _Gen()
    frames, _ = recurse(g, table, None)
    cols = tool_columns(g, frames[-1], tool_entries)

    def residual(which: Sequence[int]) -> str:
        """Sum over columns ``which`` of the squared differences (broadcastable to ``B``)."""
        acc: str | None = None
        for c in which:
            t, s = cols[c]
            for r in range(3):
                # (s v - goal)² = s² (v - goal / s)², in the row's own (broadcastable) shape
                diff = g.let(f"torch.add({t}[{r}], GR[:, {4 * r + c}], alpha={-1.0 / s!r})")
                if acc is None:
                    acc = g.let(
                        f"{diff} * {diff}" if s * s == 1.0 else f"{diff} * {diff} * {s * s!r}"
                    )
                else:
                    acc = g.let(f"torch.addcmul({acc}, {diff}, {diff}, value={s * s!r})")
        assert acc is not None
        return acc

    ok = g.let(f"{residual([3])} <= TP")
    if pose:
        ok = g.let(f"{ok} & ({residual([0, 1, 2])} <= TR)")
    return build(
        "res_soa(qT, P, BT, TT, consts, B, GR, K, TP, TR, CS=None)",
        ["X0, Y0, Z0, O0, ZERO, ONE = consts"],
        g.lines,
        f"    return {ok}.expand(B).reshape(K, -1)",
        f"fk residual n={len(table.revolute)}",
    )
