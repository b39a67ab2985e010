"""Tasks: each environment's dynamics, observation, reward, success and goal sampling, once.

See :mod:`dhkin_envs.tasks._base` for the interface and how to write a new task.
"""

from __future__ import annotations

from ._base import RANDOMIZABLE as RANDOMIZABLE
from ._base import RobotLike as RobotLike
from ._base import State as State
from ._base import Task as Task
from ._base import Transition as Transition
from ._base import resolve_robot as resolve_robot
from ._base import validate_action as validate_action
from ._dynamics import JointLimits as JointLimits
from ._dynamics import integrate_joints as integrate_joints
from .grind import GrindState as GrindState
from .grind import GrindTask as GrindTask
from .reach import ReachGoalTask as ReachGoalTask
from .reach import ReachState as ReachState
from .reach import ReachTask as ReachTask
from .reach import rotation_error as rotation_error
from .reach import rotation_matrix as rotation_matrix

__all__ = [
    "RANDOMIZABLE",
    "GrindState",
    "GrindTask",
    "JointLimits",
    "ReachGoalTask",
    "ReachState",
    "ReachTask",
    "RobotLike",
    "State",
    "Task",
    "Transition",
    "integrate_joints",
    "resolve_robot",
    "rotation_error",
    "rotation_matrix",
    "validate_action",
]
