"""The task interface: one batched definition of an environment, viewed by every env.

A :class:`Task` holds everything an environment *is* (dynamics, observation, reward, success,
goal sampling) as pure functions over a batch of B episodes, written against an array
namespace ``xp`` (:mod:`dhkin_envs._xp`), so the single env (:class:`~dhkin_envs.TaskEnv`,
NumPy, B = 1) and the torch vector env run the same rules.

Writing a new task
------------------
1. Subclass :class:`State` as a frozen dataclass adding the task's per-episode arrays (goals,
   workpiece, step counters...). Every field is an ``xp`` array with the batch first, ``(B, ...)``,
   or a value shared by the batch (the namespace, the robot).
2. Subclass :class:`Task`; call ``super().__init__(robot, dt=..., max_episode_steps=...,
   success_tolerance=...)`` and implement:

   - :meth:`Task.observation_space` (single-episode space, float32 Box or a Dict of them);
   - :meth:`Task.reset`: ``fields = self.start(rngs, xp)`` draws the per-episode robot and the
     start joints, then draw the task's own data from ``rngs[i]`` for episode i only (NumPy
     draws, converted with ``xp.asarray``), and return your State;
   - :meth:`Task.transition`: ``q, qd = self.move(state, action)`` integrates the joints (the
     shared dynamics of :mod:`._dynamics`), then compute reward, termination and infos and
     return a new State (``dataclasses.replace`` or the constructor; never mutate ``state``);
   - :meth:`Task.observe`: ``(B, obs_dim)`` in the state's dtype, or a dict of such arrays.

   Use only ``xp`` operations on state arrays (no ``.item()``, no in-place writes, no NumPy
   on torch arrays), so the torch path stays batched and differentiable.
3. Optionally extend :meth:`Task.scene` with what the renderer should draw: keys named as
   the fields of :class:`dhkin_envs.render.PlanarScene` / ``SpatialScene`` reach the scene
   (see :meth:`Task.render_scene`).

:meth:`Task.step` validates the action (shape, NaN/Inf, named errors) before
:meth:`Task.transition` runs, so a bad action changes nothing.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from gymnasium import spaces

import dhkin
from dhkin import DHRobot
from dhkin.errors import InputShapeError, InputValueError

from .._xp import Array, ArrayNamespace
from ._dynamics import JointLimits, integrate_joints

if TYPE_CHECKING:
    from ..render import PlanarScene, SpatialScene

__all__ = [
    "RANDOMIZABLE",
    "RobotLike",
    "State",
    "Task",
    "Transition",
    "check_weight",
    "resolve_robot",
    "validate_action",
]

RobotLike = str | Path | DHRobot
"""A built-in robot name (``"planar2r"``), a path to a YAML table, or a :class:`DHRobot`."""

RANDOMIZABLE = ("theta", "d", "a", "alpha", "offset")
"""The D-H fields ``robot_randomization`` may perturb, in the order they are drawn."""


def check_weight(value: object, name: str) -> float:
    """A reward weight or cost as a float >= 0, or a named error."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise InputValueError(f"{name}: expected a number >= 0, got {value!r}")
    return float(value)


def resolve_robot(robot: RobotLike, name: str = "robot") -> DHRobot:
    """A :class:`DHRobot` from a built-in name, a YAML path or a robot.

    Raises:
        InputValueError: For any other type (a bad name or file raises dhkin's own errors).
    """
    if isinstance(robot, DHRobot):
        return robot
    if isinstance(robot, (str, Path)):
        return dhkin.load_robot(robot)
    raise InputValueError(
        f"{name}: expected a built-in robot name, a YAML path or a dhkin.DHRobot, "
        f"got {type(robot).__name__}"
    )


