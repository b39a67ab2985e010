"""IK controllers as policies: SB3's ``predict`` over observations and the robot model alone.

Each controller is built from an env, ``Controller(env)``, and reads only what it may: the
observation (which carries the whole task: joints as cos/sin, the goal) and the env's robot
model and control constants (nominal D-H table, limits, ``dt``). No simulator state is read.

``predict(obs, state=None, episode_start=None, deterministic=False) -> (action, state)`` is
SB3's signature, batched over a leading axis (a single observation gives a single action), so
evaluation treats controllers and trained policies alike.

The recurrent ``state`` (B, 2n) of the reach controllers carries the joint velocity of the
previous step's command (after the limits) and its IK target. The joints are read from
the observation's cos/sin, which are exact but fold a joint onto (−π, π], unfolded onto the
turn that the observation's joints scaled to their limits point at (coarse in float32, but
never off by π): +π and −π, and the PUMA flange's ±266°, are told apart at every step.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import dhkin
from dhkin import DHRobot
from dhkin.errors import InputShapeError, InputValueError
from dhkin.threads import torch_threads

from .tasks._base import Task
from .tasks.reach import ReachGoalTask, ReachTask

__all__ = ["AnalyticIKController", "Controller", "NumericIKController"]

_TWO_PI = 2.0 * math.pi


class Controller:
    """Base of the controllers: SB3's ``predict`` around a batched :meth:`act`.

    Args:
        env: The env (wrappers allowed); only its task's robot model, limits, ``dt`` and
            observation layout are used.
        threads: torch's intra-op threads during :meth:`predict` (restored afterwards), as
            :func:`dhkin.ik.solve` takes them; None keeps the current setting. The IK kernels
            are small, and on shared cores a thread team costs far more than it saves (a
            500-episode PUMA batch ran 14x slower with 2 threads than with 1 here).

    Attributes:
        task: The env's task (read for its constants and layout only).
        observation_space: The single-episode observation space the controller reads.
        robot: The nominal robot model.
    """

    def __init__(self, env: gym.Env[Any, Any], *, threads: int | None = 1) -> None:
        self.threads = threads
        task = getattr(env.unwrapped, "task", None)
        if not isinstance(task, Task):
            raise InputValueError(
                f"env: expected a dhkin_envs env, got {type(env.unwrapped).__name__}"
            )
        self.task = task
        self.observation_space = task.observation_space()
        self.robot: DHRobot = task.robot
        jl = task.joint_limits
        self.lower, self.upper = jl.lower, jl.upper
        self.qdlim, self.qddlim = jl.qdlim, jl.qddlim
        self.revolute = np.asarray(self.robot.revolute)
        # joints whose range exceeds 2π: IK solutions have more than one turn inside it
        self.folded = self.revolute & ((self.upper - self.lower) > _TWO_PI + 1e-9)

    # -- SB3 interface ----------------------------------------------------------------------
    def predict(
        self,
        observation: Any,
        state: np.ndarray | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Actions for a batch of observations (SB3's signature).

        Args:
            observation: (B, obs_dim), or a dict of (B, k) arrays; or one unbatched observation.
            state: The state returned by the previous call (B, k), or None.
            episode_start: (B,) bools, True where an episode began with this observation (its
                state entry is then ignored).
            deterministic: Ignored (the controllers are deterministic).

        Returns:
            ``(actions, state)``: (B, n) float32 in [-1, 1] (or (n,) for one observation),
            and the new state (B, k) to pass to the next call.
        """
        del deterministic
        obs, single = self._batched(observation)
        B = next(iter(obs.values())).shape[0] if isinstance(obs, dict) else obs.shape[0]
        starts = np.ones(B, bool) if episode_start is None else np.asarray(episode_start, bool)
        if state is not None:
            state = np.asarray(state, dtype=np.float64).reshape(B, -1)
        with torch_threads(self.threads):
            actions, new_state = self.act(obs, state, starts.reshape(B))
        actions = np.clip(actions, -1.0, 1.0).astype(np.float32)
        return (actions[0], new_state) if single else (actions, new_state)

    def act(
        self, obs: Any, state: np.ndarray | None, episode_start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Batched actions (B, n) and the new state; subclasses implement it."""
        raise NotImplementedError

    def _batched(self, observation: Any) -> tuple[Any, bool]:
        space = self.observation_space
        if isinstance(observation, dict):
            obs = {k: np.asarray(v, dtype=np.float64) for k, v in observation.items()}
            single = obs["observation"].ndim == 1
            return ({k: v[None] for k, v in obs.items()} if single else obs), single
        obs_arr = np.asarray(observation, dtype=np.float64)
        shape = getattr(space, "shape", None)
        if shape is None or obs_arr.shape[-1:] != shape:
            raise InputShapeError(
                f"observation: expected shape (..., {shape and shape[0]}), got {obs_arr.shape}"
            )
        single = obs_arr.ndim == 1
        return (obs_arr[None] if single else obs_arr.reshape(-1, shape[0])), single

    # -- helpers ----------------------------------------------------------------------------
    def joints(self, cos_sin: np.ndarray, fraction: np.ndarray) -> np.ndarray:
        """Joint values (B, n) from observed ``[cos q, sin q]`` (B, 2n) and scaled joints (B, n).

        A revolute joint is its principal angle atan2(sin, cos), exact to the observation's
        rounding, moved by the whole turns that bring it nearest the coarse value the scaled
        joint gives; a prismatic joint is the scaled value itself. Both are clipped to the
        limits.
        """
        n = self.task.n
        lo, hi = self.lower, self.upper
        coarse = lo + (fraction + 1.0) * 0.5 * (hi - lo)
        principal = np.arctan2(cos_sin[:, n:], cos_sin[:, :n])
        turns = np.round((coarse - principal) / _TWO_PI)
        q = np.where(self.revolute, principal + turns * _TWO_PI, coarse)
        return np.clip(q, lo, hi)

    def nearest_turn(self, target: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``target`` with each wide-range joint moved by ±2π, inside the limits, nearest q."""
        best = target.copy()
        for k in (-1.0, 1.0):
            cand = target + k * _TWO_PI
            ok = self.folded & (cand >= self.lower) & (cand <= self.upper)
            closer = np.abs(cand - q) < np.abs(best - q)
            best = np.where(ok & closer, cand, best)
        return best

    def toward(self, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Actions (B, n) driving joints q to ``target`` within one step where the limits allow.

        The velocity is ``min(qdlim, |e| / dt)`` toward the target, and with ``accel_limit``
        also at most ``sqrt(qddlim |e|)``, so the joint can still brake in time.
        """
        e = target - q
        speed = np.minimum(self.qdlim, np.abs(e) / self.task.dt)
        if self.task.accel_limit:
            speed = np.minimum(speed, np.sqrt(self.qddlim * np.abs(e)))
        return np.sign(e) * speed / self.qdlim


class _ReachController(Controller):
    """Shared observation parsing and the control loop of the reach IK controllers."""

    task: ReachTask

    def __init__(self, env: gym.Env[Any, Any], *, threads: int | None = 1) -> None:
        super().__init__(env, threads=threads)
        if not isinstance(self.task, ReachTask):
            raise InputValueError(
                f"env: expected a reach env, got a {type(self.task).__name__} task"
            )

    def parse(self, obs: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(joints q (B, n), goal (B, g))`` from observations (see :meth:`joints`)."""
        n, m = self.task.n, self.task.m
        if isinstance(self.task, ReachGoalTask):
            o, goal = obs["observation"], obs["desired_goal"]
        else:
            o = obs
            goal = o[:, 4 * n + m : 4 * n + 2 * m]
            if self.task.orientation:
                goal = np.concatenate([goal, o[:, 4 * n + 3 * m + 6 :]], -1)
        return self.joints(o[:, : 2 * n], o[:, 2 * n : 3 * n]), goal

    def act(
        self, obs: Any, state: np.ndarray | None, episode_start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve IK for the goal, then step the joints toward the nearest solution.

        The state (B, 2n) holds the joint velocity commanded and the IK target of the previous
        step (which fixes the orientation PUMA position goals keep).
        """
        n = self.task.n
        q, goal = self.parse(obs)
        memory = np.full_like(q, np.nan)
        if state is not None and state.shape[1] == 2 * n:
            memory = np.where(episode_start[:, None], np.nan, state[:, n:])
        target = self.nearest_turn(self.solve(q, goal, memory), q)
        action = self.toward(q, target)
        cmd = np.clip(action, -1.0, 1.0) * self.qdlim
        if self.task.accel_limit and state is not None:
            prev_v = np.where(episode_start[:, None], 0.0, state[:, :n])
            dv = self.qddlim * self.task.dt
            cmd = np.clip(cmd, prev_v - dv, prev_v + dv)
        expected = np.clip(q + cmd * self.task.dt, self.lower, self.upper) - q
        return action, np.concatenate([expected / self.task.dt, target], -1)

    def solve(self, q: np.ndarray, goal: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """Goal joints (B, n) for goals (B, g) from joints q (B, n).

        ``memory`` (B, n) is the previous step's target (NaN rows at an episode's start).
        """
        raise NotImplementedError

    # goal poses and positions as dhkin takes them
    def goal_position(self, q: np.ndarray, goal: np.ndarray) -> torch.Tensor:
        """Goal positions (B, 3) (a planar goal's z is the tool's current z)."""
        p = goal[:, : self.task.m]
        if self.task.m == 2:
            z = self.robot.fk(torch.from_numpy(q))[:, 2, 3].numpy()
            p = np.concatenate([p, z[:, None]], -1)
        return torch.from_numpy(np.ascontiguousarray(p))

    def goal_pose(
        self, q: np.ndarray, goal: np.ndarray, keep: np.ndarray | None = None
    ) -> torch.Tensor:
        """Goal poses (B, 4, 4) at the goal position.

        The orientation is the goal's (``orientation=True``), or else that of FK of ``keep``
        (default q: the tool's current orientation).
        """
        T = self.robot.fk(torch.from_numpy(q if keep is None else keep)).clone()
        m = self.task.m
        T[:, :3, 3] = self.goal_position(q, goal)
        if self.task.orientation:
            c1 = torch.from_numpy(goal[:, m : m + 3])
            c2 = torch.from_numpy(goal[:, m + 3 : m + 6])
            R = torch.stack([c1, c2, torch.linalg.cross(c1, c2)], -1)
            T[:, :3, :3] = dhkin.orthonormalize(R)
        return T

    def nearest_branch(self, q: np.ndarray, sols_q: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """The valid branch (B, n) nearest q in joint space; NaN rows where none is valid."""
        cand = np.stack([self.nearest_turn(sols_q[:, k], q) for k in range(sols_q.shape[1])], 1)
        ok = np.asarray(valid, dtype=bool)
        dist = np.where(ok, np.linalg.norm(np.nan_to_num(cand - q[:, None]), axis=-1), np.inf)
        best = np.argmin(dist, axis=1)
        out = cand[np.arange(len(q)), best]
        some = np.any(ok, axis=1)
        return np.where(some[:, None], out, np.nan)

    def numeric(
        self, q: np.ndarray, goal: np.ndarray, pose: bool, start: np.ndarray | None = None
    ) -> np.ndarray:
        """Numeric IK (:func:`dhkin.ik.solve`) warm-started at ``start`` (default q): (B, n)."""
        gen = torch.Generator().manual_seed(0)
        q0 = torch.from_numpy(np.ascontiguousarray(q if start is None else start))
        if pose:
            target = self.goal_pose(q, goal)
            res = dhkin.ik.solve(self.robot, target, q0=q0, seeds=4, max_iters=30, generator=gen)
        else:
            p = self.goal_position(q, goal)
            res = dhkin.ik.solve(
                self.robot, position=p, q0=q0, seeds=4, max_iters=30, generator=gen
            )
        return res.q.numpy().astype(np.float64)


class AnalyticIKController(_ReachController):
    """Closed-form IK (:func:`dhkin.ik.analytic`) toward the goal, nearest branch first.

    Planar 2R goals use the position-only closed form. PUMA position goals keep the tool's
    current orientation (from FK of the observed joints at the episode's first step, then
    that of the previous target, so the pose solved stays fixed and the branches cannot
    alternate) and solve the pose; where no branch is valid there, the position-only
    numeric IK of :func:`dhkin.ik.solve` takes over. Pose goals (``orientation=True``) solve
    the goal pose, numerically where no branch is valid.

    Args:
        env: A reach env (planar 2R or PUMA-family robot).
        threads: torch threads during ``predict`` (see :class:`Controller`).

    Raises:
        InputValueError: For robots without a closed form for the env's goals.
    """

    def __init__(self, env: gym.Env[Any, Any], *, threads: int | None = 1) -> None:
        super().__init__(env, threads=threads)
        family = dhkin.ik.closed_form_family(self.robot)
        if self.task.planar and family != "2r":
            raise InputValueError(
                f"env: planar position goals have a closed form for a 2R only; {self.robot.name}"
                " needs NumericIKController"
            )

    def solve(self, q: np.ndarray, goal: np.ndarray, memory: np.ndarray) -> np.ndarray:  # noqa: D102
        if self.task.planar:
            sols = dhkin.ik.analytic(self.robot, position=self.goal_position(q, goal))
        else:  # position goals keep the orientation of the previous target (at first: now)
            keep = np.where(np.isnan(memory), q, memory)
            sols = dhkin.ik.analytic(self.robot, self.goal_pose(q, goal, keep))
        target = self.nearest_branch(q, sols.q.numpy(), sols.valid.numpy())
        missing = np.isnan(target).any(axis=-1)
        if missing.any():  # no valid branch: position-only (or pose) numeric IK
            rows = np.flatnonzero(missing)
            target[rows] = self.numeric(q[rows], goal[rows], pose=self.task.orientation)
        return target


class NumericIKController(_ReachController):
    """Numeric IK (:func:`dhkin.ik.solve`, warm-started at the observed joints) toward the goal.

    Position goals are solved position-only; pose goals as poses.

    Args:
        env: A reach env (any robot).
        threads: torch threads during ``predict`` (see :class:`Controller`).
    """

    def solve(self, q: np.ndarray, goal: np.ndarray, memory: np.ndarray) -> np.ndarray:  # noqa: D102
        start = np.where(np.isnan(memory), q, memory)  # the previous solution: no jumps
        return self.numeric(q, goal, pose=self.task.orientation, start=start)
