"""Reaching envs: ``dhkin/PlanarReach-v0``, ``dhkin/PumaReach-v0`` and their HER goal forms.

Each is a :class:`~dhkin_envs.TaskEnv` over :class:`~dhkin_envs.tasks.ReachTask` (or
:class:`~dhkin_envs.tasks.ReachGoalTask`); the classes only set the task and its arguments.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from dhkin.errors import InputValueError

from ._single import TaskEnv
from ._xp import NUMPY
from .tasks._base import RobotLike
from .tasks.reach import ReachGoalTask, ReachTask, RewardType

__all__ = ["PlanarReachEnv", "PlanarReachGoalEnv", "PumaReachEnv", "PumaReachGoalEnv"]


class _ReachEnv(TaskEnv):
    """Shared tolerance accessors of the reach envs."""

    task: ReachTask

    @property
    def rotation_tolerance(self) -> float:
        """Orientation success threshold, rad (settable; used with ``orientation=True``)."""
        return self.task.rotation_tolerance

    @rotation_tolerance.setter
    def rotation_tolerance(self, value: float) -> None:
        if not (isinstance(value, (int, float)) and value > 0):
            raise InputValueError(f"rotation_tolerance: expected a positive number, got {value!r}")
        self.task.rotation_tolerance = float(value)


class _GoalMixin(_ReachEnv):
    """``compute_reward`` of the goal envs (HER)."""

    task: ReachGoalTask

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> np.ndarray:
        """The reward of achieved and desired goals, vectorised for HER relabelling.

        Args:
            achieved_goal: (..., g) goal vectors (``obs["achieved_goal"]``), float32 or float64.
            desired_goal: (..., g) goal vectors (``obs["desired_goal"]``).
            info: Ignored (SB3's ``HerReplayBuffer`` passes a list of dicts).

        Returns:
            (...) float array in the goals' dtype: the step reward the env returned for these
            goals, exactly.
        """
        del info
        a, d = np.asarray(achieved_goal), np.asarray(desired_goal)
        g = self.task.goal_dim
        if a.shape[-1:] != (g,) or d.shape[-1:] != (g,):
            raise InputValueError(
                f"achieved_goal, desired_goal: expected shape (..., {g}), got {a.shape} and "
                f"{d.shape}"
            )
        if not np.issubdtype(a.dtype, np.floating):
            a = a.astype(np.float64)
        if not np.issubdtype(d.dtype, np.floating):
            d = d.astype(np.float64)
        return np.asarray(self.task.goal_reward(NUMPY, a, d))


class PlanarReachEnv(_ReachEnv):
    """Reach a goal point in the plane with a 2-link planar arm (``dhkin/PlanarReach-v0``).

    ## Description
    The planar 2R arm of the course (``planar2r``: a1 = a2 = 0.5 m, joints in [-π, π]) moves
    its tool point, the end of link 2, to a goal in the x-y plane. Control is kinematic: the
    action sets joint velocities. Goals are the FK of uniform random joints, so every goal is
    reachable.

    ## Action Space
    ``Box(-1, 1, (n,), float32)``: joint velocity as a fraction of the table's ``qdlim``
    (3 rad/s), integrated over ``dt`` and clipped to the joint limits (joints never wrap);
    values outside [-1, 1] are clipped.

    | Num | Action                       | Min | Max | Unit      |
    |-----|------------------------------|-----|-----|-----------|
    | 0   | shoulder velocity / qdlim    | -1  | 1   | 1         |
    | 1   | elbow velocity / qdlim       | -1  | 1   | 1         |

    ## Observation Space
    ``Box((14,), float32)`` (4n + 6 for an n-joint planar arm), bounded: 1 for cos, sin, scaled
    joints and actions, the reach (1.1 m) for points, twice it for differences:

    | Num    | Observation                                     | Unit |
    |--------|-------------------------------------------------|------|
    | 0-1    | cos q                                           | 1    |
    | 2-3    | sin q                                           | 1    |
    | 4-5    | q scaled to the limits (-1 lower, 1 upper)      | 1    |
    | 6-7    | last action (clipped)                           | 1    |
    | 8-9    | tool x, y                                       | m    |
    | 10-11  | goal x, y                                       | m    |
    | 12-13  | goal - tool                                     | m    |

    The scaled joints tell +π from -π, which cos and sin cannot: a goal behind a limit needs
    the arm to go the long way round.

    ## Rewards
    ``-|goal - tool| - action_cost * |a|²`` per step (dense).

    ## Starting State
    Joints uniform inside the limits, velocity zero; the goal is the FK of uniform joints,
    redrawn while it is already within ``success_tolerance`` of the tool.

    ## Episode End
    Truncation after 100 steps (the registered ``max_episode_steps``). With
    ``terminate_on_success=True`` the episode terminates at the first success; by default it
    runs on, so the final step shows whether the policy holds the goal. ``info`` holds
    ``is_success`` (distance <= ``success_tolerance``) and ``pos_err`` (m) at every step; the
    episode's success is the final step's.

    ## Arguments
    ```python
    gymnasium.make("dhkin/PlanarReach-v0", robot="planar2r", dt=0.05, success_tolerance=0.05,
                   action_cost=0.01, terminate_on_success=False, accel_limit=False,
                   robot_randomization=None, render_mode=None)
    ```

    | Parameter              | Default      | Description                                        |
    |------------------------|--------------|----------------------------------------------------|
    | `robot`                | `"planar2r"` | built-in name, YAML path or `dhkin.DHRobot` (planar) |
    | `dt`                   | `0.05`       | control period, s                                  |
    | `success_tolerance`    | `0.05`       | success distance, m (settable on the env)          |
    | `action_cost`          | `0.01`       | weight of the action penalty                       |
    | `terminate_on_success` | `False`      | end the episode at the first success               |
    | `accel_limit`          | `False`      | bound the velocity change per step by `qddlim`     |
    | `robot_randomization`  | `None`       | `{field: std}` per-episode D-H perturbation (m, rad) |
    | `render_mode`          | `None`       | `None` or `"rgb_array"`                            |

    ## Version History
    * v0: Initial version (before the first release, the observation gained the joints scaled
      to their limits).
    """

    def __init__(
        self,
        robot: RobotLike = "planar2r",
        *,
        dt: float = 0.05,
        success_tolerance: float = 0.05,
        action_cost: float = 0.01,
        terminate_on_success: bool = False,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
        render_mode: str | None = None,
    ) -> None:
        task = ReachTask(
            robot,
            planar=True,
            dt=dt,
            max_episode_steps=100,
            success_tolerance=success_tolerance,
            action_cost=action_cost,
            terminate_on_success=terminate_on_success,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        super().__init__(task, render_mode=render_mode)


class PumaReachEnv(_ReachEnv):
    """Reach a goal position (optionally a pose) with the PUMA 560 (``dhkin/PumaReach-v0``).

    ## Description
    The course's PUMA 560 (``puma560``) moves its tool point, the flange centre, to a goal
    position in space; with ``orientation=True`` the tool must also match a goal orientation.
    Control is kinematic: the action sets joint velocities. Goals are FK poses of uniform
    random joints, so every goal is reachable.

    ## Action Space
    ``Box(-1, 1, (6,), float32)``: joint velocities as fractions of the table's ``qdlim``
    (180 deg/s for joints 1-3, 300 deg/s for the wrist), integrated over ``dt`` and clipped to
    the joint limits (joints never wrap); values outside [-1, 1] are clipped.

    | Num | Action                     | Min | Max | Unit |
    |-----|----------------------------|-----|-----|------|
    | 0-5 | joint i velocity / qdlim_i | -1  | 1   | 1    |

    ## Observation Space
    ``Box((33,), float32)``, or ``(45,)`` with ``orientation=True``, bounded (1 for cos, sin,
    scaled joints, actions and rotation columns, the reach for points):

    | Num   | Observation                                        | Unit |
    |-------|----------------------------------------------------|------|
    | 0-5   | cos q                                              | 1    |
    | 6-11  | sin q                                              | 1    |
    | 12-17 | q scaled to the limits (-1 lower, 1 upper)         | 1    |
    | 18-23 | last action (clipped)                              | 1    |
    | 24-26 | tool position                                      | m    |
    | 27-29 | goal position                                      | m    |
    | 30-32 | goal - tool                                        | m    |
    | 33-38 | tool rotation, columns 1-2 (`orientation=True`)    | 1    |
    | 39-44 | goal rotation, columns 1-2 (`orientation=True`)    | 1    |

    ## Rewards
    ``-pos_err - rotation_weight * rot_err - action_cost * |a|²`` per step (the rotation term
    with ``orientation=True`` only; ``rot_err`` is the geodesic angle, rad).

    ## Starting State
    Joints uniform inside the limits, velocity zero; the goal is the FK of uniform joints,
    redrawn while it is already reached at the start.

    ## Episode End
    Truncation after 200 steps (the registered ``max_episode_steps``). With
    ``terminate_on_success=True`` the episode terminates at the first success; by default it
    runs on. ``info`` holds ``is_success`` (``pos_err <= success_tolerance``, and with
    orientation ``rot_err <= rotation_tolerance``), ``pos_err`` (m) and with orientation
    ``rot_err`` (rad) at every step; the episode's success is the final step's.

    ## Arguments
    ```python
    gymnasium.make("dhkin/PumaReach-v0", robot="puma560", orientation=False, dt=0.05,
                   success_tolerance=0.05, rotation_tolerance=0.1, action_cost=0.01,
                   rotation_weight=0.5, terminate_on_success=False, accel_limit=False,
                   robot_randomization=None, render_mode=None)
    ```

    | Parameter              | Default     | Description                                       |
    |------------------------|-------------|---------------------------------------------------|
    | `robot`                | `"puma560"` | built-in name, YAML path or `dhkin.DHRobot`       |
    | `orientation`          | `False`     | goals are poses (position and orientation)        |
    | `dt`                   | `0.05`      | control period, s                                 |
    | `success_tolerance`    | `0.05`      | success distance, m (settable on the env)         |
    | `rotation_tolerance`   | `0.1`       | success angle, rad (settable on the env)          |
    | `action_cost`          | `0.01`      | weight of the action penalty                      |
    | `rotation_weight`      | `0.5`       | weight of the orientation error, per rad          |
    | `terminate_on_success` | `False`     | end the episode at the first success              |
    | `accel_limit`          | `False`     | bound the velocity change per step by `qddlim`    |
    | `robot_randomization`  | `None`      | `{field: std}` per-episode D-H perturbation       |
    | `render_mode`          | `None`      | `None` or `"rgb_array"`                           |

    ## Version History
    * v0: Initial version (before the first release, the observation gained the joints scaled
      to their limits).
    """

    def __init__(
        self,
        robot: RobotLike = "puma560",
        *,
        orientation: bool = False,
        dt: float = 0.05,
        success_tolerance: float = 0.05,
        rotation_tolerance: float = 0.1,
        action_cost: float = 0.01,
        rotation_weight: float = 0.5,
        terminate_on_success: bool = False,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
        render_mode: str | None = None,
    ) -> None:
        task = ReachTask(
            robot,
            planar=False,
            orientation=orientation,
            dt=dt,
            max_episode_steps=200,
            success_tolerance=success_tolerance,
            rotation_tolerance=rotation_tolerance,
            action_cost=action_cost,
            rotation_weight=rotation_weight,
            terminate_on_success=terminate_on_success,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        super().__init__(task, render_mode=render_mode)


class PlanarReachGoalEnv(_GoalMixin):
    """Goal-conditioned planar reaching for HER (``dhkin/PlanarReachGoal-v0``).

    ## Description
    :class:`PlanarReachEnv`'s task (the same dynamics, goals and success) with dict
    observations and a reward computed from goals alone, so SB3's ``HerReplayBuffer`` can
    relabel goals through :meth:`compute_reward`.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``, as in :class:`PlanarReachEnv`.

    ## Observation Space
    ``Dict`` of float32 boxes:

    | Key             | Shape | Content                          | Unit |
    |-----------------|-------|----------------------------------|------|
    | `observation`   | (8,)  | cos q, sin q, q scaled, last action | 1 |
    | `achieved_goal` | (2,)  | tool x, y                        | m    |
    | `desired_goal`  | (2,)  | goal x, y                        | m    |

    ## Rewards
    ``compute_reward(obs["achieved_goal"], obs["desired_goal"], info)``: with
    ``reward_type="sparse"`` ``-1`` while the distance exceeds ``success_tolerance``, else
    ``0``; with ``"dense"`` minus the distance. The step reward is computed from the float32
    goals of the returned observation, so recomputing it gives the same number exactly.

    ## Starting State
    As in :class:`PlanarReachEnv`.

    ## Episode End
    As in :class:`PlanarReachEnv` (100 steps; ``is_success`` and ``pos_err`` in ``info``).

    ## Arguments
    ```python
    gymnasium.make("dhkin/PlanarReachGoal-v0", reward_type="sparse", robot="planar2r",
                   dt=0.05, success_tolerance=0.05, terminate_on_success=False,
                   accel_limit=False, robot_randomization=None, render_mode=None)
    ```

    | Parameter     | Default    | Description                                  |
    |---------------|------------|----------------------------------------------|
    | `reward_type` | `"sparse"` | `"sparse"` or `"dense"`                      |
    | others        |            | as in :class:`PlanarReachEnv`                |

    ## Version History
    * v0: Initial version (before the first release, the observation gained the joints scaled
      to their limits).
    """

    def __init__(
        self,
        robot: RobotLike = "planar2r",
        *,
        reward_type: RewardType = "sparse",
        dt: float = 0.05,
        success_tolerance: float = 0.05,
        terminate_on_success: bool = False,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
        render_mode: str | None = None,
    ) -> None:
        task = ReachGoalTask(
            robot,
            reward_type=reward_type,
            planar=True,
            dt=dt,
            max_episode_steps=100,
            success_tolerance=success_tolerance,
            terminate_on_success=terminate_on_success,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        super().__init__(task, render_mode=render_mode)


class PumaReachGoalEnv(_GoalMixin):
    """Goal-conditioned PUMA 560 reaching for HER (``dhkin/PumaReachGoal-v0``).

    ## Description
    :class:`PumaReachEnv`'s task (the same dynamics, goals and success) with dict
    observations and a reward computed from goals alone, so SB3's ``HerReplayBuffer`` can
    relabel goals through :meth:`compute_reward`.

    ## Action Space
    ``Box(-1, 1, (6,), float32)``, as in :class:`PumaReachEnv`.

    ## Observation Space
    ``Dict`` of float32 boxes (g = 3, or 9 with ``orientation=True``):

    | Key             | Shape | Content                                                  | Unit |
    |-----------------|-------|----------------------------------------------------------|------|
    | `observation`   | (24,) | cos q, sin q, q scaled, last action                      | 1    |
    | `achieved_goal` | (g,)  | tool position (then rotation columns 1-2 with orientation) | m, 1 |
    | `desired_goal`  | (g,)  | goal position (then rotation columns 1-2 with orientation) | m, 1 |

    ## Rewards
    ``compute_reward(obs["achieved_goal"], obs["desired_goal"], info)``: with
    ``reward_type="sparse"`` ``-1`` until success, else ``0``; with ``"dense"``
    ``-pos_err - rotation_weight * rot_err``. The step reward is computed from the float32
    goals of the returned observation, so recomputing it gives the same number exactly.

    ## Starting State
    As in :class:`PumaReachEnv`.

    ## Episode End
    As in :class:`PumaReachEnv` (200 steps; ``is_success``, ``pos_err`` and with orientation
    ``rot_err`` in ``info``).

    ## Arguments
    ```python
    gymnasium.make("dhkin/PumaReachGoal-v0", reward_type="sparse", robot="puma560",
                   orientation=False, dt=0.05, success_tolerance=0.05,
                   rotation_tolerance=0.1, rotation_weight=0.5, terminate_on_success=False,
                   accel_limit=False, robot_randomization=None, render_mode=None)
    ```

    | Parameter     | Default    | Description                     |
    |---------------|------------|---------------------------------|
    | `reward_type` | `"sparse"` | `"sparse"` or `"dense"`         |
    | others        |            | as in :class:`PumaReachEnv`     |

    ## Version History
    * v0: Initial version (before the first release, the observation gained the joints scaled
      to their limits).
    """

    def __init__(
        self,
        robot: RobotLike = "puma560",
        *,
        reward_type: RewardType = "sparse",
        orientation: bool = False,
        dt: float = 0.05,
        success_tolerance: float = 0.05,
        rotation_tolerance: float = 0.1,
        rotation_weight: float = 0.5,
        terminate_on_success: bool = False,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
        render_mode: str | None = None,
    ) -> None:
        task = ReachGoalTask(
            robot,
            reward_type=reward_type,
            planar=False,
            orientation=orientation,
            dt=dt,
            max_episode_steps=200,
            success_tolerance=success_tolerance,
            rotation_tolerance=rotation_tolerance,
            rotation_weight=rotation_weight,
            terminate_on_success=terminate_on_success,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        super().__init__(task, render_mode=render_mode)
