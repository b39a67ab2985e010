"""The resolved-rate controller of ``dhkin/Grind-v0``: Jacobian tracking of the offset profile."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

import dhkin
from dhkin.errors import InputShapeError, InputValueError

from .tasks.grind.profile import from_ends, project
from .tasks.grind.reference import offset_trajectory
from .tasks.grind.task import OBS_DIM, OBS_LAYOUT, GrindTask
from .tasks.grind.tool import DISC_RADIUS

__all__ = ["ResolvedRateController"]

_BEYOND = 0.02
"""How far past B the reference continues (m), so the tool crosses B's end instead of stopping."""


class ResolvedRateController:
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
    model.

    Args:
        env: A ``dhkin/Grind-v0`` env (wrapped or not).
        gain: Fraction of the position error corrected per step (1: dead-beat).

    Example:
        >>> import gymnasium as gym, dhkin_envs
        >>> env = gym.make("dhkin/Grind-v0")
        >>> ctrl = dhkin_envs.ResolvedRateController(env)
        >>> obs, _ = env.reset(seed=0)
        >>> action, _ = ctrl.predict(obs)
        >>> action.shape
        (2,)
    """

    def __init__(self, env: gym.Env[Any, Any], *, gain: float = 1.0) -> None:
        task = getattr(env.unwrapped, "task", None)
        if not isinstance(task, GrindTask):
            raise InputValueError(
                f"env: expected a dhkin/Grind-v0 env, got {type(env.unwrapped).__name__}"
            )
        if not (isinstance(gain, (int, float)) and 0.0 < gain <= 1.0):
            raise InputValueError(f"gain: expected a number in (0, 1], got {gain!r}")
        self.robot = task.robot
        self.dt = task.dt
        self.gain = float(gain)
        self.qdlim = task.joint_limits.qdlim.copy()

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Actions for observations, SB3's signature.

        Args:
            observation: (35,) or (B, 35) observations.
            state: Passed through (the controller has none).
            episode_start: Ignored.
            deterministic: Ignored (the controller is deterministic).

        Returns:
            ``(action, state)``: actions (2,) or (B, 2) float32 in [-1, 1].
        """
        del episode_start, deterministic
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        if obs.shape[-1:] != (OBS_DIM,) or obs.ndim > 2:
            raise InputShapeError(
                f"observation: expected shape ({OBS_DIM},) or (B, {OBS_DIM}), got {obs.shape}"
            )
        o = torch.from_numpy(obs.reshape(-1, OBS_DIM))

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
        action = np.clip(qd.numpy() / self.qdlim, -1.0, 1.0).astype(np.float32)
        return (action[0] if single else action), state
