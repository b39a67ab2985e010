"""Collision geometry and sampling-based motion planning in joint space.

- :mod:`~dhkin.planning.geometry`: obstacles (:class:`Sphere`, :class:`Box`, :class:`HalfSpace`)
  and exact, batched, differentiable segment distances.
- :mod:`~dhkin.planning.collision`: the robot as link capsules, :func:`distance`,
  :func:`in_collision`, self-collision, and :class:`CollisionModel` for fast repeated queries.
- :func:`plan`: RRT-Connect with batched, certified edge checks, shortcut smoothing and a timed
  trajectory, returning a :class:`PlanResult`.
"""

from ._result import PlanResult as PlanResult
from .collision import distance as distance
from .collision import in_collision as in_collision
from .collision import link_capsules as link_capsules
from .collision import self_collision_pairs as self_collision_pairs
from .collision import self_distance as self_distance
from .geometry import Box as Box
from .geometry import HalfSpace as HalfSpace
from .geometry import Obstacle as Obstacle
from .geometry import Sphere as Sphere
from .geometry import point_box_distance as point_box_distance
from .geometry import segment_box_distance as segment_box_distance
from .geometry import segment_halfspace_distance as segment_halfspace_distance
from .geometry import segment_segment_distance as segment_segment_distance
from .geometry import segment_sphere_distance as segment_sphere_distance
from .model import CollisionModel as CollisionModel
from .planner import plan as plan

__all__ = [
    "Box",
    "CollisionModel",
    "HalfSpace",
    "Obstacle",
    "PlanResult",
    "Sphere",
    "distance",
    "in_collision",
    "link_capsules",
    "plan",
    "point_box_distance",
    "segment_box_distance",
    "segment_halfspace_distance",
    "segment_segment_distance",
    "segment_sphere_distance",
    "self_collision_pairs",
    "self_distance",
]
