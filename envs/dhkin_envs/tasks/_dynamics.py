"""Kinematic joint-velocity control: the one integrator every task steps its joints with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dhkin import DHRobot

from .._xp import Array, ArrayNamespace

__all__ = ["JointLimits", "integrate_joints"]


@dataclass(frozen=True)
class JointLimits:
    """A robot's limits as the integrator uses them (float64 NumPy, converted per namespace).

    Attributes:
        lower: Lower joint limits, (n,) rad or m (``-pi`` for a continuous revolute joint).
        upper: Upper joint limits, (n,) (``pi`` for a continuous revolute joint).
        qdlim: Velocity limits, (n,) rad/s or m/s; ``1.0`` where the table sets none.
        qddlim: Acceleration limits, (n,) rad/s² or m/s²; ``inf`` where the table sets none.
    """

    lower: np.ndarray
    upper: np.ndarray
    qdlim: np.ndarray
    qddlim: np.ndarray

    @classmethod
    def of(cls, robot: DHRobot) -> JointLimits:
        """The limits of ``robot``'s table.

        A continuous joint (``qlim=None``) samples its start and goal in [-pi, pi] but is not
        clipped there (it keeps its real value). A missing ``qdlim`` means 1 rad/s (or m/s)
        per unit action.
        """
        lim = robot.qlim.numpy().copy()
        qd = robot.qdlim.numpy().copy()
        qd[~np.isfinite(qd)] = 1.0
        return cls(lim[:, 0], lim[:, 1], qd, robot.qddlim.numpy().copy())

    def sample_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The box start and goal joints are drawn uniformly from: the limits, or [-pi, pi]."""
        lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        return lo, hi


def integrate_joints(
    xp: ArrayNamespace,
    q: Array,
    qd: Array,
    action: Array,
    limits: tuple[Array, Array, Array, Array],
    dt: float,
    accel_limit: bool,
) -> tuple[Array, Array]:
    """One step of kinematic joint-velocity control.

    The action, already in [-1, 1] (:meth:`Task.step` clips it), scales the velocity
    limits: ``qd_cmd = a * qdlim``. With ``accel_limit`` the commanded velocity moves at most
    ``qddlim * dt`` from the previous velocity. Joints integrate by explicit Euler over ``dt``
    and are clipped to their limits; they never wrap. The returned velocity is the one
    realised, ``(q_new - q) / dt``, so a joint stopped at a limit has velocity 0.

    Args:
        xp: Array namespace.
        q: Joints, (B, n) rad or m.
        qd: Previous realised joint velocities, (B, n).
        action: Actions, (B, n) in [-1, 1] (validated and clipped by the caller).
        limits: ``(lower, upper, qdlim, qddlim)`` in ``xp`` arrays, each (n,) (see
            :class:`JointLimits`; infinite lower/upper limits leave a joint unclipped).
        dt: Time step, s.
        accel_limit: Whether to bound the change of velocity by ``qddlim * dt``.

    Returns:
        ``(q_new, qd_new)``, each (B, n).
    """
    lower, upper, qdlim, qddlim = limits
    cmd = action * qdlim
    if accel_limit:
        dv = qddlim * dt
        cmd = xp.clip(cmd, qd - dv, qd + dv)
    q_new = xp.clip_joints(q + cmd * dt, lower, upper)
    return q_new, (q_new - q) / dt
