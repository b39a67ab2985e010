"""Writing robots as YAML tables that :func:`~dhkin.robots.load_robot` reads back unchanged.

The table is written in SI units and radians (no ``units`` key), every number as the shortest
decimal that reads back to the same float64 (Python's ``repr``), so a written robot loads with
exactly its values: convention, joint types, theta, d, a, alpha, offset, ``qlim`` (``null`` for
continuous joints), ``qdlim``, ``qddlim``, ``radius``, joint names, named configurations, base
and tool (as 4x4 matrices). Float32 tensor parameters are written as their exact float64
values (they load as Python floats).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
import yaml

from ..errors import InputValueError

if TYPE_CHECKING:
    from ..dh import DHRobot
    from ..links import Param

__all__ = ["robot_to_dict", "save_robot", "to_yaml"]

_HEADER = "# dhkin robot table (written by dhkin.save_robot): metres and radians\n"


def _scalar(value: Param, what: str) -> float:
    if isinstance(value, torch.Tensor):
        if value.dim() != 0:
            raise InputValueError(
                f"{what}: expected a scalar parameter to write a robot table, got a tensor of "
                f"shape {tuple(value.shape)} (a table holds one robot; write each robot of a "
                "batch separately)"
            )
        return float(value.detach().cpu().double().item())
    return float(value)


def _matrix(T: torch.Tensor | None, what: str) -> list[list[float]] | None:
    if T is None:
        return None
    if T.shape != (4, 4):
        raise InputValueError(
            f"{what}: expected a single (4, 4) transform to write a robot table, got shape "
            f"{tuple(T.shape)}"
        )
    rows: list[list[float]] = T.detach().cpu().double().tolist()
    return rows


def robot_to_dict(robot: DHRobot, *, description: str | None = None) -> dict[str, Any]:
    """The table of a robot as the plain mapping a YAML file holds (inverse of ``robot_from_dict``).

    Args:
        robot: A robot with unbatched parameters, base and tool.
        description: Optional free text stored under ``description``.

    Returns:
        A mapping of ``name``, ``convention``, optional ``description``, ``base`` and ``tool``
        (4x4 lists), ``links`` (one mapping per link, every field) and ``configs`` (when the
        robot has any); metres and radians, Python floats.

    Raises:
        InputValueError: A parameter, the base or the tool has a batch dimension.
    """
    if description is not None and not isinstance(description, str):
        raise InputValueError(f"description: expected a string or None, got {description!r}")
    out: dict[str, Any] = {"name": str(robot.name), "convention": robot.convention}
    if description is not None:
        out["description"] = description
    for key in ("base", "tool"):
        T = _matrix(getattr(robot, key), f"robot.{key}")
        if T is not None:
            out[key] = T
    links: list[dict[str, Any]] = []
    for i, link in enumerate(robot.links):
        what = f"robot.links[{i}]"
        row: dict[str, Any] = {"type": "revolute" if link.revolute else "prismatic"}
        for f in ("theta", "d", "a", "alpha", "offset"):
            row[f] = _scalar(getattr(link, f), f"{what}.{f}")
        row["qlim"] = None if link.qlim is None else [float(v) for v in link.qlim]
        row["qdlim"] = link.qdlim
        row["qddlim"] = link.qddlim
        row["radius"] = float(link.radius)
        if link.name is not None:
            row["name"] = str(link.name)
        links.append(row)
    out["links"] = links
    if robot.configs:
        out["configs"] = {str(k): [float(v) for v in vals] for k, vals in robot.configs.items()}
    return out


def _new_file_mode() -> int:
    """The mode ``open(path, "w")`` gives a new file: 0o666 less the process umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper (floats as ``repr``, strings quoted where needed), no aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.SequenceNode:
    """Lists of numbers inline (``[0.0, 1.0]``), lists of lists as blocks of such rows."""
    flat = not any(isinstance(v, (list, dict)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)


_Dumper.add_representer(list, _represent_list)


_GEOMETRY = ("type", "theta", "d", "a", "alpha", "offset")


def _dump(data: Any, *, flow: bool) -> str:
    return yaml.dump(
        data,
        Dumper=_Dumper,
        sort_keys=False,
        default_flow_style=flow,
        allow_unicode=True,
        width=1_000_000,  # no line breaks inside a row or a list
    )


def _row(row: dict[str, Any]) -> str:
    """A link as a flow mapping on two lines: geometry, then limits, radius and name."""
    geometry = _dump({k: row[k] for k in _GEOMETRY}, flow=True).strip()
    rest = _dump({k: v for k, v in row.items() if k not in _GEOMETRY}, flow=True).strip()
    return f"  - {geometry[:-1]},\n     {rest[1:]}\n"


def to_yaml(robot: DHRobot, *, description: str | None = None) -> str:
    """The YAML table of a robot, which :func:`~dhkin.robots.load_robot` reads back unchanged.

    Args:
        robot: A robot with unbatched parameters, base and tool.
        description: Optional free text stored under ``description``.

    Returns:
        The document (see :mod:`dhkin.robots` for the format), in metres and radians.

    Raises:
        InputValueError: A parameter, the base or the tool has a batch dimension.
    """
    data = robot_to_dict(robot, description=description)
    links, configs = data.pop("links"), data.pop("configs", None)
    text = _HEADER + _dump(data, flow=False)
    text += "links:\n" + "".join(_row(row) for row in links)
    if configs is not None:
        text += _dump({"configs": configs}, flow=False)
    return text


def save_robot(
    robot: DHRobot, path: str | os.PathLike[str], *, description: str | None = None
) -> Path:
    """Write a robot's YAML table to a file, atomically.

    The text of :func:`to_yaml` goes to a temporary file in the same folder, which is flushed
    to disk and then renamed over ``path``: a reader sees the old file or the new one, never a
    partial one. ``load_robot(path)`` returns the same robot (a string path needs a ``.yaml`` or
    ``.yml`` suffix or a folder part to be read as a path rather than a built-in name).

    Args:
        robot: A robot with unbatched parameters, base and tool.
        path: The file to write; its folder must exist.
        description: Optional free text stored under ``description``.

    Returns:
        The path written.

    Raises:
        InputValueError: A parameter, the base or the tool has a batch dimension.
        OSError: The file cannot be written.

    Example:
        >>> import dhkin, tempfile, pathlib
        >>> arm = dhkin.load_robot("planar2r")
        >>> out = dhkin.save_robot(arm, pathlib.Path(tempfile.mkdtemp()) / "arm.yaml")
        >>> dhkin.load_robot(out).to_yaml() == arm.to_yaml()
        True
    """
    text = to_yaml(robot, description=description)
    out = Path(path)
    mode = out.stat().st_mode & 0o777 if out.is_file() else _new_file_mode()
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, mode)  # mkstemp makes 0600; keep the mode a plain write would give
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
