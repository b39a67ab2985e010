"""Batched-state helpers of the vector env: partial resets and cutting the autograd graph.

A task's :class:`~dhkin_envs.tasks.State` holds, besides the namespace, the robot and the joint
limits, arrays with the batch first, ``(B, ...)`` (the contract of :mod:`dhkin_envs.tasks._base`),
or None for an optional field the task leaves unused.
These helpers work on any such state without knowing the task: :func:`put_rows` writes the
episodes a partial reset drew into rows of the batch, :func:`detached` cuts the graph.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import torch

from dhkin.errors import InputValueError

from .tasks._base import State, Task

__all__ = ["batch_fields", "detached", "put_rows"]

_SHARED = ("xp", "robot", "limits")
"""State fields shared by the whole batch (never row-merged as arrays)."""


def batch_fields(state: State) -> list[str]:
    """The names of the state's (B, ...) tensor fields (every field but the shared ones)."""
    return [f.name for f in dataclasses.fields(state) if f.name not in _SHARED]


def put_rows(task: Task, state: State, rows: torch.Tensor, fresh: State) -> State:
    """``state`` with episodes ``rows`` replaced by the B' episodes of ``fresh``.

    Out of place (``index_put``), so a graph through the other rows is kept; the fresh rows
    carry no graph. With ``robot_randomization`` the episodes' robot parameters are merged the
    same way and the robot rebuilt from the nominal one with ``robot.replace``.

    Args:
        task: The task both states belong to.
        state: The batch, B episodes.
        rows: (B',) int64 indices into the batch, distinct.
        fresh: B' episodes from ``task.reset`` (same namespace).

    Raises:
        InputValueError: If a field is not a (B, ...) tensor (a task breaking the contract).
    """
    B = state.batch
    changes: dict[str, Any] = {}
    for name in batch_fields(state):
        old, new = getattr(state, name), getattr(fresh, name)
        if old is None and new is None:
            continue  # an optional field the task does not use (e.g. rotations without goals)
        if not (isinstance(old, torch.Tensor) and old.ndim >= 1 and old.shape[0] == B):
            raise InputValueError(
                f"{type(state).__name__}.{name}: expected a (B, ...) tensor with B = {B} "
                f"(every state field but {list(_SHARED)}), got "
                f"{getattr(old, 'shape', type(old).__name__)}"
            )
        changes[name] = old.index_put((rows,), new.to(old.dtype))
    if task.robot_randomization:
        params = {}
        for field_name in task.robot_randomization:
            old_p = getattr(state.robot, field_name)
            new_p = getattr(fresh.robot, field_name).to(old_p.dtype)
            params[field_name] = old_p.index_put((rows,), new_p)
        changes["robot"] = state.xp.episode_robot(task.robot.replace(**params))
    return dataclasses.replace(state, **changes)


def detached(state: State) -> State:
    """``state`` with every (B, ...) tensor detached from the autograd graph (values shared)."""
    changes: dict[str, Any] = {}
    for name in batch_fields(state):
        value = getattr(state, name)
        if isinstance(value, torch.Tensor) and value.requires_grad:
            changes[name] = value.detach()
    return dataclasses.replace(state, **changes) if changes else state
