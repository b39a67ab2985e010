"""Closed-form inverse kinematics: every branch of the planar 2R and 3R, the PUMA and UR families.

:func:`analytic` recognises the robot's family from its D-H table, solves every branch in
closed form (batched over any leading shape; a large batch runs in cache-sized blocks of
vectorised kernels, never a loop over targets), and validates each branch:
it is *valid* when it exists (the target lies in the workspace to within ``pos_tol``), it
lies inside the joint limits after wrapping by 2π (the value in (−π, π] where two fit, the rule
of :meth:`dhkin.DHRobot.wrap_to_limits`, to within ``rot_tol``), and its forward kinematics
reaches the target to within ``pos_tol`` in m and ``rot_tol`` in rad (the geodesic angle;
position only for position targets). Invalid
branches hold NaN. Any other table raises :class:`~dhkin.errors.NoClosedFormError`; numeric IK
(:func:`dhkin.ik.solve`) covers every robot.

Families (standard D-H, revolute joints only):

- **planar 2R** (two links, ``alpha = 0``; any ``d``, ``theta``, ``offset``, base and tool):
  the target is the tool point (the origin of ``fk``), given as ``position`` (..., 3) in the
  world frame, or (..., 2) in the plane of the arm's base frame (its height is implied), or as
  a 4x4 goal whose position is used. The tool's in-plane offset extends link 2 and its
  out-of-plane offset adds to the height, so any tool has a closed form. Branches
  ``("up", "down")`` (:mod:`dhkin.ik._planar`); "up" is ``q2 <= 0`` for a plain arm.
- **planar 3R** (three links, ``alpha = 0``): the planar pose ``(x, y, phi)`` of the tool
  frame from a 4x4 goal; branches ``("up", "down")`` of the elbow, joint 2.
- **PUMA family** (six links, spherical wrist; see :mod:`dhkin.ik._puma` for the conditions,
  the derivation and the geometric definition of the eight branches
  ``left/right × up/down × noflip/flip``, in the order of ``sols.branch``).
- **UR family** (six links, joints 2, 3 and 4 parallel: the Universal Robots UR3, UR5, UR10;
  see :mod:`dhkin.ik._ur` for the conditions, the derivation and the geometric definition of
  the eight branches ``left/right × wristup/wristdown × elbowup/elbowdown``, in the order of
  ``sols.branch``).

Singular targets return finite, valid representatives and set ``infinite``: the 2R or 3R wrist
point on joint 1's axis with ``|a1|`` equal to the reach of link 2 (``q1`` = the value inside
its limits closest to 0); the PUMA and UR shoulder, elbow and wrist singularities (see
:mod:`dhkin.ik._puma` and :mod:`dhkin.ik._ur`). At a boundary of the workspace (stretched
arm, wrist centre on the shoulder-offset cylinder) branches coincide and are all valid.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from .._checks import as_float_tensor, check_last_dims, check_rigid, is_compiling
from .._deprecation import warn_renamed
from .._engine.parallel import run_blocks
from ..dh import DHRobot
from ..errors import InputDTypeError, InputShapeError, InputValueError, NoClosedFormError
from ..fk import dh_standard
from ..transform import transform_inverse
from ._planar import PLANAR_BRANCHES, Branches, Param, phypot, psgn, solve_2r, solve_3r
from ._puma import PUMA_BRANCHES, solve_puma
from ._result import IKSolutions
from ._ur import UR_BRANCHES, solve_ur

__all__ = ["DEFAULT_TOL", "analytic", "closed_form_family"]

Tensor = torch.Tensor
Family = Literal["2r", "3r", "puma", "ur"]
Tols = tuple[float, float]  # (pos_tol in m, rot_tol in rad)

DEFAULT_TOL: dict[torch.dtype, float] = {torch.float64: 1e-9, torch.float32: 2e-5}
"""Tolerance (m and rad) used when ``pos_tol`` or ``rot_tol`` is None, per dtype of the target."""

CHUNK = 2048  # targets per cache-sized block of a large batch
_STRUCT = 1e-12  # |value - expected| below which a structural table entry counts as exact
_PUMA_FAMILY = (
    "alpha2 = 0, |alpha1| = |alpha3| = |alpha4| = |alpha5| = pi/2, a1 = a4 = a5 = 0, d5 = 0"
)
_UR_FAMILY = "alpha2 = alpha3 = 0, |alpha1| = |alpha4| = |alpha5| = pi/2, a1 = a4 = a5 = 0"
_FAMILIES = (
    f"the planar 2R and 3R (revolute, alpha = 0), the PUMA family (6 revolute joints, "
    f"{_PUMA_FAMILY}) and the UR family (6 revolute joints, {_UR_FAMILY}) in standard D-H"
)


def _no_closed_form(robot: DHRobot, reason: str) -> NoClosedFormError:
    return NoClosedFormError(
        f"robot: no closed-form IK applies to {robot.name!r} ({reason}); closed forms exist "
        f"for {_FAMILIES}. Use dhkin.ik.solve (numeric IK) for this robot."
    )


def _close(x: Tensor, value: float) -> bool:
    return bool(((x.detach() - value).abs() <= _STRUCT).all())


def _zero(p: Param) -> bool:
    """Whether a parameter is exactly zero everywhere."""
    return p == 0.0 if isinstance(p, float) else bool((p == 0.0).all())


def closed_form_family(robot: DHRobot) -> Family:
    """The closed-form family of a robot's table.

    Args:
        robot: The robot.

    Returns:
        ``"2r"``, ``"3r"``, ``"puma"`` or ``"ur"``.

    Raises:
        NoClosedFormError: If no closed form applies; the message says why.
    """
    if robot.convention != "standard":
        raise _no_closed_form(robot, f"{robot.convention} D-H")
    if not all(robot.revolute):
        kinds = "".join("R" if r else "P" for r in robot.revolute)
        raise _no_closed_form(robot, f"joints {kinds}, not all revolute")
    alpha, a, d = robot.alpha, robot.a, robot.d
    if robot.n in (2, 3):
        for i in range(robot.n):
            if not _close(alpha[..., i], 0.0):
                raise _no_closed_form(robot, f"link {i + 1}: alpha != 0, not planar")
        if robot.n == 3:
            for i in (0, 1):
                if _close(a[..., i], 0.0):
                    raise _no_closed_form(robot, f"link {i + 1}: a = 0, a degenerate 3R")
            return "3r"
        if _close(a[..., 0], 0.0):
            raise _no_closed_form(robot, "link 1: a = 0, a degenerate 2R")
        return "2r"
    if robot.n != 6:
        raise _no_closed_form(robot, f"{robot.n} joints")
    shared = [
        (alpha[..., 1], 0.0, "alpha2 = 0"),
        (alpha[..., 0].cos(), 0.0, "|alpha1| = pi/2"),
        (alpha[..., 3].cos(), 0.0, "|alpha4| = pi/2"),
        (alpha[..., 4].cos(), 0.0, "|alpha5| = pi/2"),
        (a[..., 0], 0.0, "a1 = 0"),
        (a[..., 3], 0.0, "a4 = 0"),
        (a[..., 4], 0.0, "a5 = 0"),
    ]
    puma = [(alpha[..., 2].cos(), 0.0, "|alpha3| = pi/2"), (d[..., 4], 0.0, "d5 = 0")]
    ur = [(alpha[..., 2], 0.0, "alpha3 = 0")]

    def first_miss(checks: list[tuple[Tensor, float, str]]) -> str | None:
        return next((what for value, expect, what in checks if not _close(value, expect)), None)

    miss_puma, miss_ur = first_miss(shared + puma), first_miss(shared + ur)
    if miss_puma is None:
        if _close(a[..., 1], 0.0):
            raise _no_closed_form(robot, "PUMA family with a2 = 0, degenerate")
        if _close(torch.hypot(a[..., 2], d[..., 3]), 0.0):
            raise _no_closed_form(robot, "PUMA family with a3 = d4 = 0, degenerate")
        return "puma"
    if miss_ur is None:
        for i in (1, 2):
            if _close(a[..., i], 0.0):
                raise _no_closed_form(robot, f"UR family with a{i + 1} = 0, degenerate")
        return "ur"
    raise _no_closed_form(
        robot,
        f"6R but neither the PUMA family (expected {miss_puma}) nor the UR family "
        f"(expected {miss_ur})",
    )


# ----------------------------------------------------------------------------- helpers
def _rep(lo: float, hi: float) -> float:
    """The joint value inside [lo, hi] closest to 0 (the representative of a continuum)."""
    return min(max(0.0, lo), hi)


def _wrap(q: Tensor, lo: float, hi: float, tol: float) -> tuple[Tensor, Tensor | None]:
    """Wrap revolute values by 2π into [lo, hi], preferring (−π, π]; snap within ``tol``.

    Closed form of :meth:`dhkin.DHRobot.wrap_to_limits`: the principal value if it fits,
    else the smallest shift by 2π that reaches the limits.

    Returns:
        The wrapped values clamped into the limits, and whether they were within ``tol`` of
        them (None when every value fits).
    """
    two_pi = 2.0 * math.pi
    if math.isfinite(lo) and math.isfinite(hi) and hi - lo + 2.0 * tol < two_pi:
        # at most one value of q + 2πk lies within the limits (and tol): the one in
        # [lo - tol, lo - tol + 2π), if it is below hi + tol (fewer kernels than the rule below)
        lo_t = lo - tol
        p = torch.remainder(q - lo_t, two_pi).add_(lo_t)
        ok_short = p <= hi + tol
        return p.clamp_(lo, hi), ok_short
    p = torch.add(q, torch.ceil_(q * (1.0 / two_pi) - 0.5), alpha=-two_pi)  # (−π, π]
    if lo <= -math.pi and hi >= math.pi:  # the principal value always fits
        return p, None
    lo_t, hi_t = lo - tol, hi + tol
    if lo_t > -math.pi:  # shift up where below; one period is enough unless lo > π
        if lo_t <= math.pi:
            p = torch.add(p, (p < lo_t).to(p.dtype), alpha=two_pi)
        else:
            p = p + two_pi * torch.ceil((lo_t - p) / two_pi).clamp(min=0.0)
    if hi_t < math.pi:  # shift down where above
        if hi_t >= -math.pi:
            p = torch.add(p, (p > hi_t).to(p.dtype), alpha=-two_pi)
        else:
            p = p + two_pi * torch.floor((hi_t - p) / two_pi).clamp(max=0.0)
    ok: Tensor | None = None
    if math.isfinite(lo):
        ok = p >= lo_t
    if math.isfinite(hi):
        ok = p <= hi_t if ok is None else ok & (p <= hi_t)
    p = p.clamp(min=lo if math.isfinite(lo) else None, max=hi if math.isfinite(hi) else None)
    return p, ok


def _param_shape(robot: DHRobot, frames_only: bool = False) -> torch.Size:
    """Batch shape of the robot's tensor parameters (and base and tool transforms)."""
    fields = () if frames_only else ("theta", "d", "a", "alpha", "offset")
    shapes = [getattr(robot, f).shape[:-1] for f in fields]
    shapes += [T.shape[:-2] for T in (robot.base, robot.tool) if T is not None]
    return torch.broadcast_shapes(*shapes)


