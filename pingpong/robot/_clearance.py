"""A compiled lower bound on the arm's clearance, to skip Drake's distance query where it is far.

`ArmKinematics.is_clear` must decide whether the arm keeps ``ik.min_distance`` from the table,
the net and the torso at a posture; Drake's signed-distance query decides it exactly, at some
40 us a call, once per knot of every swing. Most knots are far from everything, and a cheap
bound says so: for convex shapes A and B and any unit axis u, the gap between their extents
along u, ``min_b u.b - max_a u.a``, is at most their distance. The bound is the largest gap over
a few axes (the direction between the centres, each box's face normals, each cylinder's axis);
it is exact for two spheres and for a box face against a parallel one.

`ClearanceBound` reads the collision pairs SceneGraph would test (its collision candidates) and
each geometry's shape and pose once from the plant: a geometry on an arm link rides the frame of
the last arm joint before it (its pose from the compiled chain, `joint_frames`); the others are
placed in the IK scene's frame (W shifted by the arm mount's offset, `ArmKinematics.
mount_offset_W`) by `ClearanceBound.placements`. Upright, one on the robot's torso or base is
fixed there, and the table's (welded to W) is shifted by minus the stance. With the trunk leaning
by theta (`pingpong.robot.LeanGeometry`) the mount moves by offset(theta): what rides the mount
(above the shoulder girdle) stays fixed, the trunk (between the waist and the girdle) turns by
theta about the waist's axis and shifts by minus offset(theta), the pelvis (below the waist)
shifts by minus offset(theta), the table by minus the stance and offset(theta). Where the bound
reaches the threshold the knot is clear; elsewhere Drake's query decides, so the decision is
Drake's either way. A model with a shape the bound does not cover (a mesh, a half space) gets no
bound (`from_scene` returns None).
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Body, Joint
from pydrake.systems.framework import Context

from pingpong._compilation import inner
from pingpong.exceptions import ModelError

from ._assembly import RobotHandles
from ._chain import ArmChain, joint_frames
from ._lean import LeanGeometry, lean_offset

__all__ = ["CLEAR_SLACK", "ClearanceBound", "clearance_bound"]

_SPHERE, _BOX, _CYLINDER, _CAPSULE = 0, 1, 2, 3
# Carriers that are not arm joints, each placed by `ClearanceBound.placements` row -c - 1: the
# robot (what rides the mount), W, the trunk and the pelvis of a leaning robot.
_ROBOT, _WORLD, _TRUNK, _PELVIS = -1, -2, -3, -4
_CHECK_TOLERANCE = 1e-9  # m, the bound may exceed Drake's distance by no more than this
#: m, a bound shows the clearance only this far above the threshold (past its rounding)
CLEAR_SLACK = 1e-9


@inner("float64(int64, float64[:, ::1], float64[::1], float64[::1], float64, float64, float64)")
def _support(kind: int, R: np.ndarray, p: np.ndarray, dims: np.ndarray, ux: float, uy: float,
             uz: float) -> float:
    """The support of the shape along the unit vector (ux, uy, uz): max of u.x over it [m]."""
    c = ux * p[0] + uy * p[1] + uz * p[2]
    if kind == _SPHERE:
        return c + dims[0]
    if kind == _BOX:
        for i in range(3):
            c += dims[i] * abs(ux * R[0, i] + uy * R[1, i] + uz * R[2, i])
        return c
    a = abs(ux * R[0, 2] + uy * R[1, 2] + uz * R[2, 2])  # along the axis (z of G)
    if kind == _CYLINDER:
        return c + dims[1] * a + dims[0] * math.sqrt(max(1.0 - a * a, 0.0))
    return c + dims[1] * a + dims[0]  # capsule


@inner("float64(int64[::1], float64[:, :, ::1], float64[:, ::1], float64[:, ::1], int64, int64, "
       "float64, float64, float64)")
def _gap(kinds: np.ndarray, Rs: np.ndarray, ps: np.ndarray, dims: np.ndarray, a: int, b: int,
         ux: float, uy: float, uz: float) -> float:
    """The larger gap between shapes a and b along +u and -u (u unit) [m]."""
    ha = _support(kinds[a], Rs[a], ps[a], dims[a], ux, uy, uz)
    ha_minus = _support(kinds[a], Rs[a], ps[a], dims[a], -ux, -uy, -uz)
    hb = _support(kinds[b], Rs[b], ps[b], dims[b], ux, uy, uz)
    hb_minus = _support(kinds[b], Rs[b], ps[b], dims[b], -ux, -uy, -uz)
    return max(-hb_minus - ha, -ha_minus - hb)


@inner("float64(int64[::1], float64[:, :, ::1], float64[:, ::1], float64[:, ::1], int64, int64)")
def _pair_bound(kinds: np.ndarray, Rs: np.ndarray, ps: np.ndarray, dims: np.ndarray, a: int,
                b: int) -> float:
    """A lower bound on the distance of shapes a and b [m] (module docstring)."""
    dx, dy, dz = ps[b, 0] - ps[a, 0], ps[b, 1] - ps[a, 1], ps[b, 2] - ps[a, 2]
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    best = -np.inf
    if norm > 1e-12:
        best = _gap(kinds, Rs, ps, dims, a, b, dx / norm, dy / norm, dz / norm)
    for g in (a, b):
        if kinds[g] == _SPHERE:
            continue
        for i in range(3) if kinds[g] == _BOX else range(2, 3):
            R = Rs[g]
            best = max(best, _gap(kinds, Rs, ps, dims, a, b, R[0, i], R[1, i], R[2, i]))
    return best


@numba.njit("float64(float64[:, ::1], float64[::1], float64[:, ::1], float64[:, :, ::1], "
            "float64[:, ::1], float64[::1], float64[:, :, ::1], float64[:, ::1], int64[::1], "
            "int64[::1], float64[:, :, ::1], float64[:, ::1], float64[:, ::1], int64[:, ::1])",
            cache=True, nogil=True)
def clearance_bound(R0: np.ndarray, p0: np.ndarray, axes: np.ndarray, link_R: np.ndarray,
                    link_p: np.ndarray, q: np.ndarray, place_R: np.ndarray, place_p: np.ndarray,
                    kinds: np.ndarray, carriers: np.ndarray, R_CG: np.ndarray, p_CG: np.ndarray,
                    dims: np.ndarray, pairs: np.ndarray) -> float:
    """The smallest lower bound over the pairs on their distance at q and the placements [m].

    Args:
        R0: The chain's first rotation (`ArmChain.arrays`), shape (3, 3).
        p0: Its first translation, shape (3,) [m].
        axes: Its joint axes, shape (7, 3).
        link_R: Its link rotations, shape (7, 3, 3).
        link_p: Its link translations, shape (7, 3) [m].
        q: Joint angles, shape (7,) [rad].
        place_R: The rotations of the carriers that are not arm joints (carrier c in row
            -c - 1) in the IK scene's frame, shape (4, 3, 3) (`ClearanceBound.placements`).
        place_p: Their translations there, shape (4, 3) [m].
        kinds: Each geometry's shape (0 sphere, 1 box, 2 cylinder, 3 capsule), shape (G,).
        carriers: The frame each rides (an arm joint's index; -1 the robot, -2 W, -3 the
            trunk, -4 the pelvis), (G,).
        R_CG: Each geometry's rotation in its carrier, shape (G, 3, 3).
        p_CG: Its translation there, shape (G, 3) [m].
        dims: Sphere (r, 0, 0), box half sizes, cylinder and capsule (r, half length, 0) [m].
        pairs: The geometry pairs to bound, shape (P, 2).

    Returns:
        The bound (inf without pairs).

    """
    Rj, pj = joint_frames(R0, p0, axes, link_R, link_p, q)
    n = kinds.shape[0]
    Rs = np.empty((n, 3, 3))
    ps = np.empty((n, 3))
    for g in range(n):
        c = carriers[g]
        if c >= 0:
            for r in range(3):
                ps[g, r] = pj[c, r]
                for k in range(3):
                    Rs[g, r, k] = (Rj[c, r, 0] * R_CG[g, 0, k] + Rj[c, r, 1] * R_CG[g, 1, k]
                                   + Rj[c, r, 2] * R_CG[g, 2, k])
                    ps[g, r] += Rj[c, r, k] * p_CG[g, k]
        else:
            R, p = place_R[-c - 1], place_p[-c - 1]
            for r in range(3):
                ps[g, r] = (R[r, 0] * p_CG[g, 0] + R[r, 1] * p_CG[g, 1] + R[r, 2] * p_CG[g, 2]
                            + p[r])
                for k in range(3):
                    Rs[g, r, k] = (R[r, 0] * R_CG[g, 0, k] + R[r, 1] * R_CG[g, 1, k]
                                   + R[r, 2] * R_CG[g, 2, k])
    best = np.inf
    for k in range(pairs.shape[0]):
        best = min(best, _pair_bound(kinds, Rs, ps, dims, pairs[k, 0], pairs[k, 1]))
    return best


_UPRIGHT = (np.array([1.0, 0.0, 0.0]), np.zeros(3), np.zeros(11))  # (no lean: never read)


def _placements(stance: np.ndarray, lean_angle: float, axis: np.ndarray, origin: np.ndarray,
                lean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`ClearanceBound.placements` (its arguments, and the bound's ``lean`` fields).

    The trunk's rotation is Rodrigues' about the waist's unit axis. (numpy: a few calls a
    plan, not worth a compiled kernel.)
    """
    R = np.tile(np.eye(3), (4, 1, 1))
    p = np.zeros((4, 3))
    offset = np.zeros(3)
    if lean_angle != 0.0:
        offset = lean_offset(lean, lean_angle)
        s, c = math.sin(lean_angle), math.cos(lean_angle)
        K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                      [-axis[1], axis[0], 0.0]])
        R[2] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
        p[2] = origin - R[2] @ origin - offset
        p[3] = -offset
    p[1] = -offset
    p[1, 0] -= stance[0]
    p[1, 1] -= stance[1]
    return R, p


