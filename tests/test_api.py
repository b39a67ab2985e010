"""Everything the packages export exists, and the fixed public names of DESIGN.md §2 are there."""

from __future__ import annotations

import importlib

import pytest

PACKAGES = [
    "dhkin",
    "dhkin.ik",
    "dhkin.trajectory",
    "dhkin.planning",
    "dhkin.plot",
    "dhkin_envs",
    "dhkin_train",
]


@pytest.mark.parametrize("name", PACKAGES)
def test_all_exports_exist(name: str) -> None:
    mod = importlib.import_module(name)
    assert isinstance(mod.__all__, list)
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing


@pytest.mark.parametrize("sub", ["rotation", "transform", "errors", "links", "dh"])
def test_submodule_exports_exist_and_reach_the_top_level(sub: str) -> None:
    import dhkin

    mod = importlib.import_module(f"dhkin.{sub}")
    for n in mod.__all__:
        assert hasattr(mod, n), f"dhkin.{sub}.{n}"
        assert getattr(dhkin, n) is getattr(mod, n), f"dhkin.{n}"


def test_fixed_public_names() -> None:
    import dhkin

    for n in [
        "DHRobot",
        "Revolute",
        "Prismatic",
        "DHKinError",
        "load_robot",
        "ik",
        "euler_to_matrix",
        "matrix_to_euler",
    ]:
        assert hasattr(dhkin, n), n
    robot = dhkin.load_robot("puma560")
    for attr in [
        "n",
        "fk",
        "fk_all",
        "jacobian",
        "to_urdf",
        "to_pk",
        "replace",
        "d",
        "a",
        "alpha",
        "theta",
        "offset",
    ]:
        assert hasattr(robot, attr), attr


def test_py_typed_shipped() -> None:
    from importlib.resources import files

    for pkg in ["dhkin", "dhkin_envs", "dhkin_train"]:
        assert files(pkg).joinpath("py.typed").is_file()
