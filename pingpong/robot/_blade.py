"""A clash test of the paddle's blade, to skip Drake's full IK where the blade alone collides.

The full IK (`ArmKinematics.solve_pose`) keeps every collision pair at least ``min_distance``
apart. The blade is a disc about the paddle's z axis, centred on it: its place in space is fixed
by the blade centre and the face normal alone (the roll about the normal leaves it where it is).
So is that of any geometry of the paddle that is a sphere on P's z axis, or a cylinder or
capsule along it. Against the geometries that do not move with the arm (the robot's torso and
base, the table and net), the distance of such a geometry is then known before any posture is;
if it is below ``min_distance`` by more than the IK's tolerances move the blade, no posture meets
the distance constraint and the solver cannot succeed from any seed.

An upper bound on that distance suffices, and any pair of points, one in each shape, gives one:
alternating projections (from the blade's centre onto the obstacle, back onto the blade, and so
on) approach the closest pair of two convex shapes, or a common point when they overlap. Every
iterate's distance is an upper bound; the smallest is kept. (Drake's own distance of the blade's
cylinder from a box, which the IK's constraint uses, is approximate: over 1,268 random postures
with the humanoid's blade within 2 cm of the torso or the table it exceeded this bound by up to
0.18 mm, well inside ``BLADE_SLACK``.)

The shapes and their frames are read from `ClearanceBound` (its kinds: 0 sphere, 1 box,
2 cylinder, 3 capsule; its carriers: the last arm joint that moves a geometry, -1 the robot, -2
W, which the stance shifts by minus the stance in the nominal-stance frame, -3 and -4 a leaning
robot's trunk and pelvis, which sit as the rest of the robot does while it stands upright: the
only posture this test is for, `ArmKinematics.upright_blade`).
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from pingpong._compilation import inner

from ._chain import ArmChain
from ._clearance import ClearanceBound

__all__ = ["BLADE_SLACK", "BladeClash", "blade_distance_bound"]

_SPHERE, _BOX, _CYLINDER, _CAPSULE = 0, 1, 2, 3  # (`ClearanceBound.kinds`)
_WORLD = -2
_ITERATIONS = 40
_STALL = 1e-9  # m, the projections stop when an iteration gains less
#: m, besides the IK tolerances the blade counts as clashing only this far inside min_distance
BLADE_SLACK = 1e-3
_ON_AXIS = 1e-12  # m and -, a paddle geometry this close to P's z axis counts as on it


@inner("void(int64, float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1])")
def _nearest(kind: int, R: np.ndarray, p: np.ndarray, dims: np.ndarray, x: np.ndarray,
             out: np.ndarray) -> None:
    """Into out (3,): the point of the shape nearest to x (3,).

    The shape's frame is R (3, 3), its centre p (3,) and its sizes dims (3,). (Scalars, not
    array expressions: each of those compiles a loop of its own, with its shape checks, and
    this kernel compiled several times larger.)
    """
    v0, v1, v2 = x[0] - p[0], x[1] - p[1], x[2] - p[2]
    if kind == _SPHERE:
        r = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if r <= dims[0]:
            out[0], out[1], out[2] = x[0], x[1], x[2]
        else:
            f = dims[0] / r
            out[0], out[1], out[2] = p[0] + v0 * f, p[1] + v1 * f, p[2] + v2 * f
        return
    l0 = R[0, 0] * v0 + R[1, 0] * v1 + R[2, 0] * v2  # R^T v
    l1 = R[0, 1] * v0 + R[1, 1] * v1 + R[2, 1] * v2
    l2 = R[0, 2] * v0 + R[1, 2] * v1 + R[2, 2] * v2
    if kind == _BOX:
        l0 = min(max(l0, -dims[0]), dims[0])
        l1 = min(max(l1, -dims[1]), dims[1])
        l2 = min(max(l2, -dims[2]), dims[2])
    else:
        a = min(max(l2, -dims[1]), dims[1])
        if kind == _CAPSULE:  # the ball of radius r about the nearest point of the segment
            l2 -= a
            r = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
        else:  # cylinder: the disc of radius r at the clamped height
            l2 = 0.0
            r = math.hypot(l0, l1)
        if r > dims[0]:
            f = dims[0] / r
            l0, l1, l2 = l0 * f, l1 * f, l2 * f
        l2 += a
    for i in range(3):
        out[i] = p[i] + (R[i, 0] * l0 + R[i, 1] * l1 + R[i, 2] * l2)


@numba.njit("float64(float64[::1], float64[::1], int64, float64[::1], float64, int64[::1], "
            "float64[:, :, ::1], float64[:, ::1], float64[:, ::1])", cache=True, nogil=True)
def blade_distance_bound(p_WP: np.ndarray, z_W: np.ndarray, kind: int,
                         dims: np.ndarray, offset: float, kinds: np.ndarray, Rs: np.ndarray,
                         ps: np.ndarray, obstacle_dims: np.ndarray) -> float:
    """An upper bound on the distance of the blade from the nearest obstacle [m].

    Args:
        p_WP: Blade centre, shape (3,) [m], nominal-stance frame.
        z_W: P's z axis there (unit), shape (3,).
        kind: The blade geometry's kind (sphere, cylinder or capsule).
        dims: Its sizes, shape (3,) [m].
        offset: Its centre's place on P's z axis [m].
        kinds: The obstacles' kinds, shape (O,).
        Rs: Their rotations, shape (O, 3, 3).
        ps: Their centres, shape (O, 3) [m] (W's shifted by minus the stance).
        obstacle_dims: Their sizes, shape (O, 3) [m].

    Returns:
        The bound (inf without obstacles); 0 where the blade meets one.

    """
    # A frame with z along z_W (its x and y do not matter: the blade is round about z).
    t0, t1 = (1.0, 0.0) if abs(z_W[0]) < 0.9 else (0.0, 1.0)
    s = t0 * z_W[0] + t1 * z_W[1] + 0.0 * z_W[2]
    x_axis = np.empty(3)
    x_axis[0], x_axis[1], x_axis[2] = t0 - s * z_W[0], t1 - s * z_W[1], 0.0 - s * z_W[2]
    norm = math.sqrt(x_axis[0] ** 2 + x_axis[1] ** 2 + x_axis[2] ** 2)
    R_blade, centre = np.empty((3, 3)), np.empty(3)
    for i in range(3):
        x_axis[i] /= norm
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3  # the y axis z_W x x_axis, as np.cross computes it
        R_blade[i, 0], R_blade[i, 1], R_blade[i, 2] = (
            x_axis[i], z_W[j] * x_axis[k] - z_W[k] * x_axis[j], z_W[i])
        centre[i] = p_WP[i] + offset * z_W[i]
    best = np.inf
    x, y = np.empty(3), np.empty(3)
    for o in range(kinds.shape[0]):
        x[0], x[1], x[2] = centre[0], centre[1], centre[2]
        last = np.inf
        for _ in range(_ITERATIONS):
            _nearest(kinds[o], Rs[o], ps[o], obstacle_dims[o], x, y)
            _nearest(kind, R_blade, centre, dims, y, x)
            d0, d1, d2 = y[0] - x[0], y[1] - x[1], y[2] - x[2]
            distance = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            best = min(best, distance)
            if best <= 0.0:
                return 0.0
            if last - distance < _STALL:  # (the distances decrease: converged)
                break
            last = distance
    return best


@dataclasses.dataclass(frozen=True)
class BladeClash:
    """The blade and the fixed obstacles it is checked against (module docstring).

    Attributes:
        kind: The blade geometry's kind.
        dims: Its sizes, shape (3,) [m].
        offset: Its centre on P's z axis [m].
        kinds: The obstacles' kinds, shape (O,).
        R_CG: Their rotations, nominal-stance frame, shape (O, 3, 3).
        p_CG: Their centres there with the stance at zero, shape (O, 3) [m].
        dims_G: Their sizes, shape (O, 3) [m].
        in_W: Whether each is W's (the table: shifted by minus the stance), shape (O,).

    """

    kind: int
    dims: np.ndarray
    offset: float
    kinds: np.ndarray
    R_CG: np.ndarray
    p_CG: np.ndarray
    dims_G: np.ndarray
    in_W: np.ndarray

    @classmethod
    def from_clearance(cls, clearance: ClearanceBound | None, chain: ArmChain
                       ) -> BladeClash | None:
        """The test from the clearance bound's geometry (None: no test).

        None also without a paddle geometry round about P's z axis, or without fixed
        geometries paired with it.
        """
        if clearance is None:
            return None
        last = chain.axes.shape[0] - 1
        R_M, p_M = chain.link_R[last], chain.link_p[last]  # X_MP of the last joint's frame M
        for g in np.flatnonzero(clearance.carriers == last):
            R_PG = R_M.T @ clearance.R_CG[g]
            p_PG = R_M.T @ (clearance.p_CG[g] - p_M)
            round_about_z = clearance.kinds[g] == _SPHERE or (
                clearance.kinds[g] in (_CYLINDER, _CAPSULE)
                and abs(abs(R_PG[2, 2]) - 1.0) <= _ON_AXIS)
            if not round_about_z or math.hypot(p_PG[0], p_PG[1]) > _ON_AXIS:
                continue
            others = [int(b if a == g else a) for a, b in clearance.pairs if g in (a, b)]
            fixed = [o for o in others if clearance.carriers[o] < 0]
            if fixed:
                return cls(int(clearance.kinds[g]), clearance.dims[g].copy(), float(p_PG[2]),
                           clearance.kinds[fixed].copy(), clearance.R_CG[fixed].copy(),
                           clearance.p_CG[fixed].copy(), clearance.dims[fixed].copy(),
                           clearance.carriers[fixed] == _WORLD)
        return None

    def distance_bound(self, p_WP: np.ndarray, z_W: np.ndarray, stance: np.ndarray) -> float:
        """`blade_distance_bound` with the base at ``stance`` (2,) [m].

        p_WP (3,) [m] is the blade centre and z_W (3,) P's z axis (unit), both in the
        nominal-stance frame.
        """
        ps = self.p_CG.copy()
        ps[self.in_W, :2] -= np.asarray(stance, dtype=float)
        return blade_distance_bound(np.array(p_WP, dtype=float, order="C"),
                                    np.array(z_W, dtype=float, order="C"), self.kind,
                                    self.dims, self.offset, self.kinds, self.R_CG, ps,
                                    self.dims_G)

    def slack(self, position_tolerance: float, angle_tolerance: float) -> float:
        """How far the IK's tolerances and ``BLADE_SLACK`` let the blade move [m].

        The blade centre may be off by the position box's diagonal, and the blade tilted by
        the angle tolerance about its centre, which moves its points by at most their
        distance from P's origin times that angle.
        """
        reach = abs(self.offset) + float(self.dims[0] + self.dims[1])
        return math.sqrt(3.0) * position_tolerance + reach * angle_tolerance + BLADE_SLACK