@dataclass(frozen=True)
class _Table:
    """What :func:`analytic` reads off a robot with a constant table (cached per robot)."""

    family: Family
    cols: dict[str, tuple[float, ...]]  # theta, d, a, alpha, offset
    lim: list[list[float]]


_TABLES: weakref.WeakKeyDictionary[DHRobot, _Table] = weakref.WeakKeyDictionary()


def _constant_table(robot: DHRobot) -> _Table | None:
    """The cached table of a robot whose D-H parameters are all floats, else None."""
    hit = _TABLES.get(robot)
    if hit is not None:
        return hit
    fields = ("theta", "d", "a", "alpha", "offset")
    if any(isinstance(getattr(link, f), Tensor) for link in robot.links for f in fields):
        return None
    cols = {f: tuple(float(getattr(link, f)) for link in robot.links) for f in fields}
    table = _Table(closed_form_family(robot), cols, robot.qlim.tolist())
    _TABLES[robot] = table
    return table


_POS = (3, 7, 11)  # entries of a row-major 4x4 transform holding the position
_ROT = (0, 1, 2, 4, 5, 6, 8, 9, 10)


def _weights(like: Tensor) -> Tensor:
    """(12, 2): sums the squared position and rotation entries of flattened transforms."""
    W = torch.zeros((12, 2), dtype=like.dtype, device=like.device)
    W[list(_POS), 0] = 1.0
    W[list(_ROT), 1] = 1.0
    return W


