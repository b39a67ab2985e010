"""Code generation of FK and its vector-Jacobian product on Python floats, for one configuration.

At batch 1 the cost of FK is the number of tensor operations (each a few microseconds of
dispatch), not arithmetic. This generator emits the same D-H recursion as :mod:`dhkin._engine.soa`
(the shared :func:`~dhkin._engine.soa.recurse`), but on Python floats: a column named ``t`` is the
three variables ``t_0, t_1, t_2``. Column scales, sign flips and exact zeros of constant
parameters are resolved while generating, as for the tensor programs, so ``alpha = ±pi/2``
costs nothing. The caller turns the 16 results into one tensor.

The backward half computes, for the upstream gradient ``G = dL/dT`` (see
:mod:`dhkin._engine.soa_vjp`), ``z_i · (h − o_i × g_v)`` for a revolute joint and
``z_i · g_v`` for a prismatic one, with ``h = Σ_c T_c × G_c`` over the four top-block
columns, from the axes and axis points that the forward half returns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

from .soa import Coef, Col, SoAProgram, Table, _Gen, build, recurse, tool_columns

__all__ = ["generate_scalar"]

_BASE = ("X0", "Y0", "Z0", "O0")


def _term(factor: float, value: str) -> tuple[str, str]:
    """(sign, text) of ``factor * value`` in a sum."""
    if factor == 1.0:
        return "+", value
    if factor == -1.0:
        return "-", value
    return "+", f"{factor!r} * {value}"


def _sum(parts: Sequence[tuple[str, str]]) -> str:
    sign, text = parts[0]
    out = f"-{text}" if sign == "-" else text
    for sign, text in parts[1:]:
        out += f" {sign} {text}"
    return out


class _ScalarGen(_Gen):
    """Emits float code: column ``t`` is ``t_0, t_1, t_2``; scalars are plain names."""

    def comb(self, terms: Sequence[tuple[Coef, Col]]) -> Col:
        live = [(c, col) for c, col in terms if isinstance(c, str) or c != 0.0]
        if not live:  # pragma: no cover - callers always pass a non-zero term
            raise AssertionError("comb needs a non-zero term")
        first_float = next((i for i, (c, _) in enumerate(live) if not isinstance(c, str)), None)
        if first_float is None:
            scale = live[0][1][1]
        else:
            c0, (t0, s0) = live[first_float]
            scale = float(c0) * s0
            if len(live) == 1:  # a scaled column: no code
                return t0, scale
        self.count += 1
        name = f"t{self.count}"
        for k in range(3):
            parts = []
            for c, (t, s) in live:
                if isinstance(c, str):
                    parts.append(_term(s / scale, f"{t}_{k} * {c}"))
                else:
                    parts.append(_term(c * s / scale, f"{t}_{k}"))
            self.lines.append(f"    {name}_{k} = {_sum(parts)}")
        return name, scale

    def cos_sin(self, angle: Coef) -> tuple[Coef, Coef]:
        if isinstance(angle, str):
            return self.let(f"cos({angle})"), self.let(f"sin({angle})")
        return super().cos_sin(angle)


def _entry(col: Col, k: int) -> str:
    t, s = col
    return f"{t}_{k}" if s == 1.0 else f"{s!r} * {t}_{k}"


def _emit_jacobian(
    g: _Gen, frames: list[list[Col]], cols: list[Col], table: Table, tool_frame: bool
) -> list[str]:
    """The (6, n) Jacobian's entries, row-major.

    ``v = z × (p − o)``, ``w = z`` per revolute joint, ``v = z``, ``w = 0`` per prismatic one;
    both rotated into the tool frame by ``Rᵀ`` with ``tool_frame``.
    """
    pt, ps = cols[3]
    levers: dict[Col, list[str]] = {}

    def lever(origin: Col) -> list[str]:
        """``p − o`` from the axis point to the tool point, once per distinct point."""
        if origin not in levers:
            ot, os_ = origin
            levers[origin] = [
                g.let(f"{_entry((pt, ps), k)} - {_entry((ot, os_), k)}") for k in range(3)
            ]
        return levers[origin]

    v_cols: list[list[str]] = []
    w_cols: list[list[str]] = []
    for i, rev in enumerate(table.revolute):
        fr = frames[i + 1 if table.modified else i]
        z = [_entry(fr[2], k) for k in range(3)]
        if rev:
            d = lever(fr[3])
            v = [
                f"({z[(k + 1) % 3]}) * {d[(k + 2) % 3]} - ({z[(k + 2) % 3]}) * {d[(k + 1) % 3]}"
                for k in range(3)
            ]
            w = z
        else:
            v, w = z, ["0.0"] * 3
        v_cols.append([g.let(e) for e in v])
        w_cols.append([e if e == "0.0" else g.let(e) for e in w])
    if tool_frame:  # rows of R^T u: the tool's axes dotted with u
        R = [[_entry(cols[c], k) for k in range(3)] for c in range(3)]

        def rotate(u: list[str]) -> list[str]:
            return [
                g.let(" + ".join(f"({R[c][k]}) * {u[k]}" for k in range(3) if u[k] != "0.0"))
                if any(x != "0.0" for x in u)
                else "0.0"
                for c in range(3)
            ]

        v_cols = [rotate(u) for u in v_cols]
        w_cols = [rotate(u) for u in w_cols]
    return [c[r] for r in range(3) for c in v_cols] + [c[r] for r in range(3) for c in w_cols]


def generate_scalar(
    table: Table,
    *,
    tool_entries: Sequence[Sequence[Coef]] | None,
    part: Literal["fk", "fk all", "forward", "backward", "jacobian", "jacobian tool"],
) -> SoAProgram:
    """Generate a program for one configuration on Python floats: FK, FK's halves, or J.

    Args:
        table: The D-H table (floats only: constant parameters).
        tool_entries: None for no tool, else the tool's 3x4 entries as floats.
        part: What the program computes, for ``qT`` a sequence of n floats and ``BASE`` the
            constant base's 12 top-block entries, column by column:

            - ``"fk"``: ``fn(qT, BASE) -> list``, the 16 row-major entries of the tool pose;
            - ``"fk all"``: the same for the n + 1 frames of ``fk_all``, frame after frame;
            - ``"forward"``: ``fn(qT, BASE) -> (list, S)``, the tool pose and the floats ``S``
              that the backward reads;
            - ``"backward"``: ``fn(S, T, G) -> list``, dL/dq (n floats) from ``S``, the pose
              ``T`` (16 floats) and ``G = dL/dT`` (16 floats, row-major);
            - ``"jacobian"``, ``"jacobian tool"``: ``fn(qT, BASE) -> list``, the 6 n row-major
              entries of the (6, n) geometric Jacobian (rows v, w) of the tool point, in the
              world frame or in the tool frame.

    Returns:
        The program.
    """
    g = _ScalarGen()
    frames, _ = recurse(g, table, None)
    cols = tool_columns(g, frames[-1], tool_entries)
    pose = [_entry(cols[c], r) for r in range(3) for c in range(4)]
    pose += ["0.0", "0.0", "0.0", "1.0"]
    prologue = [", ".join(f"{c}_{k}" for c in _BASE for k in range(3)) + " = BASE"]
    label = f"n={len(table.revolute)}"
    namespace: dict[str, object] = {"cos": math.cos, "sin": math.sin}
    if part == "fk":
        ret = f"    return [{', '.join(pose)}]"
        return build("fk_scalar(qT, BASE)", prologue, g.lines, ret, f"fk scalar {label}", namespace)
    if part == "fk all":
        bottom = ["0.0", "0.0", "0.0", "1.0"]
        ents = [
            e
            for fr in frames
            for e in [_entry(fr[c], r) for r in range(3) for c in range(4)] + bottom
        ]
        ret = f"    return [{', '.join(ents)}]"
        return build(
            "fk_all_scalar(qT, BASE)", prologue, g.lines, ret, f"fk all scalar {label}", namespace
        )
    if part in ("jacobian", "jacobian tool"):
        J = _emit_jacobian(g, frames, cols, table, part == "jacobian tool")
        ret = f"    return [{', '.join(J)}]"
        return build("jac_scalar(qT, BASE)", prologue, g.lines, ret, f"{part} {label}", namespace)

    # what the backward reads: each joint's axis and axis point, as (name, scale) columns
    axes = [frames[i + 1 if table.modified else i] for i in range(len(table.revolute))]
    names = sorted({col[0] for fr in axes for col in (fr[2], fr[3])})
    saved = [f"{t}_{k}" for t in names for k in range(3)]
    if part == "forward":
        ret = f"    return [{', '.join(pose)}], ({''.join(v + ', ' for v in saved)})"
        return build(
            "fk_save(qT, BASE)", prologue, g.lines, ret, f"fk scalar saving {label}", namespace
        )

    b = _Gen()
    b.lines.append(f"    {''.join(v + ', ' for v in saved)}= S" if saved else "    del S")
    gv = ["G[3]", "G[7]", "G[11]"]
    h = []  # h_r = sum_c (T_c x G_c)_r, T_c and G_c the top-block columns c
    for r in range(3):
        j, m = (r + 1) % 3, (r + 2) % 3
        terms = [
            f"T[{4 * j + c}] * G[{4 * m + c}] - T[{4 * m + c}] * G[{4 * j + c}]" for c in range(4)
        ]
        h.append(b.let(" + ".join(terms)))
    levers: dict[Col, list[str]] = {}

    def lever(origin: Col) -> list[str]:
        """``h − origin × g_v``, once per distinct axis point."""
        rows = levers.get(origin)
        if rows is None:
            t, s = origin
            o = [f"{t}_{k}" for k in range(3)]
            rows = []
            for r in range(3):
                j, m = (r + 1) % 3, (r + 2) % 3
                cross = f"({o[j]} * {gv[m]} - {o[m]} * {gv[j]})"
                rows.append(b.let(f"{h[r]} - {cross}" if s == 1.0 else f"{h[r]} - {s!r} * {cross}"))
            levers[origin] = rows
        return rows

    grads = []
    for rev, fr in zip(table.revolute, axes, strict=True):
        (zt, zs), origin = fr[2], fr[3]
        u = lever(origin) if rev else gv
        dot = " + ".join(f"{zt}_{k} * {u[k]}" for k in range(3))
        grads.append(dot if zs == 1.0 else f"{zs!r} * ({dot})")
    ret = f"    return [{', '.join(grads)}]"
    return build("vjp_scalar(S, T, G)", [], b.lines, ret, f"fk scalar vjp {label}", namespace)
