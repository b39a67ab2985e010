"""``plan``: collision-free joint-space motion between two configurations.

The pipeline: validate the query (shapes, limits, start and goal clearance), batched
RRT-Connect (:mod:`dhkin.planning.rrt`), batched shortcut smoothing
(:mod:`dhkin.planning.smoothing`), then a time parameterisation
(:mod:`dhkin.planning._timing`). Every edge the planner accepts is certified collision free
along its whole length (:mod:`dhkin.planning._edges`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import torch

from .._checks import as_float_tensor
from .._deprecation import renamed_keyword
from ..dh import DHRobot
from ..errors import InputShapeError, InputValueError
from ._edges import EdgeChecker
from ._result import PlanResult
from ._space import JointSpace
from ._timing import quintic_segments
from .collision import Obstacles
from .model import CollisionModel
from .rrt import rrt_connect
from .smoothing import shortcut

__all__ = ["plan"]


def _rng(seed: int | None, generator: torch.Generator | None) -> np.random.Generator:
    if seed is not None and generator is not None:
        raise InputValueError("seed, generator: pass at most one of them")
    if generator is not None:
        seed = int(torch.randint(0, 2**62, (), generator=generator))
    return np.random.default_rng(seed)


def _limit_violation(q: torch.Tensor, space: JointSpace, name: str) -> str | None:
    """Why ``q`` is outside the limits (compared in q's own dtype), or None."""
    if q.dtype in (torch.float32, torch.float64):
        qv = q.detach().cpu().numpy()
        lo, hi = space.lo.astype(qv.dtype), space.hi.astype(qv.dtype)
    else:  # half precisions: limits rounded like q, compared in float32
        qv = q.detach().cpu().float().numpy()
        lo = torch.from_numpy(space.lo).to(q.dtype).float().numpy()
        hi = torch.from_numpy(space.hi).to(q.dtype).float().numpy()
    bad = ~(((qv >= lo) & (qv <= hi)) | space.continuous)
    if not bad.any():
        return None
    i = int(np.flatnonzero(bad)[0])
    return (
        f"{name} outside joint limits (joint {i + 1}: {float(qv[i]):.6g} not in "
        f"[{space.lo[i]:.6g}, {space.hi[i]:.6g}])"
    )


_DEFAULT_QDLIM = 1.0
_DEFAULT_QDDLIM = 2.0


def _fill_limits(table: np.ndarray, value: object, default: float, name: str) -> np.ndarray:
    """The table's limits (n,), with ``value`` (a scalar or (n,)) where the table has none."""
    n = len(table)
    if value is None:
        value = default
    try:
        v = np.asarray(
            value.detach().cpu() if isinstance(value, torch.Tensor) else value, dtype=np.float64
        )
    except (TypeError, ValueError):
        raise InputValueError(
            f"{name}: expected a number or {n} numbers, got {type(value).__name__}"
        ) from None
    if v.shape not in ((), (n,)):
        raise InputShapeError(f"{name}: expected a scalar or shape ({n},), got shape {v.shape}")
    if not (np.isfinite(v).all() and (v > 0).all()):
        raise InputValueError(f"{name}: expected finite values > 0, got {v.tolist()}")
    return np.where(np.isfinite(table), table, v)


def plan(
    robot: DHRobot,
    q_start: torch.Tensor,
    q_goal: torch.Tensor,
    obstacles: Obstacles = (),
    *,
    margin: float = 0.0,
    self_collision: bool = False,
    self_collision_pairs: Sequence[tuple[int, int]] | None = None,
    tool_radius: float | None = None,
    time_limit: float = 1.0,
    max_iterations: int = 1_000_000,
    step: float | None = None,
    resolution: float = 0.05,
    batch: int = 32,
    smooth: bool = True,
    smoothing_rounds: int = 4,
    qlim: object = None,
    qdlim: float | Sequence[float] | torch.Tensor | None = None,
    qddlim: float | Sequence[float] | torch.Tensor | None = None,
    dt: float = 0.01,
    seed: int | None = None,
    generator: torch.Generator | None = None,
    default_qdlim: float | None = None,
    default_qddlim: float | None = None,
) -> PlanResult:
    """Plan a collision-free joint-space path from ``q_start`` to ``q_goal``.

    Limited joints are never wrapped: the planner samples and interpolates inside the joint
    box. Continuous revolute joints (``qlim=None``) move the short way round.

    Args:
        robot: The robot (unbatched D-H parameters); links are capsules of ``robot.radius``.
        q_start: Start configuration, (n,) rad or m.
        q_goal: Goal configuration, (n,) rad or m.
        obstacles: An obstacle or a sequence of :class:`Sphere`, :class:`Box`,
            :class:`HalfSpace`.
        margin: Required clearance between capsules and obstacles (m).
        self_collision: Also keep non-adjacent links apart: the capsule pairs of
            :func:`~dhkin.planning.self_collision_pairs` for this ``margin``.
        self_collision_pairs: Capsule index pairs (0-based, the tool capsule ``n``) to keep
            apart instead of the default ones; giving them turns the self-collision check on.
        tool_radius: Radius of a tool capsule from frame n to the tool point (m), or None.
        time_limit: Wall-time budget of the tree search (s); smoothing uses what is left.
        max_iterations: Largest number of random samples.
        step: Largest joint-space extension (rad / m); default 0.2 times the diagonal of the
            joint box, as OMPL's RRTConnect.
        resolution: Largest capsule-point motion between neighbouring edge samples (m);
            intervals are certified free between samples (see ``dhkin.planning._edges``).
        batch: Largest number of samples per batched round.
        smooth: Shorten the path with batched shortcuts.
        smoothing_rounds: Largest number of random-shortcut rounds.
        qlim: Optional (n, 2) limits used instead of ``robot.qlim`` (needed for prismatic
            joints without limits).
        qdlim: Velocity limit (rad/s or m/s), a scalar or (n,), for the joints whose table has
            no ``qdlim``; default 1. Joints with a table limit keep it.
        qddlim: Acceleration limit (rad/s² or m/s²), a scalar or (n,), for the joints whose
            table has no ``qddlim``; default 2.
        dt: Sample period of the trajectory (s).
        seed: Seed of the planner's random numbers.
        generator: A ``torch.Generator`` to draw the seed from (instead of ``seed``).
        default_qdlim: Deprecated alias of ``qdlim`` (a ``DeprecationWarning``).
        default_qddlim: Deprecated alias of ``qddlim`` (a ``DeprecationWarning``).

    Returns:
        A :class:`PlanResult`. A query that cannot be solved is reported, not raised:
        ``success=False`` with ``reason`` one of "start outside joint limits (...)",
        "goal outside joint limits (...)", "start in collision (...)", "goal in collision
        (...)", "time budget exhausted after N iterations" or "iteration limit reached after
        N iterations". A collision reason names the closest pair and its signed distance, as
        :func:`~dhkin.planning.distance` and :func:`~dhkin.planning.self_distance` give it:
        "start in collision (self-collision of links 2 and 4, clearance -0.01 m with margin
        0 m)", "goal in collision (link 2 and obstacle 0, clearance -0.05 m with margin 0 m)".

    Raises:
        InputShapeError: ``q_start`` or ``q_goal`` is not (n,).
        InputValueError: NaN/Inf inputs, a non-positive budget or option, bad
            ``self_collision_pairs``, or both a keyword and its deprecated alias.

    Example:
        >>> import dhkin, math, torch
        >>> from dhkin.planning import Box, plan
        >>> arm = dhkin.DHRobot(
        ...     [dhkin.Revolute(a=0.5, qlim=(-math.pi, math.pi), radius=0.03)] * 2)
        >>> box = Box.from_bounds([0.35, -0.15, -0.1], [0.65, 0.15, 0.1])
        >>> res = plan(arm, torch.tensor([0.8, -1.2]), torch.tensor([2.0, 0.5]), [box], seed=0)
        >>> res.success, res.path.shape[-1]
        (True, 2)
    """
    t0 = time.perf_counter()
    qdlim = renamed_keyword("plan", "qdlim", qdlim, "default_qdlim", default_qdlim)
    qddlim = renamed_keyword("plan", "qddlim", qddlim, "default_qddlim", default_qddlim)
    qd = _fill_limits(robot.qdlim.numpy(), qdlim, _DEFAULT_QDLIM, "qdlim")
    qdd = _fill_limits(robot.qddlim.numpy(), qddlim, _DEFAULT_QDDLIM, "qddlim")
    qs = as_float_tensor(q_start, "q_start")
    qg = as_float_tensor(q_goal, "q_goal", like=qs)
    for name, q in (("q_start", qs), ("q_goal", qg)):
        if tuple(q.shape) != (robot.n,):
            raise InputShapeError(
                f"{name}: expected shape ({robot.n},) for {robot.name}, got {tuple(q.shape)}"
            )
    for name, v in (("time_limit", time_limit), ("resolution", resolution), ("dt", dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputValueError(f"{name}: expected a finite number > 0, got {v!r}")
    if step is not None and not step > 0:
        raise InputValueError(f"step: expected a number > 0, got {step!r}")
    if int(batch) < 1 or int(max_iterations) < 0:
        raise InputValueError("batch, max_iterations: expected batch >= 1, max_iterations >= 0")
    deadline = t0 + float(time_limit)
    space = JointSpace(robot, qlim)
    n = robot.n
    empty = qs.new_zeros((0, n))

    def fail(reason: str, **stats: int) -> PlanResult:
        return PlanResult(
            success=False,
            path=empty,
            trajectory=None,
            reason=reason,
            raw_path=empty,
            planning_time=time.perf_counter() - t0,
            **stats,
        )

    for name, q in (("start", qs), ("goal", qg)):
        msg = _limit_violation(q, space, name)
        if msg is not None:
            return fail(msg)
    start = qs.detach().cpu().to(torch.float64).numpy().copy()
    goal = qg.detach().cpu().to(torch.float64).numpy().copy()
    lim = ~space.continuous
    start[lim] = np.clip(start[lim], space.lo[lim], space.hi[lim])
    goal[lim] = np.clip(goal[lim], space.lo[lim], space.hi[lim])

    model = CollisionModel(
        robot,
        obstacles,
        margin=margin,
        self_collision=self_collision,
        self_collision_pairs=self_collision_pairs,
        tool_radius=tool_radius,
        qlim=None if qlim is None else np.stack((space.lo, space.hi), axis=1),
    )
    checker = EdgeChecker(model, resolution)
    # the straight edge first: its end samples are the start and goal clearances
    direct = float(checker.check(start[None], space.diff(start, goal)[None])[0])
    for name, qn, ci in zip(("start", "goal"), (start, goal), checker.last_ends[0], strict=True):
        if not ci > 0:
            d, what = model.closest(torch.from_numpy(qn).to(model.dtype))
            return fail(
                f"{name} in collision ({what}, clearance {d:.4g} m with margin {margin:g} m)"
            )

    rng = _rng(seed, generator)
    out = rrt_connect(
        space,
        checker,
        start,
        goal,
        rng=rng,
        step=float(step) if step is not None else 0.2 * space.extent,
        batch=int(batch),
        deadline=deadline,
        max_samples=int(max_iterations),
        direct=direct,
    )
    stats = {"iterations": out.samples, "nodes": out.nodes}
    if out.path is None:
        return fail(out.reason, collision_checks=checker.evaluations, **stats)

    raw = space.unwrap(out.path)
    path = raw
    if smooth:
        path = shortcut(raw, space, checker, rng=rng, rounds=smoothing_rounds, deadline=deadline)
    # continuous joints: shift by the multiple of 2 pi that makes the path start at q_start
    shift = start - space.canon(start)
    raw, path = raw + shift, path + shift
    path[0, lim], path[-1, lim] = start[lim], goal[lim]

    traj = quintic_segments(path, qd, qdd, dt=float(dt), like=qs)

    def tens(x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, dtype=qs.dtype, device=qs.device)

    return PlanResult(
        success=True,
        path=tens(path),
        trajectory=traj,
        reason="solved",
        raw_path=tens(raw),
        planning_time=time.perf_counter() - t0,
        collision_checks=checker.evaluations,
        **stats,
    )
