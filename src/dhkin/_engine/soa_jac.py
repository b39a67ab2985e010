"""Code generation of the structure-of-arrays geometric Jacobian of one robot.

Columns are carried as ``(3, B)`` tensors with generation-time scales, as in the FK generator
(:mod:`dhkin._engine.soa`), so sign flips and exact zeros of constant parameters cost nothing.

World frame (``jacob0``): the forward FK recursion gives every joint axis ``z`` and origin; the
Jacobian is written row by row, revolute ``(z × (p_tool - p_axis), z)`` and prismatic ``(z, 0)``:

- the cross product is six ``(B,)`` kernels with the scales folded into their constants;
- a lever arm that is, by construction of the table, a multiple of the axis (the last joint of a
  wrist with ``a = 0`` and no tool offset) gives an exact zero column without any work.

Tool frame (``jacobe``): a backward recursion from the tool, ``U_{i-1} = A_i U_i``, carries the
tool frame seen from frame ``i`` (its rotation's rows ``r0, r1, r2`` as ``(3, B)`` columns and its
origin ``p`` component-wise). Joint axis and lever arm are then ``e_z`` and ``p`` in that frame,
so the column is ``(R_Uᵀ (e_z × p), R_Uᵀ e_z) = (p_x r1 - p_y r0, r2)``: two kernels per joint,
without a world-frame detour. The base does not enter.

The result is straight-line Python returning ``(B, 6 n)``, rows of ``J`` in row-major order.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from .soa import Coef, Col, SoAProgram, Table, _Gen, _neg, build, recurse

__all__ = ["generate_jacobian"]

Row = tuple[str, float] | None  # value = scale * (B,) tensor expression; None is an exact zero
Sc = float | tuple[str, float]  # a constant, or scale * (B,) / 0-d tensor
_FULL = re.compile(r"\b(?:qT|CQ|SQ|BT)\[")
_TOK = re.compile(r"\bt\d+\b")


@dataclass
class _Jac:
    """Emission helpers on top of the FK generator."""

    g: _Gen

    def row_product(self, pairs: Sequence[tuple[str, str, float]]) -> Row:
        """Emit ``sum(c * a * b)`` over ``(a, b, c)`` row pairs, as a row of scale 1."""
        live = [p for p in pairs if p[2] != 0.0]
        if not live:
            return None
        # start from a term whose coefficient is 1 so that the first kernel is a plain product
        first = next((i for i, p in enumerate(live) if p[2] == 1.0), None)
        if first is None:
            a, b, c = live[0]
            out = self.g.let(f"torch.addcmul(ZERO, {a}, {b}, value={c!r})")
            rest = live[1:]
        else:
            a, b, _ = live[first]
            out = self.g.let(f"{a} * {b}")
            rest = live[:first] + live[first + 1 :]
        for a, b, c in rest:
            out = self.g.let(f"torch.addcmul({out}, {a}, {b}, value={c!r})")
        return out, 1.0

    def cross(self, u: Col, w: Col) -> list[Row]:
        """Rows of ``u × w``."""
        (U, su), (W, sw) = u, w
        k = su * sw
        rows: list[Row] = []
        for i in range(3):
            j, m = (i + 1) % 3, (i + 2) % 3
            rows.append(
                self.row_product([(f"{U}[{j}]", f"{W}[{m}]", k), (f"{U}[{m}]", f"{W}[{j}]", -k)])
            )
        return rows

    def row_sum(self, terms: Sequence[tuple[str, float]]) -> Row:
        """``sum(c * row)`` over ``(row, c)``, as a row with a scale (no kernel for one term)."""
        live = [t for t in terms if t[1] != 0.0]
        if not live:
            return None
        (r0, c0), rest = live[0], live[1:]
        out = r0
        for r, c in rest:
            out = self.g.let(f"torch.add({out}, {r}, alpha={c / c0!r})")
        return out, c0

    def const_cross(self, u: Sequence[float], w: Col) -> list[Row]:
        """Rows of ``u × w`` for a constant vector ``u``."""
        W, sw = w
        rows: list[Row] = []
        for i in range(3):
            j, m = (i + 1) % 3, (i + 2) % 3
            rows.append(self.row_sum([(f"{W}[{m}]", u[j] * sw), (f"{W}[{j}]", -u[m] * sw)]))
        return rows

    def lin(self, pairs: Sequence[tuple[Coef, Sc]]) -> Sc:
        """``sum(c * x)`` of scalar rows, with constant products folded."""
        const = 0.0
        terms: list[tuple[Coef, Col]] = []
        for c, x in pairs:
            if isinstance(x, float):
                if isinstance(c, str):
                    if x != 0.0:
                        terms.append((x, (c, 1.0)))
                else:
                    const += c * x
            elif isinstance(c, str) or c != 0.0:
                terms.append((c, x))
        if not terms:
            return const
        out, scale = self.g.comb(terms)
        if const != 0.0:
            out = self.g.let(f"{out} + {const / scale!r}")
        return out, scale

    def moment(self, px: Sc, py: Sc, r0: Col, r1: Col) -> Col | None:
        """``px r1 - py r0``: the scalar rows scale the (3, B) columns."""
        terms: list[tuple[Coef, Col]] = []
        for p, (t, s) in ((px, r1), (py, _neg(r0))):
            if isinstance(p, float):
                if p != 0.0:
                    terms.append((p, (t, s)))
            else:
                terms.append((p[0], (t, s * p[1])))
        return self.comb_unit(terms) if terms else None

    def comb_unit(self, terms: Sequence[tuple[Coef, Col]]) -> Col:
        """``sum(coef * column)`` as a tensor of scale exactly 1 (no rescaling kernel later)."""
        live = [(c, col) for c, col in terms if isinstance(c, str) or c != 0.0]
        first = next(
            (k for k, (c, (_, sc)) in enumerate(live) if not isinstance(c, str) and c * sc == 1.0),
            None,
        )
        if first is None:
            first = next((k for k, (c, (_, sc)) in enumerate(live) if sc == 1.0), 0)
            c, (t, sc) = live[first]
            if isinstance(c, str):
                op = f"{t} * {c}" if sc == 1.0 else f"torch.addcmul(ZERO, {t}, {c}, value={sc!r})"
            else:
                op = f"{t} * {c * sc!r}"
            out = self.g.let(op)
        else:
            out = live[first][1][0]
        for k, (c, (t, sc)) in enumerate(live):
            if k == first:
                continue
            if isinstance(c, str):
                out = self.g.let(f"torch.addcmul({out}, {t}, {c}, value={sc!r})")
            else:
                out = self.g.let(f"torch.add({out}, {t}, alpha={c * sc!r})")
        return out, 1.0


def _neg_sc(x: Sc) -> Sc:
    return -x if isinstance(x, float) else (x[0], -x[1])


def _const_row(c: float) -> Row:
    return None if c == 0.0 else ("ONE", c)


def _col_rows(col: Col) -> list[Row]:
    t, s = col
    return [(f"{t}[{i}]", s) for i in range(3)]


def _live(lines: list[str], ret: str) -> list[str]:
    """Drop the assignments whose value is never used."""
    used = set(_TOK.findall(ret))
    keep: list[str] = []
    for line in reversed(lines):
        name, expr = line.strip().split(" = ", 1)
        if name in used:
            keep.append(line)
            used.update(_TOK.findall(expr))
    return keep[::-1]


def _world_columns(
    jg: _Jac,
    table: Table,
    *,
    base_entries: Sequence[Sequence[Coef]] | None,
    tool_entries: Sequence[Sequence[Coef]] | None,
    base_z: Sequence[float] | None,
    base_at_origin: bool,
) -> tuple[list[list[Row]], list[Col]]:
    """Per joint, the six rows of the world-frame column, and the tool pose's columns.

    One forward recursion gives both; the pose columns ``x, y, z, p`` cost nothing when
    unused (dead code is dropped).
    """
    modified, revolute = table.modified, table.revolute
    g = jg.g
    n = len(revolute)
    frames, moves = recurse(g, table, base_entries)
    cols = frames[-1]

    x, y, z, p = cols
    rot = [x, y, z]
    tool_moves: list[tuple[Coef, Col]] = []
    if tool_entries is not None:
        te = tool_entries
        tool_moves = [(te[r][3], ax) for r, ax in enumerate(rot)]
        tool_moves = [(cf, ax) for cf, ax in tool_moves if isinstance(cf, str) or cf != 0.0]
        p = g.comb([(1.0, p), *tool_moves])
    p_tool = p

    columns: list[list[Row]] = []  # per joint, the six rows (v, w)
    levers: dict[Col, Col] = {}  # p_tool - origin, per origin
    for i in range(n):
        k = i + 1 if modified else i
        axis, origin = frames[k][2], frames[k][3]
        const_axis = k == 0 and base_z is not None
        z_rows = [_const_row(c) for c in base_z] if const_axis and base_z else _col_rows(axis)
        v: list[Row]
        w: list[Row]
        if not revolute[i]:
            v, w = z_rows, [None, None, None]
        else:
            w = z_rows
            lever = [m for ms in moves[k:] for m in ms] + tool_moves
            if all(ax[0] == axis[0] for _, ax in lever):  # parallel to the axis: no moment
                v = [None, None, None]
            else:
                arm = levers.get(origin)
                if arm is None and origin == ("O0", 1.0) and base_at_origin:
                    arm = p_tool  # a constant base at the world origin: the lever is p_tool
                if arm is None:
                    arm = g.comb([(1.0, p_tool), (-1.0, origin)])
                levers[origin] = arm
                v = jg.const_cross(base_z, arm) if const_axis and base_z else jg.cross(axis, arm)
        columns.append(v + w)
    pose = [x, y, z, p_tool]
    if tool_entries is not None:
        tr = tool_entries
        pose[:3] = [g.comb([(tr[0][j], x), (tr[1][j], y), (tr[2][j], z)]) for j in range(3)]
    return columns, pose


def _tool_columns(
    jg: _Jac,
    table: Table,
    *,
    tool_entries: Sequence[Sequence[Coef]] | None,
) -> list[list[Row]]:
    """Per joint, the six rows of the tool-frame column (backward recursion from the tool)."""
    modified, revolute, theta, d, a, alpha, offset = table
    g = jg.g
    n = len(revolute)
    # U_n = tool: rotation rows, origin components
    if tool_entries is not None and any(isinstance(e, str) for row in tool_entries for e in row):
        te = tool_entries
        rows: list[Col] = []
        for r in range(3):
            parts = [
                e if isinstance(e, str) else f"torch.full_like(ZERO, {e!r})" for e in te[r][:3]
            ]
            rows.append((g.let(f"torch.stack(({', '.join(parts)},)).reshape(3, -1)"), 1.0))
        p: list[Sc] = [(e, 1.0) if isinstance(e, str) else float(e) for e in (r[3] for r in te)]
    else:
        rows = [("R0", 1.0), ("R1", 1.0), ("R2", 1.0)]
        p = [0.0, 0.0, 0.0] if tool_entries is None else [float(r[3]) for r in tool_entries]
    r0, r1, r2 = rows
    px, py, pz = p
    columns: list[list[Row]] = [[] for _ in range(n)]

    def column(i: int) -> None:
        zero: list[Row] = [None, None, None]
        if revolute[i]:
            v = jg.moment(px, py, r0, r1)
            columns[i] = (zero if v is None else _col_rows(v)) + _col_rows(r2)
        else:
            columns[i] = _col_rows(r2) + zero

    def add(x: Sc, c: Coef) -> Sc:
        return jg.lin([(1.0, x), (c, 1.0)])

    def rot_z(c: Coef, s: Coef) -> None:  # U <- Rz U: rows 0, 1 and p_x, p_y
        nonlocal r0, r1, px, py
        if isinstance(s, str):  # -s on a tensor: negate the other factor instead
            r0, r1 = g.comb([(c, r0), (s, _neg(r1))]), g.comb([(s, r0), (c, r1)])
            px, py = jg.lin([(c, px), (s, _neg_sc(py))]), jg.lin([(s, px), (c, py)])
        else:
            r0, r1 = g.comb([(c, r0), (-s, r1)]), g.comb([(s, r0), (c, r1)])
            px, py = jg.lin([(c, px), (-s, py)]), jg.lin([(s, px), (c, py)])

    def rot_x(c: Coef, s: Coef) -> None:  # U <- Rx U: rows 1, 2 and p_y, p_z
        nonlocal r1, r2, py, pz
        if isinstance(s, str):
            r1, r2 = g.comb([(c, r1), (s, _neg(r2))]), g.comb([(s, r1), (c, r2)])
            py, pz = jg.lin([(c, py), (s, _neg_sc(pz))]), jg.lin([(s, py), (c, pz)])
        else:
            r1, r2 = g.comb([(c, r1), (-s, r2)]), g.comb([(s, r1), (c, r2)])
            py, pz = jg.lin([(c, py), (-s, pz)]), jg.lin([(s, py), (c, pz)])

    for i in reversed(range(n)):
        qi: Coef = f"qT[{i}]"
        joint = g.add(qi, offset[i])
        if revolute[i]:
            c, s = g.cos_sin(g.add(joint, theta[i]))
            di: Coef = d[i]
        else:
            c, s = g.cos_sin(theta[i])
            di = g.add(joint, d[i])
        ca, sa = g.cos_sin(alpha[i])
        if modified:  # A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d); joint i's axis is z_i
            column(i)
            pz = add(pz, di)
            rot_z(c, s)
            px = add(px, a[i])
            rot_x(ca, sa)
        else:  # A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha); joint i's axis is z_{i-1}
            rot_x(ca, sa)
            px = add(px, a[i])
            pz = add(pz, di)
            rot_z(c, s)
            column(i)
    return columns


def generate_jacobian(
    table: Table,
    *,
    base_entries: Sequence[Sequence[Coef]] | None,
    tool_entries: Sequence[Sequence[Coef]] | None,
    tool_frame: bool,
    batch_last: bool = False,
    base_z: Sequence[float] | None = None,
    base_at_origin: bool = False,
    with_pose: bool = False,
) -> SoAProgram:
    """Generate the Jacobian function of one chain.

    Args:
        table: The D-H table.
        base_entries: None when the base is constant (its columns come in ``consts``), else the
            3x4 entries as floats or tensor names.
        tool_entries: None for no tool, else the 3x4 entries as floats or tensor names.
        tool_frame: Express the Jacobian in the tool frame (backward recursion) instead of the
            world frame.
        batch_last: Return (6 n, B), the batch as the contiguous axis, instead of (B, 6 n).
        base_z: The z column of a constant base (``base_entries`` None), as floats: joint 1's
            axis in the standard convention, whose exact zeros then cost nothing.
        base_at_origin: The constant base has no translation (``O0`` is zero), so lever arms
            from the base origin need no subtraction.
        with_pose: World frame only: append the tool pose's 12 entries after the Jacobian's
            rows, position first, then the rotation in row-major order (the recursion is
            shared, so this costs a few copies instead of a second FK).

    Returns:
        The program: ``fn(qT, P, BT, TT, consts, B, out=None, CS=None) -> (B, 6 n)`` (``(6 n,
        B)`` with ``batch_last``; 12 more columns or rows with ``with_pose``) with the
        arguments of :class:`dhkin._engine.soa.SoAProgram`, whose ``consts`` also carries the tool's
        rotation rows ``R0, R1, R2`` as (3, 1) columns; ``out`` is an optional (B, 6 n) output
        buffer and ``CS`` optional precomputed ``(cos qT, sin qT)``.
    """
    jg = _Jac(_Gen())
    g = jg.g
    n = len(table.revolute)
    pose: list[Col] = []
    if tool_frame:
        columns = _tool_columns(jg, table, tool_entries=tool_entries)
    else:
        columns, pose = _world_columns(
            jg,
            table,
            base_entries=base_entries,
            tool_entries=tool_entries,
            base_z=base_z,
            base_at_origin=base_at_origin,
        )

    # (B,)-sized names: anything computed from the joints or a batched base
    full: set[str] = {"ZERO", "ONE"}
    for line in g.lines:
        name, expr = line.strip().split(" = ", 1)
        if _FULL.search(expr) or any(t in full for t in _TOK.findall(expr)):
            full.add(name)
    rows: list[Row] = [columns[i][r] for r in range(6) for i in range(n)]
    if with_pose:  # p, then R row-major: entry (r, c) is row r of column c
        if tool_frame:
            raise ValueError("with_pose: only for the world-frame Jacobian")
        rows += [(f"{pose[3][0]}[{r}]", pose[3][1]) for r in range(3)]
        rows += [(f"{pose[c][0]}[{r}]", pose[c][1]) for r in range(3) for c in range(3)]
    entries: list[str] = []
    for row in rows:
        if row is None:
            entries.append("ZERO")
            continue
        expr, scale = row
        sized = expr.split("[", 1)[0] in full or bool(_FULL.search(expr))
        if scale != 1.0:
            expr = g.let(f"{expr} * {scale!r}")
        if not sized:
            expr = g.let(f"{expr}.expand(B)")
        entries.append(expr)
    dim = 0 if batch_last else -1  # (6 n, B) or (B, 6 n)
    ret = f"    return torch.stack(({', '.join(entries)},), dim={dim}, out=out)"
    return build(
        "jac_soa(qT, P, BT, TT, consts, B, out=None, CS=None)",
        [
            "X0, Y0, Z0, O0, ZERO, ONE, R0, R1, R2 = consts",
            "ZERO = ZERO.expand(B)",
            "ONE = ONE.expand(B)",
        ],
        _live(g.lines, ret),
        ret,
        f"jacobian n={n}",
    )