def _randomization(spec: Mapping[str, object] | None, n: int) -> dict[str, np.ndarray]:
    """``{field: std (n,)}`` from ``robot_randomization``, validated; zero stds dropped."""
    if spec is None:
        return {}
    if not isinstance(spec, Mapping):
        raise InputValueError(
            f"robot_randomization: expected a mapping from D-H field to standard deviation, "
            f"got {type(spec).__name__}"
        )
    out: dict[str, np.ndarray] = {}
    for key, value in spec.items():
        if key not in RANDOMIZABLE:
            raise InputValueError(
                f"robot_randomization: unknown field {key!r}; expected any of {list(RANDOMIZABLE)}"
            )
        try:
            std = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
        except (TypeError, ValueError) as exc:
            raise InputValueError(
                f"robot_randomization[{key!r}]: expected a number or {n} numbers, got {value!r}"
            ) from exc
        if not np.all(np.isfinite(std)) or np.any(std < 0):
            raise InputValueError(
                f"robot_randomization[{key!r}]: expected finite standard deviations >= 0, "
                f"got {value!r}"
            )
        if np.any(std > 0):
            out[key] = std
    return {k: out[k] for k in RANDOMIZABLE if k in out}


def validate_action(
    xp: ArrayNamespace, action: object, batch: int, n: int, *, single: bool = False
) -> Array:
    """The action as a (B, n) float ``xp`` array clipped to [-1, 1], or a named error.

    Args:
        xp: Array namespace the action is converted to.
        action: (B, n) actions (``(n,)`` with ``single``); values outside [-1, 1] are
            clipped (with the clamp's gradient on the torch path).
        batch: B.
        n: Number of joints.
        single: Whether this is one episode's ``(n,)`` action (the single env's view).

    Raises:
        InputShapeError: If the shape is not (B, n) (or (n,)).
        InputValueError: If the action is not numeric or holds NaN or Inf (the message lists
            the joints, or for a batch the episodes, concerned).
    """
    want = (n,) if single else (batch, n)
    shape = tuple(getattr(action, "shape", None) or np.shape(action))  # type: ignore[call-overload]
    if shape != want:
        raise InputShapeError(f"action: expected shape {want}, got {shape}")
    if single and xp.name == "numpy":  # the single env's hot path: Python floats, ~1 µs
        try:
            values = [float(v) for v in np.asarray(action).tolist()]
        except (TypeError, ValueError) as exc:
            raise InputValueError(f"action: expected numbers, got {action!r}") from exc
        if not all(map(math.isfinite, values)):
            bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
            raise InputValueError(f"action: expected finite values, got NaN or Inf at joints {bad}")
        return np.array([[min(max(v, -1.0), 1.0) for v in values]])
    try:
        a = xp.asarray(action)  # the namespace's float dtype; a torch graph is kept
    except (TypeError, ValueError, RuntimeError) as exc:
        raise InputValueError(f"action: expected numbers, got {action!r}") from exc
    if not xp.all_finite(a):
        bad = ~np.isfinite(xp.to_numpy(a))
        if single:
            where = f"at joints {np.flatnonzero(bad).tolist()}"
        else:
            where = f"in episodes {np.flatnonzero(bad.any(axis=-1)).tolist()}"
        raise InputValueError(f"action: expected finite values, got NaN or Inf {where}")
    return xp.clip(a.reshape(batch, n) if single else a, -1.0, 1.0)


@dataclass(frozen=True, eq=False)
class State:
    """The state of B episodes; tasks subclass it (frozen dataclasses) to add their fields.

    A state is never mutated: :meth:`Task.step` returns a new one.

    Attributes:
        xp: The array namespace every array of the state lives in.
        robot: The episodes' robot: the nominal one, or with ``robot_randomization`` a robot
            whose D-H parameters are batched (B,) per link (through ``robot.replace``).
        limits: ``(lower, upper, qdlim, qddlim)`` as ``xp`` arrays, each (n,) (see
            :class:`~dhkin_envs.tasks._dynamics.JointLimits`).
        q: Joints, (B, n) rad or m.
        qd: Realised joint velocities of the last step, (B, n) (zeros at reset).
        action: The last action (clipped to [-1, 1]), (B, n) (zeros at reset).
    """

    xp: ArrayNamespace
    robot: DHRobot
    limits: tuple[Array, Array, Array, Array]
    q: Array
    qd: Array
    action: Array

    @property
    def batch(self) -> int:
        """B, the number of episodes."""
        return int(self.q.shape[0])


class Transition(NamedTuple):
    """What :meth:`Task.step` returns (a tuple: ``state, reward, terminated, info = ...``).

    Attributes:
        state: The new state.
        reward: (B,) rewards.
        terminated: (B,) bools: the episode ended (success with ``terminate_on_success``,
            a failure such as a collision). Time limits truncate outside the task.
        info: Per-episode diagnostics, each a (B,) array (``is_success``, ``pos_err``...).
    """

    state: State
    reward: Array
    terminated: Array
    info: dict[str, Array]