def _fk_ok(
    robot: DHRobot,
    qs: list[Tensor],
    full: tuple[int, ...],
    cand: Tensor,
    goal: Tensor,
    pose: bool,
    tols: Tols,
    fk_batch: torch.Size | None,
) -> Tensor:
    """FK residual check of the candidate branches.

    Args:
        robot: The robot.
        qs: Joint values, one tensor per joint, each broadcastable to ``full``.
        full: The branches' shape and the batch, ``(*branch_shape, B)``.
        cand: (k, B) bool, the branches worth checking (k = prod(branch_shape)).
        goal: World targets as the first three rows of flattened 4x4 transforms, (B, 12)
            (only the position entries are read for a position target).
        pose: Whether the rotation is checked as well.
        tols: Tolerances ``(pos_tol, rot_tol)``, m and rad.
        fk_batch: The batch shape the flat B comes from when the robot has batched
            parameters, else None.

    Returns:
        (k, B) bool, cand and within tolerance.
    """
    n, B = len(qs), full[-1]
    k = math.prod(full[:-1])
    chain = robot._chain
    if fk_batch is None and chain.constant:  # the fused recursion and residual
        fn = chain.residual_program(pose).fn
        tp, tr = _thresholds(*tols)
        c = chain._consts(goal)
        ones = (1,) * len(full)
        consts = (*(col.view(3, *ones) for col in c[:4]), c[4], c[5])
        # each joint at its own distinct values: the PUMA's q1 takes 2 per target, q2 and q3
        # take 4, so the recursion's first links run on a quarter and a half of the branches
        CS = ([x.cos() for x in qs], [x.sin() for x in qs])
        # every branch, candidates or not: gathering the candidates costs what it saves
        rows = goal.t().contiguous().t()  # each entry a contiguous row: ~25% faster kernels
        return cand & fn(qs, [], None, None, consts, full, rows, k, tp, tr, CS)
    q = torch.stack([x.expand(full) for x in qs]).reshape(n, k, B)
    qf = q.reshape(n, k * B)
    W = _weights(q)
    if fk_batch is not None:  # FK broadcasts the parameters' batch: branches first
        T = robot.fk(qf.t().reshape(k, *fk_batch, n), check=False).reshape(k, B, 16)
        return cand & _within(torch.matmul((T[..., :12] - goal).square_(), W), pose, tols)
    cf = cand.reshape(k * B)
    m = int(cf.count_nonzero())
    if m == 0:
        return cand.clone()
    if m < 0.8 * k * B:  # many branches already failed: FK only the others
        idx = cf.nonzero().squeeze(-1)
        T = robot.fk(qf.index_select(1, idx).t(), check=False).reshape(m, 16)[:, :12]
        E = torch.matmul((T - goal.index_select(0, idx % B)).square_(), W)
        out = torch.zeros_like(cf)
        out[idx] = _within(E, pose, tols)
        return out.reshape(k, B)
    T = robot.fk(qf.t(), check=False).reshape(k, B, 16)[..., :12]
    return cand & _within(torch.matmul((T - goal).square_(), W), pose, tols)


