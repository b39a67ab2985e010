"""Trajectories: a path is geometry without time; a trajectory is its time history.

- Joint space: :func:`cubic`, :func:`quintic` (rtb ``jtraj``), :func:`lspb` / :func:`trapezoidal`
  (velocity and acceleration limits or a duration, triangular where the cruise is unreachable),
  :func:`mstraj` (via points, synchronised joints, parabolic blends).
- Time scaling: :func:`min_time`, :func:`min_time_duration`, :func:`min_time_path` (a geometric
  joint path under per-joint limits), :func:`constant_speed_scaling`, :func:`duration_scaling`.
- Cartesian paths (:mod:`~dhkin.trajectory.paths`): :func:`line` (lerp + SLERP), :func:`arc`,
  :func:`arc_through`, :func:`polyline`, :func:`curve`, all parameterised by arc length; timed by
  :func:`cartesian_trajectory` (constant tool speed; a polyline stops at its corners or blends
  them) or :func:`ctraj`.
- To joint space: :func:`ik_path` (per-point IK that keeps one branch) and
  :func:`resolved_rate_path` (Jacobian tracking), reporting unreached and singular samples in a
  :class:`JointPathResult`. ``resolved_rate`` is the deprecated name of
  :func:`resolved_rate_path`.

Joint trajectories are :class:`Trajectory` objects (``t`` (T,), ``q``/``qd``/``qdd``
(..., T, n)); Cartesian ones :class:`CartesianTrajectory` (``pose`` (..., T, 4, 4), ``twist`` and
``accel`` (..., T, 6), world frame, rows (v, w)).
"""

from ._types import CartesianTrajectory as CartesianTrajectory
from ._types import JointPathResult as JointPathResult
from ._types import TimeScaling as TimeScaling
from ._types import Trajectory as Trajectory
from .cartesian import cartesian_trajectory as cartesian_trajectory
from .cartesian import ctraj as ctraj
from .cartesian import follow as follow
from .lspb import lspb as lspb
from .lspb import min_time_duration as min_time_duration
from .lspb import trapezoidal as trapezoidal
from .multi import mstraj as mstraj
from .paths import ArcPath as ArcPath
from .paths import CartesianPath as CartesianPath
from .paths import CurvePath as CurvePath
from .paths import LinePath as LinePath
from .paths import PathSample as PathSample
from .paths import PolylinePath as PolylinePath
from .paths import arc as arc
from .paths import arc_through as arc_through
from .paths import curve as curve
from .paths import line as line
from .paths import polyline as polyline
from .polynomial import cubic as cubic
from .polynomial import quintic as quintic
from .timing import constant_speed_scaling as constant_speed_scaling
from .timing import duration_scaling as duration_scaling
from .timing import min_time as min_time
from .timing import min_time_path as min_time_path
from .tracking import ik_path as ik_path
from .tracking import resolved_rate as resolved_rate
from .tracking import resolved_rate_path as resolved_rate_path

__all__ = [
    "ArcPath",
    "CartesianPath",
    "CartesianTrajectory",
    "CurvePath",
    "JointPathResult",
    "LinePath",
    "PathSample",
    "PolylinePath",
    "TimeScaling",
    "Trajectory",
    "arc",
    "arc_through",
    "cartesian_trajectory",
    "constant_speed_scaling",
    "ctraj",
    "cubic",
    "curve",
    "duration_scaling",
    "follow",
    "ik_path",
    "line",
    "lspb",
    "min_time",
    "min_time_duration",
    "min_time_path",
    "mstraj",
    "polyline",
    "quintic",
    "resolved_rate",
    "resolved_rate_path",
    "trapezoidal",
]
