"""Closed-form IK of the UR family (standard D-H, three parallel axes, any signs of the twists).

The family: six revolute joints with ``alpha2 = alpha3 = 0`` (joints 2, 3 and 4 parallel),
``|alpha1| = |alpha4| = |alpha5| = π/2`` (either sign, ``s_i = sin alpha_i``),
``a1 = a4 = a5 = 0`` and non-zero ``a2``, ``a3``; any ``d1 .. d6``, ``theta`` and ``offset``.
The Universal Robots UR3, UR5 and UR10 (and their e-series) have this structure, as do other
arms with a "UR" wrist. The constant ``Tx(a6) Rx(alpha6)`` at the end of link 6 is folded into
the tool, so ``a6`` and ``alpha6`` are free as well. Joint angles below are D-H angles
``theta_i`` (table ``theta + offset + q``); ``t234 = t2 + t3 + t4``. Frames 1, 2 and 3 share
the direction of their z axes, ``z1 = z2 = z3``.

Derivation (frame ``i`` as in :mod:`dhkin.links`; after the derivation of K. P. Hawkins,
"Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms", 2013, written here
for a general table of the family):

1. Wrist point. Link 6 adds ``d6`` along ``z5``: ``o5 = p - d6 z5``, with ``z5`` the third
   column ``a`` of ``R06``.
2. Shoulder. Every origin after frame 1 lies in planes normal to ``z1``; ``o5`` in frame 1 is
   ``(X, Y, dl)`` with the lateral offset ``dl = d2 + d3 + d4`` (``d5`` runs along ``z4``,
   which is normal to ``z1``). As for the PUMA (:func:`dhkin.ik._puma.shoulder`),
   ``Y = s1 (o5z - d1)``, ``X = ±sqrt(o5x² + o5y² - dl²)`` and
   ``t1 = atan2(o5y, o5x) - atan2(-s1 dl, X)``.
3. Wrist 2. With ``M = R01ᵀ R06 = Rz(t234) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6)``, the third
   row of ``M`` is ``(s4 sin t5 cos t6, -s4 sin t5 sin t6, -s4 s5 cos t5)``; its last entry is
   ``z1 · z5``. So ``cos t5 = -s4 s5 (z1 · z5)`` and ``|sin t5| = |z1 × z5|``.
4. Wrist 1 direction. ``z4`` is normal to ``z1`` (``z3``) and to ``z5``, so
   ``z4 = w (z1 × z5) / |z1 × z5|`` with ``w = ±1``, the wrist branch; then
   ``z4 · (z3 × z5) = w |z1 × z5| = -s4 s5 sin t5``, and in frame 1,
   ``z4 = (s4 sin t234, -s4 cos t234, 0)`` gives ``t234``.
5. Elbow. ``o4 = o5 - d5 z4``: in frame 1 the planar point ``(X, Y) - d5 (z4x, z4y)``, which
   joints 2 and 3 reach as the planar two-link problem with link lengths ``a2`` and ``a3``
   (:func:`dhkin.ik._planar.two_link`); ``t4 = t234 - t2 - t3``.
6. Wrist 3. ``t6`` is read off ``(Rz(t234) Rx(alpha4) Rz(t5) Rx(alpha5))ᵀ M = Rz(t6)``, which
   keeps the rotation exact near the wrist singularity.

Branches, in the order of :data:`UR_BRANCHES` (``4 shoulder + 2 wrist + elbow``), with ``z0``
up:

- shoulder ``left`` / ``right``: as for the PUMA family (:mod:`dhkin.ik._puma`), with the
  wrist point ``o5`` in place of the wrist centre: seen from above, the shoulder offset (from
  the ``z0`` axis to the arm's plane) points to the right of the horizontal reach from the
  arm's plane to ``o5`` (``right``: ``s1 dl X > 0``; with ``dl = 0``, ``s1 X > 0``).
- wrist ``wristup`` / ``wristdown``: ``z4 · (z3 × z5) <= 0`` or ``>= 0`` for the axes of joints
  4, 5 and 6 (the PUMA's ``noflip`` / ``flip`` condition); for a positive ``d5``, ``wristup``
  puts ``o4`` (on joint 5's axis) on the side of ``z3 × z5`` from ``o5``. For ``ur5.yaml``
  (``s4 = 1``, ``s5 = -1``, zero ``theta`` and ``offset``) ``wristup`` is ``sin q5 <= 0``.
  The two wrist branches differ in ``o4`` by ``2 d5``, so they differ in joints 2 to 4 too.
- elbow ``elbowup`` / ``elbowdown``: the elbow (origin of frame 2) lies above or below the line
  from the shoulder (origin of frame 1) to ``o3`` (on joint 4's axis), in the arm's plane.
  The label is the turning sense of the elbow, ``sin t3``'s sign (a fixed sign per shoulder
  branch, as for the PUMA), so that it never changes inside the workspace; "above" holds as
  stated wherever ``o3`` and ``o5`` lie on the same side of the vertical through the
  shoulder in the arm's plane, which fails only within ``|d5|`` of it.

Singular targets give finite representatives and are flagged ``infinite`` (to within the
tolerance, as for the PUMA):

- wrist (``sin t5 = 0``: the tool axis ``z5`` parallel to the shoulder axes): joints 2, 3, 4
  and 6 are parallel and a one-parameter family of solutions moves ``o4`` on the circle of
  radius ``|d5|`` about ``o5`` in the arm's plane. The representatives put ``o4`` at the
  distance from joint 2's axis nearest to the middle of the elbow's reach,
  ``max(|a2|, |a3|)``, that the circle allows, so that they exist wherever any member does;
  ``wristup`` and ``wristdown`` hold the two such points, mirror images about the line from
  joint 2's axis to ``o5`` (with ``d5 = 0``, or ``o5`` on joint 2's axis, ``z4`` is taken
  along that line, or along frame 1's x axis). ``t6`` takes up the rest.
- shoulder (``dl = 0`` and ``o5`` on ``z0``): ``q1`` is the value inside its limits closest
  to 0. Unlike the PUMA's, this representative can miss a target that other values of
  ``q1`` reach, since ``z4``, and with it ``o4``, turns with ``q1``; it needs a table without
  lateral offset, which no UR arm is;
- elbow (``|a2| = |a3|`` and ``o3`` on joint 2's axis): ``q2`` likewise.
"""

