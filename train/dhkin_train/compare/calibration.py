"""Fitting a controller's D-H lengths to tool poses measured on the real robot, through FK.

The recipe of docs/ik.md ("Calibrating D-H parameters through FK") as a function: joints
drawn inside the limits, the tool poses the real robot reaches there, and the nominal table's
link lengths ``a`` and offsets ``d`` fitted to them by Gauss-Newton (Levenberg-Marquardt
damped) on the pose residual, its Jacobian by autograd through ``fk``. The twists and joint
offsets are kept, so a table with a closed form keeps it.
"""

from __future__ import annotations

import numpy as np
import torch

from dhkin import DHRobot

__all__ = ["calibrate_table"]


def calibrate_table(
    nominal: DHRobot, measured_on: DHRobot, poses: int = 50, seed: int = 0, iterations: int = 20
) -> DHRobot:
    """The nominal table with ``a`` and ``d`` fitted to tool poses measured on a robot.

    Args:
        nominal: The model to correct.
        measured_on: The robot whose tool poses are "measured" (its FK, float64): in a
            comparison, the env's true table.
        poses: Number of measured poses (joints uniform inside the nominal limits).
        seed: Seed of the joint draws.
        iterations: Gauss-Newton steps.

    Returns:
        A new :class:`DHRobot` with float64 ``a`` and ``d`` (m), no autograd graph.
    """
    n = nominal.n
    lim = nominal.qlim.detach().to(torch.float64).numpy()
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -np.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.pi)
    q = torch.from_numpy(np.random.default_rng(seed).uniform(lo, hi, (poses, n)))
    with torch.no_grad():
        target = measured_on.fk(q)[:, :3, :].reshape(-1)

    def residual(p: torch.Tensor) -> torch.Tensor:
        T = nominal.replace(a=p[:n], d=p[n:]).fk(q)
        return T[:, :3, :].reshape(-1) - target

    p = torch.cat([nominal.a.detach(), nominal.d.detach()]).to(torch.float64)
    for _ in range(iterations):
        r = residual(p)
        J = torch.autograd.functional.jacobian(residual, p, vectorize=True)
        H = J.T @ J
        step = torch.linalg.solve(H + 1e-9 * torch.eye(2 * n, dtype=p.dtype), J.T @ r)
        p = p - step
        if float(step.abs().max()) < 1e-12:
            break
    return nominal.replace(a=p[:n].clone(), d=p[n:].clone())
