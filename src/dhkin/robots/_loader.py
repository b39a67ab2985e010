"""Reading and validating YAML robot tables (the format is documented in :mod:`dhkin.robots`)."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from ..dh import DHRobot
from ..errors import RobotTableError, UnknownRobotError
from ..links import Link, Prismatic, Revolute

__all__ = ["list_robots", "load_robot", "robot_from_dict", "robot_path"]

_DIR = Path(__file__).resolve().parent
_TOP_REQUIRED = ("name", "convention", "links")
_TOP_OPTIONAL = ("description", "units", "base", "tool", "configs")
_LINK_REQUIRED = ("type", "theta", "d", "a", "alpha", "offset", "qlim", "qdlim", "qddlim", "radius")
_LINK_OPTIONAL = ("name",)
_LENGTH_UNITS = {"m": 1.0, "mm": 1000.0}  # divisor to metres
_ANGLE_UNITS = ("rad", "deg")
_RIGID_TOL = 1e-6
_NOTHING = object()
# a float with an exponent that PyYAML (YAML 1.1) reads as a string: 1e-4, 1.0e4, .5E3
_EXPONENT_STRING = re.compile(r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+")


class _Quoted(str):
    """A YAML scalar written in quotes: text, even where it looks like a number."""

    __slots__ = ()


class _DuplicateKey(yaml.YAMLError):
    """A mapping holds a key twice (raised while a table is constructed)."""

    def __init__(self, node: yaml.Node, key: object, lines: tuple[int, int]) -> None:
        super().__init__(f"duplicate key {key!r}")
        self.node, self.key, self.lines = node, key, lines


class _TableLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that rejects duplicate mapping keys and marks quoted strings.

    PyYAML keeps the last of two equal keys silently (``alpha: 0.0, alpha: 90.0`` reads as
    90); here a mapping with a repeated key raises :class:`_DuplicateKey` instead (keys merged
    in with ``<<`` may still be overridden, as YAML means them to be). Quoted scalars become
    :class:`_Quoted`, so that a quoted number can be reported as a string.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                if key in seen:
                    raise _DuplicateKey(node, key, (seen[key], line))
                seen[key] = line
            except TypeError:  # an unhashable key: PyYAML reports it
                continue
        return super().construct_mapping(node, deep=deep)

    def construct_quoted_str(self, node: yaml.ScalarNode) -> str:
        """A string scalar; :class:`_Quoted` if it was written in quotes."""
        value = str(self.construct_scalar(node))
        return _Quoted(value) if node.style in ("'", '"') else value


_TableLoader.add_constructor("tag:yaml.org,2002:str", _TableLoader.construct_quoted_str)


def _node_path(root: yaml.Node, target: yaml.Node) -> list[str | int] | None:
    """Keys and indices from ``root`` down to ``target`` (identity), or None."""
    if root is target:
        return []
    children: list[tuple[str | int, yaml.Node]] = []
    if isinstance(root, yaml.MappingNode):
        children = [(str(k.value), v) for k, v in root.value if isinstance(k, yaml.ScalarNode)]
    elif isinstance(root, yaml.SequenceNode):
        children = list(enumerate(root.value))
    for step, child in children:
        sub = _node_path(child, target)
        if sub is not None:
            return [step, *sub]
    return None


def _parse(text: str, source: str) -> object:
    """The YAML document of a table, duplicate keys rejected with file, link and key."""
    loader = _TableLoader(text)
    root = None
    try:
        root = loader.get_single_node()
        return None if root is None else loader.construct_document(root)
    except _DuplicateKey as exc:
        path = _node_path(root, exc.node) if root is not None else None
        tab = _Table(source)
        link = None
        if path is not None and len(path) >= 2 and path[0] == "links" and isinstance(path[1], int):
            link, path = path[1], path[2:]
        prefix = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path or [])
        first, again = exc.lines
        where = f"on line {first}" if first == again else f"on lines {first} and {again}"
        raise tab.error(
            f"{prefix.lstrip('.')}.{exc.key}".lstrip("."),
            f"each key once in a mapping, found this key twice ({where}); PyYAML would keep "
            "the last value silently",
            link=link,
        ) from None
    except yaml.YAMLError as exc:
        raise RobotTableError(f"{source}: not valid YAML: {exc}") from exc
    finally:
        loader.dispose()


class _Table:
    """Error reporting and unit conversion for one table being read."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.length_div = 1.0
        self.degrees = False

    def error(
        self, field: str, expected: str, got: object = _NOTHING, *, link: int | None = None
    ) -> RobotTableError:
        """A :class:`RobotTableError` naming the file, the link and the field."""
        where = f"links[{link}] (joint {link + 1}): " if link is not None else ""
        what = f"field {field!r}: " if field else ""
        tail = "" if got is _NOTHING else f", got {got!r}"
        return RobotTableError(f"{self.source}: {where}{what}expected {expected}{tail}")

    # ------------------------------------------------------------ conversion
    def length(self, v: float) -> float:
        """Convert a length in the table's unit to metres."""
        return v / self.length_div if self.length_div != 1.0 else v

    def angle(self, v: float) -> float:
        """Convert an angle in the table's unit to radians."""
        return math.radians(v) if self.degrees else v

    def joint(self, v: float, revolute: bool) -> float:
        """Convert a joint quantity (angle for revolute, length for prismatic)."""
        return self.angle(v) if revolute else self.length(v)

    # --------------------------------------------------------------- readers
    def number(self, value: object, field: str, *, link: int | None = None) -> float:
        """A finite number (int or float, not bool)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, _Quoted) and _numeric_string(value):
                raise self.error(
                    field,
                    f"a number, got the quoted string {str(value)!r}: a value in quotes is "
                    "text, so write the number without quotes"
                    + (
                        " (an exponent as 1.0e-4 or 1.0e+4)"
                        if _EXPONENT_STRING.fullmatch(value)
                        else ""
                    ),
                    link=link,
                )
            if isinstance(value, str) and _EXPONENT_STRING.fullmatch(value):
                raise self.error(
                    field,
                    f"a number, got the string {value!r}: PyYAML reads an exponent without a "
                    "decimal point or without a sign as a string, so write 1.0e-4 or 1.0e+4 "
                    "rather than 1e-4 or 1.0e4",
                    link=link,
                )
            raise self.error(
                field, "a number", str(value) if isinstance(value, str) else value, link=link
            )
        out = float(value)
        if not math.isfinite(out):
            raise self.error(field, "a finite number", value, link=link)
        return out

    def numbers(
        self, value: object, field: str, size: int, *, link: int | None = None
    ) -> list[float]:
        """A list of exactly ``size`` finite numbers."""
        if not isinstance(value, list) or len(value) != size:
            raise self.error(field, f"a list of {size} numbers", value, link=link)
        return [self.number(v, f"{field}[{k}]", link=link) for k, v in enumerate(value)]

    def mapping(
        self,
        value: object,
        field: str,
        required: tuple[str, ...],
        optional: tuple[str, ...],
        *,
        link: int | None = None,
    ) -> dict[str, Any]:
        """A mapping with string keys, all required keys and no unknown keys."""
        if not isinstance(value, dict):
            what = "a mapping of link fields" if link is not None and not field else "a mapping"
            raise self.error(field, what, value, link=link)
        prefix = f"{field}." if field else ""
        for key in value:
            if not isinstance(key, str):
                raise self.error(f"{prefix}{key!r}", "string keys", key, link=link)
        allowed = required + optional
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise self.error(
                f"{prefix}{unknown[0]}",
                f"one of the keys {', '.join(allowed)}; this key is unknown",
                link=link,
            )
        missing = [k for k in required if k not in value]
        if missing:
            raise self.error(
                f"{prefix}{missing[0]}",
                f"this required key to be present (missing: {', '.join(missing)}; "
                f"required: {', '.join(required)})",
                link=link,
            )
        return value


def _numeric_string(s: str) -> bool:
    try:
        float(s.replace("_", ""))
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------- parts
def _read_units(tab: _Table, value: object) -> None:
    units = tab.mapping(value, "units", (), ("length", "angle"))
    length = units.get("length", "m")
    if length not in _LENGTH_UNITS:
        raise tab.error("units.length", "'m' or 'mm'", length)
    angle = units.get("angle", "rad")
    if angle not in _ANGLE_UNITS:
        raise tab.error("units.angle", "'rad' or 'deg'", angle)
    tab.length_div = _LENGTH_UNITS[str(length)]
    tab.degrees = angle == "deg"


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (URDF's fixed-axis roll, pitch, yaw)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _read_transform(tab: _Table, value: object, field: str) -> torch.Tensor:
    T = np.eye(4)
    if isinstance(value, dict):
        compact = tab.mapping(value, field, (), ("xyz", "rpy"))
        xyz = tab.numbers(compact.get("xyz", [0.0, 0.0, 0.0]), f"{field}.xyz", 3)
        rpy = tab.numbers(compact.get("rpy", [0.0, 0.0, 0.0]), f"{field}.rpy", 3)
        T[:3, :3] = _rpy_matrix(*(tab.angle(v) for v in rpy))
        T[:3, 3] = [tab.length(v) for v in xyz]
        return torch.from_numpy(T)
    expected = "a 4x4 matrix (list of 4 rows of 4 numbers) or a mapping {xyz: [..], rpy: [..]}"
    if not isinstance(value, list) or len(value) != 4:
        raise tab.error(field, expected, value)
    for r, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 4:
            raise tab.error(f"{field}[{r}]", "a row of 4 numbers", row)
        T[r] = [tab.number(v, f"{field}[{r}][{c}]") for c, v in enumerate(row)]
    if not np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise tab.error(f"{field}[3]", "the last row [0, 0, 0, 1]", value[3])
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), rtol=0.0, atol=_RIGID_TOL) or np.linalg.det(R) < 0.0:
        raise tab.error(
            field, f"an orthonormal rotation block with determinant +1 (to {_RIGID_TOL})"
        )
    T[:3, 3] = [tab.length(v) for v in T[:3, 3]]
    return torch.from_numpy(T)


def _read_limit(tab: _Table, value: object, field: str, i: int, revolute: bool) -> float | None:
    if value is None:
        return None
    v = tab.number(value, field, link=i)
    if not v > 0.0:
        raise tab.error(field, "a positive number or null", value, link=i)
    return tab.joint(v, revolute)


def _read_link(tab: _Table, value: object, i: int) -> Link:
    row = tab.mapping(value, "", _LINK_REQUIRED, _LINK_OPTIONAL, link=i)
    kind = row["type"]
    if kind not in ("revolute", "prismatic"):
        raise tab.error("type", "'revolute' or 'prismatic'", kind, link=i)
    rev = kind == "revolute"
    theta = tab.angle(tab.number(row["theta"], "theta", link=i))
    d = tab.length(tab.number(row["d"], "d", link=i))
    a = tab.length(tab.number(row["a"], "a", link=i))
    alpha = tab.angle(tab.number(row["alpha"], "alpha", link=i))
    offset = tab.joint(tab.number(row["offset"], "offset", link=i), rev)
    qlim: tuple[float, float] | None = None
    if row["qlim"] is not None:
        lo, hi = tab.numbers(row["qlim"], "qlim", 2, link=i)
        if not lo < hi:
            raise tab.error(
                "qlim", "[lower, upper] with lower < upper, or null", row["qlim"], link=i
            )
        qlim = (tab.joint(lo, rev), tab.joint(hi, rev))
    qdlim = _read_limit(tab, row["qdlim"], "qdlim", i, rev)
    qddlim = _read_limit(tab, row["qddlim"], "qddlim", i, rev)
    radius = tab.number(row["radius"], "radius", link=i)
    if radius < 0.0:
        raise tab.error("radius", "a number >= 0", row["radius"], link=i)
    name = row.get("name")
    if name is not None and (not isinstance(name, str) or not name):
        raise tab.error("name", "a non-empty string", name, link=i)
    cls = Revolute if rev else Prismatic
    try:
        return cls(
            theta=theta,
            d=d,
            a=a,
            alpha=alpha,
            offset=offset,
            qlim=qlim,
            qdlim=qdlim,
            qddlim=qddlim,
            radius=tab.length(radius),
            name=None if name is None else str(name),
        )
    except RobotTableError as exc:  # pragma: no cover - every field is checked above
        raise RobotTableError(f"{tab.source}: links[{i}] (joint {i + 1}): {exc}") from exc


def _read_configs(tab: _Table, value: object, links: list[Link]) -> dict[str, tuple[float, ...]]:
    if not isinstance(value, dict):
        raise tab.error("configs", "a mapping of name -> list of joint values", value)
    n = len(links)
    out: dict[str, tuple[float, ...]] = {}
    for key, vals in value.items():
        if not isinstance(key, str) or not key:
            raise tab.error(f"configs.{key!r}", "a non-empty string name", key)
        field = f"configs.{key}"
        if not isinstance(vals, list) or len(vals) != n:
            got = f"{len(vals)} values" if isinstance(vals, list) else repr(vals)
            raise tab.error(field, f"a list of {n} joint values (one per link), got {got}")
        out[str(key)] = tuple(
            tab.joint(tab.number(v, f"{field}[{j}]"), link.revolute)
            for j, (v, link) in enumerate(zip(vals, links, strict=True))
        )
    return out


# ------------------------------------------------------------------------ API
def robot_from_dict(data: object, source: str = "<dict>") -> DHRobot:
    """Build a robot from a parsed table (the mapping a YAML file holds).

    Args:
        data: The table, as ``yaml.safe_load`` returns it; see :mod:`dhkin.robots`.
        source: Name used at the start of error messages (normally the file path).

    Returns:
        The robot, in metres and radians.

    Raises:
        RobotTableError: The table is malformed; the message names ``source``, the link index and
            the field.
    """
    tab = _Table(source)
    top = tab.mapping(data, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = top["name"]
    if not isinstance(name, str) or not name:
        raise tab.error("name", "a non-empty string", name)
    convention = top["convention"]
    if convention not in ("standard", "modified"):
        raise tab.error("convention", "'standard' or 'modified'", convention)
    desc = top.get("description")
    if desc is not None and not isinstance(desc, str):
        raise tab.error("description", "a string", desc)
    if "units" in top:
        _read_units(tab, top["units"])
    rows = top["links"]
    if not isinstance(rows, list) or not rows:
        raise tab.error("links", "a non-empty list of links", rows)
    links = [_read_link(tab, row, i) for i, row in enumerate(rows)]
    seen: dict[str, int] = {}
    for i, link in enumerate(links):
        jn = link.name or f"q{i + 1}"
        if jn in seen:
            raise tab.error("name", f"a joint name not used by links[{seen[jn]}]", jn, link=i)
        seen[jn] = i
    base = _read_transform(tab, top["base"], "base") if top.get("base") is not None else None
    tool = _read_transform(tab, top["tool"], "tool") if top.get("tool") is not None else None
    configs = _read_configs(tab, top["configs"], links) if top.get("configs") is not None else {}
    return DHRobot(
        links=links,
        convention="modified" if convention == "modified" else "standard",
        base=base,
        tool=tool,
        name=str(name),
        configs=configs,
    )


def list_robots() -> list[str]:
    """Names of the built-in robot tables, sorted.

    Returns:
        Names accepted by :func:`load_robot`, e.g. ``["panda", "planar2r", ...]``.
    """
    return sorted(p.stem for p in _DIR.glob("*.yaml"))


def robot_path(name: str) -> Path:
    """Path of a built-in robot table.

    Args:
        name: A name from :func:`list_robots`.

    Returns:
        The YAML file that ships with dhkin.

    Raises:
        UnknownRobotError: ``name`` is not a built-in robot.
    """
    known = list_robots()
    if name not in known:
        raise UnknownRobotError(
            f"name_or_path: unknown built-in robot {name!r}; known robots: {', '.join(known)} "
            "(or pass a path to a .yaml file)"
        )
    return _DIR / f"{name}.yaml"


def _is_path(name_or_path: str | os.PathLike[str]) -> bool:
    if isinstance(name_or_path, os.PathLike):
        return True
    s = str(name_or_path)
    return s.endswith((".yaml", ".yml")) or os.sep in s or "/" in s


def load_robot(name_or_path: str | os.PathLike[str]) -> DHRobot:
    """Load a robot from a built-in name or a YAML file.

    Args:
        name_or_path: A built-in name (see :func:`list_robots`), or a path to a YAML table (any
            ``os.PathLike``, or a string ending in ``.yaml``/``.yml`` or containing a path
            separator). The format is documented in :mod:`dhkin.robots`.

    Returns:
        The robot, in metres and radians, with the table's named configurations.

    Raises:
        UnknownRobotError: A name that is not a built-in robot.
        RobotTableError: A file that cannot be read or parsed, or a malformed table; the message
            names the file, the link index and the field.

    Example:
        >>> import dhkin
        >>> dhkin.load_robot("planar2r").n
        2
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise UnknownRobotError(
            f"name_or_path: expected a robot name or a path, got {type(name_or_path).__name__}"
        )
    path = Path(name_or_path) if _is_path(name_or_path) else robot_path(str(name_or_path))
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RobotTableError(f"{source}: cannot read the robot table ({exc.strerror})") from exc
    data = _parse(text, source)
    if not isinstance(data, Mapping):
        raise RobotTableError(
            f"{source}: expected a mapping at the top level (name, convention, links, ...), "
            f"got {type(data).__name__}"
        )
    return robot_from_dict(dict(data), source)
