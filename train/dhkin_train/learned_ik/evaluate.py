"""Held-out evaluation of a learned-IK model: success at three tolerances, median errors, speed.

The targets are FK of uniform joints drawn from a seed that training never uses (training
draws from ``seed``'s generator, the evaluation from :data:`EVAL_SEED` and up). Success at
a tolerance means a position error within it, a rotation error within ten times its value in
rad for pose targets (1 cm with 0.1 rad, 1 mm with 0.01 rad, 0.1 mm with 1e-3 rad, the last
being :func:`dhkin.ik.solve`'s default), and joints inside the limits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import torch

from .loss import sample_targets
from .solver import LearnedIK

__all__ = ["EVAL_SEED", "TOLERANCES", "IKScores", "evaluate_ik", "held_out_targets"]

EVAL_SEED = 1_000_003
"""Seed of the held-out targets (training seeds are small integers)."""

TOLERANCES = (1e-2, 1e-3, 1e-4)
"""Position tolerances of the success rates, m (rotation: ten times the value, rad)."""


@dataclass(frozen=True)
class IKScores:
    """Scores of a learned-IK model on a set of targets.

    Attributes:
        targets: How many.
        success: Success rate at each of :data:`TOLERANCES` (fractions).
        median_pos: Median position error, m.
        median_rot: Median rotation error, rad (0 for position targets).
        us_per_target: Wall-clock microseconds per target of the whole solve (one call).
        refine: Refinement iterations used.
    """

    targets: int
    success: tuple[float, float, float]
    median_pos: float
    median_rot: float
    us_per_target: float
    refine: int

    def line(self) -> str:
        """One human-readable line."""
        s = " ".join(f"{t:g}m {r:.2%}" for t, r in zip(TOLERANCES, self.success, strict=True))
        return (
            f"refine {self.refine:2d}: success {s}; median {self.median_pos * 1e3:.3f} mm, "
            f"{self.median_rot * 180 / torch.pi:.3f} deg; {self.us_per_target:.1f} us/target"
        )


def held_out_targets(model: LearnedIK, count: int, seed: int = EVAL_SEED) -> torch.Tensor:
    """``count`` held-out target poses (count, 4, 4) float64 for the model's robot."""
    gen = torch.Generator().manual_seed(seed)
    return sample_targets(model.robot, count, generator=gen, dtype=torch.float64)[1]


def evaluate_ik(model: LearnedIK, T_goal: torch.Tensor, *, refine: int = 0) -> IKScores:
    """Score ``model`` on target poses (M, 4, 4).

    Args:
        model: The learned-IK model.
        T_goal: Targets (M, 4, 4) (for position models only the positions count).
        refine: Refinement iterations of :meth:`LearnedIK.solve`.

    Returns:
        The :class:`IKScores`.
    """
    position = model.target == "position"
    t0 = time.perf_counter()
    if position:
        res = model.solve(position=T_goal[:, :3, 3], refine=refine)
    else:
        res = model.solve(T_goal, refine=refine)
    sec = time.perf_counter() - t0
    inside = model.robot.within_limits(res.q)
    rates = []
    for tol in TOLERANCES:
        ok = (res.pos_err <= tol) & inside
        if not position:
            ok = ok & (res.rot_err <= 10.0 * tol)
        rates.append(float(ok.double().mean()))
    return IKScores(
        targets=int(T_goal.shape[0]),
        success=(rates[0], rates[1], rates[2]),
        median_pos=float(res.pos_err.median()),
        median_rot=float(res.rot_err.median()),
        us_per_target=sec / T_goal.shape[0] * 1e6,
        refine=refine,
    )
