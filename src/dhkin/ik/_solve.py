"""Batched numeric IK: damped least squares (Levenberg-Marquardt) on the analytic Jacobian.

:func:`solve` flattens every target into one queue of problems and iterates a *block* of
active ``(target, seed)`` pairs, at most :data:`BLOCK` of them. Each iteration evaluates the
tool pose and the Jacobian once for the block (one generated recursion for both), takes the
damped step

``(Jᵀ W J + λ I) dq = Jᵀ W e``,  ``λ = k E + λ₀``,  ``E = ½ eᵀ W e``

(error-scaled damping after Sugihara, 2011: a gradient-like step far from the goal, a
Gauss-Newton step close to it), projects ``q + dq`` into the joint box, retires the pairs whose
target is reached and refills the freed slots from the queue: finished problems stop costing
work and the block stays full. All linear algebra runs in structure-of-arrays layout, the batch
on the contiguous axis, with a hand-written right-looking Cholesky of the small SPD systems.

Seeds: the first seeds of a target are ``q0`` (if given) and then the configurations, in a
table of random ones drawn from ``generator``, whose poses are nearest to the target
(``init="nearest"``). A pair that stalls (no progress, or ``restart_after`` iterations) is
restarted from the target's next seed; past the nearest-neighbour list, seeds are uniform in
the limits. When the queue is empty and only a few problems remain, a restart starts several
seeds at once, so that the tail of hard targets costs few iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import torch

from .._checks import as_float_tensor, check_last_dims, check_rigid
from ..errors import InputShapeError, InputValueError
from ..jacobian import jacobian_pose_batch_last
from ..threads import torch_threads
from ._errors import judged
from ._result import IKResult

if TYPE_CHECKING:
    from ..dh import DHRobot

__all__ = ["BLOCK", "solve"]

Init = Literal["nearest", "random"]

BLOCK = 4096
"""Most (target, seed) pairs iterated together. Larger blocks spread each kernel's fixed cost
over more pairs, smaller ones keep the block's data in cache; on the 2-core development machine
4096 was 5-10% faster than 2048 and no slower than 8192 (10,000 PUMA targets, one thread)."""

_TWO_PI = 2.0 * math.pi
_TABLE = 1024  # configurations in the first nearest-neighbour table of init="nearest"
_RESTART_TABLE = 2048  # configurations in each table of the restarts
_RESTARTS = 8  # restart seeds from the second table (its nearest entries), then random ones
_ROT_SCALE = 0.25  # m: weight of the rotation part of the nearest-neighbour pose distance
_MAX_FANOUT = 16  # at most this many seeds started at once by one restart in the tail
_TAIL_FILL = 1.0  # in the tail, restarts fan out to fill this fraction of the block
_STALL_AFTER = 4  # iterations of an attempt before the no-progress test applies
_STALL_RATIO = 0.95  # no progress: E above this fraction of E two iterations before
_GATHER_BELOW = 0.5  # fewer pairs than this fraction go on: gather them before the step


@dataclass(frozen=True)
class _Box:
    """Joint box of a robot in one dtype/device, as (n, 1) columns for (n, B) joint blocks."""

    lo: torch.Tensor  # finite bounds used for sampling and clamping
    hi: torch.Tensor
    mid: torch.Tensor
    limited_rev: torch.Tensor  # bool: revolute joint with limits
    continuous: torch.Tensor  # bool: revolute joint without limits
    wrap: bool
    any_continuous: bool

    @staticmethod
    def of(robot: DHRobot, dtype: torch.dtype, device: torch.device) -> _Box:
        lim = robot.qlim.to(dtype=dtype, device=device)
        rev = torch.tensor(robot.revolute, device=device)
        finite = torch.isfinite(lim).all(dim=-1)
        reach = float((robot.a.abs().sum() + robot.d.abs().sum()).detach()) or 1.0
        pi = torch.full_like(lim[:, 0], math.pi)
        lo = torch.where(finite, lim[:, 0], torch.where(rev, -pi, -reach * torch.ones_like(pi)))
        hi = torch.where(finite, lim[:, 1], torch.where(rev, pi, reach * torch.ones_like(pi)))
        limited_rev = rev & finite
        continuous = rev & ~finite
        return _Box(
            lo=lo[:, None],
            hi=hi[:, None],
            mid=(0.5 * (lo + hi))[:, None],
            limited_rev=limited_rev[:, None],
            continuous=continuous[:, None],
            wrap=bool(limited_rev.any()),
            any_continuous=bool(continuous.any()),
        )

    def sample(self, k: int, generator: torch.Generator | None) -> torch.Tensor:
        """``k`` configurations uniform in the box, (n, k)."""
        u = torch.rand(
            (k, self.lo.shape[0]),
            generator=generator,
            dtype=self.lo.dtype,
            device=self.lo.device,
        )
        return torch.addcmul(self.lo, self.hi - self.lo, u.t())

    def project(self, q: torch.Tensor) -> torch.Tensor:
        """Bring joint columns ``q`` (n, B) into the box.

        A limited revolute joint outside its limits is first moved by a multiple of 2π into
        them where that fits (the same pose); values inside the limits are never changed. The
        rest is clamped. Continuous revolute joints are wrapped into (−π, π].
        """
        clamped = torch.clamp(q, self.lo, self.hi)
        if self.wrap:
            outside = clamped != q
            if bool(outside.any()):
                w = q - _TWO_PI * torch.round((q - self.mid) / _TWO_PI)
                fits = (w >= self.lo) & (w <= self.hi) & outside & self.limited_rev
                clamped = torch.where(fits, w, clamped)
        if not self.any_continuous:
            return clamped
        w = q - _TWO_PI * torch.floor((q + math.pi) / _TWO_PI)
        w = torch.where(w <= -math.pi, w + _TWO_PI, w)
        return torch.where(self.continuous, w, clamped)


# ---------------------------------------------------------------------------- linear algebra
def spd_solve(A: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Solve SPD systems ``A x = b`` in structure-of-arrays layout; A and b are overwritten.

    A right-looking Cholesky: per column one reciprocal square root, one scaling and one rank-1
    update of the trailing block, each a single kernel over the whole batch; then forward and
    back substitution the same way. About ``7 m`` kernels for ``m × m`` systems.

    Args:
        A: (m, m, B) symmetric positive definite matrices (a damped normal matrix).
        b: (m, B) right-hand sides.

    Returns:
        x: (m, B), the storage of ``b``.
    """
    m = A.shape[0]
    tiny = torch.finfo(A.dtype).tiny
    D = torch.empty_like(b)  # 1 / L_jj
    Ar, br, Dr = A.unbind(0), b.unbind(0), D.unbind(0)
    for j in range(m):
        torch.rsqrt(Ar[j][j].clamp_(min=tiny), out=Dr[j])
        br[j].mul_(Dr[j])
        if j + 1 < m:
            col = A[j + 1 :, j]  # becomes L[j+1:, j]
            col.mul_(Dr[j])
            A[j + 1 :, j + 1 :].addcmul_(col.unsqueeze(1), col.unsqueeze(0), value=-1.0)
            b[j + 1 :].addcmul_(col, br[j], value=-1.0)
    for j in range(m - 1, -1, -1):
        br[j].mul_(Dr[j])
        if j > 0:
            b[:j].addcmul_(Ar[j][:j], br[j], value=-1.0)
    return b


