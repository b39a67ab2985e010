"""Distance kernels on 3-vectors stored with the coordinate axis *first*: ``(3, ...)``.

A trailing axis of size 3 makes PyTorch's CPU kernels slow (reductions over three elements,
strided broadcasts). With the coordinates leading, a dot product is one multiply and one sum
over contiguous slabs, and one tensor operation covers all three coordinates. The public
functions of :mod:`dhkin.planning.geometry` move the last axis of their (..., 3) inputs to the
front; the collision model feeds FK origins straight in. Rotations are ``(3, 3, ...)`` with
``R[i, j]`` the entry of row i, column j. The maths is documented in
:mod:`dhkin.planning.geometry`.

Minimisers (segment parameters) are found without gradients and the distance is re-evaluated at
the fixed minimiser (Danskin's theorem), so gradients are finite everywhere.
"""

from __future__ import annotations

import itertools

import torch

__all__ = ["box_sdf", "seg_box", "seg_halfspace", "seg_seg", "seg_sphere", "to_frame"]

Tensor = torch.Tensor


def dot(a: Tensor, b: Tensor) -> Tensor:
    """``a . b`` over the leading coordinate axis."""
    return (a * b).sum(dim=0)


def safe_sqrt(sq: Tensor) -> Tensor:
    """``sqrt(sq)`` with value and gradient 0 where ``sq`` is (numerically) zero."""
    ok = sq > torch.finfo(sq.dtype).tiny
    return torch.where(ok, torch.sqrt(torch.where(ok, sq, torch.ones_like(sq))), 0.0 * sq)


def safe_div(num: Tensor, den: Tensor, tiny: float = 0.0) -> Tensor:
    """``num / den`` where ``den > tiny``, else 0 (no NaN, no gradient trouble)."""
    ok = den > tiny
    return torch.where(ok, num / torch.where(ok, den, torch.ones_like(den)), 0.0 * num)


def to_frame(p: Tensor, c: Tensor, R: Tensor | None) -> Tensor:
    """Coordinates ``R^T (p - c)`` of world points in a frame at ``c`` with axes ``R``."""
    r = p - c
    if R is None:
        return r
    return (r.unsqueeze(1) * R).sum(dim=0)


def seg_sphere(p0: Tensor, p1: Tensor, c: Tensor, r: Tensor) -> Tensor:
    """``min |x - c| - r`` over the segment (exact)."""
    d = p1 - p0
    with torch.no_grad():
        dd = d.detach()
        t = safe_div(dot(c.detach() - p0.detach(), dd), dot(dd, dd), torch.finfo(dd.dtype).tiny)
        t = t.clamp(0.0, 1.0)
    e = p0 + t * d - c
    return safe_sqrt(dot(e, e)) - r


def seg_halfspace(p0: Tensor, p1: Tensor, n: Tensor, off: Tensor) -> Tensor:
    """``min(n . p0, n . p1) - off`` (exact)."""
    return torch.minimum(dot(p0, n), dot(p1, n)) - off


def box_sdf(y: Tensor, h: Tensor) -> Tensor:
    """Signed distance field of the box ``|y_k| <= h_k`` at points ``y`` in the box frame."""
    q = y.abs() - h
    qp = q.clamp(min=0.0)
    return safe_sqrt(dot(qp, qp)) + q.amax(dim=0).clamp(max=0.0)


def _clean(t: Tensor) -> Tensor:
    return torch.nan_to_num(t, nan=0.0, posinf=0.0, neginf=0.0).clamp(0.0, 1.0)


def _kink_weights() -> tuple[Tensor, Tensor]:
    """(15, 3) W, V: inside kinks ``t = -(W a + V h) / (W u)`` (planes y_k = 0, face switches)."""
    W = [[1.0 if i == k else 0.0 for i in range(3)] for k in range(3)]
    V = [[0.0] * 3 for _ in range(3)]
    for j, k in ((0, 1), (0, 2), (1, 2)):  # s_j y_j - h_j = s_k y_k - h_k
        for sj, sk in itertools.product((-1.0, 1.0), repeat=2):
            w, v = [0.0] * 3, [0.0] * 3
            w[j], w[k] = sj, -sk
            v[j], v[k] = -1.0, 1.0
            W.append(w)
            V.append(v)
    return torch.tensor(W, dtype=torch.float64), torch.tensor(V, dtype=torch.float64)


_KW, _KV = _kink_weights()
_CONST: dict[tuple[torch.dtype, torch.device], tuple[Tensor, Tensor]] = {}


def _kinks(like: Tensor) -> tuple[Tensor, Tensor]:
    key = (like.dtype, like.device)
    hit = _CONST.get(key)
    if hit is None:
        hit = (_KW.to(like), _KV.to(like))
        _CONST[key] = hit
    return hit


