"""YAML robot tables: the built-in robots, unit conversion, and the errors of malformed tables."""

from __future__ import annotations

import copy
import math
import os
import re
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.errors import DHKinError, RobotTableError, UnknownRobotError
from dhkin.robots import list_robots, load_robot, robot_from_dict, robot_path

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import roboticstoolbox as rtb
    from scipy.spatial.transform import Rotation

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

PI = math.pi
BUILTIN = [
    "panda",
    "planar2r",
    "planar3r",
    "puma560",
    "puma560_corke",
    "scara",
    "stanford",
    "ur5",
]


# ------------------------------------------------------------------------------ built-ins
def test_list_robots() -> None:
    assert list_robots() == BUILTIN


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_loads(name: str) -> None:
    robot = load_robot(name)
    assert isinstance(robot, dhkin.DHRobot)
    assert robot.name == name
    assert robot_path(name).name == f"{name}.yaml"
    assert robot.configs, "every built-in has named configurations"
    for values in robot.configs.values():
        assert len(values) == robot.n
    lim = robot.qlim
    finite = torch.isfinite(lim).all(dim=1)
    assert bool((lim[finite, 0] < lim[finite, 1]).all())
    assert bool((robot.radius > 0).all())
    assert bool((robot.qdlim > 0).all()) and bool(torch.isfinite(robot.qdlim).all())
    assert bool((robot.qddlim > 0).all()) and bool(torch.isfinite(robot.qddlim).all())
    assert len(set(robot.joint_names)) == robot.n
    T = robot.fk(robot.config(next(iter(robot.configs))))
    assert T.shape == (4, 4) and T.dtype == torch.float64


def test_builtin_joint_counts_and_types() -> None:
    kinds = {
        name: "".join("R" if r else "P" for r in load_robot(name).revolute) for name in BUILTIN
    }
    assert kinds == {
        "panda": "RRRRRRR",
        "planar2r": "RR",
        "planar3r": "RRR",
        "puma560": "RRRRRR",
        "puma560_corke": "RRRRRR",
        "scara": "RRPR",
        "stanford": "RRPRRR",
        "ur5": "RRRRRR",
    }
    assert load_robot("panda").convention == "modified"
    assert load_robot("ur5").convention == "standard"


def test_puma560_is_the_seed_table() -> None:
    """The seed course's table, written out here in mm and degrees."""
    robot = load_robot("puma560")
    alpha_deg = [-90.0, 0.0, 90.0, -90.0, 90.0, 0.0]
    a_mm = [0.0, 431.8, 0.0, 0.0, 0.0, 0.0]
    d_mm = [0.0, 149.09, 0.0, 433.07, 0.0, 56.25]
    theta_shown_deg = [90.0, 0.0, 90.0, 0.0, 0.0, 0.0]
    qlim_deg = [[-160, 160], [-225, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]]
    assert robot.convention == "standard"
    assert robot.base is None and robot.tool is None
    np.testing.assert_allclose(robot.alpha.numpy(), np.radians(alpha_deg), rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.a.numpy(), np.array(a_mm) / 1000, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.d.numpy(), np.array(d_mm) / 1000, rtol=0, atol=1e-15)
    assert robot.theta.tolist() == [0.0] * 6
    assert robot.offset.tolist() == [0.0] * 6
    np.testing.assert_allclose(robot.qlim.numpy(), np.radians(qlim_deg), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        robot.config("shown").numpy(), np.radians(theta_shown_deg), rtol=0, atol=1e-15
    )
    assert robot.config("qz").tolist() == [0.0] * 6


def test_puma560_shown_pose_against_rtb() -> None:
    """FK at the course's `shown` angles equals rtb on the same (literal) table."""
    alpha = [-PI / 2, 0.0, PI / 2, -PI / 2, PI / 2, 0.0]
    a = [0.0, 0.4318, 0.0, 0.0, 0.0, 0.0]
    d = [0.0, 0.14909, 0.0, 0.43307, 0.0, 0.05625]
    ref = rtb.DHRobot([rtb.RevoluteDH(d=d[i], a=a[i], alpha=alpha[i]) for i in range(6)])
    q = [PI / 2, 0.0, PI / 2, 0.0, 0.0, 0.0]
    robot = load_robot("puma560")
    np.testing.assert_allclose(
        robot.fk(robot.config("shown")).numpy(), ref.fkine(q).A, rtol=0, atol=1e-12
    )