def _thresholds(pos_tol: float, rot_tol: float) -> tuple[float, float]:
    """Bounds of the squared position and Frobenius rotation residuals (tolerances in m, rad)."""
    # ||R - R_goal||_F = 2√2 sin(angle / 2)
    return pos_tol * pos_tol, 8.0 * math.sin(0.5 * min(rot_tol, math.pi)) ** 2


def _within(E: Tensor, pose: bool, tols: Tols) -> Tensor:
    """(..., 2) squared position and rotation residuals -> (...) within tolerance."""
    tp, tr = _thresholds(*tols)
    ok = E[..., 0] <= tp
    if pose:
        ok &= E[..., 1] <= tr
    return ok


def _finish(
    robot: DHRobot,
    br: Branches,
    const: tuple[Param, ...],
    lim: list[list[float]],
    goal: Tensor,
    pose: bool,
    tols: Tols,
    fk_batch: torch.Size | None,
    out: tuple[Tensor, Tensor, Tensor] | None = None,
) -> IKSolutions:
    """Joint values, wrapping and limits, FK validation and NaN masking of raw branches.

    Args:
        robot: The robot.
        br: The branches, each tensor (*br.shape, B) or broadcastable to it.
        const: ``theta + offset`` per joint, float or (B,).
        lim: Joint limits, n pairs.
        goal: World targets as the first three rows of flattened 4x4 transforms, (B, 12).
        pose: Whether the rotation is checked as well.
        tols: Tolerances ``(pos_tol, rot_tol)``; ``rot_tol`` also snaps joint values onto
            their limits.
        fk_batch: See :func:`_fk_ok`.
        out: Optional ``(q, valid, infinite)`` buffers, (B, k, n), (B, k), (B,), to write the
            result into.

    Returns:
        The solutions with ``q`` (B, k, n).
    """
    qs: list[Tensor] = []
    cand: Tensor | None = br.real
    for i, th in enumerate(br.theta):
        qi, oki = _wrap(th if _zero(const[i]) else th - const[i], lim[i][0], lim[i][1], tols[1])
        qs.append(qi)
        if oki is not None:
            cand = oki if cand is None else cand & oki
    B = goal.shape[0]
    full = (*br.shape, B)
    k = math.prod(br.shape)
    if cand is None:
        cand = torch.ones((k, B), dtype=torch.bool, device=goal.device)
    else:
        cand = cand.expand(full).reshape(k, B)
    with torch.no_grad():  # a mask: no graph through the parameters' FK
        qd = [x.detach() for x in qs]
        valid = _fk_ok(robot, qd, full, cand, goal.detach(), pose, tols, fk_batch)
    q = torch.stack([x.expand(full) for x in qs]).reshape(robot.n, k, B)
    if br.infinite is None:
        inf = torch.zeros((B,), dtype=torch.bool, device=q.device)
    else:
        inf = (br.infinite.expand(full).reshape(k, B) & valid).amax(0)
    # NaN where invalid: sqrt(valid - 1) is 0 or NaN (cheaper than torch.where on CPU)
    nan_mask = (valid.to(q.dtype) - 1.0).sqrt_()
    if out is None:
        qo = (q + nan_mask).permute(2, 1, 0).contiguous()
        return IKSolutions(q=qo, valid=valid.t().contiguous(), infinite=inf, branch=br.labels)
    torch.add(q, nan_mask, out=out[0].permute(2, 1, 0))  # straight into the (B, k, n) layout
    out[1].copy_(valid.t())
    out[2].copy_(inf)
    return IKSolutions(q=out[0], valid=out[1], infinite=out[2], branch=br.labels)


