"""Files a robot model refers to: ``package://`` and ``model://`` URIs, and meshes Drake takes.

A model found in the wild names its meshes as ``package://NAME/rest`` (a ROS package), as
``model://NAME/rest`` (SDFormat), as ``file://`` URLs or as paths relative to its own file.
`resolve_uri` turns each into a file: ``robot.packages: {NAME: folder}`` first, then the
packages Drake's parser knows (``pingpong_models``), then a fallback for models shipped without
a ``package.xml``: the model's own folder and the folders above it, the first that holds
``NAME/rest`` (or that is itself the package ``NAME``, by its ``package.xml`` or its name),
which is logged.

Drake's geometry takes ``.obj``, ``.vtk``, ``.gltf`` and ``.glb`` meshes (the MuJoCo parser
only ``.obj``). `drake_mesh` converts any other mesh trimesh reads (STL, DAE with pycollada,
PLY, OFF, ...) to a Wavefront OBJ in the cache folder, named by a hash of the file's content,
so that a mesh is converted once whatever model or path refers to it. A COLLADA file's
``<unit meter="...">`` is applied (trimesh keeps it as metadata only).
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pingpong.exceptions import ModelError

__all__ = ["DRAKE_MESH_SUFFIXES", "drake_mesh", "resolve_uri"]

_LOG = logging.getLogger(__name__)
DRAKE_MESH_SUFFIXES = (".obj", ".vtk", ".gltf", ".glb")
_MJCF_MESH_SUFFIXES = (".obj",)
_DAE_UNIT = re.compile(rb"<unit\b[^>]*\bmeter\s*=\s*\"([^\"]+)\"")
_PACKAGE_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


def _package_xml_name(folder: Path) -> str | None:
    """The package name in ``folder/package.xml``, or None (no such file)."""
    xml = folder / "package.xml"
    if not xml.is_file():
        return None
    found = _PACKAGE_NAME.search(xml.read_text(errors="replace"))
    return found.group(1) if found else None


def _log_fallback(name: str, folder: Path, seen: set | None) -> None:
    """Say where an unknown package was found (once per ``seen``)."""
    if seen is not None:
        if (name, folder) in seen:
            return
        seen.add((name, folder))
    _LOG.info("package://%s/...: no robot.packages entry or package.xml names package %r; "
              "found as %s/%s, under the model's folder or one above it (set robot.packages: "
              "{%s: FOLDER} to choose)", name, name, folder, name, name)


def _fallback(name: str, rest: str, model_dir: Path, seen: set | None) -> Path | None:
    """``NAME/rest`` in the model's folder or a folder above it (module docstring)."""
    for folder in (model_dir, *model_dir.parents):
        if _package_xml_name(folder) == name or (folder.name == name
                                                  and _package_xml_name(folder) is None):
            if (folder / rest).exists():
                return folder / rest
        if (folder / name / rest).exists():
            _log_fallback(name, folder, seen)
            return folder / name / rest
    return None


def resolve_uri(uri: str, model_dir: Path, packages: Mapping[str, str],
                known: Mapping[str, str], field: str = "robot.model",
                seen: set | None = None) -> Path:
    """The file a model's URI or relative path names.

    Args:
        uri: ``package://NAME/rest``, ``model://NAME/rest``, ``file://PATH`` or a path
            (relative to ``model_dir``).
        model_dir: The folder of the model file that names it.
        packages: ``robot.packages``: package name -> folder.
        known: Packages the parser knows (name -> folder).
        field: The field named in errors.
        seen: Packages already found by the fallback (each is logged once per set).

    Returns:
        The file (which exists).

    Raises:
        ModelError: The package is unknown and not found by the fallback, or the file is
            missing; names ``field`` and suggests ``robot.packages``.

    """
    for scheme in ("package://", "model://"):
        if uri.startswith(scheme):
            name, _, rest = uri[len(scheme):].partition("/")
            if name in packages:
                path = Path(packages[name]) / rest
            elif name in known:
                path = Path(known[name]) / rest
            else:
                found = _fallback(name, rest, model_dir, seen)
                if found is None:
                    raise ModelError(
                        f"{field}: refers to {uri!r} of package {name!r}, which no "
                        f"robot.packages entry, package.xml or folder at or above "
                        f"{str(model_dir)!r} provides; add robot.packages: {{{name}: FOLDER}}")
                path = found
            break
    else:
        path = Path(uri[len("file://"):] if uri.startswith("file://") else uri)
        path = path if path.is_absolute() else model_dir / path
    if not path.is_file():
        raise ModelError(f"{field}: refers to {uri!r}, file not found: {str(path)!r}")
    return path.resolve()


def drake_mesh(path: Path, cache: Path, *, mujoco: bool = False) -> Path:
    """A mesh file Drake's geometry (or MuJoCo parser) takes: ``path`` itself, or a converted OBJ.

    Args:
        path: The mesh file.
        cache: The cache folder (the OBJ goes to ``cache/meshes``).
        mujoco: Drake's MuJoCo parser is to read it (it takes ``.obj`` only).

    Returns:
        The file to give Drake.

    Raises:
        ModelError: trimesh cannot read the file (names it).

    """
    suffix = path.suffix.lower()
    if suffix in (_MJCF_MESH_SUFFIXES if mujoco else DRAKE_MESH_SUFFIXES):
        return path
    data = path.read_bytes()
    out = cache / "meshes" / f"{hashlib.sha256(data).hexdigest()[:24]}.obj"
    if out.is_file():
        return out
    import trimesh  # (slow to import; only models with such meshes need it)

    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as err:  # trimesh raises many kinds; name the file
        raise ModelError(f"robot.model: cannot convert the mesh {str(path)!r} to OBJ: "
                         f"{type(err).__name__}: {err}") from err
    if len(mesh.faces) == 0:
        raise ModelError(f"robot.model: the mesh {str(path)!r} has no triangles")
    if suffix == ".dae":
        unit = _DAE_UNIT.search(data)
        if unit is not None and not np.isclose(float(unit.group(1)), 1.0):
            mesh.apply_scale(float(unit.group(1)))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(trimesh.exchange.obj.export_obj(mesh, include_normals=False,
                                                   include_texture=False))
    tmp.replace(out)
    _LOG.info("mesh %s converted to %s (%d triangles)", path, out, len(mesh.faces))
    return out
