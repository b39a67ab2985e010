"""URDF export of D-H robots, and pytorch-kinematics chains built from it.

Each D-H link becomes one moving joint (the part of the link transform along and about ``z``,
where the joint axis is) and one fixed joint (the part along and about ``x``). For link ``i``
(parameters as in :mod:`dhkin.links`; ``q`` is the URDF joint value, so the constant ``offset``
is baked into the origins):

- **standard**, ``A_i = Rz(theta + offset + q) Tz(d) Tx(a) Rx(alpha)`` (revolute):
  ``frame{i-1}`` --[joint ``q_i``: origin ``xyz = (0, 0, d)``, ``rpy = (0, 0, theta + offset)``,
  axis z]--> ``axis{i}`` --[fixed ``dh{i}``: ``xyz = (a, 0, 0)``, ``rpy = (alpha, 0, 0)``]-->
  ``frame{i}``;
- **modified**, ``A_i = Rx(alpha) Tx(a) Rz(theta + offset + q) Tz(d)``: ``frame{i-1}``
  --[fixed ``dh{i}``: ``xyz = (a, 0, 0)``, ``rpy = (alpha, 0, 0)``]--> ``axis{i}``
  --[joint ``q_i``: ``xyz = (0, 0, d)``, ``rpy = (0, 0, theta + offset)``, axis z]-->
  ``frame{i}``.

A prismatic joint moves along z instead, with ``d + offset`` in the origin and ``theta`` in its
rpy. Rz and Tz commute, as do Rx and Tx, which makes each split exact.

The tree is ``world`` --[fixed ``base``]--> ``frame0`` ... ``frame{n}`` --[fixed ``tool``]-->
``tool``: 2n + 2 joints, of which n move, and 2n + 3 links. Link ``frame{i}`` is
``robot.fk_all(q)[..., i, :, :]`` and link ``tool`` is ``robot.fk(q)``. The moving joints carry the
robot's joint names (``robot.joint_names``), in order.

Limits. URDF requires ``effort`` and ``velocity`` on every moving joint, and readers that honour
them treat ``0`` as a joint that cannot move, so no limit is ever written as zero:

- a revolute joint with ``qlim=None`` is written ``type="continuous"`` (no ``lower``/``upper``);
  a prismatic one without limits gets ``lower/upper = -/+`` :data:`UNLIMITED_POSITION` m, since
  URDF has no unlimited prismatic joint;
- ``velocity`` is the table's ``qdlim`` (rad/s or m/s) where it has one, else
  :data:`UNLIMITED_VELOCITY`;
- ``effort`` is :data:`UNLIMITED_EFFORT` (N m or N): dhkin tables hold no effort data;
- ``qddlim`` is not written: URDF has no acceleration limit.

Numbers are written with ``repr``, so the file holds the table's float64 values exactly.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING

import numpy as np
import torch

from .errors import InputValueError

if TYPE_CHECKING:
    import pytorch_kinematics

    from .dh import DHRobot

__all__ = [
    "END_LINK",
    "ROOT_LINK",
    "UNLIMITED_EFFORT",
    "UNLIMITED_POSITION",
    "UNLIMITED_VELOCITY",
    "matrix_to_rpy",
    "to_pk",
    "to_urdf",
]

ROOT_LINK = "world"
"""Name of the URDF root link (the world frame of :meth:`dhkin.DHRobot.fk`)."""
END_LINK = "tool"
"""Name of the URDF link of the tool frame (the pose :meth:`dhkin.DHRobot.fk` returns)."""
UNLIMITED_POSITION = 1.0e9
"""``lower``/``upper`` magnitude (m) written for a prismatic joint without ``qlim``."""
UNLIMITED_VELOCITY = 1.0e9
"""``velocity`` (rad/s or m/s) written for a joint without ``qdlim``."""
UNLIMITED_EFFORT = 1.0e9
"""``effort`` (N m or N) written for every joint: dhkin tables hold no effort data."""


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation matrix: ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Accurate to rounding everywhere, gimbal lock (pitch = ±π/2) included: yaw is taken from
    the first column, and roll and pitch from ``Rz(yaw)ᵀ R``, whose entries stay well-scaled.

    Args:
        R: Rotation matrix, (3, 3) float64.

    Returns:
        ``(roll, pitch, yaw)`` in radians.
    """
    yaw = math.atan2(float(R[1, 0]), float(R[0, 0]))
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rp = np.array([[cy, sy, 0.0], [-sy, cy, 0.0], [0.0, 0.0, 1.0]]) @ R  # Ry(pitch) Rx(roll)
    pitch = math.atan2(-float(Rp[2, 0]), float(Rp[0, 0]))
    roll = math.atan2(-float(Rp[1, 2]), float(Rp[1, 1]))
    return roll, pitch, yaw


def _fmt(*values: float) -> str:
    return " ".join(repr(float(v)) for v in values)


def _scalar(value: float | torch.Tensor, what: str) -> float:
    if isinstance(value, torch.Tensor):
        if value.numel() != 1:
            raise InputValueError(
                f"{what}: expected a scalar parameter for URDF export, got a tensor of shape "
                f"{tuple(value.shape)}"
            )
        return float(value.detach().reshape(()).item())
    return float(value)


