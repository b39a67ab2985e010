"""dhkin_envs: Gymnasium environments on dhkin robots (reaching, grinding).

Importing the package registers the environments in the ``dhkin`` namespace::

    import gymnasium as gym
    import dhkin_envs

    env = gym.make("dhkin/PlanarReach-v0")

Each env is a view (:class:`TaskEnv`) of one batched task definition in :mod:`dhkin_envs.tasks`.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from . import tasks as tasks
from ._single import TaskEnv as TaskEnv
from .controllers import AnalyticIKController as AnalyticIKController
from .controllers import Controller as Controller
from .controllers import NumericIKController as NumericIKController
from .controllers_grind import ResolvedRateController as ResolvedRateController
from .grind import GrindEnv as GrindEnv
from .reach import PlanarReachEnv as PlanarReachEnv
from .reach import PlanarReachGoalEnv as PlanarReachGoalEnv
from .reach import PumaReachEnv as PumaReachEnv
from .reach import PumaReachGoalEnv as PumaReachGoalEnv

__all__ = [
    "ENV_IDS",
    "AnalyticIKController",
    "Controller",
    "GrindEnv",
    "NumericIKController",
    "PlanarReachEnv",
    "PlanarReachGoalEnv",
    "PumaReachEnv",
    "PumaReachGoalEnv",
    "ResolvedRateController",
    "TaskEnv",
    "tasks",
]

_ENVS: dict[str, tuple[str, int]] = {
    # id: (entry point, max_episode_steps)
    "dhkin/PlanarReach-v0": ("dhkin_envs.reach:PlanarReachEnv", 100),
    "dhkin/PumaReach-v0": ("dhkin_envs.reach:PumaReachEnv", 200),
    "dhkin/PlanarReachGoal-v0": ("dhkin_envs.reach:PlanarReachGoalEnv", 100),
    "dhkin/PumaReachGoal-v0": ("dhkin_envs.reach:PumaReachGoalEnv", 200),
    "dhkin/Grind-v0": ("dhkin_envs.grind:GrindEnv", 750),  # 0.2 m at 0.02 m/s + 50%, dt 0.02
}

ENV_IDS: tuple[str, ...] = tuple(_ENVS)
"""The registered ids."""

for _id, (_entry, _steps) in _ENVS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point=_entry,
            max_episode_steps=_steps,
            # the torch vector env of each id: dhkin_envs.vector.<Name>VectorEnv for <Name>Env
            vector_entry_point=f"dhkin_envs.vector:{_entry.split(':')[1][:-3]}VectorEnv",
        )
