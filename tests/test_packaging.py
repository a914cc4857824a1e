"""Packaging: the wheel ships scenarios/ and models/ and works outside the repository.

``.ci/run`` also installs the wheel into a fresh venv and runs ``pingpong evaluate`` from another
folder; the tests here check the configuration and the built wheel without a new venv.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from setuptools import find_packages

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("scenarios", "models")


def _config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_pyproject_lists_every_package_and_every_data_folder() -> None:
    """The explicit package list is the code packages plus one entry per shipped folder."""
    listed = set(_config()["packages"])
    code = set(find_packages(where=str(ROOT), include=["sadmp*", "pingpong*"]))
    data = {"pingpong._data." + ".".join(d.relative_to(ROOT).parts)
            for name in SHIPPED for d in [ROOT / name, *(ROOT / name).rglob("*")]
            if d.is_dir() and d.name != "__pycache__"}
    assert listed == code | data, (sorted(listed - code - data), sorted((code | data) - listed))
    assert _config()["package-dir"] == {f"pingpong._data.{n}": n for n in SHIPPED}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel, built from a copy of the sources (no build/ left in the repository)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "pingpong", "sadmp", *SHIPPED):
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy
        copy(ROOT / name, src / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                          if (ROOT / name).is_dir() else {}))
    out = tmp_path_factory.mktemp("wheel")
    # Build isolation fetches the build backend of pyproject.toml (setuptools >= 68).
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                           str(out), str(src)], capture_output=True, text=True, timeout=300)
    if proc.returncode != 0 and "No matching distribution found" in proc.stderr:
        pytest.skip("the build backend cannot be fetched (offline)")
    assert proc.returncode == 0, proc.stderr
    return next(out.glob("pingpong-*.whl"))


def test_wheel_carries_the_shipped_folders(wheel: Path) -> None:
    """Every file of scenarios/ and models/ is in the wheel under pingpong/_data/."""
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in SHIPPED:
        for f in (ROOT / folder).rglob("*"):
            if f.is_file() and "__pycache__" not in f.parts:
                assert f"pingpong/_data/{f.relative_to(ROOT).as_posix()}" in names, f


@pytest.mark.slow
def test_installed_wheel_runs_from_another_folder(wheel: Path, tmp_path: Path) -> None:
    """The unpacked wheel (as site-packages holds it) finds its own data from any folder and
    evaluates one ball."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"}
    probe = ("import json, pingpong; from pingpong.scenario import load_scenario; "
             "from pingpong.robot import MODELS_DIR; s = load_scenario('rally'); "
             "print(json.dumps([pingpong.__file__, str(pingpong.data_root()), s.balls.file, "
             "s.demonstrations, str(MODELS_DIR)]))")
    # (The first import compiles every numba kernel cold, with no cache beside the unpacked
    # wheel: about 75 s on a 2-core machine, more when the other tests load it; the timeout
    # only stops a hang.)
    proc = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    paths = json.loads(proc.stdout.splitlines()[-1])
    assert all(p.startswith(str(site)) for p in paths), paths
    proc = subprocess.run([sys.executable, "-m", "pingpong.cli", "evaluate", "rally", "--count",
                           "1", "--json", "x.json", "--no-progress"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "x.json").read_text())["summary"]["balls"] == 1