def _matrix(T: torch.Tensor | None, what: str) -> np.ndarray | None:
    if T is None:
        return None
    if T.shape != (4, 4):
        raise InputValueError(
            f"{what}: expected a single (4, 4) transform for URDF export, got shape "
            f"{tuple(T.shape)}"
        )
    return T.detach().to(device="cpu", dtype=torch.float64).numpy()


def _link(robot_el: ET.Element, name: str) -> None:
    ET.SubElement(robot_el, "link", name=name)


def _joint(
    robot_el: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    rpy: tuple[float, float, float],
) -> ET.Element:
    j = ET.SubElement(robot_el, "joint", name=name, type=kind)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)
    ET.SubElement(j, "origin", xyz=_fmt(*xyz), rpy=_fmt(*rpy))
    return j


def _fixed_transform(
    robot_el: ET.Element, name: str, parent: str, child: str, T: np.ndarray | None
) -> None:
    if T is None:
        xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    else:
        xyz = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))
        rpy = matrix_to_rpy(T[:3, :3])
    _joint(robot_el, name, "fixed", parent, child, xyz, rpy)


def to_urdf(robot: DHRobot) -> str:
    """URDF text of a D-H robot (the structure is described in :mod:`dhkin.urdf`).

    Args:
        robot: A robot with scalar parameters and an unbatched base and tool.

    Returns:
        The URDF document: root link ``world``, end link ``tool``, 2n + 2 joints (n moving).

    Raises:
        InputValueError: A parameter, the base or the tool is batched, or a joint name clashes
            with a fixed joint's name (``base``, ``tool``, ``dh1`` ... ``dhn``).
    """
    names = robot.joint_names
    fixed = ["base", "tool", *(f"dh{i + 1}" for i in range(robot.n))]
    all_names = [*names, *fixed]
    if len(set(all_names)) != len(all_names):
        dup = sorted({x for x in all_names if all_names.count(x) > 1})
        raise InputValueError(
            f"robot.joint_names: expected unique names that differ from the fixed joints "
            f"'base', 'tool', 'dh<i>', found duplicates {dup}"
        )
    root = ET.Element("robot", name=robot.name)
    _link(root, ROOT_LINK)
    _link(root, "frame0")
    _fixed_transform(root, "base", ROOT_LINK, "frame0", _matrix(robot.base, "robot.base"))
    modified = robot.convention == "modified"
    for i, link in enumerate(robot.links):
        what = f"robot.links[{i}]"
        theta, d, a, alpha, offset = (
            _scalar(getattr(link, f), f"{what}.{f}") for f in ("theta", "d", "a", "alpha", "offset")
        )
        if link.revolute:
            z_xyz, z_rpy = (0.0, 0.0, d), (0.0, 0.0, theta + offset)
            kind = "revolute" if link.qlim is not None else "continuous"
        else:
            z_xyz, z_rpy = (0.0, 0.0, d + offset), (0.0, 0.0, theta)
            kind = "prismatic"
        x_xyz, x_rpy = (a, 0.0, 0.0), (alpha, 0.0, 0.0)
        prev, axis, frame = f"frame{i}", f"axis{i + 1}", f"frame{i + 1}"
        _link(root, axis)
        _link(root, frame)
        # standard: joint (z part) then fixed (x part); modified: fixed (x part) then joint
        j_parent, j_child = (axis, frame) if modified else (prev, axis)
        f_parent, f_child = (prev, axis) if modified else (axis, frame)
        if modified:
            _joint(root, f"dh{i + 1}", "fixed", f_parent, f_child, x_xyz, x_rpy)
        j = _joint(root, names[i], kind, j_parent, j_child, z_xyz, z_rpy)
        ET.SubElement(j, "axis", xyz="0.0 0.0 1.0")
        velocity = UNLIMITED_VELOCITY if link.qdlim is None else link.qdlim
        lim = {"effort": repr(UNLIMITED_EFFORT), "velocity": repr(float(velocity))}
        if link.qlim is not None:
            lim["lower"], lim["upper"] = repr(link.qlim[0]), repr(link.qlim[1])
        elif not link.revolute:
            lim["lower"], lim["upper"] = repr(-UNLIMITED_POSITION), repr(UNLIMITED_POSITION)
        ET.SubElement(j, "limit", lim)
        if not modified:
            _joint(root, f"dh{i + 1}", "fixed", f_parent, f_child, x_xyz, x_rpy)
    _link(root, END_LINK)
    _fixed_transform(root, "tool", f"frame{robot.n}", END_LINK, _matrix(robot.tool, "robot.tool"))
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def to_pk(
    robot: DHRobot, *, dtype: torch.dtype | None = None, device: torch.device | str | None = None
) -> pytorch_kinematics.SerialChain:
    """A pytorch-kinematics serial chain of the robot, from :func:`to_urdf`.

    pytorch-kinematics parses URDF origins in float32, so the chain's constant transforms carry
    float32 rounding (about 1e-7 relative) even after ``dtype=torch.float64``.

    Args:
        robot: A robot with scalar parameters and an unbatched base and tool.
        dtype: Optional dtype to move the chain to (its default is float32).
        device: Optional device to move the chain to.

    Returns:
        ``pytorch_kinematics.SerialChain`` from ``world`` to ``tool``; its joint values are
        ``q`` in the order of ``robot.joint_names``.
    """
    import pytorch_kinematics as pk

    chain = pk.build_serial_chain_from_urdf(to_urdf(robot), END_LINK)
    if dtype is not None or device is not None:
        chain = chain.to(dtype=dtype, device=device)
    return chain
