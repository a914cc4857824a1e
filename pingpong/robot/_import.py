"""A robot model as users have it, made into a file Drake's parser takes.

`prepare_model` reads the ``robot.model`` file (URDF, SDFormat, or MuJoCo XML) and, where Drake
would refuse it, writes a copy into the cache folder (``models/<hash>/``) with:

- every mesh reference resolved to an absolute file (`pingpong.robot._meshes.resolve_uri`:
  ``robot.packages``, known packages, then the model's folder and those above it) and, for a
  mesh Drake does not read (STL, DAE, ...), the OBJ `drake_mesh` converted it to;
- a massless link's inertia set to zero (Drake warns about a massless link with one; a link
  welded to the base, or to a link that moves with mass, needs none);
- every non-physical inertia (negative or non-finite mass, principal moments that are negative
  or break the triangle inequality) refused naming its link, or, with
  ``robot.fix_inertia: true``, replaced (logged): moments clamped to >= 1e-9 kg m^2 and raised
  to half the largest, so that any two sum to at least the third, about the same principal
  axes; a non-finite or negative mass becomes 0 (a massless link);
- a URDF link's inertia that no body of its mass within its meshes can have (a placeholder)
  warned about, or with ``robot.fix_inertia: true`` replaced by its meshes' convex hull's
  (`pingpong.robot._mesh_inertia`).

The user's file is never changed; a model that needs none of this is parsed where it is.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pingpong.exceptions import ModelError

from ._mesh_inertia import geometry_inertias
from ._meshes import drake_mesh, resolve_uri

__all__ = ["MODEL_SUFFIXES", "cache_dir", "prepare_model", "model_kind"]

_LOG = logging.getLogger(__name__)
MODEL_SUFFIXES = {".urdf": "urdf", ".sdf": "sdf", ".xml": "mjcf"}
_MIN_MOMENT = 1e-9  # kg m^2, the smallest principal moment a fixed inertia keeps
_URDF_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
#: The (row, column) of each of `_URDF_KEYS` in the inertia matrix.
_URDF_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def cache_dir() -> Path:
    """The cache folder (``$PINGPONG_CACHE_DIR``, else ``~/.cache/pingpong``)."""
    return Path(os.environ.get("PINGPONG_CACHE_DIR", Path.home() / ".cache" / "pingpong"))


def model_kind(path: Path, model: str) -> str:
    """``urdf``, ``sdf`` or ``mjcf`` by the file's suffix; ModelError naming robot.model."""
    kind = MODEL_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise ModelError(f"robot.model: must be a URDF (.urdf), SDFormat (.sdf) or MuJoCo "
                         f"(.xml) file, got {model!r}")
    return kind


def _inertia_matrix(v: Mapping[str, float]) -> np.ndarray:
    return np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                     [v["ixz"], v["iyz"], v["izz"]]])


def _inertia_problem(mass: float, I_B: np.ndarray) -> str | None:
    """What makes (mass, I_B) non-physical, or None."""
    if not math.isfinite(mass) or mass < 0.0:
        return f"mass {mass} kg"
    if not np.all(np.isfinite(I_B)):
        return "a non-finite inertia"
    if mass == 0.0:
        return None  # a massless link: its inertia is ignored (Drake warns)
    moments = np.linalg.eigvalsh(I_B)
    tol = 1e-12 + 1e-9 * abs(moments).max()
    if moments[0] < -tol:
        return f"a negative principal moment ({moments[0]:.3g} kg m^2)"
    if moments[0] + moments[1] < moments[2] - tol:
        return (f"principal moments {np.round(moments, 9).tolist()} kg m^2 that break the "
                "triangle inequality")
    return None


def _fixed_inertia(mass: float, I_B: np.ndarray) -> tuple[float, np.ndarray]:
    """The replacement of a non-physical inertia (module docstring)."""
    if not math.isfinite(mass) or mass < 0.0:
        return 0.0, np.zeros((3, 3))
    I_B = np.where(np.isfinite(I_B), I_B, 0.0)
    I_B = 0.5 * (I_B + I_B.T)
    moments, axes = np.linalg.eigh(I_B)
    moments = np.maximum(moments, _MIN_MOMENT)
    moments = np.maximum(moments, 0.5 * moments.max())
    return mass, axes @ np.diag(moments) @ axes.T


