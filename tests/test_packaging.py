"""The built wheel holds every module and data file of the source tree, and imports from there.

The wheel is built from this checkout and installed without dependencies into a temporary
folder; every module is then imported in a fresh interpreter that puts that folder first, and
must come from it (not from the source tree), so a package missing from pyproject's
``packages`` fails here.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {
    "dhkin": ROOT / "src" / "dhkin",
    "dhkin_envs": ROOT / "envs" / "dhkin_envs",
    "dhkin_train": ROOT / "train" / "dhkin_train",
}

pytestmark = pytest.mark.slow


def _source_files() -> set[str]:
    files = set()
    for top, base in SOURCES.items():
        for path in base.rglob("*"):
            wanted = path.is_file() and path.suffix in (".py", ".yaml", ".typed")
            if wanted and "__pycache__" not in path.parts:
                files.add(f"{top}/{path.relative_to(base).as_posix()}")
    return files


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # a clean copy: a stale build/ folder in the checkout would hide a missing package
    tree = tmp_path_factory.mktemp("tree")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, tree / name)
    for base in SOURCES.values():
        dest = tree / base.relative_to(ROOT)
        shutil.copytree(base, dest, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(tree)]
    try:
        import setuptools  # noqa: F401

        cmd.insert(4, "--no-build-isolation")  # offline-safe when the venv has setuptools
    except ImportError:
        pass
    subprocess.run(cmd, check=True, capture_output=True)
    (whl,) = out.glob("dhkin-*.whl")
    return whl


def test_wheel_holds_every_source_file(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as z:
        names = {n for n in z.namelist() if not n.startswith("dhkin-")}
    missing = _source_files() - names
    assert not missing, f"not in the wheel: {sorted(missing)}"


def test_every_module_imports_from_the_installed_wheel(wheel: Path, tmp_path: Path) -> None:
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), wheel],
        check=True,
        capture_output=True,
    )
    script = f"""
import importlib, json, pkgutil, sys
sys.path.insert(0, {str(target)!r})
seen = {{}}
for top in {sorted(SOURCES)!r}:
    pkg = importlib.import_module(top)
    seen[top] = pkg.__file__
    for info in pkgutil.walk_packages(pkg.__path__, top + "."):
        seen[info.name] = importlib.import_module(info.name).__file__
print(json.dumps(seen))
"""
    run = subprocess.run(
        [sys.executable, "-c", script], check=True, capture_output=True, text=True, cwd=tmp_path
    )
    seen = json.loads(run.stdout)
    outside = {m: f for m, f in seen.items() if not f.startswith(str(target))}
    assert not outside, f"imported from outside the wheel: {outside}"
    expected = {
        f[: -len(".py")].replace("/", ".").removesuffix(".__init__")
        for f in _source_files()
        if f.endswith(".py")
    }
    assert expected <= set(seen), f"not importable: {sorted(expected - set(seen))}"