def _box_candidates(a: Tensor, u: Tensor, h: Tensor, inside: bool) -> Tensor:
    """Candidate parameters t in [0, 1], (..., k), of the segment ``a + t u`` in the box frame.

    The face planes ``y_k = +-h_k`` cut [0, 1] into 7 pieces on which every coordinate keeps its
    side of the box, so the squared outside distance is one quadratic; its minimiser clamped to
    the piece is the piece's candidate (an inside piece gives its midpoint). With ``inside``, the
    15 kinks of the inside field (planes ``y_k = 0``, switches of the deepest face) are added.
    """
    cuts = torch.cat(((h - a) / u, (-h - a) / u), dim=0)  # (6, ...)
    ends = torch.zeros((2, *cuts.shape[1:]), dtype=cuts.dtype, device=cuts.device)
    ends[1] = 1.0
    T = _clean(torch.cat((ends, cuts), dim=0).movedim(0, -1)).sort(dim=-1).values  # (..., 8)
    lo, hi = T[..., :-1], T[..., 1:]
    mid = 0.5 * (lo + hi)
    a1, u1, h1 = a.unsqueeze(-1), u.unsqueeze(-1), h.unsqueeze(-1)
    y = a1 + mid * u1  # (3, ..., 7)
    side = torch.where(y.abs() > h1, torch.sign(y), torch.zeros_like(y))  # active coordinates
    su = side * u1
    num = (su * (side * a1 - h1)).sum(dim=0)
    den = (su * su).sum(dim=0)
    ok = den > 0
    t = torch.where(ok, -num / torch.where(ok, den, torch.ones_like(den)), mid)
    t = torch.minimum(torch.maximum(t, lo), hi)
    if not inside:
        return t
    W, V = _kinks(a)
    tk = -(torch.tensordot(W, a, dims=1) + torch.tensordot(V, h, dims=1))
    tk = _clean(tk / torch.tensordot(W, u, dims=1)).movedim(0, -1)  # (..., 15)
    return torch.cat((t, tk), dim=-1)


def seg_box(
    p0: Tensor, p1: Tensor, c: Tensor, R: Tensor | None, h: Tensor, inside: bool = True
) -> Tensor:
    """``min sdf_box(x)`` over the segment (exact; with ``inside=False`` exact only if > 0)."""
    a = to_frame(p0, c, R)
    u = to_frame(p1, c, R) - a
    grad = torch.is_grad_enabled() and (a.requires_grad or u.requires_grad or h.requires_grad)
    with torch.no_grad():
        a_, u_, h_ = torch.broadcast_tensors(a.detach(), u.detach(), h.detach())
        t = _box_candidates(a_, u_, h_, inside)
        f = box_sdf(a_.unsqueeze(-1) + t * u_.unsqueeze(-1), h_.unsqueeze(-1))
        best, idx = f.min(dim=-1)
        if not grad:
            return best
        t_star = t.gather(-1, idx.unsqueeze(-1)).squeeze(-1)
    return box_sdf(a + t_star * u, h)


def seg_seg(p0: Tensor, p1: Tensor, q0: Tensor, q1: Tensor) -> Tensor:
    """Distance between segments ``p0 -> p1`` and ``q0 -> q1`` (exact; Ericson 5.1.9)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    with torch.no_grad():
        D1, D2, Rr = d1.detach(), d2.detach(), r.detach()
        a, e, f = dot(D1, D1), dot(D2, D2), dot(D2, Rr)
        c, b = dot(D1, Rr), dot(D1, D2)
        a, e, f, c, b = torch.broadcast_tensors(a, e, f, c, b)
        eps = torch.finfo(a.dtype).eps
        tiny = eps * 1e-3
        denom = a * e - b * b
        par = denom <= 16.0 * eps * a * e  # (near) parallel: start from s = 0
        s = torch.where(par, 0.0 * a, safe_div(b * f - c * e, denom)).clamp(0.0, 1.0)
        t = safe_div(b * s + f, e, tiny)
        s = torch.where(t < 0, safe_div(-c, a, tiny).clamp(0.0, 1.0), s)
        s = torch.where(t > 1, safe_div(b - c, a, tiny).clamp(0.0, 1.0), s)
        t = t.clamp(0.0, 1.0)
        pa, pe = a <= tiny, e <= tiny  # point segments
        s = torch.where(pa, 0.0 * s, s)
        t = torch.where(pa, safe_div(f, e, tiny).clamp(0.0, 1.0), t)
        s = torch.where(pe & ~pa, safe_div(-c, a, tiny).clamp(0.0, 1.0), s)
        t = torch.where(pe, 0.0 * t, t)
    g = r + s * d1 - t * d2
    return safe_sqrt(dot(g, g))
