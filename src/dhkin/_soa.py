"""Code generation of the structure-of-arrays FK recursion for one robot.

The recursion carries the rotation's columns ``x, y, z`` and the origin ``p`` of the current
frame as ``(3, B)`` tensors: the batch is the contiguous axis, so each step is one vectorised
elementwise kernel. Every column also carries a Python float scale that is resolved while the
code is generated, so that sign flips and exact zeros of constant parameters (``alpha = ±pi/2``,
``a = 0``) cost no tensor operation at run time. The result is straight-line Python with only the
tensor operations this robot needs; tensor parameters (with grad or batch dimensions) enter as
arguments, so gradients reach them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import cast

import torch

__all__ = ["SoAProgram", "build", "generate", "recurse"]

_SNAP = 1e-15  # |cos|, |sin| of a constant angle below this are exact zeros (cos(pi/2) = 6e-17)

Coef = float | str  # a float literal, or the name of a (B,) / 0-d tensor in the generated code
Col = tuple[str, float]  # value = scale * tensor named by the string


@dataclass
class _Gen:
    lines: list[str] = field(default_factory=list)
    count: int = 0

    def let(self, expr: str) -> str:
        self.count += 1
        name = f"t{self.count}"
        self.lines.append(f"    {name} = {expr}")
        return name

    def comb(self, terms: Sequence[tuple[Coef, Col]]) -> Col:
        """Emit sum(coef * scale * tensor) and return it as a column; float zeros are skipped."""
        live = [(c, col) for c, col in terms if isinstance(c, str) or c != 0.0]
        if not live:  # pragma: no cover - callers always pass a non-zero term
            raise AssertionError("comb needs a non-zero term")
        base_i = next((i for i, (c, _) in enumerate(live) if not isinstance(c, str)), 0)
        c0, (t0, s0) = live[base_i]
        if isinstance(c0, str):
            out, scale = self.let(f"{t0} * {c0}"), s0
        else:
            out, scale = t0, c0 * s0
        for i, (c, (t, s)) in enumerate(live):
            if i == base_i:
                continue
            if isinstance(c, str):
                out = self.let(f"torch.addcmul({out}, {t}, {c}, value={s / scale!r})")
            else:
                out = self.let(f"torch.add({out}, {t}, alpha={c * s / scale!r})")
        return out, scale

    def cos_sin(self, angle: Coef) -> tuple[Coef, Coef]:
        if isinstance(angle, str):
            m = re.fullmatch(r"qT\[(\d+)\]", angle)
            if m:  # a bare joint angle: a row of the one cos/sin of all joints
                return f"CQ[{m.group(1)}]", f"SQ[{m.group(1)}]"
            return self.let(f"{angle}.cos()"), self.let(f"{angle}.sin()")
        c, s = math.cos(angle), math.sin(angle)
        return (0.0 if abs(c) < _SNAP else c), (0.0 if abs(s) < _SNAP else s)

    def add(self, a: Coef, b: Coef) -> Coef:
        if isinstance(a, str) and isinstance(b, str):
            return self.let(f"{a} + {b}")
        if isinstance(a, str):
            return a if b == 0.0 else self.let(f"{a} + {b!r}")
        if isinstance(b, str):
            return b if a == 0.0 else self.let(f"{b} + {a!r}")
        return a + b


def _free_dead(lines: list[str], ret: str) -> list[str]:
    """Insert ``del`` after each temporary's last use, so buffers are reused while cache-hot."""
    tok = re.compile(r"\bt\d+\b")
    in_ret = set(tok.findall(ret))
    last: dict[str, int] = {}
    for i, line in enumerate(lines):
        for name in tok.findall(line):
            last[name] = i
    out: list[str] = []
    for i, line in enumerate(lines):
        out.append(line)
        dead = sorted(n for n, k in last.items() if k == i and n not in in_ret)
        if dead:
            out.append(f"    del {', '.join(dead)}")
    return out


def _neg(col: Col) -> Col:
    return col[0], -col[1]


Move = tuple[Coef, Col]  # a translation: coefficient times an axis column