def _shape(shape: object) -> tuple[int, list[float]] | None:
    """(kind, dims) of a shape the bound covers, else None."""
    if isinstance(shape, Sphere):
        return _SPHERE, [shape.radius(), 0.0, 0.0]
    if isinstance(shape, Box):
        return _BOX, [0.5 * shape.width(), 0.5 * shape.depth(), 0.5 * shape.height()]
    if isinstance(shape, Cylinder):
        return _CYLINDER, [shape.radius(), 0.5 * shape.length(), 0.0]
    if isinstance(shape, Capsule):
        return _CAPSULE, [shape.radius(), 0.5 * shape.length(), 0.0]
    return None


@dataclasses.dataclass(frozen=True)
class ClearanceBound:
    """The geometry of `clearance_bound` (its last six arguments) and the geometries' ids.

    Attributes:
        kinds: Shape kinds, shape (G,).
        carriers: Carrier frames, shape (G,).
        R_CG: Rotations in the carriers, shape (G, 3, 3).
        p_CG: Translations there, shape (G, 3) [m].
        dims: Shape sizes, shape (G, 3) [m].
        pairs: Geometry pairs, shape (P, 2).
        ids: The geometries' ``GeometryId`` values, in their order here, shape (G,).
        lean: The waist's axis (3,) (unit) and a point on it (3,) [m] in the nominal-stance
            frame, and `pingpong.robot.LeanGeometry.arrays` (11,); None without a lean.

    """

    kinds: np.ndarray
    carriers: np.ndarray
    R_CG: np.ndarray
    p_CG: np.ndarray
    dims: np.ndarray
    pairs: np.ndarray
    ids: np.ndarray
    lean: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @classmethod
    def from_scene(cls, plant: MultibodyPlant, scene_graph: SceneGraph, context: Context,
                   chain: ArmChain, robot: RobotHandles, lean: LeanGeometry | None,
                   samples: list[tuple[np.ndarray, np.ndarray, float, np.ndarray]]
                   ) -> ClearanceBound | None:
        """Read the collision pairs and shapes (at zero positions), then check the bound.

        Args:
            plant: The arm's plant.
            scene_graph: Its scene graph.
            context: The diagram's root context holding both (its positions are changed).
            chain: The arm's chain.
            robot: The robot's handles (arm joints root to tip; base axes x, y of W, if any;
                the lean's joints, if on).
            lean: The robot's lean (None: none; then ``robot.lean_joints`` are none).
            samples: (q (7,) [rad], stance (2,) [m], lean [rad], the plant's positions there)
                at which the bound is checked against Drake's distances.

        Returns:
            The bound's geometry, or None when a shape is not covered.

        Raises:
            ModelError: The bound exceeds Drake's distance at a sample (a frame read wrong).

        """
        plant_context = plant.GetMyMutableContextFromRoot(context)
        sg_context = scene_graph.GetMyContextFromRoot(context)
        plant.SetPositions(plant_context, np.zeros(plant.num_positions()))
        query = scene_graph.get_query_output_port().Eval(sg_context)
        inspector = query.inspector()
        candidates = [tuple(p) for p in inspector.GetCollisionCandidates()]
        ids = sorted({g for p in candidates for g in p}, key=lambda g: g.get_value())
        Rj, pj = joint_frames(*chain.arrays, np.zeros(len(robot.arm_joints)))
        rows = []
        for g in ids:
            shape = _shape(inspector.GetShape(g))
            if shape is None:
                return None
            carrier = _carrier(plant, plant.GetBodyFromFrameId(inspector.GetFrameId(g)), robot)
            X_WG = query.GetPoseInWorld(g)
            if carrier >= 0:
                X_WC = RigidTransform(RotationMatrix(Rj[carrier]), pj[carrier])
                X_WG = X_WC.InvertAndCompose(X_WG)
            rows.append((shape[0], carrier, X_WG.rotation().matrix(), X_WG.translation(),
                         shape[1]))
        index = {g: i for i, g in enumerate(ids)}
        kinds, carriers, R_CG, p_CG, dims = (np.array(c) for c in zip(*rows, strict=True))
        waist = None
        if lean is not None:
            origin = robot.lean_joints[0].frame_on_child().CalcPoseInWorld(plant_context)
            waist = (lean.axis_W.copy(), origin.translation().copy(), lean.arrays())
        bound = cls(kinds.astype(np.int64), carriers.astype(np.int64),
                    *(np.ascontiguousarray(a, dtype=float) for a in (R_CG, p_CG, dims)),
                    np.array([[index[a], index[b]] for a, b in candidates], dtype=np.int64
                             ).reshape(-1, 2),
                    np.array([g.get_value() for g in ids], dtype=np.int64), waist)
        for q, stance, angle, positions in samples:
            plant.SetPositions(plant_context, positions)
            pairs = scene_graph.get_query_output_port().Eval(
                sg_context).ComputeSignedDistancePairwiseClosestPoints(np.inf)
            bound.check(chain, q, bound.placements(stance, angle), [p.distance for p in pairs])
        return bound

    def placements(self, stance: np.ndarray, lean_angle: float = 0.0
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Where the carriers that are not arm joints sit in the IK scene's frame.

        The IK scene's frame is W shifted by the mount's offset (the stance, and the lean's
        offset(theta)); module docstring.

        Args:
            stance: The base's offset (x, y of W), shape (2,) [m].
            lean_angle: The trunk's lean theta [rad] (0: upright).

        Returns:
            (rotations (4, 3, 3), translations (4, 3) [m]): rows the robot's mount, W, the
            trunk and the pelvis (carrier c in row -c - 1), as `clearance_bound` takes them.

        Raises:
            ValueError: A lean on a robot without one, or a stance not of shape (2,).

        """
        if lean_angle != 0.0 and self.lean is None:
            raise ValueError(f"lean_angle: the robot has no lean, got {lean_angle} rad")
        b = np.asarray(stance, dtype=float)
        if b.shape != (2,):
            raise ValueError(f"stance: must have shape (2,) (x, y of W), got {b.shape}")
        axis, origin, arrays = _UPRIGHT if self.lean is None else self.lean
        return _placements(b, float(lean_angle), axis, origin, arrays)

    def bound(self, chain: ArmChain, q: np.ndarray,
              placements: tuple[np.ndarray, np.ndarray]) -> float:
        """`clearance_bound` at q (7,) [rad] with the carriers at ``placements``."""
        return clearance_bound(*chain.arrays, np.array(q, dtype=float, order="C"),
                               *placements, self.kinds, self.carriers, self.R_CG, self.p_CG,
                               self.dims, self.pairs)

    def check(self, chain: ArmChain, q: np.ndarray, placements: tuple[np.ndarray, np.ndarray],
              distances: list[float]) -> None:
        """Raise ModelError unless the bound is at most Drake's smallest distance ``distances``."""
        bound = self.bound(chain, q, placements)
        if distances and not bound <= min(distances) + _CHECK_TOLERANCE:
            raise ModelError(f"robot.model: the clearance bound {bound:.6f} m exceeds the "
                             f"distance {min(distances):.6f} m at q={np.round(q, 3)}")


def _carrier(plant: MultibodyPlant, body: Body, robot: RobotHandles) -> int:
    """The last arm joint that moves the body, else the robot's part or W (module docstring).

    -1 for what rides the mount (the rest of the robot, upright), -3 the trunk and -4 the
    pelvis of a leaning robot, -2 what is welded to W.
    """
    def moved_by(joints: list[Joint]) -> bool:
        return bool(joints) and body.index() in plant.GetBodiesKinematicallyAffectedBy(
            [j.index() for j in joints])

    for j in range(len(robot.arm_joints) - 1, -1, -1):
        if moved_by([robot.arm_joints[j]]):
            return j
    if robot.lean_joints:
        waist, girdle = robot.lean_joints
        if moved_by([girdle]):
            return _ROBOT
        if moved_by([waist]):
            return _TRUNK
        if moved_by(robot.base_joints):
            return _PELVIS
    if moved_by(robot.base_joints):
        return _ROBOT
    # Welded to W: the table (a fixed base's robot too, which the stance never moves).
    return _WORLD