from __future__ import annotations

import itertools

import torch

from .._checks import is_compiling
from ._planar import Branches, Param, axpy, pabs, pair, psgn, scale, two_link
from ._puma import shoulder, wrist_point

__all__ = ["UR_BRANCHES", "solve_ur"]

Tensor = torch.Tensor

UR_BRANCHES = tuple(
    "-".join(p)
    for p in itertools.product(
        ("left", "right"), ("wristup", "wristdown"), ("elbowup", "elbowdown")
    )
)
"""Branch labels of the UR family, in order: ``left-wristup-elbowup``,
``left-wristup-elbowdown``, ``left-wristdown-elbowup``, ..."""


def _singular_z4(
    X: Tensor, Y: Tensor, w: Tensor, a2: Param, a3: Param, d5: Param
) -> tuple[Tensor, Tensor]:
    """In-plane direction of ``z4`` (frame 1) of the wrist-singular representatives.

    Args:
        X, Y: The wrist point ``o5`` in the plane of frame 1, (2, 1, B) m.
        w: (1, 2, 1) the sign of the placement, per wrist branch.
        a2, a3: D-H ``a`` of links 2 and 3, m.
        d5: D-H ``d`` of link 5, m.

    Returns:
        ``(ux, uy)``, each (2, 2, B), a unit vector.
    """
    r = torch.hypot(X, Y)
    tiny = torch.finfo(X.dtype).tiny
    on_axis = r <= tiny
    ex = torch.where(on_axis, 1.0, X / r.clamp(min=tiny))
    ey = torch.where(on_axis, 0.0, Y / r.clamp(min=tiny))
    mid = torch.maximum(torch.as_tensor(pabs(a2)), torch.as_tensor(pabs(a3))).to(X)
    # |o5 - d5 u|² = r² - 2 r d5 cos(gamma) + d5² = mid², as near as the circle allows
    den = (2.0 * d5) * r
    num = r * r + d5 * d5 - mid * mid
    ok = den.abs() > tiny
    cg = torch.where(ok, num / torch.where(ok, den, 1.0), 1.0).clamp(-1.0, 1.0)
    sg = w * (1.0 - cg * cg).clamp(min=0.0).sqrt()
    return cg * ex - sg * ey, sg * ex + cg * ey


