"""Where the shipped data is: the ``scenarios/`` and ``models/`` folders.

In the repository (and an editable install) they are the top-level folders of the checkout; a
wheel ships copies of them inside the package as ``pingpong/_data/scenarios`` and
``pingpong/_data/models`` (``pyproject.toml``, ``[tool.setuptools.package-dir]``). Everything
that reads shipped data asks this module, so both layouts work from any working directory.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["data_path", "data_root"]

#: The folders the package ships (top-level folders of the repository).
SHIPPED = ("scenarios", "models")


def data_root() -> Path:
    """The folder that holds ``scenarios/`` and ``models/``.

    Returns:
        ``pingpong/_data`` of an installed wheel when it is there, else the repository root
        (a source checkout or an editable install).
    """
    packaged = Path(str(resources.files("pingpong").joinpath("_data")))
    if all((packaged / name).is_dir() for name in SHIPPED):
        return packaged
    return Path(__file__).resolve().parents[1]


def data_path(*parts: str) -> Path:
    """A path inside the shipped data, e.g. ``data_path("scenarios", "strike.yaml")``.

    Args:
        *parts: Path components below :func:`data_root`.

    Returns:
        The absolute path (it is not checked to exist).
    """
    return data_root().joinpath(*parts)