def _as_target(x: object, name: str, check: bool) -> Tensor:
    """A target tensor; array-likes that are not tensors become float64."""
    if not isinstance(x, torch.Tensor):
        try:
            x = torch.as_tensor(np.asarray(x, dtype=np.float64))
        except (TypeError, ValueError) as exc:
            raise InputDTypeError(
                f"{name}: expected a numeric array, got {type(x).__name__}"
            ) from exc
    return as_float_tensor(x, name, check=check)  # float32 or float64 (the dtype rule)


def _apply(T: Tensor, p: Tensor) -> Tensor:
    """Transform (B, 3) points by a (4, 4) or (B, 4, 4) transform."""
    if T.dim() == 2:
        return torch.addmm(T[:3, 3], p, T[:3, :3].t())
    return (T[:, :3, :3] @ p.unsqueeze(-1)).squeeze(-1) + T[:, :3, 3]


def _flat_transform(T: Tensor | None, like: Tensor, bshape: torch.Size) -> Tensor | None:
    """A robot transform in the target's dtype: (4, 4) if constant, else (B, 4, 4)."""
    if T is None:
        return None
    T = T.to(dtype=like.dtype, device=like.device)
    if T.dim() == 2:
        return T
    return T.expand(*bshape, 4, 4).reshape(-1, 4, 4)


_LABELS: dict[Family, tuple[str, ...]] = {
    "2r": PLANAR_BRANCHES,
    "3r": PLANAR_BRANCHES,
    "puma": PUMA_BRANCHES,
    "ur": UR_BRANCHES,
}
_FAMILY_NAMES: dict[Family, str] = {
    "2r": "planar 2R",
    "3r": "planar 3R",
    "puma": "PUMA-family arm",
    "ur": "UR-family arm",
}


def _deprecated_tol(
    tol: float | None, pos_tol: float | None, rot_tol: float | None
) -> tuple[float | None, float | None]:
    """``(pos_tol, rot_tol)`` with the deprecated ``tol`` resolved.

    ``tol`` warns, and is an error when given with either of the others.
    """
    if tol is None:
        return pos_tol, rot_tol
    if pos_tol is not None or rot_tol is not None:
        raise InputValueError(
            "tol: deprecated alias of pos_tol and rot_tol; give either tol or "
            "pos_tol/rot_tol, not both"
        )
    warn_renamed("dhkin.ik.analytic", "tol=", "pos_tol= (m) and rot_tol= (rad)", stacklevel=4)
    return tol, tol