def recurse(
    g: _Gen,
    modified: bool,
    revolute: Sequence[bool],
    theta: Sequence[Coef],
    d: Sequence[Coef],
    a: Sequence[Coef],
    alpha: Sequence[Coef],
    offset: Sequence[Coef],
    base_entries: Sequence[Sequence[Coef]] | None,
) -> tuple[list[list[Col]], list[list[Move]]]:
    """Emit the D-H recursion from the base: every frame's columns and every link's translations.

    Args:
        g: The generator to emit into.
        modified, revolute, theta, d, a, alpha, offset: The table, as for :func:`generate`.
        base_entries: None for a constant base (columns ``X0, Y0, Z0, O0``), else its 3x4
            entries as floats or tensor names.

    Returns:
        ``frames``: n + 1 lists of columns ``[x, y, z, p]`` (index 0 the base, index i after
        link i), and per link the translations ``(coef, axis)`` it applied to ``p``.
    """
    if base_entries is None:
        cols: list[Col] = [("X0", 1.0), ("Y0", 1.0), ("Z0", 1.0), ("O0", 1.0)]
    else:
        cols = []
        for j in range(4):
            ent = [base_entries[i][j] for i in range(3)]
            parts = [
                e if isinstance(e, str) else f"torch.full_like(ZERO.expand(B), {e!r})" for e in ent
            ]
            cols.append((g.let(f"torch.stack(({', '.join(parts)},)).reshape(3, -1)"), 1.0))
    frames: list[list[Col]] = [list(cols)]
    moves: list[list[Move]] = []

    for i in range(len(revolute)):
        x, y, z, p = cols
        qi: Coef = f"qT[{i}]"
        joint = g.add(qi, offset[i])
        if revolute[i]:
            c, s = g.cos_sin(g.add(joint, theta[i]))
            di: Coef = d[i]
        else:
            c, s = g.cos_sin(theta[i])
            di = g.add(joint, d[i])
        ai: Coef = a[i]
        ca, sa = g.cos_sin(alpha[i])
        link_moves: list[Move] = []

        def translate(p: Col, coef: Coef, axis: Col, link_moves: list[Move]) -> Col:
            if not isinstance(coef, str) and coef == 0.0:
                return p
            link_moves.append((coef, axis))
            return g.comb([(1.0, p), (coef, axis)])

        if modified:
            y, z = g.comb([(ca, y), (sa, z)]), g.comb([(ca, z), (sa, _neg(y))])
            p = translate(p, ai, x, link_moves)
            x, y = g.comb([(c, x), (s, y)]), g.comb([(c, y), (s, _neg(x))])
            p = translate(p, di, z, link_moves)
        else:
            p = translate(p, di, z, link_moves)
            x, y = g.comb([(c, x), (s, y)]), g.comb([(c, y), (s, _neg(x))])
            p = translate(p, ai, x, link_moves)
            y, z = g.comb([(ca, y), (sa, z)]), g.comb([(ca, z), (sa, _neg(y))])
        cols = [x, y, z, p]
        frames.append(list(cols))
        moves.append(link_moves)
    return frames, moves


@dataclass(frozen=True)
class SoAProgram:
    """A generated FK function and its source.

    Attributes:
        fn: ``fn(qT, P, BT, TT, consts, B, CS=None, out=None) -> (B, F, 4, 4)``, F = 1 or n + 1,
            written into ``out`` if given:
            ``CS`` optionally holds ``(qT.cos(), qT.sin())`` computed by the caller; ``qT`` is
            (n, B) contiguous, ``P`` the flattened tensor parameters, ``BT`` and ``TT`` tensor
            base and tool transforms indexed ``[i][j]`` (or None), ``consts`` the (3, 1) columns
            of a constant base and the 0-d zero and one, all in q's dtype.
        source: The generated Python source.
    """

    fn: Callable[..., torch.Tensor]
    source: str


