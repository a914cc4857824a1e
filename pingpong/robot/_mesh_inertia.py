"""Inertias that no body of a link's mass inside the link's own geometry can have.

A URDF link's rotational inertia about its centre of mass is bounded by its geometry: every
mass element lies within the distance R of the centre of mass that the farthest vertex of the
link's collision meshes has, so no principal moment exceeds m R^2. Placeholder inertias break
the bound by far: pybullet's Franka Panda gives every link 0.1 kg m^2 (the 0.2 kg
``panda_link7``, whose mesh reaches 0.09 m from its centre of mass, can have at most
0.0016 kg m^2), which makes the wrist ten to a hundred times heavier to turn than the
arm is, beyond what its 12 N m joints can swing in a stroke.

`geometry_inertias` checks each link of a URDF whose collision (else visual) geometry is
meshes, once the meshes are resolved. A moment above ``_SLACK`` times the bound is logged as
a warning naming the link; with ``robot.fix_inertia: true`` the link's rotational inertia is
replaced by that of the convex hull of its meshes, of uniform density, scaled to the link's
mass, about the model's centre of mass (mass and centre of mass kept; logged). SDFormat and
MuJoCo files, and links of primitive shapes, are not checked.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET

import numpy as np

__all__ = ["geometry_inertias"]

_LOG = logging.getLogger(__name__)
#: -, a principal moment above this times m R^2 is flagged (room for collision meshes that
#: are simplified inside the body).
_SLACK = 1.1
_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """The URDF rotation R = Rz(yaw) Ry(pitch) Rx(roll), shape (3, 3)."""
    (cr, sr), (cp, sp), (cy, sy) = ((np.cos(a), np.sin(a)) for a in rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    """(p (3,), R (3, 3)) of an element's ``<origin>`` (identity if none)."""
    origin = None if el is None else el.find("origin")
    if origin is None:
        return np.zeros(3), np.eye(3)
    p = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    return p, _rpy_matrix(np.array([float(v) for v in origin.get("rpy", "0 0 0").split()]))


def _link_vertices(link: ET.Element) -> np.ndarray | None:
    """The vertices of the link's collision (else visual) meshes in the link frame (V, 3) [m]."""
    import trimesh

    for kind in ("collision", "visual"):
        parts = []
        for geo in link.findall(kind):
            mesh = geo.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            loaded = trimesh.load(mesh.get("filename"), force="mesh")
            scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
            p, R = _origin(geo)
            parts.append((np.asarray(loaded.vertices) * scale) @ R.T + p)
        if parts:
            return np.vstack(parts)
    return None


def _hull_inertia(V: np.ndarray, mass: float, p_com: np.ndarray) -> np.ndarray | None:
    """The inertia (3, 3) [kg m^2] about p_com of the uniform convex hull of V of mass m."""
    import trimesh

    hull = trimesh.Trimesh(V).convex_hull
    if hull.volume <= 0.0:
        return None
    hull.density = mass / hull.volume
    d = np.asarray(hull.center_mass) - p_com
    return np.asarray(hull.moment_inertia) + mass * (d @ d * np.eye(3) - np.outer(d, d))


def _fix(link: str, inertia_el: ET.Element, R_LI: np.ndarray, I_new_L: np.ndarray) -> None:
    """Write I_new (in the link frame L) into the inertia element, in its inertial frame."""
    I_I = R_LI.T @ I_new_L @ R_LI
    for key, (i, j) in zip(_KEYS, _INDEX, strict=True):
        inertia_el.set(key, repr(float(I_I[i, j])))
    _LOG.warning("robot.fix_inertia: link %r: inertia replaced by its meshes' convex hull's "
                 "at the same mass, principal moments %s kg m^2", link,
                 np.round(np.linalg.eigvalsh(I_I), 6).tolist())


def geometry_inertias(root: ET.Element, fix: bool) -> bool:
    """Check each URDF link's inertia against its meshes (module docstring); True if changed.

    Meshes must be resolved to files Drake or trimesh reads (`prepare_model` does it first).
    """
    changed = False
    for link in root.iter("link"):
        inertial = link.find("inertial")
        mass_el = None if inertial is None else inertial.find("mass")
        inertia_el = None if inertial is None else inertial.find("inertia")
        if mass_el is None or inertia_el is None:
            continue
        try:
            mass = float(mass_el.get("value", "0"))
            I_I = np.array([[float(inertia_el.get(k, "0")) for k in row] for row in
                            (("ixx", "ixy", "ixz"), ("ixy", "iyy", "iyz"),
                             ("ixz", "iyz", "izz"))])
        except ValueError:
            continue  # refused or fixed by the physical checks
        V = _link_vertices(link) if mass > 0.0 else None
        if V is None or not np.all(np.isfinite(I_I)):
            continue
        p_com, R_LI = _origin(inertial)
        bound = mass * float(np.max(np.sum((V - p_com) ** 2, axis=1)))
        largest = float(np.linalg.eigvalsh(I_I).max())
        if largest <= _SLACK * bound:
            continue
        name = link.get("name", "?")
        if not fix:
            _LOG.warning("robot.model: link %r (%.3g kg) has a principal moment %.3g kg m^2, "
                         "more than any body of its mass within its meshes can have (%.3g): a "
                         "placeholder? robot.fix_inertia: true replaces it by its meshes'",
                         name, mass, largest, bound)
            continue
        I_new = _hull_inertia(V, mass, p_com)
        if I_new is not None:
            _fix(name, inertia_el, R_LI, I_new)
            changed = True
    return changed