def _tolerance(value: float | None, name: str, dtype: torch.dtype) -> float:
    """A positive tolerance, or the dtype's default for None."""
    v = DEFAULT_TOL[dtype] if value is None else float(value)
    if not v > 0.0:
        raise InputValueError(f"{name}: expected a positive tolerance, got {value!r}")
    return v


# ------------------------------------------------------------------------------ public
def analytic(
    robot: DHRobot,
    T_goal: Tensor | None = None,
    *,
    position: Tensor | None = None,
    pos_tol: float | None = None,
    rot_tol: float | None = None,
    check: bool = True,
    tol: float | None = None,
) -> IKSolutions:
    """Every closed-form IK branch of a planar 2R or 3R, a PUMA-family or a UR-family arm.

    Args:
        robot: The robot; its table decides the family (see the module docstring).
        T_goal: Target tool poses in the world frame, (..., 4, 4) (the 2R uses the position).
        position: Position-only targets instead of ``T_goal`` (planar 2R only): (..., 3) in
            the world frame, or (..., 2) in the plane of the arm's base frame (m).
        pos_tol: Position tolerance for validity, m (also the reach tolerance of each
            branch); None for :data:`DEFAULT_TOL` of the target's dtype (1e-9 in float64,
            2e-5 in float32).
        rot_tol: Rotation tolerance for validity, rad (the geodesic angle of Rᵀ R_goal; also
            how far a joint value may lie outside its limits and be snapped onto them); None
            for :data:`DEFAULT_TOL` of the target's dtype.
        check: Check the target for NaN and Inf, and that ``T_goal`` is a rigid transform
            (skipped under ``torch.compile``).
        tol: Deprecated alias that sets both ``pos_tol`` and ``rot_tol`` (a
            ``DeprecationWarning``; giving it with either of them is an error).

    Returns:
        :class:`~dhkin.ik.IKSolutions` with ``q`` (..., k, n) rad (NaN where invalid),
        ``valid`` (..., k), ``infinite`` (...) and the ``k`` labels of ``branch`` (2 for the
        planar arms, 8 for the PUMA and UR families). The dtype and device follow the
        target; ``...`` is the target's batch broadcast with that of batched robot
        parameters.

    Raises:
        NoClosedFormError: If the robot has no closed form here (use :func:`dhkin.ik.solve`).
        InputValueError: If neither or both of ``T_goal`` and ``position`` are given, a
            position target is given for an arm that needs a pose, ``T_goal`` is not a rigid
            transform (rotation block orthonormal with determinant +1 and last row
            ``[0, 0, 0, 1]``, each entry to 1e-6 in float64 and 1e-4 in float32, see
            :func:`dhkin._checks.rigid_tolerance`), a tolerance is not positive, or ``tol``
            is given with ``pos_tol`` or ``rot_tol``.
        InputShapeError: If a target has the wrong shape.
        InputDTypeError: If a target is not float32 or float64.

    Example:
        >>> import dhkin, torch
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=1.0), dhkin.Revolute(a=1.0)])
        >>> sols = dhkin.ik.analytic(arm, position=torch.tensor([1.0, 1.0]))
        >>> sols.branch, sols.valid.tolist()
        (('up', 'down'), [True, True])
    """
    table = _constant_table(robot)
    family = closed_form_family(robot) if table is None else table.family
    pos_tol, rot_tol = _deprecated_tol(tol, pos_tol, rot_tol)
    if (T_goal is None) == (position is None):
        raise InputValueError("T_goal, position: expected exactly one of them")
    if T_goal is not None:
        goal = _as_target(T_goal, "T_goal", check)
        check_last_dims(goal, "T_goal", (4, 4), "homogeneous transforms")
        if check:
            check_rigid(goal, "T_goal", error=InputValueError)
    else:
        if family != "2r":
            raise InputValueError(
                f"position: position-only targets need a planar 2R; {robot.name!r} is a "
                f"{_FAMILY_NAMES[family]} and needs T_goal "
                "(..., 4, 4)"
            )
        goal = _as_target(position, "position", check)
        if goal.dim() == 0 or goal.shape[-1] not in (2, 3):
            raise InputShapeError(
                f"position: expected shape (..., 3) or (..., 2) point targets, got "
                f"{tuple(goal.shape)}"
            )
    tols = (_tolerance(pos_tol, "pos_tol", goal.dtype), _tolerance(rot_tol, "rot_tol", goal.dtype))
    npt = 2 if T_goal is not None else 1  # trailing dimensions of one target
    tail = goal.shape[goal.dim() - npt :]
    pshape = _param_shape(robot) if table is None else _param_shape(robot, frames_only=True)
    bshape = torch.broadcast_shapes(goal.shape[: goal.dim() - npt], pshape)
    B = math.prod(bshape)
    k = 2 if family in ("2r", "3r") else 8
    if B == 0:
        labels = _LABELS[family]
        return IKSolutions(
            q=goal.new_empty((*bshape, k, robot.n)),
            valid=torch.zeros((*bshape, k), dtype=torch.bool, device=goal.device),
            infinite=torch.zeros(bshape, dtype=torch.bool, device=goal.device),
            branch=labels,
        )
    gf = goal.expand(*bshape, *tail).reshape(B, *tail)
    solver = _Solver(robot, family, goal, tols, bshape if len(pshape) else None, table)
    grad = torch.is_grad_enabled() and goal.requires_grad
    if len(pshape) or grad or B <= CHUNK or is_compiling():
        sols = solver(gf)
    else:  # a large batch: blocks that stay in cache, written into one output
        q = torch.empty((B, k, robot.n), dtype=goal.dtype, device=goal.device)
        valid = torch.empty((B, k), dtype=torch.bool, device=goal.device)
        inf = torch.empty((B,), dtype=torch.bool, device=goal.device)
        run_blocks(
            lambda i, j: solver(gf[i:j], (q[i:j], valid[i:j], inf[i:j])), B, CHUNK, goal.device
        )
        sols = IKSolutions(q=q, valid=valid, infinite=inf, branch=solver.labels)
    return IKSolutions(
        q=sols.q.reshape(*bshape, k, robot.n),
        valid=sols.valid.reshape(*bshape, k),
        infinite=sols.infinite.reshape(bshape),
        branch=sols.branch,
    )


