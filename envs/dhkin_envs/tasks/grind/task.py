"""GrindTask: a planar 2R arm grinds a 2 mm layer off a workpiece from A to B at a target speed.

The rules of ``dhkin/Grind-v0``, written once over the array namespace (NumPy for the single
env, torch for the vector env). The pieces live in their own modules: the workpiece and its
draw (:mod:`.profile`, :mod:`.draw`), the tool (:mod:`.tool`), collisions (:mod:`.collision`)
and the material's height field (:mod:`.material`).

Differentiability of the torch path (for first-order policy optimisation): the joints, the tool
position and velocity, the progress, the height samples of the observation, and the reward terms
for speed error, gouge depth and action smoothness are differentiable almost everywhere (absolute
values and clips have subgradients; a saturated clip has gradient 0). Material removal is a
minimum over the old height and the disc's edge per cell: its gradient flows only through the
cells the disc is cutting at that step, and is 0 for a disc above the material (no gradient
pulls a lifted tool down). The collision term, the termination, success and the counters
(collisions, maximum gouge) are piecewise constant: gradient 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

import dhkin
from dhkin.errors import InputValueError

from ..._xp import Array, ArrayNamespace
from .._base import RobotLike, State, Task, Transition, check_weight, resolve_robot
from . import collision, material, profile
from .draw import SHAPES, draw_workpiece
from .profile import Profile
from .tool import DISC_RADIUS, SHANK_LENGTH, capsule_radii, capsules, with_tool

__all__ = [
    "GOUGE_TOLERANCE",
    "MAX_STEPS",
    "MAX_TARGET_SPEED",
    "MIN_REMOVED",
    "MIN_TARGET_SPEED",
    "OBS_LAYOUT",
    "SAMPLES",
    "SAMPLE_SPACING",
    "GrindState",
    "GrindTask",
]

MIN_TARGET_SPEED = 0.02
"""Slowest target tool speed v*, m/s."""
MAX_TARGET_SPEED = 0.10
"""Fastest target tool speed v*, m/s."""
DT = 0.02
"""Control period, s."""
MAX_STEPS = round(1.5 * material.MAX_LENGTH / MIN_TARGET_SPEED / DT)
"""Registered time limit: the longest path at the slowest speed, plus 50% (750 steps). Each
episode's own limit is its path's length at the slowest speed, plus 50%
(:meth:`GrindTask.time_limit`)."""
GOUGE_TOLERANCE = 0.0005
"""Deepest cut below the profile that is not a gouge, m."""
MIN_REMOVED = 0.95
"""Removed fraction of the layer that success needs."""
SAMPLES = 16
"""Height samples ahead of the tool in the observation."""
SAMPLE_SPACING = 0.005
"""Spacing of the height samples, m."""

OBS_LAYOUT: dict[str, slice] = {
    "q": slice(0, 2),
    "action": slice(2, 4),
    "tool": slice(4, 6),
    "tool_velocity": slice(6, 8),
    "progress": slice(8, 9),
    "a": slice(9, 11),
    "b": slice(11, 13),
    "normal_a": slice(13, 15),
    "normal_b": slice(15, 17),
    "curvature": slice(17, 18),
    "target_speed": slice(18, 19),
    "heights": slice(19, 19 + SAMPLES),
}
"""Where each part of the flat observation sits (35 values)."""
OBS_DIM = 19 + SAMPLES
_MAX_VELOCITY = 10.0
"""Bound of the tool velocity in the observation space, m/s."""


@dataclass(frozen=True, eq=False)
class GrindState(State):
    """State of B grinding episodes (base fields in :class:`~dhkin_envs.tasks.State`).

    Every field is (B, ...) in the namespace's dtype. Attributes:
        start, tangent, normal, curvature, length: The profile (:class:`~.profile.Profile`).
        end, end_normal: B and its outward normal, (B, 2).
        shape: Index into :data:`~.draw.SHAPES` as a float, (B,).
        cell_point, cell_tangent, cell_normal: The cells' frames, (B, C, 2).
        cell_mask: Whether a cell lies on the path (not padding), (B, C) bool.
        cell_width: (B,) m.
        heights: Material heights above the profile, (B, C) m.
        layer_total: Area of the untouched layer from A to B, (B,) m².
        layer_left: Area of the layer still standing, (B,) m².
        target_speed: v*, (B,) m/s.
        tool, tool_velocity: Disc centre (B, 2) m and its velocity over the last step, m/s.
        progress: Unclipped progress ``u / L`` of the disc centre's foot, (B,).
        steps: Steps taken, (B,).
        path_sq, speed_sq: Sums of squared path and speed errors, (B,).
        max_gouge: Deepest cut below the profile so far, (B,) m.
        collisions: Steps with a capsule touching the workpiece, (B,).
    """

    start: Array
    tangent: Array
    normal: Array
    curvature: Array
    length: Array
    end: Array
    end_normal: Array
    shape: Array
    cell_point: Array
    cell_tangent: Array
    cell_normal: Array
    cell_mask: Array
    cell_width: Array
    heights: Array
    layer_total: Array
    layer_left: Array
    target_speed: Array
    tool: Array
    tool_velocity: Array
    progress: Array
    steps: Array
    path_sq: Array
    speed_sq: Array
    max_gouge: Array
    collisions: Array

    @property
    def profile(self) -> Profile:
        """The profiles, batch (B,)."""
        return Profile(self.start, self.tangent, self.normal, self.curvature, self.length)

    @property
    def cells(self) -> material.Cells:
        """The cells."""
        return material.Cells(
            self.cell_point,
            self.cell_tangent,
            self.cell_normal,
            self.cell_mask,
            self.cell_width,
            self.curvature,
        )


class GrindTask(Task):
    """Grinding a layer off a workpiece from A to B with a disc on a planar 2R arm.

    Args:
        robot: A planar 2R without a tool (``"planar2r"``); the shank becomes its tool.
        removal_weight: Weight of the material removed per step.
        speed_weight: Weight of the speed error.
        gouge_weight: Weight of the depth cut below the profile.
        collision_weight: Weight of the collision penalty.
        smoothness_weight: Weight of the change of action.
        success_tolerance: Gouge tolerance, m: a cut deeper than this below the profile is a
            gouge (default 0.5 mm).
        min_removed: Removed fraction success needs (default 0.95).
        accel_limit: Bound each step's change of joint velocity by ``qddlim``.
        robot_randomization: ``{field: std}`` per-episode D-H perturbation.

    Attributes:
        robot: The arm with the shank as its tool (``Tx(0.1)``).
        weights: The reward weights by term name.
        min_removed: Removed fraction success needs.
        radii: Capsule radii, links then shank, (n + 1,) m.
    """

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
    ) -> None:
        arm = resolve_robot(robot)
        if arm.n != 2 or dhkin.ik.closed_form_family(arm) != "2r":
            raise InputValueError(f"robot: expected a planar 2R arm, got {arm.name!r}")
        super().__init__(
            with_tool(arm),
            dt=DT,
            max_episode_steps=MAX_STEPS,
            success_tolerance=success_tolerance,
            accel_limit=accel_limit,
            robot_randomization=robot_randomization,
        )
        self.weights = {
            "removal": check_weight(removal_weight, "removal_weight"),
            "speed": check_weight(speed_weight, "speed_weight"),
            "gouge": check_weight(gouge_weight, "gouge_weight"),
            "collision": check_weight(collision_weight, "collision_weight"),
            "smoothness": check_weight(smoothness_weight, "smoothness_weight"),
        }
        if not (isinstance(min_removed, (int, float)) and 0.0 < min_removed <= 1.0):
            raise InputValueError(
                f"min_removed: expected a fraction in (0, 1], got {min_removed!r}"
            )
        self.min_removed = float(min_removed)
        self.radii = np.array(capsule_radii(self.robot))

    # -- spaces ---------------------------------------------------------------------------
    def observation_space(self) -> spaces.Space[Any]:
        """``Box(low, high, (35,), float32)``, laid out as :data:`OBS_LAYOUT`.

        Bounds: joints within the limits, actions and normals in [-1, 1], positions within the
        reach (the arm's length plus the shank), velocities within 10 m/s (above what the
        joint rate limits allow), progress in [0, 1], curvature in [0, 20] 1/m, v* in its
        range, heights in [-2 r, layer] (the samples are clipped there).
        """
        lo, hi = np.empty(OBS_DIM), np.empty(OBS_DIM)
        reach = float(self.robot.a.abs().sum()) + SHANK_LENGTH
        jl = self.joint_limits
        bounds: dict[str, tuple[Any, Any]] = {
            "q": (jl.lower, jl.upper),
            "action": (-1.0, 1.0),
            "tool": (-reach, reach),
            "tool_velocity": (-_MAX_VELOCITY, _MAX_VELOCITY),
            "progress": (0.0, 1.0),
            "a": (-reach, reach),
            "b": (-reach, reach),
            "normal_a": (-1.0, 1.0),
            "normal_b": (-1.0, 1.0),
            "curvature": (0.0, 20.0),
            "target_speed": (MIN_TARGET_SPEED, MAX_TARGET_SPEED),
            "heights": (-2.0 * DISC_RADIUS, material.LAYER),
        }
        for key, (low, high) in bounds.items():
            lo[OBS_LAYOUT[key]], hi[OBS_LAYOUT[key]] = low, high
        return spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)

    # -- episodes -------------------------------------------------------------------------
    def reset(self, rngs: Sequence[np.random.Generator], xp: ArrayNamespace) -> GrindState:
        """Draw each episode's workpiece and v*, and start 1 cm above A, elbow up.

        Episode i draws from ``rngs[i]`` only: the robot perturbation and start joints of
        :meth:`Task.start` (the joints are then replaced), the workpiece
        (:func:`~.draw.draw_workpiece`, checked with the nominal robot), then v*.
        """
        fields = self.start(rngs, xp)
        draws = [draw_workpiece(rng, self.robot, max_speed=MAX_TARGET_SPEED) for rng in rngs]
        speed = np.array([rng.uniform(MIN_TARGET_SPEED, MAX_TARGET_SPEED) for rng in rngs])
        prof = Profile(*(np.concatenate(f) for f in zip(*(d.profile for d in draws), strict=True)))
        q0 = np.stack([d.q_path[0] for d in draws])
        robot = fields["robot"]
        if self.robot_randomization:
            q0 = self._start_joints(robot, prof, q0)
        cells, heights = material.make_cells(prof)
        end, end_normal = profile.end_point(prof)
        B = len(rngs)
        a = xp.asarray
        q = a(q0)
        tool = self.tool_point(xp, robot, q)
        tprof = Profile(*(a(x) for x in prof))
        tcells = material.Cells(
            a(cells.point),
            a(cells.tangent),
            a(cells.normal),
            a(cells.mask) > 0.5,
            a(cells.width),
            tprof.curvature,
        )
        heights_x = material.cut(a(heights), tcells, tool, DISC_RADIUS)
        zeros = xp.zeros((B,))
        fields["q"] = q
        return GrindState(
            **fields,
            start=tprof.start,
            tangent=tprof.tangent,
            normal=tprof.normal,
            curvature=tprof.curvature,
            length=tprof.length,
            end=a(end),
            end_normal=a(end_normal),
            shape=a(np.array([float(d.shape) for d in draws])),
            cell_point=tcells.point,
            cell_tangent=tcells.tangent,
            cell_normal=tcells.normal,
            cell_mask=tcells.mask,
            cell_width=tcells.width,
            heights=heights_x,
            layer_total=material.full_area(tcells),
            layer_left=material.layer_area(heights_x, tcells),
            target_speed=a(speed),
            tool=tool,
            tool_velocity=xp.zeros((B, 2)),
            progress=profile.project(tprof, tool) / tprof.length,
            steps=zeros,
            path_sq=zeros,
            speed_sq=zeros,
            max_gouge=zeros,
            collisions=zeros,
        )

    def _start_joints(self, robot: dhkin.DHRobot, prof: Profile, q0: np.ndarray) -> np.ndarray:
        """Elbow-up joints of the episodes' (perturbed) robots at 1 cm above A (NumPy)."""
        target = torch.from_numpy(prof.start + DISC_RADIUS * prof.normal)
        sols = dhkin.ik.analytic(robot, position=target)
        up = sols.branch.index("up")
        q = sols.q[..., up, :].detach().to(torch.float64).numpy().reshape(q0.shape)
        ok = sols.valid[..., up].numpy().reshape(-1)
        return np.where(ok[:, None], q, q0)  # an unreachable start keeps the nominal joints

    def tool_point(self, xp: ArrayNamespace, robot: dhkin.DHRobot, q: Array) -> Array:
        """The disc centre (B, 2) m: the tool point of ``robot.fk(q)``."""
        return self._frames(xp, robot, q)[1]

    def _frames(self, xp: ArrayNamespace, robot: dhkin.DHRobot, q: Array) -> tuple[Array, Array]:
        """Planar frame origins (B, n + 1, 2) and the tool point (B, 2), from one ``fk_all``."""
        Ts = xp.fk_all(robot, q)
        origins = Ts[:, :, :2, 3]
        tool = origins[:, -1] + SHANK_LENGTH * Ts[:, -1, :2, 0]
        return origins, tool

    # -- rules ----------------------------------------------------------------------------
    def transition(self, state: State, action: Array) -> Transition:
        """Move, cut, check collisions and gouges, reward (see the env's docstring)."""
        assert isinstance(state, GrindState)
        xp = state.xp
        q, qd = self.move(state, action)
        origins, tool = self._frames(xp, state.robot, q)
        prof, cells = state.profile, state.cells
        velocity = (tool - state.tool) * (1.0 / self.dt)
        # material
        heights = material.cut(state.heights, cells, tool, DISC_RADIUS)
        layer_left = material.layer_area(heights, cells)
        removed = state.layer_left - layer_left
        fraction = 1.0 - layer_left / state.layer_total
        # faults
        u, sdf = profile.locate(prof, tool)
        depth = xp.maximum(DISC_RADIUS - sdf, 0.0 * sdf)
        max_gouge = xp.maximum(state.max_gouge, depth)
        p0, p1 = capsules(origins, tool)
        clear = collision.clearance(prof, p0, p1, xp.asarray(self.radii))
        hit = (clear <= 0.0).any(-1)
        collisions = state.collisions + xp.where(hit, 1.0 + 0.0 * sdf, 0.0 * sdf)
        # progress and errors
        progress = u / prof.length
        path_err = xp.abs(sdf - DISC_RADIUS)
        speed = xp.norm(velocity, -1)
        speed_err = speed - state.target_speed
        steps = state.steps + 1.0
        path_sq = state.path_sq + path_err * path_err
        speed_sq = state.speed_sq + speed_err * speed_err
        # reward terms, each about [-1, 1] per step
        vstar = state.target_speed
        per_step = (material.LAYER + 0.5 * state.curvature * material.LAYER**2) * vstar * self.dt
        terms = {
            "removal": xp.clip(removed / per_step, 0.0, 1.0),
            "speed": 0.0 - xp.clip(xp.abs(speed_err) / vstar, 0.0, 1.0),
            "gouge": 0.0 - xp.clip(depth / self.success_tolerance, 0.0, 1.0),
            "collision": xp.where(hit, -1.0 + 0.0 * sdf, 0.0 * sdf),
            "smoothness": 0.0 - xp.sum((action - state.action) ** 2, -1) / (4.0 * self.n),
        }
        reward = terms["removal"] * self.weights["removal"]
        for key in ("speed", "gouge", "collision", "smoothness"):
            reward = reward + terms[key] * self.weights[key]
        reached = progress >= 1.0
        ever_hit = collisions > 0.0
        success = (
            reached
            & (fraction >= self.min_removed)
            & (max_gouge <= self.success_tolerance)
            & ~ever_hit
        )
        terminated = reached | hit
        new = GrindState(
            **{f: getattr(state, f) for f in _STATIC},
            q=q,
            qd=qd,
            action=action,
            heights=heights,
            layer_left=layer_left,
            tool=tool,
            tool_velocity=velocity,
            progress=progress,
            steps=steps,
            path_sq=path_sq,
            speed_sq=speed_sq,
            max_gouge=max_gouge,
            collisions=collisions,
        )
        info: dict[str, Array] = {
            "is_success": success,
            "pos_err": path_err,
            "path_rms": xp.sqrt(path_sq / steps),
            "speed_rms": xp.sqrt(speed_sq / steps),
            "removed_fraction": fraction,
            "max_gouge": max_gouge,
            "collisions": collisions,
            "progress": xp.clip(progress, 0.0, 1.0),
        }
        for key, value in terms.items():
            info[f"reward_{key}"] = value
        return Transition(new, reward, terminated, info)

    def time_limit(self, state: State) -> Array:
        """This episode's limit: its path's length over the slowest v*, plus 50%, (B,) steps."""
        assert isinstance(state, GrindState)
        return state.length * (1.5 / (MIN_TARGET_SPEED * DT))

    def observe(self, state: State) -> Array | dict[str, Array]:
        """The flat observation (B, 35), laid out as :data:`OBS_LAYOUT`.

        Joints (rad), last action, disc centre (m) and its velocity (m/s), progress in [0, 1],
        A, B, the outward normals at A and B, the curvature (1/m, 0 for flat and inclined
        workpieces), v* (m/s), and the material heights above the profile (m) every 5 mm ahead
        of the disc centre's foot (0 beyond B).
        """
        assert isinstance(state, GrindState)
        xp = state.xp
        u = state.progress * state.length
        ahead = material.sample_heights(
            state.heights, state.cells, u, SAMPLE_SPACING, SAMPLES, state.length
        )
        parts = [
            state.q,
            state.action,
            state.tool,
            state.tool_velocity,
            xp.clip(state.progress, 0.0, 1.0)[:, None],
            state.start,
            state.end,
            state.normal,
            state.end_normal,
            state.curvature[:, None],
            state.target_speed[:, None],
            xp.clip(ahead, -2.0 * DISC_RADIUS, material.LAYER),
        ]
        return xp.concat(parts, -1)

    def scene(self, state: State, index: int = 0) -> dict[str, Any]:
        """The base scene plus the workpiece (NumPy, episode ``index``).

        Added keys, named as :class:`dhkin_envs.render.PlanarScene` names them (``"planar"``
        True, so :meth:`~dhkin_envs.tasks.Task.render_scene` draws a planar scene): ``"origins"``
        (n + 1, 2) planar frame origins, ``"tool_point"`` (2,) the disc centre, ``"workpiece"``
        (k, 2) the profile at the height field's cells from A to B, ``"normals"`` (k, 2) its
        outward normals, ``"material"`` (k,) the material height above the profile at each (m;
        ``layer`` untouched, negative where gouged), ``"layer"`` (m) and ``"disc_radius"`` (m);
        and ``"target_path"`` (64, 2) the disc centre's target path (the profile offset by the
        disc radius), ``"shape"`` (a name of :data:`~.draw.SHAPES`), ``"curvature"`` (1/m).
        """
        assert isinstance(state, GrindState)
        out = super().scene(state, index)
        xp = state.xp
        prof = Profile(*(xp.to_numpy(x)[index : index + 1] for x in state.profile))
        u = np.linspace(0.0, float(prof.length[0]), 64)[None]
        p, _, n = profile.frame_at(prof, u)
        mask = xp.to_numpy(state.cell_mask)[index]
        out.update(
            planar=True,
            origins=out["frames"][:, :2, 3].copy(),
            tool_point=xp.to_numpy(state.tool)[index],
            workpiece=xp.to_numpy(state.cell_point)[index][mask],
            normals=xp.to_numpy(state.cell_normal)[index][mask],
            material=xp.to_numpy(state.heights)[index][mask],
            layer=material.LAYER,
            disc_radius=DISC_RADIUS,
            target_path=p[0] + DISC_RADIUS * n[0],
            shape=SHAPES[int(xp.to_numpy(state.shape)[index])],
            curvature=float(prof.curvature[0]),
        )
        return out


_STATIC = (
    "xp",
    "robot",
    "limits",
    "start",
    "tangent",
    "normal",
    "curvature",
    "length",
    "end",
    "end_normal",
    "shape",
    "cell_point",
    "cell_tangent",
    "cell_normal",
    "cell_mask",
    "cell_width",
    "layer_total",
    "target_speed",
)
