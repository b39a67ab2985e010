"""The default step rule of :func:`dhkin.ik.gradient`: per-problem Levenberg-Marquardt.

Every problem ``b`` minimises ``F_b(q) = ‖r(q)‖² + Σ_k L_k(q)`` on its own, where the residual
``r`` stacks the weighted pose error rows (``p − p_goal`` and ``−log(R_goal Rᵀ)``, with the
analytic Jacobian of :mod:`dhkin.jacobian`) and the rows of every :class:`ResidualTerm` (its
Jacobian by autograd, one backward pass per row), and ``L_k`` are the scalar terms. A scalar
term with ``L > 0`` enters the Gauss-Newton model as the row ``√L`` (Jacobian ``∇L / 2√L``,
exact for ``L = ρ²``); one with ``L ≤ 0`` adds its gradient only. The step

``(Jᵀ J + λ I) dq = −(Jᵀ r + ½ Σ ∇L_k)``,  ``λ = μ (F⁺ / 2 + λ₀ / damping)``

(``F⁺`` with the negative terms left out; ``λ₀`` scaled by ``μ / damping``) is projected into
the joint box and accepted where it lowers ``F`` below the highest value of the last three
iterations (a non-monotone safeguard): then ``μ`` halves (down to ``damping``), otherwise it
grows tenfold and the problem stays where it is. With the pose rows alone and ``μ = damping``
this is the step of :func:`dhkin.ik.solve`.

Seeds: ``q0`` (if given), then the entries of one table of random configurations (drawn from
``generator`` first, so the same for any batch) nearest in pose to the target, as many as the
attempts that fit into ``steps``. An attempt that
stalls (``F`` above 95% of its value three iterations earlier, or ``restart_after`` iterations)
is restarted from the target's next seed. Problems share nothing but the iteration counter,
so each one's result does not depend on the others in the batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch

from ..jacobian import jacobian_pose_batch_last
from ._losses import LossTerm, ResidualTerm
from ._solve import _Box, _features, _pose_error_rows

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["LMProblem", "SeedTable", "lm"]

TABLE = 2048
"""Random configurations in the seed table."""

_STALL_AFTER = 4  # iterations of an attempt before the no-progress test applies
_STALL_BACK = 3  # the no-progress test compares F with its value this many iterations back
_STALL_RATIO = 0.95  # no progress: F above this fraction of F _STALL_BACK iterations before
_MU_UP = 10.0  # damping factor after a rejected step
_MU_DOWN = 0.5  # and after an accepted one
_MU_MAX = 1e8
_HASH_A = 40503  # odd strides of the table order past the nearest seeds
_HASH_B = 2654435761  # past this the attempt counts as stalled


class SeedTable:
    """Random configurations inside the limits, and per target the ones nearest in pose.

    Args:
        robot: The robot.
        box: Its joint box.
        size: Configurations in the table, drawn with ``generator``.
        full: Whether the targets are poses (else positions).
        generator: Source of the configurations.
    """

    def __init__(
        self,
        robot: DHRobot,
        box: _Box,
        size: int,
        full: bool,
        generator: torch.Generator | None,
    ) -> None:
        self.q = box.sample(size, generator).t().contiguous()  # (K, n)
        T = robot.fk(self.q, check=False)
        goal = T[:, :3, 3].t()
        if full:
            goal = torch.cat((goal, T[:, :3, :3].reshape(size, 9).t()))
        self.f = _features(goal)  # (K, f) float32

    def nearest(self, goal: torch.Tensor, k: int) -> torch.Tensor:
        """For goals (g, N), the indices of the ``k`` nearest entries, (N, k), nearest first.

        The distances are computed entrywise (no matrix product), so a target's neighbours
        are the same whatever else is in the batch.
        """
        gf = _features(goal)
        N, K = gf.shape[0], self.f.shape[0]
        k = min(k, K)
        idx = torch.empty((N, k), dtype=torch.long, device=goal.device)
        chunk = max(1, 262144 // (K * self.f.shape[1]))
        for s in range(0, N, chunk):
            d = (gf[s : s + chunk, None, :] - self.f[None]).square().sum(dim=-1)
            idx[s : s + chunk] = torch.topk(d, k, dim=-1, largest=False).indices
        return idx


@dataclass
class LMProblem:
    """The inputs of :func:`lm`, flattened to M problems.

    Attributes:
        robot: The robot.
        batch: Batch shape of the problems (``M = prod(batch)``); terms see q as (*batch, n).
        goal: Goal columns (3 or 12, M) as in :mod:`dhkin.ik._solve`, or None.
        sw: Square roots of the goal weights, (m, 1), or None.
        terms: Extra loss terms with their weights.
        q0: First seeds, (M, n), inside the box, or None.
        box: The joint box.
        table: The seed table.
        pos_tol: Position tolerance, m.
        rot_tol: Rotation tolerance, rad.
        damping: Smallest ``μ`` of the damping.
        min_damping: ``λ₀``.
        restart_after: Iterations of one attempt at most.
    """

    robot: DHRobot
    batch: torch.Size
    goal: torch.Tensor | None
    sw: torch.Tensor | None
    terms: Sequence[tuple[float, LossTerm]]
    q0: torch.Tensor | None
    box: _Box
    table: SeedTable
    pos_tol: float
    rot_tol: float
    damping: float
    min_damping: float
    restart_after: int


@dataclass
class _Eval:
    """Values of the model at joint rows q (B, n)."""

    F: torch.Tensor  # (B,) objective
    Fpos: torch.Tensor  # (B,) objective without the negative scalar terms
    r: torch.Tensor  # (B, m) residual rows
    J: torch.Tensor  # (B, m, n) their Jacobian
    g: torch.Tensor  # (B, n) half the gradient of the gradient-only terms
    ok: torch.Tensor  # (B,) bool: pose within tolerance (False without a goal)
    free: torch.Tensor  # (B,) bool: every extra term <= 0


def _evaluate(P: LMProblem, q: torch.Tensor, idx: torch.Tensor | None) -> _Eval:
    """The model at q (B, n): all M problems (``idx`` None) or the problems ``idx`` (B,)."""
    B, n = q.shape
    dt, dev = q.dtype, q.device
    rows: list[torch.Tensor] = []
    jacs: list[torch.Tensor] = []
    g = torch.zeros((B, n), dtype=dt, device=dev)
    F = torch.zeros(B, dtype=dt, device=dev)
    Fpos = torch.zeros(B, dtype=dt, device=dev)
    ok = torch.zeros(B, dtype=torch.bool, device=dev)
    free = torch.ones(B, dtype=torch.bool, device=dev)
    if P.goal is not None:
        goal = P.goal if idx is None else P.goal[:, idx]
        full = goal.shape[0] == 12
        J, p, R = jacobian_pose_batch_last(P.robot, q.t().contiguous())
        e, pos_err, rot_err = _pose_error_rows(p, R, goal, full)
        ok = pos_err <= P.pos_tol
        if full:
            ok &= rot_err <= P.rot_tol
        m = e.shape[0]
        Jm = J[:m]
        if P.sw is not None:
            e = e * P.sw
            Jm = Jm * P.sw[:, :, None]
        r = -e.t()
        rows.append(r)
        jacs.append(Jm.permute(2, 0, 1))
        F += (r * r).sum(dim=-1)
        Fpos += F
    if P.terms:
        assert idx is None, "extra terms see the whole batch"
        with torch.enable_grad():
            qv = q.detach().requires_grad_(True)
            qb = qv.view(*P.batch, n)
            T = P.robot.fk(qb, check=False)
            for w, term in P.terms:
                if isinstance(term, ResidualTerm):
                    rr = term.rows(qb, T)
                    rr = rr.expand(*P.batch, rr.shape[-1]).reshape(B, -1)
                    if w != 1.0:
                        rr = rr * math.sqrt(w)
                    k = rr.shape[1]
                    Jr = torch.zeros((B, k, n), dtype=dt, device=dev)
                    for i in range(k):
                        (gi,) = torch.autograd.grad(
                            rr[:, i].sum(), qv, retain_graph=True, allow_unused=True
                        )
                        if gi is not None:
                            Jr[:, i] = gi
                    rd = rr.detach().to(dt)
                    Lk = (rd * rd).sum(dim=-1)
                    rows.append(rd)
                    jacs.append(Jr)
                else:
                    L = w * term(qb, T)
                    L = L.expand(P.batch).reshape(B)
                    (gL,) = torch.autograd.grad(L.sum(), qv, retain_graph=True, allow_unused=True)
                    gL = torch.zeros_like(g) if gL is None else gL
                    Lk = L.detach().to(dt)
                    pos = Lk > 0.0
                    rho = torch.where(pos, Lk, torch.ones_like(Lk)).sqrt()
                    rows.append(torch.where(pos, rho, torch.zeros_like(rho))[:, None])
                    jacs.append(torch.where(pos[:, None], gL / (2.0 * rho[:, None]), 0.0)[:, None])
                    g += torch.where(pos[:, None], 0.0, 0.5 * gL)
                F += Lk
                Fpos += Lk.clamp_min(0.0)
                free &= Lk <= 0.0
    if not rows:  # unreachable: a goal or a term is required
        raise AssertionError("no goal and no terms")
    return _Eval(F, Fpos, torch.cat(rows, dim=1), torch.cat(jacs, dim=1), g, ok, free)


def _step(J: torch.Tensor, r: torch.Tensor, g: torch.Tensor, lam: torch.Tensor) -> torch.Tensor:
    """The damped Gauss-Newton step ``(Jᵀ J + λ I) dq = −(Jᵀ r + g)``, (B, n).

    Args:
        J: Residual Jacobians, (B, m, n).
        r: Residual rows, (B, m).
        g: Half gradients of the gradient-only terms, (B, n).
        lam: Damping, (B,) > 0.
    """
    A = J.transpose(-1, -2) @ J
    A.diagonal(dim1=-2, dim2=-1).add_(lam[:, None])
    b = -((J.transpose(-1, -2) @ r[:, :, None]).squeeze(-1) + g)
    L, info = torch.linalg.cholesky_ex(A)
    dq = torch.cholesky_solve(b[:, :, None], L).squeeze(-1)
    bad = (info != 0) | ~torch.isfinite(dq).all(dim=-1)  # then a gradient step
    return torch.where(bad[:, None], b / lam[:, None], dq)


def lm(P: LMProblem, steps: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Run every problem for at most ``steps`` iterations.

    Returns:
        The best joint rows (M, n) (within tolerance first, then lowest ``F``) and the
        iteration at which each was found (M,).
    """
    M = math.prod(P.batch)
    n = P.robot.n
    box = P.box
    dt, dev = box.lo.dtype, box.lo.device
    K = P.table.q.shape[0]
    n_nn = max(1, min(K, steps // _STALL_AFTER + 2))  # more than the attempts that fit
    if P.goal is not None:
        nn = P.table.nearest(P.goal, n_nn)  # (M, n_nn)
    else:
        nn = torch.arange(n_nn, device=dev).expand(M, n_nn)
    has_q0 = P.q0 is not None
    extra = bool(P.terms)

    def seeds(t: torch.Tensor, j: torch.Tensor) -> torch.Tensor:
        """Seed j (N,) of problems t (N,): rows (N, n).

        Past the ``n_nn`` nearest entries, the table in an order of the target's own (its
        nearest entry times an odd stride): random-like, and the same in any batch.
        """
        jj = (j - 1 if has_q0 else j).clamp(0)
        near = nn[t, jj.clamp(max=n_nn - 1)]
        far = (nn[t, 0] * _HASH_A + (jj - n_nn + 1) * _HASH_B) % K
        q = P.table.q[torch.where(jj < n_nn, near, far)]
        if P.q0 is not None:
            q = torch.where((j == 0)[:, None], P.q0[t], q)
        return q

    all_t = torch.arange(M, device=dev)
    seed_j = torch.zeros(M, dtype=torch.long, device=dev)
    q_try = seeds(all_t, seed_j)
    q_cur = q_try.clone()
    F_cur = torch.full((M,), math.inf, dtype=dt, device=dev)
    hist = torch.full((M, _STALL_BACK), math.inf, dtype=dt, device=dev)
    mu = torch.full((M,), P.damping, dtype=dt, device=dev)
    age = torch.zeros(M, dtype=torch.long, device=dev)  # iterations of the current attempt
    best_q = q_try.clone()
    best_F = torch.full((M,), math.inf, dtype=dt, device=dev)
    best_ok = torch.zeros(M, dtype=torch.bool, device=dev)
    best_it = torch.zeros(M, dtype=torch.long, device=dev)
    done = torch.zeros(M, dtype=torch.bool, device=dev)
    m_rows: int | None = None
    r_cur = J_cur = g_cur = Fp_cur = None

    for it in range(steps + 1):
        act = (~done).nonzero().squeeze(-1)
        if act.numel() == 0:
            break
        if extra:
            ev_all = _evaluate(P, torch.where(done[:, None], best_q, q_try), None)
            ev = _Eval(
                ev_all.F[act],
                ev_all.Fpos[act],
                ev_all.r[act],
                ev_all.J[act],
                ev_all.g[act],
                ev_all.ok[act],
                ev_all.free[act],
            )
        else:
            ev = _evaluate(P, q_try[act], act)
        if m_rows is None:
            m_rows = ev.r.shape[1]
            r_cur = torch.zeros((M, m_rows), dtype=dt, device=dev)
            J_cur = torch.zeros((M, m_rows, n), dtype=dt, device=dev)
            g_cur = torch.zeros((M, n), dtype=dt, device=dev)
            Fp_cur = torch.zeros(M, dtype=dt, device=dev)
        assert r_cur is not None and J_cur is not None and g_cur is not None
        assert Fp_cur is not None
        qa = q_try[act]

        # ---- best so far (any evaluated point), finished problems
        ok = ev.ok
        better = (ok & ~best_ok[act]) | ((ok == best_ok[act]) & (best_F[act] > ev.F))
        tb = act[better]
        best_q[tb] = qa[better]
        best_F[tb] = ev.F[better]
        best_ok[tb] = ok[better]
        best_it[tb] = it
        fin = ok & ev.free if extra else ok

        # ---- accept or reject the trial points
        fresh = age[act] == 0
        h = hist[act]
        h = torch.where(fresh[:, None], math.inf, h)
        # non-monotone: below the highest F of the last iterations (a descent safeguard that
        # still lets an attempt leave a shallow dip, as an unguarded step does)
        ref = torch.where(torch.isfinite(h), h, F_cur[act, None]).amax(dim=-1)
        accept = fresh | (ref > ev.F)
        ta = act[accept]
        q_cur[ta] = qa[accept]
        F_cur[ta] = ev.F[accept]
        Fp_cur[ta] = ev.Fpos[accept]
        r_cur[ta] = ev.r[accept]
        J_cur[ta] = ev.J[accept]
        g_cur[ta] = ev.g[accept]
        mu_a = mu[act]
        mu_a = torch.where(accept & ~fresh, (mu_a * _MU_DOWN).clamp_min(P.damping), mu_a * _MU_UP)
        mu_a = torch.where(fresh, P.damping, mu_a)
        mu[act] = mu_a
        F_now = F_cur[act]
        stalled = (age[act] >= _STALL_AFTER) & (F_now > _STALL_RATIO * h[:, 0])
        stalled |= (age[act] + 1 >= P.restart_after) | (mu_a > _MU_MAX)
        stalled |= ~torch.isfinite(F_now)
        hist[act] = torch.cat((h[:, 1:], F_now[:, None]), dim=1)
        age[act] += 1
        if extra:  # an attempt that ends having reached the pose ends the problem
            fin |= stalled & best_ok[act]
        done[act[fin]] = True
        if it == steps:
            break

        # ---- restarts and steps
        live = ~fin
        rs = act[live & stalled]
        if rs.numel():
            seed_j[rs] += 1
            q_try[rs] = seeds(rs, seed_j[rs])
            age[rs] = 0
        st = act[live & ~stalled]
        if st.numel():
            lam = mu[st] * (0.5 * Fp_cur[st] + P.min_damping / P.damping)
            dq = _step(J_cur[st], r_cur[st], g_cur[st], lam)
            q_try[st] = box.project((q_cur[st] + dq).t()).t()
    return best_q, best_it