class Task(abc.ABC):
    """Base class of every task: one batched definition of an environment.

    Args:
        robot: Robot name, YAML path or :class:`DHRobot` (the nominal robot).
        dt: Control period, s (> 0).
        max_episode_steps: Time limit the envs register and the vector env truncates at.
        success_tolerance: Success threshold (m for reach positions); evaluation may set the
            attribute to override it.
        accel_limit: Whether to bound each step's change of joint velocity by ``qddlim``.
        robot_randomization: ``{field: std}``, a per-episode Gaussian perturbation of D-H
            fields (``theta, d, a, alpha, offset``; std in m or rad, a number or n numbers),
            applied with ``robot.replace`` (domain randomisation). None or {} for none.

    Attributes:
        robot: The nominal robot.
        n: Number of joints.
        dt: Control period, s.
        max_episode_steps: Time limit, steps.
        success_tolerance: Success threshold.
        accel_limit: Whether accelerations are bounded.
        robot_randomization: The validated perturbation, ``{field: std (n,)}``.
        joint_limits: The nominal robot's :class:`JointLimits`.
    """

    def __init__(
        self,
        robot: RobotLike,
        *,
        dt: float,
        max_episode_steps: int,
        success_tolerance: float,
        accel_limit: bool = False,
        robot_randomization: Mapping[str, object] | None = None,
    ) -> None:
        self.robot = resolve_robot(robot)
        self.n = self.robot.n
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise InputValueError(f"dt: expected a positive number of seconds, got {dt!r}")
        if not (isinstance(max_episode_steps, int) and max_episode_steps > 0):
            raise InputValueError(
                f"max_episode_steps: expected a positive int, got {max_episode_steps!r}"
            )
        self.dt = float(dt)
        self.max_episode_steps = max_episode_steps
        self.success_tolerance = _positive(success_tolerance, "success_tolerance")
        self.accel_limit = bool(accel_limit)
        self.robot_randomization = _randomization(robot_randomization, self.n)
        self.joint_limits = JointLimits.of(self.robot)

    # -- spaces ---------------------------------------------------------------------------
    @abc.abstractmethod
    def observation_space(self) -> spaces.Space[Any]:
        """The single-episode observation space (float32 Box, or a Dict of them)."""

    def action_space(self) -> spaces.Box:
        """The single-episode action space: ``Box(-1, 1, (n,), float32)``."""
        return spaces.Box(-1.0, 1.0, (self.n,), np.float32)

    def workspace_radius(self) -> float:
        """A bound on the tool point's distance from the world origin, m.

        The sum of every link's ``|a| + |d|`` (plus the stroke of prismatic joints), the base's
        and the tool's translations, and 6 standard deviations of any randomised ``a``/``d``,
        with 10% slack: observation spaces use it for their position bounds.
        """
        r = self.robot
        length = np.abs(r.a.detach().cpu().numpy()) + np.abs(r.d.detach().cpu().numpy())
        total = float(np.max(np.sum(length.reshape(-1, self.n), axis=-1)))
        lo, hi = self.joint_limits.sample_box()
        prismatic = ~np.asarray(r.revolute)
        total += float(np.sum(np.maximum(np.abs(lo), np.abs(hi))[prismatic]))
        for T in (r.base, r.tool):
            if T is not None:
                total += float(
                    np.max(np.linalg.norm(T.detach().cpu().numpy()[..., :3, 3], axis=-1))
                )
        for key in ("a", "d"):
            if key in self.robot_randomization:
                total += 6.0 * float(np.sum(self.robot_randomization[key]))
        return 1.1 * total

    # -- episodes -------------------------------------------------------------------------
    @abc.abstractmethod
    def reset(self, rngs: Sequence[np.random.Generator], xp: ArrayNamespace) -> State:
        """Start B = ``len(rngs)`` episodes; episode i draws only from ``rngs[i]``.

        So a batch's episode i equals a single episode reset with the same generator state.
        Begin with :meth:`start`.
        """

    def step(self, state: State, action: object) -> Transition:
        """Validate a (B, n) action, then advance every episode by one :attr:`dt`.

        Raises:
            InputShapeError, InputValueError: For a bad action (nothing changes).
        """
        a = validate_action(state.xp, action, state.batch, self.n)
        return self.transition(state, a)

    @abc.abstractmethod
    def transition(self, state: State, action: Array) -> Transition:
        """The task's step on a validated (B, n) ``xp`` action in [-1, 1].

        It must not mutate ``state``. Begin with :meth:`move` for the joints. Return a
        :class:`Transition`: the new state (``action`` set to the action received), rewards
        (B,) float, ``terminated`` (B,) bool, and infos whose every value is a (B,) ``xp``
        array, holding at least ``"is_success"`` (bool); the single env hands each out as a
        Python scalar, the vector env per copy.
        """

    def time_limit(self, state: State) -> Array | None:
        """Per-episode time limits, (B,) steps (float), or None for the registered one alone.

        An episode is truncated once its step count reaches its limit (and always at
        ``max_episode_steps``). Both views apply it: :class:`~dhkin_envs.TaskEnv` and the
        vector env.
        """
        del state
        return None

    @abc.abstractmethod
    def observe(self, state: State) -> Array | dict[str, Array]:
        """Observations, (B, obs_dim) (or a dict of (B, k) arrays) in the state's dtype."""

    # -- helpers for subclasses -----------------------------------------------------------
    def start(self, rngs: Sequence[np.random.Generator], xp: ArrayNamespace) -> dict[str, Any]:
        """The base :class:`State` fields of B fresh episodes, as keyword arguments.

        Each ``rngs[i]`` draws, in order: the robot perturbation (one standard normal (n,)
        per randomised field, in :data:`RANDOMIZABLE` order), then the start joints, uniform
        in :meth:`JointLimits.sample_box`. Velocities and last actions start at zero.
        """
        B = len(rngs)
        if B < 1:
            raise InputValueError("rngs: expected at least one generator")
        robot = self.draw_robot(rngs, xp)
        q0 = np.stack([self.draw_joints(rng) for rng in rngs])
        jl = self.joint_limits
        limits = tuple(xp.asarray(v) for v in (jl.lower, jl.upper, jl.qdlim, jl.qddlim))
        zeros = xp.zeros((B, self.n))
        return {
            "xp": xp,
            "robot": robot,
            "limits": limits,
            "q": xp.asarray(q0),
            "qd": zeros,
            "action": xp.zeros((B, self.n)),
        }

    def draw_robot(self, rngs: Sequence[np.random.Generator], xp: ArrayNamespace) -> DHRobot:
        """The batch's robot: nominal, or perturbed per episode (B,) by ``robot_randomization``."""
        if not self.robot_randomization:
            return self.robot
        draws: dict[str, np.ndarray] = {}
        for field_name, std in self.robot_randomization.items():
            draws[field_name] = np.stack([rng.standard_normal(self.n) * std for rng in rngs])
        changes = {}
        for field_name, delta in draws.items():
            nominal = getattr(self.robot, field_name).detach().cpu().numpy()
            changes[field_name] = xp.as_param(nominal + delta)
        return xp.episode_robot(self.robot.replace(**changes))

    def draw_joints(self, rng: np.random.Generator) -> np.ndarray:
        """One configuration uniform in :meth:`JointLimits.sample_box`, (n,) float64."""
        lo, hi = self.joint_limits.sample_box()
        return rng.uniform(lo, hi)

    def joint_fraction(self, state: State) -> Array:
        """Joints scaled to their limits, (B, n): -1 at the lower limit, 1 at the upper.

        Observations carry it beside cos q and sin q, which alone cannot tell a joint at +π
        from one at -π (or place a joint whose range exceeds 2π): the side of a limit decides
        which way the arm must go round.
        """
        lo, hi = state.limits[0], state.limits[1]
        return (state.q - lo) * (2.0 / (hi - lo)) - 1.0

    def move(self, state: State, action: Array) -> tuple[Array, Array]:
        """The shared joint dynamics (:func:`~._dynamics.integrate_joints`): ``(q, qd)`` new."""
        return integrate_joints(
            state.xp, state.q, state.qd, action, state.limits, self.dt, self.accel_limit
        )

    # -- rendering ------------------------------------------------------------------------
    def scene(self, state: State, index: int = 0) -> dict[str, Any]:
        """Plain NumPy data of episode ``index`` for the renderer (``dhkin_envs.render``).

        Keys (tasks add their own, documented in their :meth:`scene`):

        - ``"task"``: the task's class name;
        - ``"robot"``: the nominal :class:`DHRobot`;
        - ``"q"``: joints (n,);
        - ``"frames"``: link frames of the episode's robot, (n + 1, 4, 4) (``fk_all``);
        - ``"tool"``: tool pose, (4, 4) (``fk``);
        - ``"radius"``: link collision radii, (n,) m;
        - ``"qlim"``: joint limits, (n, 2);
        - ``"planar"``: whether to draw the arm in its x-y plane (:meth:`is_planar`).

        Keys named as the fields of :class:`dhkin_envs.render.PlanarScene` (planar) or
        :class:`~dhkin_envs.render.SpatialScene` (spatial) are passed to it by
        :meth:`render_scene` (``origins``, ``goal``, ``workpiece``, ``material``...), and
        ``"tool_point"`` is its ``tool``; tasks add what they show that way.
        """
        xp = state.xp
        q = state.q
        frames = xp.to_numpy(xp.fk_all(state.robot, q))[index]
        tool = xp.to_numpy(xp.fk(state.robot, q))[index]
        return {
            "task": type(self).__name__,
            "robot": self.robot,
            "q": xp.to_numpy(q)[index],
            "frames": frames,
            "tool": tool,
            "radius": self.robot.radius.numpy().copy(),
            "qlim": self.robot.qlim.numpy().copy(),
            "planar": self.is_planar(),
        }

    def is_planar(self) -> bool:
        """Whether the robot moves in its base's x-y plane (revolute, every alpha 0 or π)."""
        alpha = self.robot.alpha.detach().cpu().numpy()
        return all(self.robot.revolute) and bool(np.all(np.abs(np.sin(alpha)) < 1e-9))

    def trail_point(self, state: State, index: int = 0) -> np.ndarray:
        """The tool point of episode ``index`` (the origin of ``fk``), (3,) m, for trails."""
        xp = state.xp
        return xp.to_numpy(xp.fk(state.robot, state.q)[:, :3, 3])[index]

    def render_scene(
        self, state: State, index: int = 0, trail: np.ndarray | None = None
    ) -> PlanarScene | SpatialScene:
        """The :mod:`dhkin_envs.render` scene of episode ``index``, from :meth:`scene`.

        Args:
            state: The batch's state.
            index: Episode to draw.
            trail: (k, 3) tool points so far (oldest first), or None.

        Returns:
            A :class:`~dhkin_envs.render.PlanarScene` when ``scene()["planar"]``, else a
            :class:`~dhkin_envs.render.SpatialScene`. Origins default to the frames'
            origins, ``tool`` to ``"tool_point"`` or the tool pose's origin, ``goal_axes`` to
            ``"goal_rotation"``, and the tool's axes are drawn where a goal has axes.
        """
        from ..render import PlanarScene, SpatialScene

        data = self.scene(state, index)
        planar = bool(data.get("planar", False))
        cls = PlanarScene if planar else SpatialScene
        dim = 2 if planar else 3
        names = {f.name for f in dataclasses.fields(cls)}
        kw: dict[str, Any] = {k: v for k, v in data.items() if k in names and v is not None}
        kw.setdefault("origins", data["frames"][:, :dim, 3])
        tool = data.get("tool_point")
        kw["tool"] = np.asarray(data["tool"][:dim, 3] if tool is None else tool)[:dim]
        if trail is not None and len(trail) > 0:
            kw["trail"] = np.asarray(trail)[:, :dim]
        if "goal" in kw:
            kw["goal"] = np.asarray(kw["goal"])[:dim]
        if planar:
            kw.setdefault("extent", max(1.1, self.workspace_radius()))
        elif data.get("goal_rotation") is not None:
            kw.setdefault("goal_axes", data["goal_rotation"])
            kw.setdefault("tool_axes", data["tool"][:3, :3])
        return cls(**kw)


def _positive(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputValueError(f"{name}: expected a positive number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise InputValueError(f"{name}: expected a positive number, got {value!r}")
    return float(value)
