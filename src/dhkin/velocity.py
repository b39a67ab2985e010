"""Velocity kinematics: tool twists, resolved-rate control and the measures of singularity.

All functions build on the geometric Jacobian of :func:`dhkin.jacobian.jacobian` (rows ``(v, w)``).
``which`` selects its rows: ``"full"`` (6), ``"position"`` (the 3 rows of ``v``) or ``"rotation"``
(the 3 rows of ``w``); with ``m`` rows and ``n`` joints a Jacobian has ``r = min(m, n)`` singular
values.

Singularity measures are computed from singular values (``torch.linalg.svdvals``), so they are 0
rather than NaN at a singularity and have finite gradients everywhere (the gradient of a
singular value is ``u vᵀ``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

import torch

from ._checks import as_float_tensor
from .errors import InputShapeError, InputValueError
from .jacobian import Frame, jacobian

if TYPE_CHECKING:
    from .dh import DHRobot

__all__ = [
    "Which",
    "condition_number",
    "damped_least_squares",
    "is_singular",
    "manipulability",
    "resolved_rate",
    "select_rows",
    "singular_values",
    "tool_twist",
]

Which = Literal["full", "position", "rotation"]
_ROWS = {"full": slice(0, 6), "position": slice(0, 3), "rotation": slice(3, 6)}


def select_rows(J: torch.Tensor, which: Which) -> torch.Tensor:
    """The rows of a geometric Jacobian that ``which`` names.

    Args:
        J: Jacobian, (..., 6, n).
        which: ``"full"``, ``"position"`` or ``"rotation"``.

    Returns:
        (..., 6, n) or (..., 3, n), a view of ``J``.
    """
    if which not in _ROWS:
        raise InputValueError(f"which: expected 'full', 'position' or 'rotation', got {which!r}")
    return J[..., _ROWS[which], :]


def tool_twist(
    robot: DHRobot,
    q: torch.Tensor,
    qd: torch.Tensor,
    *,
    frame: Frame = "base",
    check: bool = True,
) -> torch.Tensor:
    """Twist of the tool for the joint rates ``qd``: ``J(q) qd``.

    Args:
        robot: The robot.
        q: Joint values, (..., n) rad or m.
        qd: Joint rates, (..., n) rad/s or m/s; broadcast against q.
        frame: ``"base"`` (world frame of ``fk``) or ``"tool"``.
        check: Check the inputs for NaN and Inf.

    Returns:
        ``(v, w)``, (..., 6): velocity of the tool point in m/s and angular velocity in rad/s.
    """
    J = jacobian(robot, q, frame=frame, check=check)
    rate = _vector(qd, "qd", robot.n, J, check)
    return (J @ rate.unsqueeze(-1)).squeeze(-1)


def singular_values(
    robot: DHRobot, q: torch.Tensor, *, which: Which = "full", check: bool = True
) -> torch.Tensor:
    """Singular values of the Jacobian's selected rows, in descending order.

    They do not depend on the frame the Jacobian is expressed in.

    Args:
        robot: The robot.
        q: Joint values, (..., n).
        which: ``"full"``, ``"position"`` or ``"rotation"`` rows.
        check: Check q for NaN and Inf.

    Returns:
        (..., min(m, n)), in m/s or rad/s per unit joint rate (mixed for ``"full"``).
    """
    J = select_rows(jacobian(robot, q, check=check), which)
    return torch.linalg.svdvals(J)


def manipulability(
    robot: DHRobot, q: torch.Tensor, *, which: Which = "full", check: bool = True
) -> torch.Tensor:
    """Yoshikawa's manipulability ``sqrt(det(J Jᵀ))`` of the selected rows.

    Computed as the product of the singular values, so it is exactly 0, not NaN, at a
    singularity. With fewer joints than rows (``n < m``), where ``det(J Jᵀ)`` vanishes
    identically, it is the product of the ``n`` singular values, ``sqrt(det(Jᵀ J))``: the volume
    of the velocity ellipsoid in the subspace the joints can reach (``|a1 a2 sin q2|`` for the
    planar 2R's ``"position"`` rows).

    Args:
        robot: The robot.
        q: Joint values, (..., n).
        which: ``"full"``, ``"position"`` or ``"rotation"`` rows.
        check: Check q for NaN and Inf.

    Returns:
        (...), non-negative.
    """
    return singular_values(robot, q, which=which, check=check).prod(dim=-1)


def condition_number(
    robot: DHRobot, q: torch.Tensor, *, which: Which = "full", check: bool = True
) -> torch.Tensor:
    """Condition number ``sigma_max / sigma_min`` of the selected rows.

    Args:
        robot: The robot.
        q: Joint values, (..., n).
        which: ``"full"``, ``"position"`` or ``"rotation"`` rows.
        check: Check q for NaN and Inf.

    Returns:
        (...), at least 1; ``inf`` where the smallest singular value is exactly 0 (with a zero
        gradient there).
    """
    s = singular_values(robot, q, which=which, check=check)
    lo, hi = s[..., -1], s[..., 0]
    ok = lo > 0
    return torch.where(ok, hi / torch.where(ok, lo, torch.ones_like(lo)), math.inf)


def _default_tol(dtype: torch.dtype) -> float:
    return math.sqrt(torch.finfo(dtype).eps)


def is_singular(
    robot: DHRobot,
    q: torch.Tensor,
    *,
    tol: float | None = None,
    which: Which = "full",
    check: bool = True,
) -> torch.Tensor:
    """Whether the selected rows of the Jacobian lose rank: ``sigma_min <= tol``.

    Args:
        robot: The robot.
        q: Joint values, (..., n).
        tol: Threshold on the smallest singular value (m/s or rad/s per unit rate); None for
            the square root of q's machine epsilon (3.5e-4 for float32, 1.5e-8 for float64).
        which: ``"full"``, ``"position"`` or ``"rotation"`` rows.
        check: Check q for NaN and Inf.

    Returns:
        Bool tensor (...).
    """
    s = singular_values(robot, q, which=which, check=check)
    limit = _default_tol(s.dtype) if tol is None else float(tol)
    if not limit >= 0.0:
        raise InputValueError(f"tol: expected a non-negative number, got {tol!r}")
    return s[..., -1] <= limit


def damped_least_squares(
    J: torch.Tensor,
    x: torch.Tensor,
    *,
    damping: float | None = None,
    threshold: float = 0.05,
    max_damping: float | None = None,
) -> torch.Tensor:
    """Damped least-squares solution of ``J qd = x``: ``Jᵀ (J Jᵀ + λ² I)⁻¹ x``.

    With fewer columns than rows the equivalent ``(Jᵀ J + λ² I)⁻¹ Jᵀ x`` is solved, so the
    linear system is always ``min(m, n)`` square. The damping is

    - adaptive (``damping=None``, Chiaverini's rule on the smallest singular value):
      ``λ² = max_damping² (1 - (sigma_min / threshold)²)`` where ``sigma_min < threshold``, and 0
      elsewhere (the exact (pseudo-)inverse). With ``max_damping = threshold`` (the default) the
      gain is bounded everywhere: ``|qd| <= |x| / threshold``;
    - constant (``damping=λ > 0``);
    - none (``damping=0``): the minimum-norm least-squares solution ``pinv(J) x``.

    Args:
        J: Jacobians, (..., m, n).
        x: Right-hand sides, (..., m); broadcast against J.
        damping: None for adaptive, else a constant λ >= 0.
        threshold: Smallest singular value below which the adaptive damping acts (> 0).
        max_damping: The adaptive λ at a singularity; None for ``threshold``.

    Returns:
        (..., n).
    """
    m, n = J.shape[-2:]
    if x.shape[-1:] != (m,):
        raise InputShapeError(f"x: expected shape (..., {m}), got {tuple(x.shape)}")
    batch = torch.broadcast_shapes(J.shape[:-2], x.shape[:-1])
    J = J.expand(*batch, m, n)
    x = x.expand(*batch, m)
    if damping is not None:
        if not damping >= 0.0 or not math.isfinite(damping):
            raise InputValueError(f"damping: expected None or a finite λ >= 0, got {damping!r}")
        if damping == 0.0:
            return (torch.linalg.pinv(J) @ x.unsqueeze(-1)).squeeze(-1)
        lam2 = torch.full((*batch, 1, 1), damping * damping, dtype=J.dtype, device=J.device)
    else:
        lam_max = threshold if max_damping is None else max_damping
        if not threshold > 0.0 or not lam_max > 0.0:
            raise InputValueError(
                f"threshold, max_damping: expected positive numbers, got {threshold!r}, "
                f"{max_damping!r}"
            )
        s_min = torch.linalg.svdvals(J)[..., -1]
        ratio = (s_min / threshold).clamp(max=1.0)
        lam2 = (lam_max * lam_max * (1.0 - ratio * ratio))[..., None, None]
    r = min(m, n)
    eye = torch.eye(r, dtype=J.dtype, device=J.device)
    Jt = J.mT
    if n >= m:
        y = torch.linalg.solve(J @ Jt + lam2 * eye, x.unsqueeze(-1))
        return (Jt @ y).squeeze(-1)
    return torch.linalg.solve(Jt @ J + lam2 * eye, Jt @ x.unsqueeze(-1)).squeeze(-1)


def resolved_rate(
    robot: DHRobot,
    q: torch.Tensor,
    twist: torch.Tensor,
    *,
    damping: float | None = None,
    threshold: float = 0.05,
    max_damping: float | None = None,
    frame: Frame = "base",
    which: Which = "full",
    check: bool = True,
) -> torch.Tensor:
    """Joint rates that produce a tool twist, by damped least squares (Whitney, Nakamura).

    Args:
        robot: The robot.
        q: Joint values, (..., n).
        twist: Desired ``(v, w)``, (..., 6) m/s and rad/s; (..., 3) ``v`` for
            ``which="position"`` or ``w`` for ``"rotation"``. Broadcast against q.
        damping: None for the adaptive damping, else a constant λ >= 0 (0: pseudo-inverse);
            see :func:`damped_least_squares`.
        threshold: Smallest singular value below which the adaptive damping acts.
        max_damping: Adaptive λ at a singularity; None for ``threshold``.
        frame: Frame of ``twist``: ``"base"`` (world frame of ``fk``) or ``"tool"``.
        which: Rows of the Jacobian to track: ``"full"``, ``"position"`` or ``"rotation"``.
        check: Check the inputs for NaN and Inf.

    Returns:
        Joint rates, (..., n) rad/s or m/s. They reproduce ``twist`` exactly where the
        selected rows have full row rank and ``sigma_min >= threshold``.
    """
    J = select_rows(jacobian(robot, q, frame=frame, check=check), which)
    x = _vector(twist, "twist", J.shape[-2], J, check)
    return damped_least_squares(J, x, damping=damping, threshold=threshold, max_damping=max_damping)


def _vector(x: object, name: str, size: int, like: torch.Tensor, check: bool) -> torch.Tensor:
    t = as_float_tensor(x, name, like=like, check=check)
    if t.dim() == 0 or t.shape[-1] != size:
        raise InputShapeError(f"{name}: expected shape (..., {size}), got {tuple(t.shape)}")
    return t.to(dtype=like.dtype, device=like.device)
