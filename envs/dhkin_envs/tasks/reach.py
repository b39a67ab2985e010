"""Reaching: move the tool to a goal position (planar or spatial), optionally with orientation.

One definition, :class:`ReachTask`, behind ``dhkin/PlanarReach-v0`` and ``dhkin/PumaReach-v0``;
:class:`ReachGoalTask` is its goal-conditioned form (dict observations, HER rewards) behind
``dhkin/PlanarReachGoal-v0`` and ``dhkin/PumaReachGoal-v0``.

Goal vectors. A goal and the tool's "achieved goal" share one layout, (B, g): the position
(x, y for a planar arm, x, y, z otherwise), followed with ``orientation=True`` by the first two
columns of the rotation matrix, ``(R00, R10, R20, R01, R11, R21)``, so g is 2, 3 or 9.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from gymnasium import spaces

from dhkin.errors import InputValueError

from .._xp import Array, ArrayNamespace
from ._base import RobotLike, State, Task, Transition, _positive, check_weight

__all__ = [
    "ReachGoalTask",
    "ReachState",
    "ReachTask",
    "RewardType",
    "rotation_error",
    "rotation_matrix",
]

RewardType = Literal["sparse", "dense"]

_MAX_REDRAWS = 1000


def rotation_matrix(xp: ArrayNamespace, r6: Array) -> Array:
    """Rotation matrices (..., 3, 3) from their first two columns (..., 6).

    The columns come as ``(R00, R10, R20, R01, R11, R21)``; the third is their cross product
    (no re-orthonormalisation).
    """
    c1, c2 = r6[..., 0:3], r6[..., 3:6]
    return xp.stack([c1, c2, xp.cross(c1, c2)], -1)


def rotation_error(xp: ArrayNamespace, Ra: Array, Rd: Array) -> Array:
    """Geodesic angle between rotation matrices, rad (the angle of ``Raᵀ Rd``).

    With ``M = Raᵀ Rd``, ``cos θ = (tr M − 1) / 2`` and ``sin θ = |vee(M − Mᵀ)| / 2``;
    ``θ = atan2(sin θ, cos θ)`` is accurate everywhere and has finite gradients at 0 and π
    (unlike ``arccos``).

    Args:
        xp: Array namespace.
        Ra: (..., 3, 3) rotations.
        Rd: (..., 3, 3) rotations.

    Returns:
        (...) angles in [0, π].
    """
    M = xp.matmul(xp.mT(Ra), Rd)
    c = (M[..., 0, 0] + M[..., 1, 1] + M[..., 2, 2] - 1.0) * 0.5
    v = xp.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1
    )
    return xp.arctan2(xp.norm(v, -1) * 0.5, c)


@dataclass(frozen=True, eq=False)
class ReachState(State):
    """State of B reach episodes (see :class:`~dhkin_envs.tasks.State` for the base fields).

    Attributes:
        goal: Goals, (B, g) (the module's goal layout).
        achieved: The tool's current goal vector, (B, g).
        goal_rot: With orientation, the goal rotations (B, 3, 3), else None.
        tool_rot: With orientation, the tool rotations (B, 3, 3), else None.
    """

    goal: Array
    achieved: Array
    goal_rot: Array | None = None
    tool_rot: Array | None = None


class ReachTask(Task):
    """Joint-velocity reaching to goals sampled as FK of uniform joints.

    Args:
        robot: Robot name, YAML path or :class:`~dhkin.DHRobot`.
        planar: Whether the arm moves in the base's x-y plane (goals are x, y).
        orientation: Whether goals carry an orientation (spatial arms only).
        dt: Control period, s.
        max_episode_steps: Time limit, steps.
        success_tolerance: Position threshold, m.
        rotation_tolerance: Orientation threshold, rad (``orientation=True``).
        action_cost: Weight of the action penalty ``|a|²`` in the dense reward.
        rotation_weight: Weight of the orientation error (rad) in the dense reward.
        terminate_on_success: End the episode at the first success (default: run on).
        accel_limit: Bound the change of joint velocity per step by ``qddlim``.
        robot_randomization: ``{field: std}`` per-episode D-H perturbation.

    The reward is ``-pos_err - rotation_weight * rot_err - action_cost * |a|²`` (the rotation
    term with ``orientation=True`` only). Success is ``pos_err <= success_tolerance`` (and
    ``rot_err <= rotation_tolerance``), judged at every step and reported in the infos
    ``is_success``, ``pos_err`` (m) and with orientation ``rot_err`` (rad).
    """

    def __init__(
        self,
        robot: RobotLike,
        *,
        planar: bool,
        orientation: bool = False,
        dt: float = 0.05,
        max_episode_steps: int = 100,
        success_tolerance: float = 0.05,
        rotation_tolerance: float = 0.1,
        action_cost: float = 0.01,
        rotation_weight: float = 0.5,
        terminate_on_success: bool = False,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
    ) -> None:
        super().__init__(
            robot,
            dt=dt,
            max_episode_steps=max_episode_steps,
            success_tolerance=success_tolerance,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        if planar and orientation:
            raise InputValueError("orientation: planar reaching has position goals only")
        self.planar = bool(planar)
        self.orientation = bool(orientation)
        self.m = 2 if planar else 3
        self.goal_dim = self.m + (6 if orientation else 0)
        self.rotation_tolerance = _positive(rotation_tolerance, "rotation_tolerance")
        self.action_cost = check_weight(action_cost, "action_cost")
        self.rotation_weight = check_weight(rotation_weight, "rotation_weight")
        self.terminate_on_success = bool(terminate_on_success)

    # -- spaces ---------------------------------------------------------------------------
    @property
    def obs_dim(self) -> int:
        """Length of the flat observation: 4n + 3m (+ 12 with orientation)."""
        return 4 * self.n + 3 * self.m + (12 if self.orientation else 0)

    def goal_bounds(self) -> np.ndarray:
        """Bounds of a goal vector, (g,): the workspace radius for positions, 1 for rotations."""
        r = self.workspace_radius()
        return np.array([r] * self.m + [1.0] * (self.goal_dim - self.m), dtype=np.float32)

    def observation_space(self) -> spaces.Space[Any]:
        """A float32 Box of (obs_dim,); see :meth:`observe` for the layout.

        Bounds: 1 for cos, sin, scaled joints, actions and rotation columns; the workspace radius
        (:meth:`~dhkin_envs.tasks.Task.workspace_radius`) for positions, twice it for goal - tool.
        """
        n, m = self.n, self.m
        r = self.workspace_radius()
        high = [1.0] * (4 * n) + [r] * (2 * m) + [2 * r] * m
        high += [1.0] * (12 if self.orientation else 0)
        h = np.array(high, dtype=np.float32)
        return spaces.Box(-h, h, dtype=np.float32)

    # -- rules ----------------------------------------------------------------------------
    def achieved_goal(self, xp: ArrayNamespace, T: Array) -> Array:
        """The goal vector (B, g) of tool poses T (B, 4, 4)."""
        pos = T[:, : self.m, 3]
        if not self.orientation:
            return pos
        return xp.concat([pos, T[:, :3, 0], T[:, :3, 1]], -1)

    def errors(
        self,
        xp: ArrayNamespace,
        achieved: Array,
        goal: Array,
        rotations: tuple[Array, Array] | None = None,
    ) -> tuple[Array, Array | None]:
        """``(pos_err, rot_err)`` of (..., g) goal vectors, each (...) (m, rad).

        ``rot_err`` is None without orientation. ``rotations``, the achieved and the goal
        rotation matrices (..., 3, 3) where the caller has them, saves rebuilding them from
        the vectors' columns (:func:`rotation_matrix`).
        """
        m = self.m
        pos_err = xp.norm(goal[..., :m] - achieved[..., :m], -1)
        if not self.orientation:
            return pos_err, None
        if rotations is None:
            rotations = (rotation_matrix(xp, achieved[..., m:]), rotation_matrix(xp, goal[..., m:]))
        return pos_err, rotation_error(xp, *rotations)

    def success(self, pos_err: Array, rot_err: Array | None) -> Array:
        """Whether errors are within the tolerances (bool, same shape)."""
        ok = pos_err <= self.success_tolerance
        if rot_err is not None:
            ok = ok & (rot_err <= self.rotation_tolerance)
        return ok

    def reward(
        self, xp: ArrayNamespace, state: ReachState, pos_err: Array, rot_err: Array | None
    ) -> Array:
        """The dense step reward (B,) after a transition into ``state``."""
        r = -pos_err - self.action_cost * xp.sum(state.action * state.action, -1)
        if rot_err is not None:
            r = r - self.rotation_weight * rot_err
        return r

    # -- episodes -------------------------------------------------------------------------
    def reset(self, rngs: Sequence[np.random.Generator], xp: ArrayNamespace) -> ReachState:
        """Start joints uniform in the limits, then goals as FK of uniform joints.

        A goal already reached at the start (within the tolerances) is redrawn from the same
        episode's generator.
        """
        fields = self.start(rngs, xp)
        robot = fields["robot"]
        T0 = xp.fk(robot, fields["q"])
        achieved = self.achieved_goal(xp, T0)
        qg = np.stack([self.draw_joints(rng) for rng in rngs])
        for _ in range(_MAX_REDRAWS):
            Tg = xp.fk(robot, xp.asarray(qg))
            goal = self.achieved_goal(xp, Tg)
            rot = (T0[:, :3, :3], Tg[:, :3, :3]) if self.orientation else None
            bad = np.flatnonzero(xp.to_numpy(self.success(*self.errors(xp, achieved, goal, rot))))
            if bad.size == 0:
                return ReachState(
                    goal=goal,
                    achieved=achieved,
                    goal_rot=rot[1] if rot else None,
                    tool_rot=rot[0] if rot else None,
                    **fields,
                )
            for i in bad.tolist():
                qg[i] = self.draw_joints(rngs[i])
        raise InputValueError(  # pragma: no cover - needs a tolerance covering the workspace
            f"success_tolerance: every goal drawn in {_MAX_REDRAWS} tries was reached at the start"
        )

    def transition(self, state: State, action: Array) -> Transition:
        """Integrate the joints, then reward the distance to the goal."""
        assert isinstance(state, ReachState)
        xp = state.xp
        q, qd = self.move(state, action)
        T = xp.fk(state.robot, q)
        achieved = self.achieved_goal(xp, T)
        rot = (T[:, :3, :3], state.goal_rot) if self.orientation else None
        new = ReachState(
            xp=xp,
            robot=state.robot,
            limits=state.limits,
            q=q,
            qd=qd,
            action=action,
            goal=state.goal,
            achieved=achieved,
            goal_rot=state.goal_rot,
            tool_rot=rot[0] if rot else None,
        )
        pos_err, rot_err = self.errors(xp, achieved, state.goal, rot)
        ok = self.success(pos_err, rot_err)
        info = {"is_success": ok, "pos_err": pos_err}
        if rot_err is not None:
            info["rot_err"] = rot_err
        terminated = ok if self.terminate_on_success else xp.zeros_bool(ok.shape)
        return Transition(new, self.step_reward(xp, new, pos_err, rot_err), terminated, info)

    def step_reward(
        self, xp: ArrayNamespace, state: ReachState, pos_err: Array, rot_err: Array | None
    ) -> Array:
        """The reward the transition returns (the dense :meth:`reward` here)."""
        return self.reward(xp, state, pos_err, rot_err)

    def observe(self, state: State) -> Array | dict[str, Array]:
        """``[cos q, sin q, q scaled, last action, tool, goal, goal - tool]``, (B, obs_dim).

        ``q scaled`` is :meth:`~dhkin_envs.tasks.Task.joint_fraction` (-1 at the lower limit, 1
        at the upper); tool and goal are positions (m). With orientation the tool's and the
        goal's rotation columns follow, 6 values each.
        """
        assert isinstance(state, ReachState)
        xp, m = state.xp, self.m
        tool, goal = state.achieved[:, :m], state.goal[:, :m]
        joints = [xp.cos(state.q), xp.sin(state.q), self.joint_fraction(state), state.action]
        parts = [*joints, tool, goal, goal - tool]
        if self.orientation:
            parts += [state.achieved[:, m:], state.goal[:, m:]]
        return xp.concat(parts, -1)

    def scene(self, state: State, index: int = 0) -> dict[str, Any]:
        """The base scene (:meth:`Task.scene`) plus the goal.

        Added keys: ``"planar"`` (bool), ``"goal"`` (m,) position (m = 2 or 3),
        ``"goal_rotation"`` (3, 3) or None, ``"success_tolerance"`` (m).
        """
        assert isinstance(state, ReachState)
        out = super().scene(state, index)
        goal = state.xp.to_numpy(state.goal)[index]
        rot = None if state.goal_rot is None else state.xp.to_numpy(state.goal_rot)[index]
        out.update(
            planar=self.planar,
            goal=goal[: self.m],
            goal_rotation=rot,
            success_tolerance=self.success_tolerance,
        )
        return out


class ReachGoalTask(ReachTask):
    """:class:`ReachTask` with dict observations and HER rewards.

    Observations: ``observation`` = ``[cos q, sin q, q scaled, last action]`` (B, 4n),
    ``achieved_goal`` and ``desired_goal`` (B, g). The step reward is :meth:`goal_reward` of
    the very goals the observation hands out (rounded to the observation dtype), so
    recomputing it from a stored observation gives the same number.

    Args:
        robot: See :class:`ReachTask` (and its other arguments).
        reward_type: ``"sparse"``: ``-1`` until success, then ``0``; ``"dense"``:
            ``-pos_err - rotation_weight * rot_err``.
        **kwargs: The other :class:`ReachTask` arguments.
    """

    def __init__(
        self, robot: RobotLike, *, reward_type: RewardType = "sparse", **kwargs: Any
    ) -> None:
        super().__init__(robot, **kwargs)
        if reward_type not in ("sparse", "dense"):
            raise InputValueError(f"reward_type: expected 'sparse' or 'dense', got {reward_type!r}")
        self.reward_type: RewardType = reward_type

    def observation_space(self) -> spaces.Space[Any]:
        """``Dict(observation (4n,), achieved_goal (g,), desired_goal (g,))``, float32."""
        ones = np.ones(4 * self.n, dtype=np.float32)
        g = self.goal_bounds()
        return spaces.Dict(
            {
                "observation": spaces.Box(-ones, ones, dtype=np.float32),
                "achieved_goal": spaces.Box(-g, g, dtype=np.float32),
                "desired_goal": spaces.Box(-g, g, dtype=np.float32),
            }
        )

    def goal_reward(self, xp: ArrayNamespace, achieved: Array, desired: Array) -> Array:
        """HER reward of goal vectors (..., g) -> (...), in their dtype."""
        pos_err, rot_err = self.errors(xp, achieved, desired)
        if self.reward_type == "dense":
            r = -pos_err
            if rot_err is not None:
                r = r - self.rotation_weight * rot_err
            return r
        ok = self.success(pos_err, rot_err)
        return xp.where(ok, pos_err * 0.0, pos_err * 0.0 - 1.0)

    def step_reward(
        self, xp: ArrayNamespace, state: ReachState, pos_err: Array, rot_err: Array | None
    ) -> Array:
        """:meth:`goal_reward` of the observation's (rounded) goals."""
        return self.goal_reward(xp, xp.obs_cast(state.achieved), xp.obs_cast(state.goal))

    def observe(self, state: State) -> Array | dict[str, Array]:
        """``{"observation", "achieved_goal", "desired_goal"}`` (see the class docstring)."""
        assert isinstance(state, ReachState)
        xp = state.xp
        q = state.q
        obs = xp.concat([xp.cos(q), xp.sin(q), self.joint_fraction(state), state.action], -1)
        return {"observation": obs, "achieved_goal": state.achieved, "desired_goal": state.goal}
