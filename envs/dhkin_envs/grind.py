"""The grinding env ``dhkin/Grind-v0``.

A :class:`~dhkin_envs.TaskEnv` over :class:`~dhkin_envs.tasks.grind.GrindTask`; the class only
sets the task, its arguments and the documentation.
"""

from __future__ import annotations

from collections.abc import Mapping

from ._single import TaskEnv
from .tasks._base import RobotLike
from .tasks.grind.task import GOUGE_TOLERANCE, MIN_REMOVED, GrindTask

__all__ = ["GrindEnv"]


class GrindEnv(TaskEnv):
    """Grind a 2 mm layer off a workpiece from A to B at a target speed (``dhkin/Grind-v0``).

    ## Description
    The course's grinding scenario. The planar 2R arm (``planar2r``: a1 = a2 = 0.5 m) carries a
    grinding tool: a straight shank of 10 cm along link 2 with a disc of radius 1 cm at its
    end, centred at the tool point, in the arm's plane. Each episode draws a workpiece below
    the arm (x along the base's x axis, the workpiece on the -y side): a surface from A to B,
    10 to 20 cm long, every point 0.45 to 0.85 m from the base, its outward normal facing the
    arm; flat (normal +y), inclined (tilted 15 to 45 degrees) or a convex arc (radius 0.05 to
    0.5 m). A 2 mm layer of material lies on it, held as a height field of about 1 mm cells.
    The disc cuts every cell under it down to its lower edge. The task: move the disc from A
    to B at the target speed v* (drawn from [0.02, 0.10] m/s), removing the layer without
    cutting more than 0.5 mm into the workpiece and without touching it with the links (the
    table's radius, 3 cm) or the shank (radius 5 mm). Only the disc may touch it. A workpiece
    is kept only when the tool can follow the whole path elbow up with every capsule clear
    (checked by analytic IK along the path at the draw).

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: joint velocity as a fraction of ``qdlim`` (3 rad/s),
    integrated over dt = 0.02 s and clipped to the joint limits (joints never wrap); values
    outside [-1, 1] are clipped.

    | Num | Action                       | Min | Max | Unit |
    |-----|------------------------------|-----|-----|------|
    | 0   | shoulder velocity / qdlim    | -1  | 1   | 1    |
    | 1   | elbow velocity / qdlim       | -1  | 1   | 1    |

    ## Observation Space
    ``Box(-inf, inf, (35,), float32)``:

    | Num   | Observation                                                    | Unit |
    |-------|----------------------------------------------------------------|------|
    | 0-1   | joints q                                                       | rad  |
    | 2-3   | last action (clipped)                                          | 1    |
    | 4-5   | disc centre (tool point) x, y                                  | m    |
    | 6-7   | disc centre velocity over the last step                        | m/s  |
    | 8     | progress s in [0, 1]: the disc centre's foot on the path / L   | 1    |
    | 9-10  | A                                                              | m    |
    | 11-12 | B                                                              | m    |
    | 13-14 | outward unit normal at A                                       | 1    |
    | 15-16 | outward unit normal at B                                       | 1    |
    | 17    | curvature 1 / radius (0 for flat and inclined workpieces)      | 1/m  |
    | 18    | target speed v*                                                | m/s  |
    | 19-34 | remaining material height above the profile, every 5 mm ahead  | m    |

    The heights are sampled 5, 10, ..., 80 mm ahead of the disc centre's foot along the path
    (0 beyond B; negative where the workpiece was cut into). A, B, the normals and the
    curvature fix the profile (:func:`dhkin_envs.tasks.grind.profile.from_ends`).

    ## Rewards
    The sum of five terms, each normalised to about [-1, 1] per step and weighted by a
    constructor argument; each (unweighted) is in ``info["reward_<name>"]``:

    | Term         | Per step                                                     | Weight |
    |--------------|--------------------------------------------------------------|--------|
    | `removal`    | area removed / (layer x v* x dt), clipped to [0, 1]          | 1.0    |
    | `speed`      | -min(abs(speed - v*) / v*, 1)                                | 0.5    |
    | `gouge`      | -min(depth of the disc below the profile / 0.5 mm, 1)        | 1.0    |
    | `collision`  | -1 when a link or the shank touches the workpiece            | 10.0   |
    | `smoothness` | -abs(a - a_prev)² / (4 n)                                    | 0.1    |

    ## Starting State
    The disc centre 1 cm above A along the normal (its edge on the profile), elbow up, at
    rest; the layer untouched except under the disc.

    ## Episode End
    Terminates when the disc centre's foot passes B (progress s >= 1), or at a collision (a
    failure). Truncation after 750 steps (the longest path at the slowest v*, plus 50%).
    Success, judged at the end: B reached, at least 95% of the layer's area between A and B
    removed, no gouge (nothing cut more than ``success_tolerance`` = 0.5 mm below the profile)
    and no collision. ``info`` at every step: ``is_success``, ``pos_err`` (distance of the disc
    centre from its target path, m), ``path_rms`` (m) and ``speed_rms`` (m/s) so far,
    ``removed_fraction``, ``max_gouge`` (m), ``collisions`` (count), ``progress`` and the reward
    terms.

    ## Arguments
    ```python
    gymnasium.make("dhkin/Grind-v0", robot="planar2r", removal_weight=1.0, speed_weight=0.5,
                   gouge_weight=1.0, collision_weight=10.0, smoothness_weight=0.1,
                   success_tolerance=0.0005, min_removed=0.95, accel_limit=False,
                   robot_randomization=None, render_mode=None)
    ```

    | Parameter             | Default      | Description                                      |
    |-----------------------|--------------|--------------------------------------------------|
    | `robot`               | `"planar2r"` | a planar 2R (name, YAML path or `dhkin.DHRobot`) |
    | `removal_weight`      | `1.0`        | weight of the removal term                       |
    | `speed_weight`        | `0.5`        | weight of the speed error term                   |
    | `gouge_weight`        | `1.0`        | weight of the gouge term                         |
    | `collision_weight`    | `10.0`       | weight of the collision term                     |
    | `smoothness_weight`   | `0.1`        | weight of the action smoothness term             |
    | `success_tolerance`   | `0.0005`     | gouge tolerance, m (settable on the env)         |
    | `min_removed`         | `0.95`       | removed fraction success needs                   |
    | `accel_limit`         | `False`      | bound the velocity change per step by `qddlim`   |
    | `robot_randomization` | `None`       | `{field: std}` per-episode D-H perturbation      |
    | `render_mode`         | `None`       | `None` or `"rgb_array"`                          |

    ## Version History
    * v0: Initial version.
    """

    task: GrindTask

    def __init__(
        self,
        robot: RobotLike = "planar2r",
        *,
        removal_weight: float = 1.0,
        speed_weight: float = 0.5,
        gouge_weight: float = 1.0,
        collision_weight: float = 10.0,
        smoothness_weight: float = 0.1,
        success_tolerance: float = GOUGE_TOLERANCE,
        min_removed: float = MIN_REMOVED,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
        render_mode: str | None = None,
    ) -> None:
        task = GrindTask(
            robot,
            removal_weight=removal_weight,
            speed_weight=speed_weight,
            gouge_weight=gouge_weight,
            collision_weight=collision_weight,
            smoothness_weight=smoothness_weight,
            success_tolerance=success_tolerance,
            min_removed=min_removed,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        super().__init__(task, render_mode=render_mode)
