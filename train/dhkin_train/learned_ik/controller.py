"""Learned IK acting in the reach envs, as :class:`dhkin_envs.AnalyticIKController` does.

Every step: an IK solution for the goal from the network (the hypothesis nearest the observed
joints among the nearly best ones, optionally refined by :func:`dhkin.ik.solve`), then the
joint-velocity command toward it of the shared reach-controller loop. Position goals of
robots with a pose model keep the orientation of the previous step's target (at an
episode's first step, the tool's current one), so the pose solved stays fixed, as the
analytic controller keeps it for the PUMA. With refinement on, where that pose is out of
reach (the refined solve fails), position-only numeric IK warm-started from the network's
answer takes over, as the analytic controller falls back where no branch is valid; without
refinement the network's answer is used as it is.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from dhkin.errors import InputValueError
from dhkin_envs.controllers import _ReachController

from .solver import LearnedIK

__all__ = ["LearnedIKController"]


class LearnedIKController(_ReachController):
    """A learned-IK model as a reach controller with SB3's ``predict``.

    Args:
        env: A reach env whose robot has the model robot's joints (the controller uses the
            env's nominal robot for the goal poses and the model for IK).
        model: The trained :class:`~.solver.LearnedIK`.
        refine: Iterations of :func:`dhkin.ik.solve` after the network (0: the network alone,
            no fallback).
        threads: torch threads during ``predict`` (see :class:`dhkin_envs.Controller`).

    Raises:
        InputValueError: When the model's robot does not fit the env, or a position model
            meets pose goals.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        model: LearnedIK,
        *,
        refine: int = 0,
        threads: int | None = 1,
    ) -> None:
        super().__init__(env, threads=threads)
        if model.robot.n != self.robot.n:
            raise InputValueError(
                f"model: expected a model of a {self.robot.n}-joint robot, got {model.robot.n}"
            )
        if model.target == "position" and self.task.orientation:
            raise InputValueError("model: pose goals need a model trained with target='pose'")
        self.model = model
        self.refine = int(refine)

    def solve(self, q: np.ndarray, goal: np.ndarray, memory: np.ndarray) -> np.ndarray:  # noqa: D102
        near = torch.from_numpy(q)
        if self.model.target == "position":
            res = self.model.solve(
                position=self.goal_position(q, goal), q_near=near, refine=self.refine
            )
        else:  # position goals keep the orientation of the previous target (at first: now)
            keep = np.where(np.isnan(memory), q, memory)
            T = self.goal_pose(q, goal, keep)
            res = self.model.solve(T, q_near=near, refine=self.refine)
        target = res.q.numpy().astype(np.float64)
        if self.refine > 0 and self.model.target == "pose" and not self.task.orientation:
            missed = np.flatnonzero(~res.success.numpy())
            if missed.size:  # the kept orientation is out of reach there: position-only IK
                target[missed] = self.numeric(
                    q[missed], goal[missed], pose=False, start=target[missed]
                )
        return target