def _check_inertia(link: str, mass: float, I_B: np.ndarray, fix: bool
                   ) -> tuple[float, np.ndarray] | None:
    """None if physical; the fix if ``fix``; else ModelError naming the link."""
    problem = _inertia_problem(mass, I_B)
    if problem is None:
        return None
    if not fix:
        raise ModelError(f"robot.model: link {link!r} has a non-physical inertia ({problem}); "
                         "correct the model or set robot.fix_inertia: true")
    mass, I_B = _fixed_inertia(mass, I_B)
    _LOG.warning("robot.fix_inertia: link %r had %s; now mass %.6g kg, principal moments %s "
                 "kg m^2", link, problem, mass, np.round(np.linalg.eigvalsh(I_B), 9).tolist())
    return mass, I_B


def _float(text: str | None, default: float = 0.0) -> float:
    try:
        return float(text) if text is not None else default
    except ValueError:
        return math.nan


def _repaired(name: str, mass: float, values: dict[str, float],
              fix: bool) -> tuple[float, np.ndarray] | None:
    """The (mass, inertia) to write for a link, or None to leave it as it is.

    A refused inertia is fixed (with ``fix``); a massless link's inertia is dropped (Drake
    warns about it).
    """
    fixed = _check_inertia(name, mass, _inertia_matrix(values), fix)
    if fixed is None and mass == 0.0 and any(values.values()):
        fixed = (0.0, np.zeros((3, 3)))
    return fixed


def _child_text(el: ET.Element, key: str) -> str | None:
    """The text of ``el``'s child ``key`` (None if it has none): an SDFormat value."""
    child = el.find(key)
    return None if child is None else child.text


def _set_child_text(el: ET.Element, key: str, text: str) -> None:
    """Set the text of ``el``'s child ``key``, the child made if missing."""
    child = el.find(key)
    (child if child is not None else ET.SubElement(el, key)).text = text


def _link_inertias(root: ET.Element, fix: bool, sdf: bool) -> bool:
    """Check (or fix) each <link>'s <inertial> <mass> and <inertia> by `_repaired`.

    A URDF keeps the values in attributes (``<mass value=..>``), an SDFormat file in child
    elements (``<mass>..</mass>``, ``<ixx>..</ixx>``); the rule is the same.
    """
    get, put = (_child_text, _set_child_text) if sdf else (ET.Element.get, ET.Element.set)
    changed = False
    for link in root.iter("link"):
        inertial = link.find("inertial")
        mass_el = None if inertial is None else inertial.find("mass")
        if mass_el is None:
            continue
        mass_at = (inertial, "mass") if sdf else (mass_el, "value")
        inertia_el = inertial.find("inertia")
        values = {k: _float(None if inertia_el is None else get(inertia_el, k))
                  for k in _URDF_KEYS}
        fixed = _repaired(link.get("name", "?"), _float(get(*mass_at)), values, fix)
        if fixed is not None:
            put(*mass_at, repr(fixed[0]))
            if inertia_el is None:
                inertia_el = ET.SubElement(inertial, "inertia")
            for k, (i, j) in zip(_URDF_KEYS, _URDF_INDEX, strict=True):
                put(inertia_el, k, repr(float(fixed[1][i, j])))
            changed = True
    return changed


def _mjcf_inertias(root: ET.Element, fix: bool) -> bool:
    changed = False
    for body in root.iter("body"):
        inertial = body.find("inertial")
        if inertial is not None and _float(inertial.get("mass")) == 0.0:
            joint = body.find("joint")
            if joint is not None:
                raise ModelError(f"robot.model: link {body.get('name', '?')!r}, moved by joint "
                                 f"{joint.get('name', '?')!r}, has zero mass; give it a mass")
            body.remove(inertial)  # a massless link welded to its parent: nothing to carry
            _LOG.info("robot.model: link %r has zero mass and no joint: kept massless",
                      body.get("name", "?"))
            changed = True
            continue
        if inertial is None or inertial.get("diaginertia") is None:
            continue
        d = [_float(x) for x in inertial.get("diaginertia").split()]
        if len(d) != 3:
            d = [math.nan] * 3
        fixed = _check_inertia(body.get("name", "?"), _float(inertial.get("mass")),
                               np.diag(d), fix)
        if fixed is not None:
            inertial.set("mass", repr(fixed[0]))
            inertial.set("diaginertia", " ".join(repr(float(x)) for x in np.diag(fixed[1])))
            changed = True
    return changed