def generate(
    *,
    modified: bool,
    revolute: Sequence[bool],
    theta: Sequence[Coef],
    d: Sequence[Coef],
    a: Sequence[Coef],
    alpha: Sequence[Coef],
    offset: Sequence[Coef],
    base_entries: Sequence[Sequence[Coef]] | None,
    tool_entries: Sequence[Sequence[Coef]] | None,
    all_frames: bool,
) -> SoAProgram:
    """Generate the FK function of one chain.

    Args:
        modified: Modified (Craig) D-H if True, standard otherwise.
        revolute: Per link, whether the joint is revolute.
        theta, d, a, alpha, offset: Per link, a float or the name of a tensor (``"P[k]"``).
        base_entries: None when the base is constant (its columns come in ``consts``), else the
            3x4 entries as floats or tensor names.
        tool_entries: None for no tool, else the 3x4 entries as floats or tensor names.
        all_frames: Return every frame (no tool) instead of the tool frame.

    Returns:
        The program.
    """
    g = _Gen()
    n = len(revolute)
    frames, _ = recurse(g, modified, revolute, theta, d, a, alpha, offset, base_entries)
    cols = frames[-1]

    if all_frames:
        out_frames = frames
    else:
        if tool_entries is not None:
            x, y, z, p = cols
            te = tool_entries
            new = [g.comb([(te[0][j], x), (te[1][j], y), (te[2][j], z)]) for j in range(3)]
            new.append(g.comb([(1.0, p), (te[0][3], x), (te[1][3], y), (te[2][3], z)]))
            cols = new
        out_frames = [cols]

    cols_out: list[str] = []
    for fr in out_frames:
        for t, s in fr:
            v = t if s == 1.0 else g.let(f"{t} * {s!r}")
            cols_out.append(f"{v}.expand(3, B)")
    F = len(out_frames)
    # (4F, 3, B) columns -> (B, F, 3, 4) view, copied once into the output's top rows
    top = g.let(f"torch.stack(({', '.join(cols_out)},)).view({F}, 4, 3, B).permute(3, 0, 2, 1)")
    g.lines.append(
        f"    if out is None:\n"
        f"        out = torch.empty((B, {F}, 4, 4), dtype=ZERO.dtype, device=ZERO.device)"
    )
    g.lines.append("    out[:, :, 3, :] = BOTTOM")
    g.lines.append(f"    out[:, :, :3, :].copy_({top})")
    return build(
        "fk_soa(qT, P, BT, TT, consts, B, CS=None, out=None)",
        ["X0, Y0, Z0, O0, ZERO, ONE = consts", "BOTTOM = torch.stack((ZERO, ZERO, ZERO, ONE))"],
        g.lines,
        "    return out",
        f"fk n={n}",
    )


def build(
    signature: str,
    prologue: Sequence[str],
    lines: list[str],
    ret: str,
    label: str,
    namespace: dict[str, object] | None = None,
) -> SoAProgram:
    """Assemble, compile and wrap a generated function (shared by every generator).

    Args:
        signature: ``name(args)`` of the function.
        prologue: Statements before the body (unpacking the constants, ...).
        lines: The body's statements (indented by four spaces); dead temporaries are freed.
        ret: The return statement.
        label: Name of the code object (shown in tracebacks).
        namespace: Extra globals of the generated code (``torch`` is always there).

    Returns:
        The program. ``CQ``/``SQ`` (cos/sin of the joints) are defined when the body uses them,
        from the optional ``CS`` argument or computed once.
    """
    body = "\n".join(_free_dead(lines, ret))
    head = "".join(f"    {line}\n" for line in prologue)
    if "CQ[" in body or "CQ[" in ret:
        head += "    CQ, SQ = (qT.cos(), qT.sin()) if CS is None else CS\n"
    src = f"def {signature}:\n{head}{body}\n{ret}\n"
    scope: dict[str, object] = {"torch": torch, **(namespace or {})}
    exec(compile(src, f"<dhkin {label}>", "exec"), scope)
    name = signature.split("(", 1)[0]
    return SoAProgram(fn=cast("Callable[..., torch.Tensor]", scope[name]), source=src)