def _gram(J: torch.Tensor, lam: torch.Tensor) -> torch.Tensor:
    """``Σ_k J[k] J[k]ᵀ + λ I`` for J (k, p, B) and λ (B,): (p, p, B)."""
    p, B = J.shape[1], J.shape[2]
    rows = J.unbind(0)
    A = rows[0].unsqueeze(1) * rows[0].unsqueeze(0)
    for r in rows[1:]:
        A.addcmul_(r.unsqueeze(1), r.unsqueeze(0))
    A.view(p * p, B)[:: p + 1] += lam
    return A


# --------------------------------------------------------------------------------- pose error
def _pose_error(
    T: torch.Tensor, goal: torch.Tensor, full: bool
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """LM error of a block.

    Args:
        T: Poses, (B, 4, 4).
        goal: Goal positions (3, B), followed for pose targets by the goal rotations' entries
            in row-major order, (12, B).
        full: Whether the goals are poses.

    Returns:
        ``(e, pos_err, rot_err)``: ``e`` (6, B) or (3, B), ``p_goal − p`` and the world-frame
        rotation vector ``log(R_goal Rᵀ)``; ``pos_err`` (B,) m; ``rot_err`` (B,) rad, the
        rotation angle (zeros for position targets).
    """
    B = T.shape[0]
    Tc = T.reshape(B, 16).t().contiguous().view(4, 4, B)
    return _pose_error_rows(Tc[:3, 3], Tc[:3, :3], goal, full)


def _pose_error_rows(
    p: torch.Tensor, R: torch.Tensor, goal: torch.Tensor, full: bool
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """:func:`_pose_error` of poses given as positions (3, B) and rotations (3, 3, B)."""
    B = p.shape[-1]
    e = torch.empty((6 if full else 3, B), dtype=p.dtype, device=p.device)
    ep = torch.sub(goal[:3], p, out=e[:3])
    pos_err = (ep * ep).sum(dim=0).sqrt_()
    if not full:
        return e, pos_err, torch.zeros_like(pos_err)
    Rg = goal[3:].view(3, 3, B)
    # M = R_goal Rᵀ = Σ_k R_goal[:, k] R[:, k]ᵀ, its entries (9, B) in row-major order
    Mx = Rg[:, None, 0] * R[None, :, 0]
    Mx.addcmul_(Rg[:, None, 1], R[None, :, 1]).addcmul_(Rg[:, None, 2], R[None, :, 2])
    Mf = Mx.view(9, B)
    v = e[3:]  # 2 sin(θ) u, then the rotation vector
    torch.sub(Mf[7], Mf[5], out=v[0])
    torch.sub(Mf[2], Mf[6], out=v[1])
    torch.sub(Mf[3], Mf[1], out=v[2])
    c = Mf[::4].sum(dim=0).sub_(1.0).mul_(0.5)  # cos θ = (tr M − 1) / 2
    s2 = (v * v).sum(dim=0).sqrt_()  # 2 sin θ
    angle = torch.atan2(s2, 2.0 * c)
    tiny = _near_pi(p.dtype)
    small = s2 < tiny
    v *= torch.where(small, 0.5, angle / torch.where(small, 1.0, s2))
    near_pi = small & (c < 0.0)
    if bool(near_pi.any()):  # the axis from the symmetric part (1 − cos θ) u uᵀ
        i = near_pi.nonzero().squeeze(-1)
        S = Mx[:, :, i]
        S = 0.5 * (S + S.transpose(0, 1))
        d = torch.stack((S[0, 0], S[1, 1], S[2, 2]))
        j = d.argmax(dim=0)
        u = S.permute(2, 0, 1)[torch.arange(i.numel(), device=p.device), :, j].t()
        u = u - c[i] * torch.nn.functional.one_hot(j, 3).t().to(u.dtype)
        u = u / (u * u).sum(dim=0).sqrt().clamp_min(1e-30)
        sign = torch.where((u * v[:, i]).sum(dim=0) < 0.0, -1.0, 1.0)
        e[3:, i] = u * (sign * angle[i])
    return e, pos_err, angle


def _near_pi(dtype: torch.dtype) -> float:
    """``2 sin θ`` below which the axis is taken from the symmetric part (and ``θ/sin θ`` ~ 1)."""
    return 1e-6 if dtype == torch.float64 else 1e-3


# ----------------------------------------------------------------------------- inputs / seeds
def _check_goal(
    T_goal: object, position: object, check: bool = True
) -> tuple[torch.Tensor, torch.Tensor | None, torch.Size, torch.Tensor]:
    """Goal positions (..., 3), rotations (..., 3, 3) or None, batch shape, a dtype witness.

    With ``check``, a pose goal must be a rigid transform (:func:`dhkin._checks.check_rigid`).
    """
    if (T_goal is None) == (position is None):
        raise InputValueError("T_goal, position: expected exactly one of them")
    if T_goal is not None:
        T = as_float_tensor(T_goal, "T_goal")
        check_last_dims(T, "T_goal", (4, 4), "homogeneous transform")
        if check:
            check_rigid(T, "T_goal")
        return T[..., :3, 3], T[..., :3, :3], T.shape[:-2], T
    p = as_float_tensor(position, "position")
    check_last_dims(p, "position", (3,), "positions")
    return p, None, p.shape[:-1], p


def _check_weights(weights: object, full: bool, like: torch.Tensor) -> torch.Tensor | None:
    """Square roots of the task weights as an (m, 1) column, or None for unit weights."""
    if weights is None:
        return None
    w = as_float_tensor(weights, "weights", like=like).to(like)
    if w.shape not in ((6,), (3,)) or (full and w.shape != (6,)):
        want = "(6,) on (v, w)" if full else "(3,) or (6,) on (v, w)"
        raise InputShapeError(f"weights: expected shape {want}, got {tuple(w.shape)}")
    if bool((w < 0).any()) or not bool((w[: 6 if full else 3] > 0).any()):
        raise InputValueError("weights: expected non-negative values, not all zero")
    return (w if full else w[:3]).sqrt()[:, None]


def _features(goal: torch.Tensor) -> torch.Tensor:
    """Nearest-neighbour features of goals (3 or 12, N): float32 (N, 3 or 12).

    Their squared distance is ``‖Δp‖² + s² ‖ΔR‖²_F`` with ``s = _ROT_SCALE`` m; only the choice
    of seeds depends on it, so float32 is enough.
    """
    f = goal.to(torch.float32)
    if goal.shape[0] == 12:
        f = torch.cat((f[:3], _ROT_SCALE * f[3:]))
    return f.t()


class _Table:
    """Random configurations inside the limits and their nearest-neighbour features."""

    def __init__(
        self, robot: DHRobot, box: _Box, size: int, full: bool, gen: torch.Generator | None
    ) -> None:
        self.q = box.sample(size, gen)  # (n, K)
        T = robot.fk(self.q.t(), check=False)
        goal = T[:, :3, 3].t()
        if full:
            goal = torch.cat((goal, T[:, :3, :3].reshape(size, 9).t()))
        self.f = _features(goal)  # (K, f)
        self.sq = (self.f * self.f).sum(dim=-1)  # (K,)

    def nearest(self, goal: torch.Tensor, k: int = 1) -> torch.Tensor:
        """For goals (g, N), the indices of the ``k`` nearest table entries, (k, N).

        Nearest first; the distance blocks are sized to stay in cache.
        """
        gf = _features(goal)
        N = gf.shape[0]
        chunk = max(16, 65536 // self.sq.numel())
        idx = torch.empty((k, N), dtype=torch.long, device=goal.device)
        for s in range(0, N, chunk):
            d = torch.addmm(self.sq, gf[s : s + chunk], self.f.t(), alpha=-2.0)
            if k == 1:
                idx[0, s : s + chunk] = d.min(dim=-1).indices  # faster than argmin on CPU
            else:
                idx[:, s : s + chunk] = torch.topk(d, k, dim=-1, largest=False).indices.t()
        return idx


# ----------------------------------------------------------------------------------- solver
def solve(
    robot: DHRobot,
    T_goal: torch.Tensor | None = None,
    *,
    position: torch.Tensor | None = None,
    q0: torch.Tensor | None = None,
    seeds: int = 1,
    max_iters: int = 100,
    restart_after: int | None = None,
    pos_tol: float = 1e-4,
    rot_tol: float = 1e-3,
    weights: torch.Tensor | None = None,
    generator: torch.Generator | None = None,
    init: Init = "nearest",
    damping: float = 0.01,
    min_damping: float | None = None,
    block: int = BLOCK,
    threads: int | None = 1,
    check: bool = True,
) -> IKResult:
    """Batched numeric inverse kinematics (damped least squares / Levenberg-Marquardt).

    Args:
        robot: Any :class:`~dhkin.DHRobot` whose D-H parameters are not batched.
        T_goal: Goal tool poses, (..., 4, 4) in the world frame of ``robot.fk``: rigid
            transforms (checked with ``check``).
        position: Instead of ``T_goal``, goal tool positions, (..., 3) m (orientation free).
        q0: Warm start, (..., n), broadcast against the targets: the first seed of each
            target (projected into the limits).
        seeds: Seeds started together per target: ``q0`` (if given), then the nearest-
            neighbour (or random) configurations. Restarts add more, one at a time.
        max_iters: Iterations at most per target; a target stops at its first solution.
        restart_after: Iterations after which a seed that has not converged is replaced by
            the next one (default 8 for pose targets, 12 for position targets). A seed whose
            error stops shrinking is replaced earlier.
        pos_tol: Position tolerance, m.
        rot_tol: Rotation tolerance (geodesic angle), rad; ignored for position targets.
        weights: Task weights on the error ``(v, w)``, (6,) (or (3,) for position targets).
            They shape the path, not the tolerances.
        generator: Source of every random seed; the result is reproducible with it.
        init: ``"nearest"``: seeds from a table of random configurations, nearest in pose to
            the target first; ``"random"``: uniform random seeds.
        damping: ``k`` of the damping ``λ = k E + λ₀``.
        min_damping: ``λ₀`` (default 1e-6 in float64, 1e-4 in float32).
        block: Most (target, seed) pairs iterated together.
        threads: Intra-op threads of torch during the solve (restored afterwards); None keeps
            the current setting. The default 1 is fastest for the small kernels of a block:
            with more, every kernel above torch's grain size waits on a thread team, which
            costs far more than it saves when the cores are shared.
        check: Check the inputs for NaN and Inf, and that ``T_goal`` is a rigid transform:
            a rotation block orthonormal with det +1 and the last row [0, 0, 0, 1], each entry
            to :func:`dhkin._checks.rigid_tolerance` (1e-6 in float64, 1e-4 in float32).

    Returns:
        :class:`~dhkin.ik.IKResult`: ``q`` (..., n) inside the limits; ``success`` (...):
        both tolerances (position only for position targets) and inside the limits, measured
        by FK of the returned ``q``; ``pos_err`` (...) m; ``rot_err`` (...) rad (zeros for
        position targets, which have no goal rotation); and
        ``iterations`` (...): LM steps spent on the target. Where no seed succeeded, ``q`` is
        the configuration with the smallest weighted error seen at the end of an attempt.

    Raises:
        InputShapeError: Bad shapes of the goals, ``q0`` or ``weights``.
        InputValueError: Both or neither of ``T_goal`` and ``position``; a goal that is not a
            rigid transform; bad options; a robot with batched parameters.

    Example:
        >>> import dhkin, torch
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=1.0, qlim=(-3, 3))] * 2)
        >>> res = dhkin.ik.solve(arm, position=torch.tensor([1.2, 0.5, 0.0]))
        >>> bool(res.success), res.pos_err.item() < 1e-4
        (True, True)
    """
    p_goal, R_goal, batch, like = _check_goal(T_goal, position, check)
    full = R_goal is not None
    if min(seeds, max_iters, block) < 1:
        raise InputValueError(
            f"seeds, max_iters, block: expected >= 1, got {seeds}, {max_iters}, {block}"
        )
    if init not in ("nearest", "random"):
        raise InputValueError(f"init: expected 'nearest' or 'random', got {init!r}")
    if robot._chain.param_batch_shape() != torch.Size():
        raise InputValueError("robot: expected D-H parameters without batch dimensions")
    n = robot.n
    dtype, device = like.dtype, like.device
    q0t = None
    if q0 is not None:
        q0t = as_float_tensor(q0, "q0", like=like, check=check).to(dtype)
        if q0t.dim() == 0 or q0t.shape[-1] != n:
            raise InputShapeError(f"q0: expected shape (..., {n}), got {tuple(q0t.shape)}")
        batch = torch.broadcast_shapes(batch, q0t.shape[:-1])
    M = math.prod(batch)
    sw = _check_weights(weights, full, like)
    if min_damping is None:
        min_damping = 1e-6 if dtype == torch.float64 else 1e-4
    limit = restart_after if restart_after is not None else (8 if full else 12)

    with torch.no_grad(), torch_threads(threads):
        goal = p_goal.expand(*batch, 3).reshape(M, 3).t().to(dtype)
        if R_goal is not None:
            Rg = R_goal.expand(*batch, 3, 3).reshape(M, 9).t().to(dtype)
            goal = torch.cat((goal, Rg))
        goal = goal.contiguous()  # (3 or 12, M)
        box = _Box.of(robot, dtype, device)
        q0c = None
        if q0t is not None:
            q0c = box.project(q0t.expand(*batch, n).reshape(M, n).t())
        runner = _Runner(
            robot, box, goal, sw, q0c, init, pos_tol, rot_tol, damping, min_damping, generator
        )
        q_out, iters = runner.run(seeds, max_iters, limit, block)

        # ---- report with FK of the returned q
        qo = q_out.t()
        T = robot.fk(qo, check=False)
        R_goal = goal[3:].t().reshape(M, 3, 3) if full else None
        return judged(
            robot, qo, T, goal[:3].t(), R_goal,
            pos_tol=pos_tol, rot_tol=rot_tol, iterations=iters, batch=batch,
        )  # fmt: skip


class _Runner:
    """The block iteration over the queue of problems.

    Block state: ``tgt`` (B,) target of each pair, ``q`` (n, B) joint columns, ``aux`` (3, B)
    rows ``(steps in this attempt, E one step ago, E two steps ago)`` and ``goal`` (g, B).
    Pairs that enter (new targets, restarts) are evaluated first at the next iteration.
    """

    def __init__(
        self,
        robot: DHRobot,
        box: _Box,
        goal: torch.Tensor,
        sw: torch.Tensor | None,
        q0: torch.Tensor | None,
        init: Init,
        pos_tol: float,
        rot_tol: float,
        damping: float,
        min_damping: float,
        generator: torch.Generator | None,
    ) -> None:
        self.robot, self.box, self.goal, self.sw, self.q0 = robot, box, goal, sw, q0
        self.init = init
        self.pos_tol, self.rot_tol = pos_tol, rot_tol
        self.damping, self.min_damping = damping, min_damping
        self.generator = generator
        self.full = goal.shape[0] == 12
        M = goal.shape[1]
        dev = goal.device
        self.M = M
        self.first: torch.Tensor | None = None  # (n, M) nearest seeds of the first table
        self.tables: list[_Table] = []
        self.restart_nn: torch.Tensor | None = None  # (M, _RESTARTS) entries of table 1
        self.next_seed = torch.zeros(M, dtype=torch.long, device=dev)
        self.best_E = torch.full((M,), math.inf, dtype=goal.dtype, device=dev)
        self.best_q = torch.zeros((robot.n, M), dtype=goal.dtype, device=dev)

    # ---------------------------------------------------------------- seeds and best-so-far
    def table(self, k: int) -> _Table:
        """Nearest-neighbour table ``k``, drawn on first use."""
        while len(self.tables) <= k:
            size = _TABLE if not self.tables else _RESTART_TABLE
            self.tables.append(_Table(self.robot, self.box, size, self.full, self.generator))
        return self.tables[k]

    def seeds_for(self, t: torch.Tensor, j: torch.Tensor) -> torch.Tensor:
        """Seed number ``j`` (N,) of targets ``t`` (N,): joint columns (n, N).

        Seed 0 is ``q0`` when given; then (with ``init="nearest"``) the nearest entry of the
        first table, then the ``_RESTARTS`` nearest entries of the second table; then uniform
        random configurations.
        """
        q = self.box.sample(t.numel(), self.generator)
        if self.q0 is not None:
            q = torch.where(j == 0, self.q0[:, t], q)
            j = j - 1
        if self.init != "nearest":
            return q
        first = (j == 0).nonzero().squeeze(-1)
        if first.numel():  # the nearest entry of the first table, for every target in one pass
            if self.first is None:
                table = self.table(0)
                self.first = table.q[:, table.nearest(self.goal)[0]]
            q[:, first] = self.first[:, t[first]]
        later = ((j >= 1) & (j <= _RESTARTS)).nonzero().squeeze(-1)
        if later.numel():  # restarts: the nearest entries of a second table, cached per target
            tl, jl = t[later], j[later]
            table = self.table(1)
            if self.restart_nn is None:
                self.restart_nn = torch.full(
                    (self.M, _RESTARTS), -1, dtype=torch.long, device=t.device
                )
            new = tl[self.restart_nn[tl, 0] < 0].unique()
            if new.numel():
                self.restart_nn[new] = table.nearest(self.goal[:, new], k=_RESTARTS).t()
            q[:, later] = table.q[:, self.restart_nn[tl, jl - 1]]
        return q

    def offer_best(self, t: torch.Tensor, E: torch.Tensor, q: torch.Tensor) -> None:
        """Keep, per target, the configuration with the smallest error offered so far."""
        if t.numel() == 0:
            return
        cur = torch.full_like(self.best_E, math.inf)
        cur.scatter_reduce_(0, t, E, reduce="amin")
        better = (cur[t] == E) & (self.best_E[t] > E)
        tb = t[better]
        self.best_E[tb] = E[better]
        self.best_q[:, tb] = q[:, better]

    # -------------------------------------------------------------------------- the step
    def step(
        self, q: torch.Tensor, e: torch.Tensor, E: torch.Tensor, J: torch.Tensor
    ) -> torch.Tensor:
        """One damped least-squares step from ``q`` (n, B) with error ``e`` (m, B).

        ``J`` is the (6, n, B) Jacobian at ``q``; it is overwritten.
        """
        sw = self.sw
        m = e.shape[0]
        n = self.robot.n
        J = J[:m]  # (m, n, B)
        if sw is not None:
            J *= sw[:, :, None]
        lam = (E * self.damping).add_(self.min_damping)
        if n > m:  # the (m, m) system (J Jᵀ + λ I) y = e, dq = Jᵀ y
            A = _gram(J.transpose(0, 1), lam)
            y = spd_solve(A, e.clone())
            dq = (J * y.unsqueeze(1)).sum(dim=0)
        else:  # the (n, n) system (Jᵀ J + λ I) dq = Jᵀ e
            A = _gram(J, lam)
            dq = spd_solve(A, (J * e.unsqueeze(1)).sum(dim=0))
        return self.box.project(q.add_(dq))

    # -------------------------------------------------------------------------- iteration
    def run(
        self, seeds: int, max_iters: int, limit: int, block: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Solve every target; return joint columns (n, M) and iterations per target (M,)."""
        robot, sw = self.robot, self.sw
        M, n = self.M, robot.n
        goal_all = self.goal
        dtype, dev = goal_all.dtype, goal_all.device
        full = self.full
        solved = torch.zeros(M, dtype=torch.bool, device=dev)
        enter = torch.zeros(M, dtype=torch.long, device=dev)
        iters = torch.zeros(M, dtype=torch.long, device=dev)
        per_block = max(1, block // seeds)

        tgt = torch.zeros(0, dtype=torch.long, device=dev)
        q = torch.zeros((n, 0), dtype=dtype, device=dev)
        aux = torch.zeros((3, 0), dtype=dtype, device=dev)
        goal = torch.zeros((goal_all.shape[0], 0), dtype=dtype, device=dev)
        fresh = torch.tensor([[0.0], [math.inf], [math.inf]], dtype=dtype, device=dev)
        self.pend_t: list[torch.Tensor] = []  # restarts waiting for a batch: targets
        self.pend_j: list[torch.Tensor] = []  # and their seed numbers
        n_pend = 0
        queued = 0  # targets [queued, M) have not entered yet
        it = 0
        while True:
            # ---- refill the block: pending restarts (in batches, since each batch of
            # nearest-neighbour seeds has a fixed cost), then new targets from the queue
            t_in = tgt[:0]
            q_in = q[:, :0]
            n_pend = sum(t.numel() for t in self.pend_t)
            if n_pend and (n_pend >= block // 8 or queued >= M or tgt.numel() == 0):
                t_r, j_r = torch.cat(self.pend_t), torch.cat(self.pend_j)
                self.pend_t, self.pend_j = [], []
                live = ~solved[t_r]
                t_in, j_r = t_r[live], j_r[live]
                q_in = self.seeds_for(t_in, j_r)
            free = block - tgt.numel() - t_in.numel()
            if queued < M and free >= max(seeds, block // 8):
                k = min(M - queued, free // seeds, per_block)
                t_new = torch.arange(queued, queued + k, device=dev).repeat_interleave(seeds)
                j_new = torch.arange(seeds, device=dev).repeat(k)
                self.next_seed[queued : queued + k] = seeds
                enter[queued : queued + k] = it
                queued += k
                t_in = torch.cat((t_in, t_new))
                q_in = torch.cat((q_in, self.seeds_for(t_new, j_new)), dim=1)
            if t_in.numel():
                tgt = torch.cat((tgt, t_in))
                q = torch.cat((q, q_in), dim=1)
                aux = torch.cat((aux, fresh.expand(3, t_in.numel())), dim=1)
                goal = torch.cat((goal, goal_all.index_select(1, t_in)), dim=1)
            if tgt.numel() == 0:
                if not self.pend_t and queued >= M:
                    break
                continue

            # ---- error at q; record solutions
            J, p_now, R_now = jacobian_pose_batch_last(robot, q)  # one recursion for both
            e, pos_err, rot_err = _pose_error_rows(p_now, R_now, goal, full)
            ok = pos_err <= self.pos_tol
            if full:
                ok &= rot_err <= self.rot_tol
            if bool(ok.any()):
                t_ok = tgt[ok]
                self.best_q[:, t_ok] = q[:, ok]
                self.best_E[t_ok] = -math.inf
                solved[t_ok] = True
                iters[t_ok] = it - enter[t_ok]
            if sw is not None:
                e *= sw
            E = 0.5 * (e * e).sum(dim=0)

            # ---- retire solved and spent pairs, restart stalled ones
            done = solved[tgt]
            spent = (it - enter[tgt]) >= max_iters
            stalled = (aux[0] >= limit) | ((aux[0] >= _STALL_AFTER) & (_STALL_RATIO * aux[2] < E))
            end = done | spent | stalled
            if bool(end.any()):
                unsolved = end & ~done
                u_idx = unsolved.nonzero().squeeze(-1)
                if u_idx.numel():
                    t_u = tgt[u_idx]
                    self.offer_best(t_u, E[u_idx], q[:, u_idx])
                    out = spent[u_idx]
                    iters[t_u[out]] = it - enter[t_u[out]]
                    t_r = t_u[~out]
                    n_r = t_r.numel()
                    if n_r:
                        self.queue_restarts(t_r, queued >= M, int((~end).sum()), block)
                keep: torch.Tensor | None = (~end).nonzero().squeeze(-1)
                assert keep is not None
                if keep.numel() < _GATHER_BELOW * tgt.numel():  # drop them before the step
                    tgt, q, aux, goal = tgt[keep], q[:, keep], aux[:, keep], goal[:, keep]
                    e, E, J = e[:, keep], E[keep], J.index_select(2, keep)
                    keep = None
            else:
                keep = None
            it += 1
            if tgt.numel() == 0:
                continue

            # ---- step; a few retiring pairs are stepped too and dropped afterwards, since
            # gathering the (6, n, B) Jacobian along its batch axis costs more than their steps
            q = self.step(q, e, E, J)
            aux = torch.stack((aux[0] + 1.0, E, aux[1]))
            if keep is not None:
                tgt, q, aux, goal = tgt[keep], q[:, keep], aux[:, keep], goal[:, keep]
        return self.best_q, iters

    def queue_restarts(self, t_r: torch.Tensor, tail: bool, n_keep: int, block: int) -> None:
        """Queue new seeds for the targets ``t_r`` of stalled pairs (``pend_t``, ``pend_j``).

        In the tail (queue empty, block less than half full) each restart starts several seeds.
        """
        n_r = t_r.numel()
        fan = 1
        if tail and n_keep + n_r < _TAIL_FILL * block:
            fan = max(1, min(_MAX_FANOUT, int(_TAIL_FILL * block) // (n_keep + n_r)))
        j0 = self.next_seed[t_r]
        self.next_seed[t_r] = j0 + fan
        if fan > 1:  # the target's next fan seeds at once
            t_r = t_r.repeat_interleave(fan)
            j0 = j0.repeat_interleave(fan) + torch.arange(fan, device=t_r.device).repeat(n_r)
        self.pend_t.append(t_r)
        self.pend_j.append(j0)