def _drop_couplings(root: ET.Element, kind: str) -> bool:
    """Remove URDF ``<mimic>`` and MuJoCo joint equalities (mimic joints are locked)."""
    changed = False
    parents = ([(j, j.find("mimic")) for j in root.iter("joint")] if kind == "urdf" else
               [(e, x) for e in root.iter("equality") for x in e.findall("joint")]
               if kind == "mjcf" else [])
    for parent, el in parents:
        if el is not None:
            parent.remove(el)
            _LOG.info("robot.model: the coupling of joint %r to %r is dropped (a mimic joint "
                      "is locked)", parent.get("name") or el.get("joint1"),
                      el.get("joint") or el.get("joint2"))
            changed = True
    return changed


def _mesh_refs(root: ET.Element, kind: str, model_dir: Path):
    """(element, attribute or None for .text, reference, folder it is relative to) of meshes."""
    if kind == "urdf":
        return [(el, "filename", el.get("filename"), model_dir) for el in root.iter("mesh")
                if el.get("filename")]
    if kind == "sdf":
        return [(uri, None, uri.text.strip(), model_dir) for el in root.iter("mesh")
                for uri in el.findall("uri") if uri.text]
    compiler = root.find("compiler")
    sub = "" if compiler is None else compiler.get("meshdir") or compiler.get("assetdir") or ""
    return [(el, "file", el.get("file"), model_dir / sub)
            for asset in root.iter("asset") for el in asset.iter("mesh") if el.get("file")]


def prepare_model(path: Path, model: str, packages: Mapping[str, str],
                  known: Mapping[str, str], fix_inertia: bool = False) -> Path:
    """The file to give Drake's parser for the model file ``path`` (module docstring).

    Args:
        path: The model file.
        model: ``robot.model`` as written (for messages).
        packages: ``robot.packages`` (name -> folder).
        known: Packages the parser knows (name -> folder).
        fix_inertia: ``robot.fix_inertia``.

    Returns:
        ``path`` itself, or the rewritten copy in the cache folder.

    Raises:
        ModelError: An unparsable file, a mesh not found or not convertible, a non-physical
            inertia (without ``fix_inertia``); the message names the field.

    """
    kind = model_kind(path, model)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"robot.model: cannot parse {model!r}: {err}") from err
    changed = (_mjcf_inertias(root, fix_inertia) if kind == "mjcf"
               else _link_inertias(root, fix_inertia, sdf=kind == "sdf"))
    changed = _drop_couplings(root, kind) or changed
    cache, seen = cache_dir(), set()
    for el, attr, ref, folder in _mesh_refs(root, kind, path.parent):
        file = resolve_uri(ref, folder, packages, known, seen=seen)
        target = drake_mesh(file, cache, mujoco=kind == "mjcf")
        scheme, _, rest = ref.partition("://")
        if target != file or (rest and rest.partition("/")[0] not in known):
            changed = True  # (Drake resolves relative paths and the packages it knows)
        if attr is None:
            el.text = str(target)
        else:
            el.set(attr, str(target))
    if kind == "urdf":
        changed = geometry_inertias(root, fix_inertia) or changed
    if not changed:
        return path
    if kind == "mjcf":
        compiler = root.find("compiler")
        for name in ("meshdir", "assetdir"):
            if compiler is not None and name in compiler.attrib:
                del compiler.attrib[name]
        for include in root.iter("include"):
            include.set("file", str((path.parent / include.get("file", "")).resolve()))
    text = ET.tostring(root, encoding="unicode")
    out = cache / "models" / hashlib.sha256(text.encode()).hexdigest()[:20] / path.name
    if not out.is_file():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{os.getpid()}.{path.name}")
        tmp.write_text(text)
        tmp.replace(out)
        _LOG.info("robot.model %s: meshes and references resolved in %s", model, out)
    return out
