"""A trained learned-IK network with its robot: hypotheses, the best one, and refinement.

:class:`LearnedIK` pairs an :class:`~.model.IKNet` with the robot it was trained on. Its
:meth:`~LearnedIK.solve` returns an :class:`dhkin.ik.IKResult` as the numeric solvers do:
the network's K hypotheses are scored by the FK error (float64), the best one is taken (or,
with ``q_near``, the one nearest ``q_near`` among those almost as good: the branch choice of a
controller), and optionally refined by a few iterations of :func:`dhkin.ik.solve` warm-started
from it.
"""

from __future__ import annotations

import torch

import dhkin
from dhkin import DHRobot
from dhkin.errors import InputShapeError, InputValueError
from dhkin.ik import IKResult

from .loss import reach
from .model import IKNet, Target, encode_target

__all__ = ["LearnedIK"]


class LearnedIK:
    """A learned-IK model: the network and its robot.

    Args:
        robot: The robot the network was trained for.
        net: The trained network.
        info: Free-form facts about the training (steps, seconds, seed...), saved with it.

    Attributes:
        robot: The robot.
        net: The network (float32).
        target: ``"pose"`` or ``"position"``.
        info: The training facts.
    """

    def __init__(self, robot: DHRobot, net: IKNet, info: dict[str, object] | None = None) -> None:
        if net.config.n != robot.n:
            raise InputValueError(
                f"net: expected {robot.n} joints for {robot.name}, got {net.config.n}"
            )
        self.robot = robot
        self.net = net
        self.info: dict[str, object] = dict(info or {})

    @property
    def target(self) -> Target:
        """What the network takes: ``"pose"`` or ``"position"``."""
        return self.net.config.target

    def _goal(self, T_goal: torch.Tensor | None, position: torch.Tensor | None) -> torch.Tensor:
        if (T_goal is None) == (position is None):
            raise InputValueError("T_goal, position: expected exactly one of them")
        if T_goal is not None:
            T = torch.as_tensor(T_goal, dtype=torch.float64)
            if T.shape[-2:] != (4, 4):
                raise InputShapeError(f"T_goal: expected shape (..., 4, 4), got {tuple(T.shape)}")
            return T
        if self.target == "pose":
            raise InputValueError("position: this model takes poses (trained with target='pose')")
        p = torch.as_tensor(position, dtype=torch.float64)
        if p.shape[-1:] != (3,):
            raise InputShapeError(f"position: expected shape (..., 3), got {tuple(p.shape)}")
        T = torch.eye(4, dtype=torch.float64).expand(*p.shape[:-1], 4, 4).clone()
        T[..., :3, 3] = p
        return T

    @torch.no_grad()
    def hypotheses(self, T_goal: torch.Tensor) -> torch.Tensor:
        """The network's joint hypotheses, (..., K, n) float64, for target poses (..., 4, 4)."""
        x = encode_target(torch.as_tensor(T_goal), self.target).float()
        return self.net(x).double()

    @torch.no_grad()
    def solve(
        self,
        T_goal: torch.Tensor | None = None,
        *,
        position: torch.Tensor | None = None,
        q_near: torch.Tensor | None = None,
        branch_slack: float = 0.01,
        refine: int = 0,
        pos_tol: float = 1e-4,
        rot_tol: float = 1e-3,
    ) -> IKResult:
        """IK of targets by the network, optionally refined.

        Args:
            T_goal: Target poses (..., 4, 4); or
            position: target positions (..., 3) m (models trained with ``target="position"``).
            q_near: Joints (..., n): where given, the hypothesis nearest them in joint space is
                taken among those whose error is within ``branch_slack`` of the best one.
            branch_slack: Slack of that choice, in the loss's units (error per reach, and
                0.3 per rad).
            refine: Iterations of :func:`dhkin.ik.solve` warm-started from the chosen
                hypothesis (0: none).
            pos_tol: Position tolerance of ``success``, m.
            rot_tol: Rotation tolerance of ``success``, rad (ignored for position targets).

        Returns:
            :class:`dhkin.ik.IKResult`, float64: ``q`` (..., n) inside the limits;
            ``success``, ``pos_err`` m, ``rot_err`` rad and ``iterations`` (the
            refinement's), each (...).
        """
        T = self._goal(T_goal, position)
        batch = T.shape[:-2]
        Tf = T.reshape(-1, 4, 4)
        hyp = self.hypotheses(Tf)  # (M, K, n)
        Th = self.robot.fk(hyp)
        pos = (Th[..., :3, 3] - Tf[:, None, :3, 3]).norm(dim=-1)
        score = pos / reach(self.robot)
        if self.target == "pose":
            score = score + 0.3 * dhkin.geodesic_angle(Th[..., :3, :3], Tf[:, None, :3, :3])
        if q_near is None:
            pick = score.argmin(dim=-1)
        else:
            near = torch.as_tensor(q_near, dtype=torch.float64).expand(*batch, self.robot.n)
            dist = (hyp - near.reshape(-1, 1, self.robot.n)).norm(dim=-1)
            good = score <= score.min(dim=-1, keepdim=True).values + branch_slack
            pick = torch.where(good, dist, torch.inf).argmin(dim=-1)
        q = hyp[torch.arange(hyp.shape[0]), pick]
        iterations = torch.zeros(q.shape[0], dtype=torch.int64)
        if refine > 0:
            pos_only = self.target == "position"
            res = dhkin.ik.solve(
                self.robot,
                None if pos_only else Tf,
                position=Tf[:, :3, 3] if pos_only else None,
                q0=q,
                seeds=1,
                max_iters=refine,
                restart_after=refine,
                pos_tol=pos_tol,
                rot_tol=rot_tol,
                generator=torch.Generator().manual_seed(0),
                # all warm starts in one block: with more targets than the default block
                # (4096) queued behind it, 10 warm-started iterations reached 1e-4 m on
                # 93.9% of 10,000 PUMA targets instead of 98.1% (and ran slower)
                block=max(4096, q.shape[0]),
            )
            q, iterations = res.q, res.iterations
        Tq = self.robot.fk(q)
        pos_err = (Tq[:, :3, 3] - Tf[:, :3, 3]).norm(dim=-1)
        ok = (pos_err <= pos_tol) & self.robot.within_limits(q)
        if self.target == "pose":
            rot_err = dhkin.geodesic_angle(Tq[:, :3, :3], Tf[:, :3, :3])
            ok = ok & (rot_err <= rot_tol)
        else:  # no goal rotation: measured against the rotation reached
            rot_err = torch.zeros_like(pos_err)
        n = self.robot.n
        return IKResult(
            q=q.reshape(*batch, n),
            success=ok.reshape(batch),
            pos_err=pos_err.reshape(batch),
            rot_err=rot_err.reshape(batch),
            iterations=iterations.reshape(batch),
        )