class _Solver:
    """The robot's constants in the target's dtype and device, and the solve of a flat block.

    Args:
        robot: The robot.
        family: Its closed-form family.
        goal: The targets (for dtype and device).
        tols: Tolerances ``(pos_tol, rot_tol)``.
        fk_batch: The broadcast batch shape when the robot has batched parameters, else None;
            parameters are then flattened to (B,).
    """

    def __init__(
        self,
        robot: DHRobot,
        family: Family,
        goal: Tensor,
        tols: Tols,
        fk_batch: torch.Size | None,
        table: _Table | None = None,
    ) -> None:
        dtype, device = goal.dtype, goal.device
        self.robot, self.family, self.tols, self.fk_batch = robot, family, tols, fk_batch
        self.lim: list[list[float]] = robot.qlim.tolist() if table is None else table.lim
        self.labels = _LABELS[family]
        bshape = fk_batch if fk_batch is not None else torch.Size()

        def col(name: str) -> tuple[Param, ...]:
            if fk_batch is None and table is not None:
                return table.cols[name]
            t = getattr(robot, name)
            if fk_batch is None:  # constant table: Python floats
                return tuple(float(v) for v in t.detach().reshape(-1, robot.n)[0].tolist())
            t = t.to(dtype=dtype, device=device).expand(*bshape, robot.n).reshape(-1, robot.n)
            return tuple(c.contiguous() for c in t.unbind(-1))  # (B,) each

        theta, offset, d, a, alpha = (col(f) for f in ("theta", "offset", "d", "a", "alpha"))
        self.const: tuple[Param, ...] = tuple(t + o for t, o in zip(theta, offset, strict=True))
        self.d, self.a = d, a
        base = _flat_transform(robot.base, goal, bshape)
        tool = _flat_transform(robot.tool, goal, bshape)
        self.base = base
        self.base_inv = None if base is None else transform_inverse(base, check=False)
        right: Tensor | None = None  # the right factor that strips the tool
        self.tool_p: tuple[Param, Param, Param] | None = None
        if family == "2r":
            if tool is not None:
                tp = tool[..., :3, 3]
                if tp.dim() == 1:
                    self.tool_p = (float(tp[0]), float(tp[1]), float(tp[2]))
                else:
                    self.tool_p = (tp[:, 0], tp[:, 1], tp[:, 2])
            u = a[1] if self.tool_p is None else a[1] + self.tool_p[0]
            w = 0.0 if self.tool_p is None else self.tool_p[1]
            if _close(torch.as_tensor(phypot(u, w)), 0.0):
                raise _no_closed_form(
                    robot, "2R whose tool point lies on joint 2's axis, degenerate"
                )
        elif family == "3r":
            right = None if tool is None else transform_inverse(tool, check=False)
        else:
            # fold the constant Tx(a6) Rx(alpha6) of link 6 into the tool
            if not (_zero(a[5]) and _zero(alpha[5]) and tool is None):
                a6 = torch.as_tensor(a[5], dtype=dtype, device=device)
                al6 = torch.as_tensor(alpha[5], dtype=dtype, device=device)
                zero = torch.zeros_like(a6)
                E6 = dh_standard(zero, zero, a6, al6)
                if tool is not None:
                    E6 = E6 @ tool
                right = transform_inverse(E6, check=False)
            twists = (0, 2, 3, 4) if family == "puma" else (0, 3, 4)
            self.sign = tuple(psgn(alpha[i]) for i in twists)
            # the representative's rotation error is <= 2 sin t5, its position error
            # <= 2 |d6| sin t5
            self.sing_tol = 0.1 * min(tols)
        self.right = right
        # constant base and tool: one (16, 16) map of flattened transforms, kron(A, C^T)
        self.K: Tensor | None = None
        L, R = self.base_inv, right
        if (L is not None or R is not None) and all(M is None or M.dim() == 2 for M in (L, R)):
            eye = torch.eye(4, dtype=dtype, device=device)
            Rt = (eye if R is None else R).t().contiguous()
            self.K = torch.kron(eye if L is None else L, Rt)

    def _strip(self, gf: Tensor) -> Tensor:
        """``base⁻¹ T right`` of (B, 4, 4) targets, as 16 rows (16, B)."""
        B = gf.shape[0]
        if self.K is not None:
            return torch.matmul(self.K, gf.reshape(B, 16).t())
        T = gf
        if self.base_inv is not None:
            T = torch.matmul(self.base_inv, T)
        if self.right is not None:
            T = torch.matmul(T, self.right)
        return T.reshape(B, 16).t().contiguous()

    def __call__(self, gf: Tensor, out: tuple[Tensor, Tensor, Tensor] | None = None) -> IKSolutions:
        """Solve and validate a flat block of targets, (B, 4, 4), (B, 3) or (B, 2).

        Args:
            gf: The targets.
            out: Optional output buffers (see :func:`_finish`).

        Returns:
            The solutions, ``q`` (B, k, n).
        """
        lim, c, d, a, tols = self.lim, self.const, self.d, self.a, self.tols
        tol = tols[0]  # the solvers' reach tolerance, m
        B = gf.shape[0]
        br: Branches
        if self.family == "2r":
            if gf.dim() == 3:
                p = gf[:, :3, 3]
            elif gf.shape[-1] == 3:
                p = gf
            else:  # in-plane coordinates: add the arm's height, then go to the world frame
                h = d[0] + d[1] + (0.0 if self.tool_p is None else self.tool_p[2])
                hB = torch.as_tensor(h, dtype=gf.dtype, device=gf.device).expand(B)
                p = torch.cat((gf, hB.unsqueeze(-1)), dim=-1)
                p = p if self.base is None else _apply(self.base, p)
            goal = p.new_zeros((B, 12))
            goal[:, list(_POS)] = p
            p0 = p if self.base_inv is None else _apply(self.base_inv, p)
            tp = None if self.tool_p is None else (self.tool_p[0], self.tool_p[1])
            br = solve_2r(p0.t(), (c[0], c[1]), (a[0], a[1]), tp, _rep(*lim[0]), tol)
            return _finish(self.robot, br, c, lim, goal, False, tols, self.fk_batch, out)
        goal = gf.reshape(B, 16)[:, :12]
        Tt = self._strip(gf)
        if self.family == "3r":
            br = solve_3r(Tt, (c[0], c[1], c[2]), (a[0], a[1], a[2]), _rep(*lim[0]), tol)
        elif self.family == "puma":
            reps = (_rep(*lim[0]), _rep(*lim[1]), _rep(*lim[3]))
            br = solve_puma(Tt, c, d, a, self.sign, reps, tol, self.sing_tol)
        else:
            br = solve_ur(
                Tt, c, d, a, self.sign, (_rep(*lim[0]), _rep(*lim[1])), tol, self.sing_tol
            )
        return _finish(self.robot, br, c, lim, goal, True, tols, self.fk_batch, out)
