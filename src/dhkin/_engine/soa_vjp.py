"""Code generation of the FK vector-Jacobian product for one robot (constant parameters).

For an upstream gradient ``G = dL/dT`` of the tool pose ``T = [[R, p], [0, 1]]``, joint i
receives

- revolute: ``z_i · (h − o_i × g_v)``, with ``h = Σ_c T_c × G_c`` over the four top-block columns
  (``Σ_k R_k × G_k`` is the rotational part, ``p × g_v`` the moment of the translational one);
- prismatic: ``z_i · g_v``,

where ``z_i``, ``o_i`` are the joint's axis and a point on it, and ``g_v = G_3`` the gradient of
``p``. This is ``Jᵀ (g_v, w)`` without materialising the (B, 6, n) Jacobian (see
:mod:`dhkin._engine.autograd`). The program replays the D-H recursion (the emitter shared with FK),
reads the entries of G as ``(B,)`` rows of the ``(B, 16)`` gradient with any strides (the caller
passes a dense G through one transposing copy, and a G broadcast over the batch as it is), and
emits only ``(B,)`` row kernels after that:

- ``h``: three chains of eight multiply-adds;
- ``h − o × g_v``: two multiply-adds per row, once per distinct axis point (joints on one wrist
  centre share it), none for a base at the world origin;
- the dot product with the axis: three multiply-adds per joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from .soa import (
    FK_PROLOGUE,
    Coef,
    Col,
    SoAProgram,
    Table,
    _Gen,
    build,
    emit_output,
    recurse,
    tool_columns,
)
from .soa_jac import _TOK, Row, _Jac, _live

__all__ = ["generate_fk_saving", "generate_vjp"]


def _stack_return(grads: list[str]) -> str:
    """The return statement: the (B,) rows of dL/dq stacked into (B, n), into ``out`` if given."""
    rows = ", ".join(grads)
    return (
        f"    if out is None:\n"
        f"        return torch.stack(({rows},), dim=1)\n"
        f"    return torch.stack(({rows},), dim=1, out=out)"
    )


def _emit_vjp(
    g: _Gen,
    frames: list[list[Col]],
    cols: list[Col],
    table: Table,
    base_at_origin: bool,
) -> str:
    """Emit dL/dq from the frames' columns and the tool's ``cols``; return the return statement."""
    modified, revolute = table.modified, table.revolute
    jg = _Jac(g)
    G = [[g.let(f"G2[:, {4 * r + c}]") for c in range(4)] for r in range(3)]
    gv = [G[r][3] for r in range(3)]

    h: list[str] = []
    for r in range(3):
        j, m = (r + 1) % 3, (r + 2) % 3
        pairs: list[tuple[str, str, float]] = []
        for c, (t, s) in enumerate(cols):
            pairs += [(f"{t}[{j}]", G[m][c], s), (f"{t}[{m}]", G[j][c], -s)]
        row = jg.row_product(pairs)
        assert row is not None
        h.append(row[0])

    levers: dict[Col, list[str]] = {}

    def lever(origin: Col) -> list[str]:
        """Rows of ``h − origin × g_v``, once per distinct origin."""
        if origin == ("O0", 1.0) and base_at_origin:
            return h
        rows = levers.get(origin)
        if rows is None:
            t, s = origin
            rows = []
            for r in range(3):
                j, m = (r + 1) % 3, (r + 2) % 3
                u = g.let(f"torch.addcmul({h[r]}, {t}[{j}], {gv[m]}, value={-s!r})")
                rows.append(g.let(f"torch.addcmul({u}, {t}[{m}], {gv[j]}, value={s!r})"))
            levers[origin] = rows
        return rows

    grads: list[str] = []
    for i, rev in enumerate(revolute):
        k = i + 1 if modified else i
        (zt, zs), origin = frames[k][2], frames[k][3]
        u = lever(origin) if rev else gv
        dot: Row = jg.row_product([(f"{zt}[{r}]", u[r], zs) for r in range(3)])
        assert dot is not None
        grads.append(dot[0])
    return _stack_return(grads)


def _emit_vjp_columns(
    g: _Gen, frames: list[list[Col]], cols: list[Col], table: Table, base_at_origin: bool
) -> str:
    """As :func:`_emit_vjp`, in whole (3, B) columns: a few kernels of three rows each.

    Cross and dot products over the column axis take about a fifth of the kernels of the row
    form, which is what counts in batches of a few thousand; in larger batches the row form's
    fused multiply-adds are faster (``torch.linalg.cross`` is not vectorised).
    """
    modified, revolute = table.modified, table.revolute
    # G's top-block columns as (3, B) views of the (B, 16) rows: GC[c] is column c
    GC = g.let("G2.unflatten(1, (4, 4))[:, :3].permute(2, 1, 0)")
    h, hs = "", 1.0  # h = hs * (the tensor named h)
    for c, (t, s) in enumerate(cols):
        cross = f"torch.linalg.cross({t}, {GC}[{c}], dim=0)"
        if not h:
            h, hs = g.let(cross), s
        else:
            h = g.let(f"torch.add({h}, {cross}, alpha={s / hs!r})")
    levers: dict[Col, str] = {}

    def lever(origin: Col) -> str:
        """``h − origin × g_v`` (scale hs), once per distinct origin."""
        if origin == ("O0", 1.0) and base_at_origin:
            return h
        if origin not in levers:
            t, s = origin
            cross = f"torch.linalg.cross({t}, {GC}[3], dim=0)"
            levers[origin] = g.let(f"torch.add({h}, {cross}, alpha={-s / hs!r})")
        return levers[origin]

    grads: list[str] = []
    for i, rev in enumerate(revolute):
        k = i + 1 if modified else i
        (zt, zs), origin = frames[k][2], frames[k][3]
        u, us = (lever(origin), hs) if rev else (f"{GC}[3]", 1.0)
        dot = f"torch.linalg.vecdot({zt}, {u}, dim=0)"
        grads.append(g.let(dot if zs * us == 1.0 else f"{dot} * {zs * us!r}"))
    return _stack_return(grads)


def generate_vjp(
    table: Table,
    *,
    tool_entries: Sequence[Sequence[Coef]] | None,
    base_at_origin: bool,
) -> SoAProgram:
    """Generate ``fn(qT, P, BT, TT, consts, B, G2, CS=None, out=None) -> (B, n)``.

    Args:
        table: The D-H table (floats only: constant parameters).
        tool_entries: None for no tool, else the tool's 3x4 entries as floats.
        base_at_origin: The constant base has no translation (``O0`` is zero).

    Returns:
        The program: ``G2`` is the upstream gradient as (B, 16) (entry ``4 r + c`` is row r,
        column c; any strides), and the result dL/dq, (B, n), is written into ``out`` if given.
    """
    g = _Gen()
    frames, _ = recurse(g, table, None)
    cols = tool_columns(g, frames[-1], tool_entries)
    ret = _emit_vjp(g, frames, cols, table, base_at_origin)
    return build(
        "vjp_soa(qT, P, BT, TT, consts, B, G2, CS=None, out=None)",
        ["X0, Y0, Z0, O0, ZERO, ONE = consts"],
        _live(g.lines, ret),
        ret,
        f"fk vjp n={len(table.revolute)}",
    )


def generate_fk_saving(
    table: Table,
    *,
    tool_entries: Sequence[Sequence[Coef]] | None,
    base_at_origin: bool,
    part: Literal["forward", "backward"],
    columns: bool = False,
) -> SoAProgram:
    """One half of an FK whose backward reuses the forward's columns instead of replaying them.

    Both halves come from the same (deterministic) emission, so they agree on the names of the
    saved columns.

    Args:
        table, tool_entries, base_at_origin: As for :func:`generate_vjp`.
        part: ``"forward"``: ``fn(qT, P, BT, TT, consts, B, CS=None, out=None) -> (out,
            saved)``, FK as :func:`dhkin._engine.soa.generate` plus the tuple of (3, B) columns the
            backward reads; ``"backward"``: ``fn(S, consts, B, G2, out=None) -> (B, n)``, dL/dq
            from those columns ``S`` and the gradient ``G2`` as in :func:`generate_vjp`.
        columns: Emit the backward in whole (3, B) columns (fewer, wider kernels: faster for
            a few thousand configurations) instead of (B,) rows.
    """
    g = _Gen()
    frames, _ = recurse(g, table, None)
    cols = tool_columns(g, frames[-1], tool_entries)
    emit_output(g, [cols])
    mark = len(g.lines)
    ret = (_emit_vjp_columns if columns else _emit_vjp)(g, frames, cols, table, base_at_origin)
    back = _live(g.lines[mark:], ret)
    defined = {line.strip().split(" = ", 1)[0] for line in back}
    used = {t for line in back for t in _TOK.findall(line)} | set(_TOK.findall(ret))
    saved = sorted(used - defined, key=lambda t: int(t[1:]))
    bind = f"{', '.join(saved)}, = S" if saved else "del S"
    if part == "forward":
        return build(
            "fk_save(qT, P, BT, TT, consts, B, CS=None, out=None)",
            FK_PROLOGUE,
            g.lines[:mark],
            f"    return out, ({''.join(t + ', ' for t in saved)})",
            f"fk saving n={len(table.revolute)}",
        )
    return build(
        "vjp_saved(S, consts, B, G2, out=None)",
        ["X0, Y0, Z0, O0, ZERO, ONE = consts", bind],
        back,
        ret,
        f"fk vjp from saved n={len(table.revolute)}",
    )
