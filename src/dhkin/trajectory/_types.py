"""Result types of the trajectory generators: joint, Cartesian, time scalings and IK conversions.

A *path* is geometry without time (see :mod:`dhkin.trajectory.paths`); a *trajectory* is its
time history: positions, velocities and accelerations sampled at times ``t``. Every trajectory
starts moving at ``t[0]``; after its ``duration`` it holds its final value with zero velocity and
acceleration (batched problems of different lengths share one time grid that way).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch

__all__ = ["CartesianTrajectory", "JointPathResult", "TimeScaling", "Trajectory"]

Tensor = torch.Tensor


def _index_batch(x: Tensor | None, index: Any, trailing: int) -> Tensor | None:
    """Index the leading (batch) dimensions of ``x``, keeping its ``trailing`` dimensions."""
    if x is None:
        return None
    idx = index if isinstance(index, tuple) else (index,)
    return x[(*idx, *([slice(None)] * trailing))]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A joint-space trajectory sampled at times ``t``.

    Attributes:
        t: Sample times, (T,) s.
        q: Joint positions, (..., T, n) rad or m.
        qd: Joint velocities, (..., T, n) rad/s or m/s.
        qdd: Joint accelerations, (..., T, n) rad/s² or m/s².
        duration: Time from ``t[0]`` to the end of the motion, (...) s; afterwards the
            trajectory holds its final value at rest.
        via_times: For multi-segment trajectories, the time of each via point from ``t[0]``,
            (..., M + 1) s (start, the centre of each blend, arrival at the end); else None.
    """

    t: Tensor
    q: Tensor
    qd: Tensor
    qdd: Tensor
    duration: Tensor
    via_times: Tensor | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[-1])

    @property
    def batch_shape(self) -> torch.Size:
        """Leading (batch) dimensions of ``q``."""
        return self.q.shape[:-2]

    def __len__(self) -> int:
        """Number of samples T."""
        return int(self.t.shape[0])

    def __getitem__(self, index: Any) -> Trajectory:
        """One problem (or a sub-batch) of a batched trajectory: ``traj[i]``, ``traj[i, j]``."""
        return Trajectory(
            t=self.t,
            q=_index_batch(self.q, index, 2),  # type: ignore[arg-type]
            qd=_index_batch(self.qd, index, 2),  # type: ignore[arg-type]
            qdd=_index_batch(self.qdd, index, 2),  # type: ignore[arg-type]
            duration=_index_batch(self.duration, index, 0),  # type: ignore[arg-type]
            via_times=_index_batch(self.via_times, index, 1),
        )


@dataclass(frozen=True, eq=False)
class TimeScaling:
    """A scalar time scaling ``s(t)`` of a path parameter (arc length in m, or a fraction).

    Attributes:
        t: Sample times, (T,) s.
        s: Path parameter, (..., T).
        sd: Its rate, (..., T) per s.
        sdd: Its second derivative, (..., T) per s².
        duration: Time from ``t[0]`` to the end of the motion, (...) s.
    """

    t: Tensor
    s: Tensor
    sd: Tensor
    sdd: Tensor
    duration: Tensor


@dataclass(frozen=True, eq=False)
class CartesianTrajectory:
    """A tool-pose trajectory sampled at times ``t``.

    Twists and accelerations are in the world frame, rows ``(v, w)``: ``v`` the velocity of the
    pose's origin (m/s), ``w`` the angular velocity (rad/s); ``accel`` is their time derivative
    ``(dv/dt, dw/dt)``.

    Attributes:
        t: Sample times, (T,) s.
        pose: Poses, (..., T, 4, 4).
        twist: Twists ``(v, w)``, (..., T, 6).
        accel: Accelerations ``(dv/dt, dw/dt)``, (..., T, 6).
        s: Arc length travelled by the origin along the path, (..., T) m.
        duration: Time from ``t[0]`` to the end of the motion, (...) s.
    """

    t: Tensor
    pose: Tensor
    twist: Tensor
    accel: Tensor
    s: Tensor
    duration: Tensor

    @property
    def speed(self) -> Tensor:
        """Linear speed of the tool point ``|v|``, (..., T) m/s."""
        return torch.linalg.vector_norm(self.twist[..., :3], dim=-1)

    @property
    def batch_shape(self) -> torch.Size:
        """Leading (batch) dimensions of ``pose``."""
        return self.pose.shape[:-3]

    def __len__(self) -> int:
        """Number of samples T."""
        return int(self.t.shape[0])

    def __getitem__(self, index: Any) -> CartesianTrajectory:
        """One problem (or a sub-batch) of a batched trajectory."""
        return CartesianTrajectory(
            t=self.t,
            pose=_index_batch(self.pose, index, 3),  # type: ignore[arg-type]
            twist=_index_batch(self.twist, index, 2),  # type: ignore[arg-type]
            accel=_index_batch(self.accel, index, 2),  # type: ignore[arg-type]
            s=_index_batch(self.s, index, 1),  # type: ignore[arg-type]
            duration=_index_batch(self.duration, index, 0),  # type: ignore[arg-type]
        )


def _where(mask: Tensor) -> list[Any]:
    """Indices of the True entries: ints for a 1-D mask, tuples for a batched one."""
    idx = torch.nonzero(mask).tolist()
    if mask.dim() == 1:
        return [int(i[0]) for i in idx]
    return [tuple(int(v) for v in i) for i in idx]


@dataclass(frozen=True, eq=False)
class JointPathResult:
    """A Cartesian trajectory converted to joint space, with what went wrong on the way.

    Nothing is hidden: where a sample was not reached (outside the workspace, outside the joint
    limits, IK failure) or lies near a singularity, the masks say so, per sample. ``q`` at an
    unreached sample is the solver's best effort (numeric IK, tracking) or the last reached value
    (closed form).

    Attributes:
        trajectory: The joint trajectory, ``q``, ``qd``, ``qdd`` (..., T, n).
        reached: (..., T) bool: the sample's pose (or position) was reached within tolerance and
            inside the joint limits.
        singular: (..., T) bool: the smallest singular value of the (task rows of the) Jacobian
            is below the threshold.
        jump: (..., T) bool: the joint step into this sample is not explained by the joint
            velocity (a branch switch or a discontinuity); False at the first sample.
        pos_err: (..., T) position error in m.
        rot_err: (..., T) orientation error (geodesic angle) in rad; reported also for
            position-only conversions.
        sigma_min: (..., T) smallest singular value of the task Jacobian.
        manipulability: (..., T) Yoshikawa's measure, the product of its singular values.
        branch: (...) int64 closed-form branch index kept along the path, or None.
    """

    trajectory: Trajectory
    reached: Tensor
    singular: Tensor
    jump: Tensor
    pos_err: Tensor
    rot_err: Tensor
    sigma_min: Tensor
    manipulability: Tensor
    branch: Tensor | None = None

    @property
    def ok(self) -> Tensor:
        """(...) bool: every sample reached, none singular, no jump."""
        return (self.reached & ~self.singular & ~self.jump).all(dim=-1)

    @property
    def unreached_indices(self) -> list[Any]:
        """Sample indices that were not reached (tuples ``(*batch, k)`` when batched)."""
        return _where(~self.reached)

    @property
    def singular_indices(self) -> list[Any]:
        """Sample indices near a singularity (tuples ``(*batch, k)`` when batched)."""
        return _where(self.singular)

    @property
    def jump_indices(self) -> list[Any]:
        """Sample indices entered by a jump (tuples ``(*batch, k)`` when batched)."""
        return _where(self.jump)
