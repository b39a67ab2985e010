"""Closed-form IK of the PUMA family (standard D-H, spherical wrist, any signs of the twists).

The family: six revolute joints with ``alpha2 = 0``, ``|alpha1| = |alpha3| = |alpha4| =
|alpha5| = π/2`` (either sign, ``s_i = sin alpha_i``), ``a1 = a4 = a5 = 0`` and ``d5 = 0``; any
``d1 .. d4``, ``d6``, ``a2``, ``a3``, ``theta`` and ``offset``. The constant
``Tx(a6) Rx(alpha6)`` at the end of link 6 is folded into the tool, so ``a6`` and ``alpha6`` are
free as well. Joint angles below are D-H angles ``theta_i`` (table ``theta + offset + q``).

Derivation (frame ``i`` as in :mod:`dhkin.links`):

1. Wrist centre. Frames 4 and 5 share their origin ``p_w``, and link 6 adds ``d6`` along
   ``z5``: ``p_w = p - d6 z5`` with ``z5`` the third column of ``R06``.
2. Shoulder. In frame 1 the wrist centre is ``(X, Y, dl)`` with ``dl = d2 + d3`` (the lateral
   offset), and ``A1`` maps it to ``p_w = Rz(t1) (X, -s1 dl) + (0, 0, d1 + s1 Y)``. Hence
   ``Y = s1 (p_wz - d1)``, ``X = ±sqrt(p_wx² + p_wy² - dl²)`` and
   ``t1 = atan2(p_wy, p_wx) - atan2(-s1 dl, X)``.
3. Elbow. ``(X, Y) = Rz(t2) [(a2, 0) + Rz(t3) (a3, -s3 d4)]``: the planar two-link problem
   with link lengths ``a2`` and ``sqrt(a3² + d4²)`` and the angle ``atan2(-s3 d4, a3)``
   (:func:`dhkin.ik._planar.two_link`).
4. Wrist. ``M = R03ᵀ R06 = Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6)`` has third column
   ``(s5 sin t5 cos t4, s5 sin t5 sin t4, -s4 s5 cos t5)``; so
   ``t5 = atan2(±s4 s5 S, -s4 s5 M22)`` with ``S = |(M02, M12)|`` and
   ``t4 = atan2(±s4 M12, ±s4 M02)``. ``t6`` is then read off
   ``(Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5))ᵀ M = Rz(t6)``, which keeps the pose exact near the
   wrist singularity, where ``t4`` is ill-conditioned.

Branches, in the order of :data:`PUMA_BRANCHES` (``4 shoulder + 2 elbow + wrist``), defined by
the geometry, so that they do not depend on the signs chosen in the table, with ``z0`` up:

- shoulder ``left`` / ``right``: seen from above, the shoulder offset (from the ``z0`` axis to
  the arm's plane) points to the right of the horizontal reach from the arm's plane to the
  wrist centre (``right``: ``s1 dl X > 0``) or to its left; with ``dl = 0``, ``right`` is
  ``s1 X > 0``: the wrist centre lies on the side of ``z0 × z1`` (``z1``: joint 2's axis).
- elbow ``up`` / ``down``: the elbow (origin of frame 2) lies above or below the line from the
  shoulder (origin of frame 1) to the wrist centre, in the arm's plane.
- wrist ``noflip`` / ``flip``: ``s4 s5 sin t5 >= 0`` or ``<= 0``, that is
  ``z4 · (z3 × z5) <= 0`` or ``>= 0`` for the axes of joints 4, 5 and 6; the flip is
  ``(t4 + π, -t5, t6 + π)``.

For Robotics Toolbox's ``Puma560`` these are its ``ikine_a`` configurations ``l/r``, ``u/d``
and ``n/f``.

Singular targets give finite representatives and are flagged ``infinite`` (to within the
tolerance: ``|sin t5| <= tol / 10`` for the wrist, distances below ``tol / 2`` otherwise, so that
the representative still reaches the target):

- wrist (``sin t5 = 0``): ``q4`` is the value inside its limits closest to 0 and ``t6`` takes
  up the rest; the flip branch then equals the no-flip branch;
- shoulder (``dl = 0`` and the wrist centre on ``z0``): ``q1`` as ``q4`` above;
- elbow (``|a2| = sqrt(a3² + d4²)`` and the wrist centre on joint 2's axis): ``q2`` likewise.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import torch

from .._checks import is_compiling
from ._planar import Branches, Param, axpy, pair, psgn, scale, two_link, where_rare

__all__ = ["PUMA_BRANCHES", "Shoulder", "shoulder", "solve_puma", "wrist_point"]

Tensor = torch.Tensor

PUMA_BRANCHES = tuple(
    "-".join(p) for p in itertools.product(("left", "right"), ("up", "down"), ("noflip", "flip"))
)
"""Branch labels of the PUMA family, in order: ``left-up-noflip``, ``left-up-flip``, ..."""


@dataclass(frozen=True)
class Shoulder:
    """Both shoulder branches (``left``, ``right``) of the PUMA and UR families.

    Joint 2's axis is normal to ``z0`` and the arm's plane lies at lateral offset ``dl``
    from ``z0`` along it.

    Attributes:
        X: (2, B) x coordinate of the wrist point in frame 1 (its y coordinate is
            ``s1 (p_z - d1)`` and its z coordinate ``dl``), m.
        t1: (2, B) D-H angle of joint 1, rad.
        real: (B,) bool, or None where it cannot fail: the wrist point lies outside the
            shoulder-offset cylinder (to within ``tol``).
        infinite: (B,) bool, or None where it cannot happen: ``dl = 0`` and the wrist point
            on ``z0``; ``t1`` then holds the representative.
    """

    X: Tensor
    t1: Tensor
    real: Tensor | None
    infinite: Tensor | None


def wrist_point(T06: Tensor, d6: Param) -> tuple[Tensor, Tensor, Tensor]:
    """The point ``d6`` back from the flange along its approach axis z, (B,) each.

    ``T06`` is the flange's target pose in frame 0 as 16 rows of the row-major 4x4 matrix,
    (16, B).
    """
    ax, ay, az = T06[2], T06[6], T06[10]
    return axpy(T06[3], -d6, ax), axpy(T06[7], -d6, ay), axpy(T06[11], -d6, az)


def shoulder(px: Tensor, py: Tensor, dl: Param, s1: Param, rep1: Param, tol: float) -> Shoulder:
    """Solve ``Rz(t1) (X, -s1 dl) = (p_x, p_y)`` for the left and right shoulders.

    Args:
        px, py: The wrist point in frame 0, (B,) m.
        dl: Lateral offset of the arm's plane from ``z0``, along joint 2's axis, m.
        s1: ``sin alpha1`` (±1).
        rep1: ``t1`` returned where the wrist point is on ``z0`` and ``dl = 0``.
        tol: Tolerance in m.

    Returns:
        The branches, in the order of the shoulder labels (see the module docstring).
    """
    g = psgn(dl)
    rxy2 = torch.addcmul(px * px, py, py)
    X = pair(-s1 * g, s1 * g, px) * torch.add(rxy2, -dl * dl).clamp_(min=0.0).sqrt_()
    sdl = s1 * dl
    if isinstance(sdl, float) and sdl == 0.0:
        t1 = torch.atan2(X * py, X * px)
    else:
        t1 = torch.atan2(axpy(X * py, sdl, px), axpy(X * px, -sdl, py))
    real: Tensor | None = None  # wrist point outside the shoulder-offset cylinder
    inf: Tensor | None = None
    h = 0.5 * tol  # so that the representative reaches the target within tol
    if isinstance(dl, float):
        if abs(dl) > h:
            real = rxy2 >= max(abs(dl) - tol, 0.0) ** 2
        else:  # no offset: the waist axis is a singularity
            inf = rxy2 <= h * h
    else:
        real = rxy2 >= (dl.abs() - tol).clamp(min=0.0).square()
        inf = (rxy2 <= h * h) & (dl.abs() <= h)
    if inf is not None:
        t1 = where_rare(inf, rep1, t1)
    return Shoulder(X=X, t1=t1, real=real, infinite=inf)


def solve_puma(
    T06: Tensor,
    const: tuple[Param, ...],
    d: tuple[Param, ...],
    a: tuple[Param, ...],
    sign: tuple[Param, ...],
    rep: tuple[float, float, float],
    tol: float,
    sing_tol: float,
) -> Branches:
    """All eight branches of a PUMA-family arm.

    Args:
        T06: Target pose of the wrist flange ``A1 ... A5 Rz(t6) Tz(d6)`` in frame 0 (base, tool
            and ``Tx(a6) Rx(alpha6)`` stripped), as 16 rows of the row-major 4x4 matrix,
            (16, B) (the last row is not read).
        const: ``theta + offset`` of the six joints, rad.
        d: D-H ``d`` of the six links, m.
        a: D-H ``a`` of the six links, m.
        sign: ``sin alpha`` (±1) of links 1, 3, 4 and 5.
        rep: Joint values of joints 1, 2 and 4 returned at the shoulder, elbow and wrist
            singularities.
        tol: Tolerance in m.
        sing_tol: ``sin t5`` below which the wrist counts as singular (``q4`` is then set to
            its representative, which moves the tool's rotation by up to ``2 sing_tol``).

    Returns:
        Branches of shape ``(2, 2, 2)`` (shoulder, elbow, wrist), each tensor ``(..., B)``.
    """
    s1, s3, s4, s5 = sign
    d1, d2, d3, d4, _, d6 = d
    a2, a3 = a[1], a[2]
    nx, ny, nz = T06[0], T06[4], T06[8]
    ax, ay, az = T06[2], T06[6], T06[10]
    # 1. wrist centre, (B,)
    px, py, pz = wrist_point(T06, d6)
    # 2. shoulder, (2, B): left, right
    dl = d2 + d3
    sh = shoulder(px, py, dl, s1, rep[0] + const[0], tol)
    X, t1, real, inf = sh.X, sh.t1, sh.real, sh.infinite
    # 3. elbow, (2, 2, B): (shoulder, elbow)
    Y = scale(s1, torch.add(pz, -d1))
    ga = psgn(dl) * psgn(a2)
    up = pair(ga, -ga, T06)  # sign of sin(psi) of "up", for left and right
    elbow = torch.stack((up, -up), dim=1)
    el = two_link(X, Y, a2, a3, -s3 * d4, elbow, rep[1] + const[1], tol)
    t2, t3 = el.t1, el.t2
    el_real = el.real.unsqueeze(-2).unsqueeze(-2)
    real = el_real if real is None else real & el_real
    if el.infinite is not None:
        el_inf = el.infinite.unsqueeze(-2).unsqueeze(-2)
        inf = el_inf if inf is None else inf | el_inf
    # 4. wrist: M = R03^T R06, with R06's columns first turned back by t1; (2, 2, B)
    c1, sn1 = t1.cos(), t1.sin()
    nx1 = torch.addcmul(c1 * nx, sn1, ny).unsqueeze(-2)
    ny1 = torch.addcmul(c1 * ny, sn1, nx, value=-1.0).unsqueeze(-2)
    ax1 = torch.addcmul(c1 * ax, sn1, ay).unsqueeze(-2)
    ay1 = torch.addcmul(c1 * ay, sn1, ax, value=-1.0).unsqueeze(-2)
    t23 = t2 + t3
    c23, sn23 = t23.cos(), t23.sin()
    s13, s45 = s1 * s3, s4 * s5
    m00 = torch.addcmul(c23 * nx1, scale(s1, sn23), nz)
    m10 = scale(-s13, ny1)
    m20 = torch.addcmul(scale(s3, sn23) * nx1, scale(-s13, c23), nz)
    m02 = torch.addcmul(c23 * ax1, scale(s1, sn23), az)
    m12 = scale(-s13, ay1)
    m22 = torch.addcmul(scale(s3, sn23) * ax1, scale(-s13, c23), az)
    vx, vy = scale(s4, m02), scale(s4, m12)  # (cos t4, sin t4) times |sin t5|
    s_abs = torch.addcmul(vx * vx, vy, vy).sqrt_()
    sing = s_abs <= sing_tol
    any_sing = is_compiling() or bool(sing.any())
    if any_sing:  # q4 := its representative; t6 below takes up the rest
        rep4 = rep[2] + const[3]
        if isinstance(rep4, float):
            cr, sr = torch.tensor(math.cos(rep4)), torch.tensor(math.sin(rep4))
        else:
            cr, sr = rep4.cos(), rep4.sin()
        w = sing.to(vx)
        vx = torch.addcmul(vx * (1.0 - w), w, cr.to(vx))
        vy = torch.addcmul(vy * (1.0 - w), w, sr.to(vx))
        v_abs = torch.addcmul(vx * vx, vy, vy).sqrt_()
    else:
        v_abs = s_abs
    t4 = torch.atan2(vy, vx)
    c4, sn4 = vx / v_abs, vy / v_abs
    c5, sn5 = scale(-s45, m22), scale(s45, s_abs)
    t5 = torch.atan2(sn5, c5)
    # Rz(t6) = (Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5))^T M, first column
    n00 = torch.addcmul(c5 * torch.addcmul(c4 * m00, sn4, m10), scale(s4, sn5), m20)
    n10 = scale(s45, torch.addcmul(sn4 * m00, c4, m10, value=-1.0))
    t6 = torch.atan2(n10, n00)
    pi = math.pi
    if any_sing:  # the branches coincide at the singularity
        flip_shift = (1.0 - sing.to(t4)) * pi
        t4f, t6f = t4 + flip_shift, t6 + flip_shift
        t5f = t5 * (2.0 * sing.to(t5) - 1.0)
        s_inf = sing.unsqueeze(-2)
        inf = s_inf if inf is None else inf | s_inf
    else:
        t4f, t5f, t6f = t4 + pi, -t5, t6 + pi
    return Branches(
        theta=(
            t1.unsqueeze(-2).unsqueeze(-2),
            t2.unsqueeze(-2),
            t3.unsqueeze(-2),
            torch.stack((t4, t4f), dim=-2),
            torch.stack((t5, t5f), dim=-2),
            torch.stack((t6, t6f), dim=-2),
        ),
        real=real,
        infinite=inf,
        shape=(2, 2, 2),
        labels=PUMA_BRANCHES,
    )
