"""Closed-form IK of planar arms: the two-link core and the planar 2R and 3R solvers.

Everything here works on D-H joint angles ``theta_i`` (the table's ``theta`` plus ``offset``
plus ``q``); :mod:`dhkin.ik.analytic` turns them into joint values, wraps them into the limits
and validates them by forward kinematics.

Layout: the solvers work on a flat batch of ``B`` targets stored last and contiguous,
structure-of-arrays style (a target component is a ``(B,)`` row); branch dimensions are
*leading*, ``(2, B)``, ``(2, 2, B)``, ..., so that every elementwise kernel runs over the
contiguous batch. Robot parameters are Python floats (constant tables, so that zeros and unit
signs cost nothing) or ``(B,)`` tensors (batched tables).

The two-link core solves ``Rz(t1) [(l1, 0) + Rz(t2) (u, w)] = (x, y)`` for ``t1, t2``: link 1
is a segment of signed length ``l1`` along its x axis, link 2 any planar vector ``(u, w)`` (the
link length plus whatever in-plane offset the next frames add). With ``L2 = |(u, w)|`` and
``beta = atan2(w, u)``, the effective elbow angle ``psi = t2 + beta`` obeys
``cos psi = (x² + y² − l1² − L2²) / (2 l1 L2)``; the sign of ``sin psi`` picks the branch.

Elbow branches of the planar arms, ``("up", "down")``: seen from +z of the arm's base frame,
the elbow (the origin of joint 2's axis) lies counter-clockwise of the line from the base to
the wrist point ("up": above the line for an arm reaching along +x) or clockwise ("down").
For a plain arm (``a1, a2 > 0``, zero ``theta`` and ``offset``, no tool) "up" is ``q2 <= 0``
and "down" is ``q2 >= 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from .._checks import is_compiling

__all__ = [
    "PLANAR_BRANCHES",
    "Branches",
    "Param",
    "TwoLink",
    "axpy",
    "elbow_signs",
    "pabs",
    "pair",
    "patan2",
    "phypot",
    "psgn",
    "scale",
    "solve_2r",
    "solve_3r",
    "two_link",
    "where_rare",
]

Tensor = torch.Tensor
Param = float | Tensor
"""A robot parameter inside the solvers: a float, or a (B,) tensor of a batched table."""

PLANAR_BRANCHES = ("up", "down")
"""Branch labels of the planar 2R and 3R, in order."""


# --------------------------------------------------------------- float-or-tensor helpers
def patan2(y: Param, x: Param) -> Param:
    """atan2 of parameters."""
    if isinstance(y, float) and isinstance(x, float):
        return math.atan2(y, x)
    return torch.atan2(torch.as_tensor(y), torch.as_tensor(x))


def phypot(x: Param, y: Param) -> Param:
    """Hypot of parameters."""
    if isinstance(x, float) and isinstance(y, float):
        return math.hypot(x, y)
    return torch.hypot(torch.as_tensor(x), torch.as_tensor(y))


def pabs(x: Param) -> Param:
    """Absolute value of a parameter."""
    return abs(x) if isinstance(x, float) else x.abs()


def psgn(x: Param) -> Param:
    """Sign of a parameter, with sgn(0) = +1."""
    if isinstance(x, float):
        return -1.0 if x < 0 else 1.0
    return torch.where(x < 0, -1.0, 1.0).to(x)


def scale(c: Param, x: Tensor) -> Tensor:
    """``c * x``, free for ``c = 1``."""
    if isinstance(c, float):
        if c == 1.0:
            return x
        if c == -1.0:
            return -x
    return x * c


def axpy(x: Tensor, c: Param, y: Tensor) -> Tensor:
    """``x + c * y``, free for ``c = 0`` (x must then have the result's shape)."""
    if isinstance(c, float):
        return x if c == 0.0 else torch.add(x, y, alpha=c)
    return x + c * y


def pair(a: Param, b: Param, like: Tensor) -> Tensor:
    """(2, 1) or (2, B) tensor of two parameters, leading branch dimension."""
    if isinstance(a, float) and isinstance(b, float):
        return torch.tensor([[a], [b]], dtype=like.dtype, device=like.device)
    ta, tb = (torch.as_tensor(v, dtype=like.dtype, device=like.device) for v in (a, b))
    ta, tb = torch.broadcast_tensors(ta, tb)
    return torch.stack((ta, tb)).reshape(2, -1)


def where_rare(mask: Tensor, a: Tensor | float, b: Tensor) -> Tensor:
    """``torch.where(mask, a, b)`` for a rarely set mask: skipped when no element is set."""
    if not is_compiling() and not bool(mask.any()):
        return b
    return torch.where(mask, a, b)


# --------------------------------------------------------------------------- solvers
@dataclass(frozen=True)
class Branches:
    """Raw closed-form branches, before joint values, limits and FK validation.

    Attributes:
        theta: Per joint, the D-H joint angle (``theta + offset + q``, rad) of every branch,
            each broadcastable to ``(*shape, B)``.
        real: Bool, broadcastable to ``(*shape, B)``: the branch exists to within the
            tolerance (the target lies in the arm's workspace up to ``tol`` m).
        infinite: Bool, broadcastable to ``(*shape, B)``, or None: the branch is a
            representative of a continuum of solutions.
        shape: Branch dimensions, for example ``(2,)`` or ``(2, 2, 2)``.
        labels: ``prod(shape)`` labels, in row-major order of ``shape``.
    """

    theta: tuple[Tensor, ...]
    real: Tensor | None
    infinite: Tensor | None
    shape: tuple[int, ...]
    labels: tuple[str, ...]


@dataclass(frozen=True)
class TwoLink:
    """Both branches of the two-link problem (new branch dimension just before the batch).

    Attributes:
        t1: Angle of joint 1, (..., 2, B) rad, in (−π, π] unless replaced by ``rep1``.
        t2: Angle of joint 2, (..., 2, B) rad.
        real: (..., B) bool: the target lies within ``tol`` of the annulus the arm reaches.
        infinite: (..., B) bool, or None where it cannot happen: the target is on joint 1's
            axis and ``|l1| = L2`` (to ``tol``), so every ``t1`` solves it; ``t1`` then holds
            ``rep1``.
    """

    t1: Tensor
    t2: Tensor
    real: Tensor
    infinite: Tensor | None


def two_link(
    x: Tensor,
    y: Tensor,
    l1: Param,
    u: Param,
    w: Param,
    elbow: Tensor,
    rep1: Param,
    tol: float,
) -> TwoLink:
    """Solve ``Rz(t1) [(l1, 0) + Rz(t2) (u, w)] = (x, y)`` for both elbow branches.

    Args:
        x, y: Target in the plane of joint 1, (..., B) m (broadcastable to each other).
        l1: Signed length of link 1 (non-zero), m.
        u, w: Link 2 as a planar vector in the frame after joint 2 (non-zero), m.
        elbow: Sign of ``sin(t2 + atan2(w, u))`` per branch, broadcastable to (..., 2, B).
        rep1: ``t1`` to return where the solutions form a continuum.
        tol: Tolerance in m.

    Returns:
        The two branches; clamped where the target is out of reach (see ``real``).
    """
    L2 = phypot(u, w)
    beta = patan2(w, u)
    l1a = pabs(l1)
    outer, inner = l1a + L2, pabs(l1a - L2)
    r2 = torch.addcmul(x * x, y, y)
    # 1 ± cos psi from differences of squares against the reach limits: no cancellation
    # of the large l1² + L2² near the stretched or folded arm
    k = 0.5 / (l1a * L2)
    cp = torch.add(r2, -inner * inner).mul_(k).clamp_(min=0.0)  # 1 + cos psi (for |l1|)
    cm = torch.add(-r2, outer * outer).mul_(k).clamp_(min=0.0)  # 1 - cos psi
    s = elbow * (cp * cm).sqrt_().unsqueeze(-2)
    c = scale(psgn(l1), (cp - cm).mul_(0.5)).unsqueeze(-2)
    t2 = torch.atan2(s, c)
    if not (isinstance(beta, float) and beta == 0.0):
        t2 = t2 - beta
    mx = torch.add(scale(L2, c), l1)  # the arm's tip in the frame of joint 1, up to Rz(t1)
    my = scale(L2, s)
    xe, ye = x.unsqueeze(-2), y.unsqueeze(-2)
    t1 = torch.atan2(mx * ye - my * xe, mx * xe + my * ye)
    lo2 = (
        (inner - tol).clamp(min=0.0) ** 2
        if isinstance(inner, Tensor)
        else max(inner - tol, 0.0) ** 2
    )
    real = (r2 <= (outer + tol) ** 2) & (r2 >= lo2)
    inf: Tensor | None = None
    h = 0.5 * tol  # so that the representative reaches the target within tol
    if not (isinstance(inner, float) and inner > h):
        inf = (r2 <= h * h) & (inner <= h)
        t1 = where_rare(inf.unsqueeze(-2), rep1, t1)
    return TwoLink(t1=t1, t2=t2, real=real, infinite=inf)


def elbow_signs(l1: Param, like: Tensor) -> Tensor:
    """Sign of ``sin psi`` of the ("up", "down") branches of a planar arm, (2, 1) or (2, B)."""
    sg = psgn(l1)
    return pair(-sg, sg, like)


def solve_2r(
    p0: Tensor,
    const: tuple[Param, Param],
    a: tuple[Param, Param],
    tool_p: tuple[Param, Param] | None,
    rep_q1: float,
    tol: float,
) -> Branches:
    """Planar 2R, position target.

    Args:
        p0: Target in the arm's base frame (frame 0), (3, B) m; only x and y are used, the
            height is checked by the FK residual.
        const: ``theta + offset`` of joints 1 and 2, rad.
        a: D-H ``a`` of links 1 and 2, m.
        tool_p: In-plane tool translation in frame 2, m, or None.
        rep_q1: Joint value of joint 1 returned where the target has infinitely many solutions.
        tol: Tolerance in m.

    Returns:
        Branches of shape ``(2,)``.
    """
    a1, a2 = a
    u, w = (a2, 0.0) if tool_p is None else (a2 + tool_p[0], tool_p[1])
    sol = two_link(p0[0], p0[1], a1, u, w, elbow_signs(a1, p0), rep_q1 + const[0], tol)
    return Branches(
        theta=(sol.t1, sol.t2),
        real=sol.real,
        infinite=sol.infinite,
        shape=(2,),
        labels=PLANAR_BRANCHES,
    )


def solve_3r(
    T03: Tensor,
    const: tuple[Param, Param, Param],
    a: tuple[Param, Param, Param],
    rep_q1: float,
    tol: float,
) -> Branches:
    """Planar 3R, pose target ``(x, y, phi)`` of frame 3.

    Args:
        T03: Target pose of frame 3 in the arm's base frame (base and tool stripped), as 16
            rows of the row-major 4x4 matrix, (16, B).
        const: ``theta + offset`` of joints 1 to 3, rad.
        a: D-H ``a`` of links 1 to 3, m.
        rep_q1: Joint value of joint 1 returned where the wrist point has infinitely many
            solutions.
        tol: Tolerance in m.

    Returns:
        Branches of shape ``(2,)``.
    """
    a1, a2, a3 = a
    cphi, sphi = T03[0], T03[4]
    phi = torch.atan2(sphi, cphi)
    k = a3 / torch.addcmul(cphi * cphi, sphi, sphi).sqrt().clamp(min=torch.finfo(T03.dtype).tiny)
    x = T03[3] - k * cphi
    y = T03[7] - k * sphi
    sol = two_link(x, y, a1, a2, 0.0, elbow_signs(a1, T03), rep_q1 + const[0], tol)
    return Branches(
        theta=(sol.t1, sol.t2, phi - sol.t1 - sol.t2),
        real=sol.real,
        infinite=sol.infinite,
        shape=(2,),
        labels=PLANAR_BRANCHES,
    )