def solve_ur(
    T06: Tensor,
    const: tuple[Param, ...],
    d: tuple[Param, ...],
    a: tuple[Param, ...],
    sign: tuple[Param, ...],
    rep: tuple[float, float],
    tol: float,
    sing_tol: float,
) -> Branches:
    """All eight branches of a UR-family arm.

    Args:
        T06: Target pose of the flange ``A1 ... A5 Rz(t6) Tz(d6)`` in frame 0 (base, tool and
            ``Tx(a6) Rx(alpha6)`` stripped), as 16 rows of the row-major 4x4 matrix, (16, B)
            (the last row is not read).
        const: ``theta + offset`` of the six joints, rad.
        d: D-H ``d`` of the six links, m.
        a: D-H ``a`` of the six links, m.
        sign: ``sin alpha`` (±1) of links 1, 4 and 5.
        rep: Joint values of joints 1 and 2 returned at the shoulder and elbow singularities.
        tol: Tolerance in m.
        sing_tol: ``|sin t5|`` below which the wrist counts as singular (``t234`` is then
            set by the representative's rule, which moves the tool's rotation by up to
            ``2 sing_tol``).

    Returns:
        Branches of shape ``(2, 2, 2)`` (shoulder, wrist, elbow), each tensor ``(..., B)``.
    """
    s1, s4, s5 = sign
    d1, d2, d3, d4, d5, d6 = d
    a2, a3 = a[1], a[2]
    nx, ny, nz = T06[0], T06[4], T06[8]
    ax, ay, az = T06[2], T06[6], T06[10]
    # 1. wrist point o5, (B,)
    px, py, pz = wrist_point(T06, d6)
    # 2. shoulder, (2, B): left, right
    dl = d2 + d3 + d4
    sh = shoulder(px, py, dl, s1, rep[0] + const[0], tol)
    t1, real, inf = sh.t1, sh.real, sh.infinite
    X = sh.X.unsqueeze(-2)  # (2, 1, B)
    Y = scale(s1, torch.add(pz, -d1))  # (B,)
    # 3. wrist 2, (2, 2, B): (shoulder, wrist); z5 in frame 1 is (ax1, s1 az, -s1 ay1)
    c1, sn1 = t1.cos().unsqueeze(-2), t1.sin().unsqueeze(-2)
    ax1 = torch.addcmul(c1 * ax, sn1, ay)
    ay1 = torch.addcmul(c1 * ay, sn1, ax, value=-1.0)
    h = torch.addcmul(ax1 * ax1, az, az).sqrt_()  # |z1 x z5| = |sin t5|
    w = pair(-1.0, 1.0, T06).unsqueeze(0)  # (1, 2, 1): z4 . (z3 x z5) = w |sin t5|
    s45 = s4 * s5
    c5 = scale(s1 * s45, ay1)  # -s4 s5 (z1 . z5), z1 . z5 = -s1 ay1
    sn5 = scale(-s45, w * h)
    t5 = torch.atan2(sn5, c5)
    # 4. z4 = w (z1 x z5) / |z1 x z5|, in frame 1 (-s1 az, ax1, 0) w / h; (2, 2, B)
    wh = w / h
    ux = scale(-s1, az * wh)
    uy = ax1 * wh
    sing = h <= sing_tol
    any_sing = is_compiling() or bool(sing.any())
    if any_sing:
        vx, vy = _singular_z4(X, Y.expand_as(X), w, a2, a3, d5)
        ux, uy = torch.where(sing, vx, ux), torch.where(sing, vy, uy)
        s_inf = sing.unsqueeze(-2)
        inf = s_inf if inf is None else inf | s_inf
    c234, sn234 = scale(-s4, uy), scale(s4, ux)
    t234 = torch.atan2(sn234, c234)
    # 5. elbow, (2, 2, 2, B): (shoulder, wrist, elbow), on o4 = o5 - d5 z4
    x4 = axpy(X, -d5, ux)
    y4 = axpy(Y.expand_as(X), -d5, uy)
    ga = psgn(dl) * psgn(a2)
    up = pair(ga, -ga, T06)  # sign of sin(psi) of "elbowup", for left and right
    elbow = torch.stack((up, -up), dim=1).unsqueeze(1)  # (2, 1, 2, B or 1)
    el = two_link(x4, y4, a2, a3, 0.0, elbow, rep[1] + const[1], tol)
    t2, t3 = el.t1, el.t2
    t4 = t234.unsqueeze(-2) - t2 - t3
    el_real = el.real.unsqueeze(-2)
    real = el_real if real is None else real & el_real
    if el.infinite is not None:
        el_inf = el.infinite.unsqueeze(-2)
        inf = el_inf if inf is None else inf | el_inf
    # 6. wrist 3: Rz(t6) = (Rz(t234) Rx(alpha4) Rz(t5) Rx(alpha5))^T M, first column,
    # with M's first column n1 = (nx1, s1 nz, -s1 ny1)
    nx1 = torch.addcmul(c1 * nx, sn1, ny)
    ny1 = torch.addcmul(c1 * ny, sn1, nx, value=-1.0)
    vz = scale(-s1, ny1)
    snz = scale(s1, nz)
    ux_ = torch.addcmul(c234 * nx1, sn234, snz)
    uy_ = torch.addcmul(c234 * snz, sn234, nx1, value=-1.0)
    c6 = torch.addcmul(c5 * ux_, scale(s4, sn5), vz)
    sn6 = scale(-s45, uy_)
    t6 = torch.atan2(sn6, c6)
    return Branches(
        theta=(
            t1.unsqueeze(-2).unsqueeze(-2),
            t2,
            t3,
            t4,
            t5.unsqueeze(-2),
            t6.unsqueeze(-2),
        ),
        real=real,
        infinite=inf,
        shape=(2, 2, 2),
        labels=UR_BRANCHES,
    )
