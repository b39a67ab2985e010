"""The resolved-rate controller of ``dhkin/Grind-v0``: Jacobian tracking of the offset profile."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

import dhkin
from dhkin.errors import InputValueError

from .controllers import Controller
from .tasks.grind.profile import from_ends, project
from .tasks.grind.reference import offset_trajectory
from .tasks.grind.task import OBS_LAYOUT, GrindTask
from .tasks.grind.tool import DISC_RADIUS

__all__ = ["ResolvedRateController"]

_BEYOND = 0.02
"""How far past B the reference continues (m), so the tool crosses B's end instead of stopping."""


class ResolvedRateController(Controller):
    """Follows the constant-speed trajectory along the profile, offset by the disc radius.

    At each step it rebuilds the workpiece's profile from the observation (A, B, their normals
    and the curvature; :func:`~dhkin_envs.tasks.grind.profile.from_ends`), projects the disc
    centre on it, and takes the sample one control period ahead of that point on the
    constant-speed Cartesian trajectory of the offset profile (:func:`dhkin.trajectory.line` or
    :func:`dhkin.trajectory.arc`, timed at v* by :func:`dhkin.trajectory.follow`; see
    :mod:`dhkin_envs.tasks.grind.reference`). The Cartesian velocity that reaches it in one
    step, ``(p_ref - p) / dt``, becomes joint rates by the damped least-squares resolved rate
    (:func:`dhkin.resolved_rate`, position rows) of the robot model, and the action is those
    rates over ``qdlim``, clipped to [-1, 1]. It sees only the observation and the robot
    model. It keeps no state between calls (the returned state is an empty (B, 0) array).

    Args:
        env: A ``dhkin/Grind-v0`` env (wrapped or not).
        gain: Fraction of the position error corrected per step (1: dead-beat).
        threads: torch's intra-op threads during :meth:`predict` (see
            :class:`~dhkin_envs.Controller`; the batched 2x2 solves run faster on one).

    Example:
        >>> import gymnasium as gym, dhkin_envs
        >>> env = gym.make("dhkin/Grind-v0")
        >>> ctrl = dhkin_envs.ResolvedRateController(env)
        >>> obs, _ = env.reset(seed=0)
        >>> action, _ = ctrl.predict(obs)
        >>> action.shape
        (2,)
    """

    def __init__(
        self, env: gym.Env[Any, Any], *, gain: float = 1.0, threads: int | None = 1
    ) -> None:
        super().__init__(env, threads=threads)
        if not isinstance(self.task, GrindTask):
            raise InputValueError(
                f"env: expected a dhkin/Grind-v0 env, got {type(env.unwrapped).__name__}"
            )
        if not (isinstance(gain, (int, float)) and 0.0 < gain <= 1.0):
            raise InputValueError(f"gain: expected a number in (0, 1], got {gain!r}")
        self.dt = self.task.dt
        self.gain = float(gain)

    def act(
        self, obs: Any, state: np.ndarray | None, episode_start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Actions (B, 2) for observations (B, 35) (unclipped; ``predict`` clips them)."""
        del state, episode_start
        o = torch.from_numpy(np.asarray(obs, dtype=np.float64))

        def part(key: str) -> torch.Tensor:
            return o[:, OBS_LAYOUT[key]]

        prof = from_ends(
            part("a"), part("b"), part("normal_a"), part("normal_b"), part("curvature")[:, 0]
        )
        tool, speed = part("tool"), part("target_speed")[:, 0]
        u = project(prof, tool)
        longer = prof._replace(length=prof.length + _BEYOND)
        ahead = torch.minimum(u + speed * self.dt, longer.length)
        ref = offset_trajectory(longer, ahead, speed, DISC_RADIUS).pose[:, 0, :2, 3]
        v = (ref - tool) * (self.gain / self.dt)
        twist = torch.cat((v, torch.zeros_like(v[:, :1])), -1)
        qd = dhkin.resolved_rate(self.robot, part("q"), twist, which="position")
        return qd.numpy() / self.qdlim, np.zeros((o.shape[0], 0))