def test_planar2r_limits_are_exactly_pi() -> None:
    robot = load_robot("planar2r")
    assert [link.qlim for link in robot.links] == [(-math.pi, math.pi)] * 2
    assert robot.qlim.tolist() == [[-math.pi, math.pi]] * 2
    assert robot.a.tolist() == [0.5, 0.5]
    assert robot.alpha.tolist() == [0.0, 0.0]
    assert robot.radius.tolist() == [0.03, 0.03]
    assert robot.config("zero").tolist() == [0.0, 0.0]
    assert "up" in robot.configs


def test_degree_limits_convert_exactly() -> None:
    """180 deg is math.pi and 360 deg is 2 pi exactly; configurations convert like limits."""
    assert load_robot("ur5").qlim.tolist() == [[-2 * math.pi, 2 * math.pi]] * 6
    assert load_robot("puma560_corke").config("qn").tolist() == [
        0.0,
        math.pi / 4,
        -math.pi,
        0.0,
        math.pi / 4,
        0.0,
    ]


def test_ur5_uses_manufacturer_d1() -> None:
    robot = load_robot("ur5")
    assert robot.d.tolist() == [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
    assert robot.a.tolist() == [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]


def test_unknown_builtin_lists_known_names() -> None:
    with pytest.raises(UnknownRobotError) as info:
        load_robot("puma561")
    msg = str(info.value)
    assert "puma561" in msg
    for name in BUILTIN:
        assert name in msg
    assert isinstance(info.value, DHKinError) and isinstance(info.value, ValueError)


# ----------------------------------------------------------------------- files and units
def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


MM_DEG = """
name: mixed
convention: modified
units: {length: mm, angle: deg}
base: {xyz: [100.0, -200.0, 300.0], rpy: [30.0, -45.0, 90.0]}
tool: [[0, -1, 0, 10.0], [1, 0, 0, 20.0], [0, 0, 1, 30.0], [0, 0, 0, 1]]
links:
  - {type: revolute, theta: 90.0, d: 250.0, a: 0.0, alpha: 0.0, offset: -30.0,
     qlim: [-170.0, 170.0], qdlim: 180.0, qddlim: 360.0, radius: 50.0, name: j1}
  - {type: prismatic, theta: 45.0, d: 100.0, a: 150.0, alpha: -90.0, offset: 20.0,
     qlim: [0.0, 500.0], qdlim: 250.0, qddlim: 1000.0, radius: 40.0}
  - {type: revolute, theta: 0.0, d: 0.0, a: 300.0, alpha: 90.0, offset: 0.0,
     qlim: null, qdlim: null, qddlim: null, radius: 25.0}
configs:
  home: [45.0, 250.0, -90.0]
"""

M_RAD = """
name: mixed
convention: modified
units: {length: m, angle: rad}
base: {xyz: [0.1, -0.2, 0.3], rpy: [0.5235987755982988, -0.7853981633974483, 1.5707963267948966]}
tool: [[0, -1, 0, 0.01], [1, 0, 0, 0.02], [0, 0, 1, 0.03], [0, 0, 0, 1]]
links:
  - {type: revolute, theta: 1.5707963267948966, d: 0.25, a: 0.0, alpha: 0.0,
     offset: -0.5235987755982988, qlim: [-2.9670597283903604, 2.9670597283903604],
     qdlim: 3.141592653589793, qddlim: 6.283185307179586, radius: 0.05, name: j1}
  - {type: prismatic, theta: 0.7853981633974483, d: 0.1, a: 0.15, alpha: -1.5707963267948966,
     offset: 0.02, qlim: [0.0, 0.5], qdlim: 0.25, qddlim: 1.0, radius: 0.04}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.3, alpha: 1.5707963267948966, offset: 0.0,
     qlim: null, qdlim: null, qddlim: null, radius: 0.025}
configs:
  home: [0.7853981633974483, 0.25, -1.5707963267948966]
"""


def test_units_mm_deg_equal_m_rad(tmp_path: Path) -> None:
    r1 = load_robot(_write(tmp_path / "mm_deg.yaml", MM_DEG))
    r2 = load_robot(_write(tmp_path / "m_rad.yaml", M_RAD))
    assert r1.revolute == r2.revolute == (True, False, True)
    for f in ("theta", "d", "a", "alpha", "offset", "qlim", "qdlim", "qddlim", "radius"):
        torch.testing.assert_close(getattr(r1, f), getattr(r2, f), rtol=0, atol=1e-15, msg=f)
    assert r1.base is not None and r2.base is not None
    assert r1.tool is not None and r2.tool is not None
    torch.testing.assert_close(r1.base, r2.base, rtol=0, atol=1e-15)
    torch.testing.assert_close(r1.tool, r2.tool, rtol=0, atol=1e-15)
    torch.testing.assert_close(r1.config("home"), r2.config("home"), rtol=0, atol=1e-15)
    assert r1.joint_names == ("j1", "q2", "q3")
    assert r1.links[2].qlim is None and r1.links[2].qdlim is None
    q = torch.tensor([[0.1, 0.2, 0.3], [-1.0, 0.4, 2.0]], dtype=torch.float64)
    torch.testing.assert_close(r1.fk(q), r2.fk(q), rtol=0, atol=1e-15)


def test_compact_base_is_urdf_rpy(tmp_path: Path) -> None:
    """{xyz, rpy} means Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll) = scipy's extrinsic 'xyz'."""
    robot = load_robot(_write(tmp_path / "m_rad.yaml", M_RAD))
    R = Rotation.from_euler("xyz", [30.0, -45.0, 90.0], degrees=True).as_matrix()
    assert robot.base is not None
    np.testing.assert_allclose(robot.base[:3, :3].numpy(), R, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.base[:3, 3].numpy(), [0.1, -0.2, 0.3], rtol=0, atol=0)


def test_load_by_path_forms(tmp_path: Path) -> None:
    p = _write(tmp_path / "arm.yml", M_RAD)
    assert load_robot(p).n == 3
    assert load_robot(str(p)).n == 3
    assert load_robot(robot_path("planar2r")).n == 2


def test_robot_from_dict_source_in_errors() -> None:
    with pytest.raises(RobotTableError, match=r"^my-source: "):
        robot_from_dict({"name": "x"}, source="my-source")


# ------------------------------------------------------------------------ malformed tables
def _base_table() -> dict[str, Any]:
    link = {
        "type": "revolute",
        "theta": 0.0,
        "d": 0.0,
        "a": 0.5,
        "alpha": 0.0,
        "offset": 0.0,
        "qlim": [-1.0, 1.0],
        "qdlim": 1.0,
        "qddlim": 2.0,
        "radius": 0.03,
    }
    return {
        "name": "bad",
        "convention": "standard",
        "links": [copy.deepcopy(link) for _ in range(3)],
        "configs": {"zero": [0.0, 0.0, 0.0]},
    }


def _set(path: tuple[Any, ...], value: Any) -> Any:
    def mutate(t: dict[str, Any]) -> None:
        node: Any = t
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return mutate


def _delete(path: tuple[Any, ...]) -> Any:
    def mutate(t: dict[str, Any]) -> None:
        node: Any = t
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return mutate


# (id, mutation, link index or None, field named in the message, words of the expectation)
BAD_TABLES = [
    ("unknown-top-key", _set(("colour",), "red"), None, "colour", "unknown"),
    ("missing-top-key", _delete(("convention",)), None, "convention", "required"),
    ("bad-convention", _set(("convention",), "craig"), None, "convention", "'modified'"),
    ("bad-name", _set(("name",), 3), None, "name", "string"),
    ("empty-links", _set(("links",), []), None, "links", "non-empty"),
    ("links-not-list", _set(("links",), {"a": 1}), None, "links", "list"),
    ("unknown-link-key", _set(("links", 1, "mass"), 2.0), 1, "mass", "unknown"),
    ("missing-link-key", _delete(("links", 2, "radius")), 2, "radius", "required"),
    ("link-not-mapping", _set(("links", 1), [1, 2]), 1, "links", "mapping"),
    ("unknown-type", _set(("links", 1, "type"), "spherical"), 1, "type", "'prismatic'"),
    ("string-number", _set(("links", 0, "d"), "abc"), 0, "d", "a number"),
    ("bool-number", _set(("links", 2, "a"), True), 2, "a", "a number"),
    ("null-number", _set(("links", 1, "alpha"), None), 1, "alpha", "a number"),
    ("nan", _set(("links", 1, "theta"), float("nan")), 1, "theta", "finite"),
    ("exponent-string", _set(("links", 1, "offset"), "1e-4"), 1, "offset", "1.0e-4"),
    ("qlim-reversed", _set(("links", 2, "qlim"), [1.0, 0.5]), 2, "qlim", "lower < upper"),
    ("qlim-equal", _set(("links", 0, "qlim"), [0.5, 0.5]), 0, "qlim", "lower < upper"),
    ("qlim-length", _set(("links", 1, "qlim"), [0.5]), 1, "qlim", "2 numbers"),
    ("qlim-string", _set(("links", 1, "qlim"), [0.0, "x"]), 1, "qlim[1]", "a number"),
    ("qdlim-zero", _set(("links", 2, "qdlim"), 0.0), 2, "qdlim", "positive"),
    ("qddlim-negative", _set(("links", 0, "qddlim"), -1.0), 0, "qddlim", "positive"),
    ("radius-negative", _set(("links", 1, "radius"), -0.1), 1, "radius", ">= 0"),
    ("link-name-type", _set(("links", 1, "name"), 7), 1, "name", "string"),
    ("duplicate-names", _set(("links", 2, "name"), "q1"), 2, "name", "not used by links[0]"),
    ("units-length", _set(("units",), {"length": "cm"}), None, "units.length", "'mm'"),
    ("units-angle", _set(("units",), {"angle": "grad"}), None, "units.angle", "'deg'"),
    ("units-key", _set(("units",), {"time": "s"}), None, "units.time", "unknown"),
    ("units-not-mapping", _set(("units",), "mm"), None, "units", "mapping"),
    ("config-length", _set(("configs", "zero"), [0.0, 0.0]), None, "configs.zero", "3 joint"),
    ("config-value", _set(("configs", "up"), [0.0, "a", 0.0]), None, "configs.up[1]", "number"),
    ("configs-not-mapping", _set(("configs",), [0.0]), None, "configs", "mapping"),
    ("base-rows", _set(("base",), [[1, 0, 0, 0]] * 3), None, "base", "4x4"),
    ("base-row-length", _set(("base",), [[1, 0, 0]] * 4), None, "base[0]", "4 numbers"),
    (
        "base-last-row",
        _set(("base",), [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]),
        None,
        "base[3]",
        "[0, 0, 0, 1]",
    ),
    (
        "tool-not-rigid",
        _set(("tool",), [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        None,
        "tool",
        "orthonormal",
    ),
    (
        "tool-reflection",
        _set(("tool",), [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        None,
        "tool",
        "determinant +1",
    ),
    ("base-compact-key", _set(("base",), {"quat": [1, 0, 0, 0]}), None, "base.quat", "unknown"),
    ("base-xyz-length", _set(("base",), {"xyz": [0.0, 1.0]}), None, "base.xyz", "3 numbers"),
    ("tool-rpy-string", _set(("tool",), {"rpy": [0, 0, "1e-3"]}), None, "tool.rpy[2]", "1.0e-4"),
]


@pytest.mark.parametrize(
    ("mutate", "link", "field", "expected"),
    [pytest.param(*case[1:], id=case[0]) for case in BAD_TABLES],
)
def test_malformed_table_names_file_link_field(
    tmp_path: Path, mutate: Any, link: int | None, field: str, expected: str
) -> None:
    table = _base_table()
    mutate(table)
    path = _write(tmp_path / "broken_arm.yaml", yaml.safe_dump(table))
    with pytest.raises(RobotTableError) as info:
        load_robot(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    if link is not None:
        assert f"links[{link}] (joint {link + 1})" in msg, msg
    else:
        assert "links[" not in msg.split("expected")[0], msg
    assert f"'{field}'" in msg or f"{field}" in msg.split("expected")[0], msg
    assert expected in msg, msg
    assert isinstance(info.value, ValueError)


def test_valid_base_table_loads(tmp_path: Path) -> None:
    """The table the error cases start from is itself valid."""
    robot = load_robot(_write(tmp_path / "ok.yaml", yaml.safe_dump(_base_table())))
    assert robot.n == 3


def test_exponent_without_dot_in_yaml_text(tmp_path: Path) -> None:
    """PyYAML reads `1e-4` as a string: the error says how to write the number."""
    text = yaml.safe_dump(_base_table()).replace("qddlim: 2.0", "qddlim: 1e-4", 1)
    assert "1e-4" in text
    path = _write(tmp_path / "exp.yaml", text)
    with pytest.raises(RobotTableError, match=r"links\[0\] \(joint 1\): field 'qddlim'.*1\.0e-4"):
        load_robot(path)
    ok = _write(tmp_path / "exp_ok.yaml", text.replace("1e-4", "1.0e-4"))
    assert load_robot(ok).links[0].qddlim == 1.0e-4


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("- just\n- a list\n", "mapping at the top level"),
        ("name: [unclosed\n", "not valid YAML"),
        ("", "mapping at the top level"),
    ],
)
def test_file_level_errors_name_the_file(tmp_path: Path, text: str, expected: str) -> None:
    path = _write(tmp_path / "odd.yaml", text)
    with pytest.raises(RobotTableError, match=expected) as info:
        load_robot(path)
    assert str(info.value).startswith(str(path))


def test_missing_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.yaml"
    with pytest.raises(RobotTableError, match=r"nowhere\.yaml"):
        load_robot(path)


def test_bad_argument_type() -> None:
    with pytest.raises(UnknownRobotError, match="name_or_path"):
        load_robot(3)  # type: ignore[arg-type]


# ---------------------------------------------------------------- duplicate keys, quotes
LINK = (
    "{type: revolute, theta: 0.0, d: 0.0, a: 0.5, alpha: 0.0, offset: 0.0, "
    "qlim: [-1.0, 1.0], qdlim: 1.0, qddlim: 2.0, radius: 0.03}"
)
TABLE = f"name: dup\nconvention: standard\nlinks:\n  - {LINK}\n  - {LINK}\n"


@pytest.mark.parametrize(
    ("text", "where"),
    [
        # the case: a link row with alpha twice, in flow style
        (
            TABLE.replace("alpha: 0.0", "alpha: 0.0, alpha: 90.0", 2).replace(
                "alpha: 0.0, alpha: 90.0", "alpha: 0.0", 1
            ),
            r"links\[1\] \(joint 2\): field 'alpha'",
        ),
        # block style, the key far apart (lines 5 and 14)
        (
            "name: dup\nconvention: standard\nlinks:\n  - type: revolute\n    alpha: 0.0\n"
            "    theta: 0.0\n    d: 0.0\n    a: 0.5\n    offset: 0.0\n    qlim: null\n"
            "    qdlim: null\n    qddlim: null\n    radius: 0.0\n    alpha: 1.5\n",
            r"links\[0\] \(joint 1\): field 'alpha'.*lines 5 and 14",
        ),
        (TABLE + "name: again\n", r"dup\.yaml: field 'name'.*lines 1 and 6"),
        (TABLE + "base: {xyz: [0.0, 0.0, 0.1], xyz: [0.0, 0.0, 0.2]}\n", r"field 'base\.xyz'"),
        (TABLE + "configs:\n  home: [0.0, 0.0]\n  home: [0.1, 0.1]\n", r"field 'configs\.home'"),
        (TABLE + "units: {length: m, length: mm}\n", r"field 'units\.length'"),
    ],
    ids=["link-flow", "link-block", "top", "base", "configs", "units"],
)
def test_duplicate_keys_rejected(tmp_path: Path, text: str, where: str) -> None:
    """PyYAML would keep the last value silently: the error names the file, link and key."""
    path = _write(tmp_path / "dup.yaml", text)
    assert yaml.safe_load(text) is not None  # plain PyYAML accepts the file
    with pytest.raises(RobotTableError, match=where) as info:
        load_robot(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and "twice" in msg, msg


def test_merge_keys_may_override(tmp_path: Path) -> None:
    """A key merged in with << may be overridden (that is what merging means in YAML)."""
    text = (
        f"name: merged\nconvention: standard\nlinks:\n  - &first {LINK}\n"
        "  - {<<: *first, a: 0.25}\n"
    )
    robot = load_robot(_write(tmp_path / "merge.yaml", text))
    assert [float(link.a) for link in robot.links] == [0.5, 0.25]


@pytest.mark.parametrize(
    ("value", "field", "link"),
    [("'400.0'", "a", 1), ('"0.5"', "qdlim", 0), ("'1e-4'", "d", 0), ("'3'", "radius", 1)],
)
def test_quoted_number_is_named_a_string(tmp_path: Path, value: str, field: str, link: int) -> None:
    rows = [LINK, LINK]
    rows[link] = re.sub(rf"\b{field}: [^,}}]+", f"{field}: {value}", rows[link])
    text = f"name: q\nconvention: standard\nlinks:\n  - {rows[0]}\n  - {rows[1]}\n"
    with pytest.raises(RobotTableError) as info:
        load_robot(_write(tmp_path / "quoted.yaml", text))
    msg = str(info.value)
    assert f"links[{link}] (joint {link + 1}): field '{field}'" in msg, msg
    assert "quoted string" in msg and "without quotes" in msg, msg
    assert "PyYAML reads an exponent" not in msg, msg  # not the exponent hint


def test_quoted_number_in_base_and_configs(tmp_path: Path) -> None:
    text = TABLE + "base: {xyz: [0.0, '0.1', 0.0]}\n"
    with pytest.raises(RobotTableError, match=r"field 'base\.xyz\[1\]'.*quoted string '0\.1'"):
        load_robot(_write(tmp_path / "qb.yaml", text))
    text = TABLE + "configs:\n  home: [0.0, '0.5']\n"
    with pytest.raises(RobotTableError, match=r"field 'configs\.home\[1\]'.*quoted string"):
        load_robot(_write(tmp_path / "qc.yaml", text))


def test_quoted_strings_load_as_plain_str(tmp_path: Path) -> None:
    text = TABLE.replace("name: dup", 'name: "my arm"') + "configs:\n  'home': [0.0, 0.0]\n"
    robot = load_robot(_write(tmp_path / "names.yaml", text))
    assert type(robot.name) is str and robot.name == "my arm"
    assert all(type(k) is str for k in robot.configs)


# ------------------------------------------------------------------------ saving robots
def assert_same_robot(r1: dhkin.DHRobot, r2: dhkin.DHRobot) -> None:
    """Every field of the two robots is equal (floats exactly)."""
    assert (r1.name, r1.convention, r1.n, r1.revolute) == (
        r2.name,
        r2.convention,
        r2.n,
        r2.revolute,
    )
    for l1, l2 in zip(r1.links, r2.links, strict=True):
        assert type(l1) is type(l2)
        for f in ("theta", "d", "a", "alpha", "offset"):
            assert float(getattr(l1, f)) == float(getattr(l2, f)), f
        assert (l1.qlim, l1.qdlim, l1.qddlim, l1.radius, l1.name) == (
            l2.qlim,
            l2.qdlim,
            l2.qddlim,
            l2.radius,
            l2.name,
        )
    assert dict(r1.configs) == dict(r2.configs)
    for T1, T2 in ((r1.base, r2.base), (r1.tool, r2.tool)):
        assert (T1 is None) == (T2 is None)
        if T1 is not None and T2 is not None:
            assert torch.equal(T1.double(), T2.double())


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_round_trip(tmp_path: Path, name: str) -> None:
    robot = load_robot(name)
    path = dhkin.save_robot(robot, tmp_path / f"{name}.yaml")
    assert path == tmp_path / f"{name}.yaml"
    assert path.read_text(encoding="utf-8") == robot.to_yaml()
    again = load_robot(path)
    assert_same_robot(robot, again)
    q = torch.rand(5, robot.n, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    assert torch.equal(again.fk(q), robot.fk(q))
    assert again.to_yaml() == robot.to_yaml()


_NAMES = st.one_of(
    st.sampled_from(["yes", "no", "null", "~", "1.5", "0x1f", "on", "- x", "a: b", "#c", " pad "]),
    st.text(st.characters(blacklist_categories=("Cs", "Cc", "Zl", "Zp")), min_size=1, max_size=8),
)
_FLOATS = st.one_of(
    st.floats(-10.0, 10.0, allow_nan=False),
    st.floats(-1e-300, 1e-300, allow_nan=False),  # subnormal and tiny exponents
    st.sampled_from([0.0, -0.0, 1e-5, 1.0e16, -2.5e-12, math.pi, 0.1 + 0.2]),
)


@st.composite
def random_robots(draw: st.DrawFn) -> dhkin.DHRobot:
    """Random tables: both conventions and joint types, every optional field on or off."""
    n = draw(st.integers(1, 6))
    # joint names unique, and unlike the defaults q1, q2, ... of unnamed joints
    names = draw(
        st.lists(
            _NAMES.filter(lambda s: re.fullmatch(r"q\d+", s) is None),
            min_size=n,
            max_size=n,
            unique=True,
        )
    )
    links = []
    for i in range(n):
        lo = draw(_FLOATS)
        width = draw(st.floats(1e-6, 10.0))
        cls = dhkin.Revolute if draw(st.booleans()) else dhkin.Prismatic
        links.append(
            cls(
                **{f: draw(_FLOATS) for f in ("theta", "d", "a", "alpha", "offset")},
                qlim=draw(st.sampled_from([None, (lo, lo + width)])),
                qdlim=draw(st.one_of(st.none(), st.floats(1e-9, 1e9))),
                qddlim=draw(st.one_of(st.none(), st.floats(1e-9, 1e9))),
                radius=draw(st.floats(0.0, 1.0)),
                name=names[i] if draw(st.booleans()) else None,
            )
        )
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))

    def transform() -> torch.Tensor:
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(rng.uniform(-3.0, 3.0, 3)).as_matrix()
        T[:3, 3] = rng.uniform(-1.0, 1.0, 3)
        return torch.tensor(T)

    configs = {
        k: [draw(_FLOATS) for _ in range(n)]
        for k in draw(st.lists(_NAMES, max_size=3, unique=True))
    }
    return dhkin.DHRobot(
        links,
        convention=draw(st.sampled_from(["standard", "modified"])),
        base=transform() if draw(st.booleans()) else None,
        tool=transform() if draw(st.booleans()) else None,
        name=draw(_NAMES),
        configs=configs,
    )


@settings(max_examples=40, deadline=None)
@given(random_robots())
def test_random_round_trip(robot: dhkin.DHRobot) -> None:
    text = robot.to_yaml()
    assert "units" not in yaml.safe_load(text)  # SI: nothing is converted on load
    with tempfile.TemporaryDirectory() as folder:
        path = dhkin.save_robot(robot, Path(folder) / "random.yaml")
        assert path.read_text(encoding="utf-8") == text
        assert_same_robot(robot, load_robot(path))


def test_tensor_parameters_are_written_as_their_values(tmp_path: Path) -> None:
    """Scalar tensors (grad or float32 included) are written; they load as the same floats."""
    robot = load_robot("planar3r")
    a32 = torch.tensor([0.4, 0.3, 0.2], dtype=torch.float32)
    calibrated = robot.replace(a=a32, d=torch.full((3,), 0.01, requires_grad=True))
    again = load_robot(dhkin.save_robot(calibrated, tmp_path / "cal.yaml"))
    assert [link.a for link in again.links] == [float(v) for v in a32]  # float32 values, exact
    assert [link.d for link in again.links] == [float(torch.tensor(0.01))] * 3
    q = torch.rand(4, 3, dtype=torch.float64)
    torch.testing.assert_close(again.fk(q), calibrated.fk(q).detach(), rtol=0, atol=1e-15)


def test_batched_robot_cannot_be_written(tmp_path: Path) -> None:
    robot = load_robot("puma560")
    batched = robot.replace(d=robot.d + torch.zeros(3, 1, dtype=torch.float64))
    with pytest.raises(dhkin.InputValueError, match=r"robot\.links\[0\]\.d: .*shape \(3,\)"):
        batched.to_yaml()
    bases = torch.eye(4, dtype=torch.float64).expand(2, 4, 4)
    with pytest.raises(dhkin.InputValueError, match=r"robot\.base: .*\(2, 4, 4\)"):
        dhkin.save_robot(robot.replace(base=bases), tmp_path / "b.yaml")
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary file left


def test_save_is_atomic_and_keeps_the_old_file_on_failure(tmp_path: Path) -> None:
    path = tmp_path / "arm.yaml"
    dhkin.save_robot(load_robot("planar2r"), path)
    os.chmod(path, 0o640)
    dhkin.save_robot(load_robot("planar3r"), path)  # replaces the file, keeps its mode
    assert load_robot(path).n == 3 and (path.stat().st_mode & 0o777) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["arm.yaml"]
    with pytest.raises(OSError):
        dhkin.save_robot(load_robot("planar2r"), tmp_path / "missing" / "arm.yaml")
    assert load_robot(path).n == 3 and [p.name for p in tmp_path.iterdir()] == ["arm.yaml"]


def test_save_robot_description_and_exports() -> None:
    robot = load_robot("ur5")
    text = robot.to_yaml(description="calibrated 2026-12-16")
    assert yaml.safe_load(text)["description"] == "calibrated 2026-12-16"
    assert dhkin.save_robot is dhkin.robots.save_robot
    assert robot_from_dict(dhkin.robots.robot_to_dict(robot)).to_yaml() == robot.to_yaml()


# --------------------------------------------------------------- replace() of the limits
def test_replace_limits() -> None:
    robot = load_robot("puma560")
    r2 = robot.replace(
        qlim=[(-1.0, 1.0), None, (-0.5, 0.5), None, (-2.0, 2.0), (-3.0, 3.0)],
        qdlim=[1.0, 2.0, None, 4.0, 5.0, 6.0],
        qddlim=torch.tensor([10.0, 20.0, 30.0, 40.0, 50.0, math.inf]),
        radius=np.full(6, 0.02),
    )
    inf = math.inf
    expected_qlim = [[-1, 1], [-inf, inf], [-0.5, 0.5], [-inf, inf], [-2, 2], [-3, 3]]
    assert r2.qlim.tolist() == expected_qlim
    assert [r2.links[i].qlim is None for i in range(6)] == [False, True, False, True, False, False]
    assert r2.qdlim.tolist() == [1.0, 2.0, inf, 4.0, 5.0, 6.0] and r2.links[2].qdlim is None
    assert r2.qddlim.tolist() == [10.0, 20.0, 30.0, 40.0, 50.0, inf]
    assert r2.links[5].qddlim is None
    assert r2.radius.tolist() == [0.02] * 6
    # the rest of the table is unchanged, and the original robot too
    assert torch.equal(r2.d, robot.d) and r2.joint_names == robot.joint_names
    assert r2.configs == robot.configs and r2.qlim[0].tolist() != robot.qlim[0].tolist()
    q = torch.rand(3, 6, dtype=torch.float64)
    assert torch.equal(r2.fk(q), robot.fk(q))
    assert r2.within_limits(torch.zeros(6, dtype=torch.float64))
    assert not r2.within_limits(torch.full((6,), 1.5, dtype=torch.float64))
    # the property forms go back in unchanged (inf rows are continuous joints / no limit)
    r3 = r2.replace(qlim=r2.qlim, qdlim=r2.qdlim, qddlim=r2.qddlim, radius=r2.radius)
    assert r3.to_yaml() == r2.to_yaml()


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"qlim": [(-1.0, 1.0), (1.0, 0.5)]}, r"^qlim\[1\]: expected finite lower < upper"),
        ({"qlim": [(-1.0, 1.0), (0.0, math.inf)]}, r"^qlim\[1\]: expected finite lower"),
        ({"qlim": [(-1.0, 1.0), "x"]}, r"^qlim\[1\]: expected a pair"),
        ({"qlim": [(-1.0, 1.0)]}, r"^qlim: expected .* n = 2, got 1 entries"),
        ({"qdlim": [1.0, 0.0]}, r"^qdlim\[1\]: expected a positive number or null"),
        ({"qddlim": [-1.0, 1.0]}, r"^qddlim\[0\]: expected a positive number"),
        ({"qdlim": 1.0}, r"^qdlim: expected n values"),
        ({"radius": [0.1, -0.1]}, r"^radius\[1\]: expected a number >= 0"),
        ({"radius": [0.1, 0.1, 0.1]}, r"^radius: expected n values with n = 2, got 3"),
    ],
)
def test_replace_limits_validated(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(RobotTableError, match=match):
        load_robot("planar2r").replace(**changes)


def test_replace_unknown_field_lists_the_limits() -> None:
    with pytest.raises(dhkin.InputValueError, match="qddlim") as info:
        load_robot("planar2r").replace(qlims=[None, None])
    assert "radius" in str(info.value)
