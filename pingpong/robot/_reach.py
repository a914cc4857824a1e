"""A reach test of a paddle pose, to skip Drake's full IK where no posture can exist.

`ArmKinematics.solve_pose` runs SNOPT from several seeds; a pose out of the arm's reach fails
from every one of them, each run going on until SNOPT minimises the infeasibility or reaches its
iteration cap. For an arm with a shoulder and a wrist, a necessary condition is cheap:

- the shoulder S is the point the axes of the joints before the elbow (joint e) all pass
  through: it does not move with q (in the nominal-stance frame);
- the wrist W is the point the axes of the joints after the elbow all pass through: it is fixed
  in the paddle frame P, the blade centre at d_P from it;
- so |W - S| depends on the elbow angle alone, and lies in [r_min, r_max] over its limits.

With the blade centre at p and the face's outward normal along n (P's z axis along
sign(face) n, the roll about it free), W lies on a circle about p - d_z z_P of radius |d_xy|, in
the plane normal to n. If that circle's distances from S all fall outside [r_min, r_max] by more
than the IK tolerances move W, no posture within the joint limits reaches the pose, and the full
IK, which reports success only for a point that meets its constraints (to SNOPT's feasibility
tolerance, far below ``slack``), cannot succeed from any seed.

`ReachBound.from_chain` finds e, S and W from the compiled chain (`pingpong.robot._chain`) and
checks them at sample postures; a chain without such a shoulder and wrist gets no bound (None).
`pose_exclusion` applies it and the blade's clash test (`pingpong.robot._blade`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ._blade import BladeClash
from ._chain import ArmChain, joint_frames

__all__ = ["REACH_SLACK", "ReachBound", "pose_exclusion"]

_CHECK_TOLERANCE = 1e-9  # m, the shoulder, wrist and reach at the sample postures
#: m, besides the IK tolerances a pose counts as out of reach only this far outside it
REACH_SLACK = 2e-3
_ANGLE_SLACK = 1e-3  # rad, the elbow's range is widened by this on each side


def _meeting_point(origins: np.ndarray, axes: np.ndarray) -> np.ndarray | None:
    """The point nearest to the lines (origins (m, 3), unit axes (m, 3)), if they meet there.

    None when fewer than two of the lines are not parallel or they do not pass through one point.
    """
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for o, u in zip(origins, axes, strict=True):
        P = np.eye(3) - np.outer(u, u)
        A += P
        b += P @ o
    if len(origins) < 2 or np.linalg.eigvalsh(A)[0] < 1e-3:
        return None
    x = np.linalg.solve(A, b)
    for o, u in zip(origins, axes, strict=True):
        r = x - o
        if np.linalg.norm(r - (r @ u) * u) > _CHECK_TOLERANCE:
            return None
    return x


def _cos_range(lo: float, hi: float, phase: float) -> tuple[float, float]:
    """(min, max) of cos(q - phase) over q in [lo, hi]."""
    ends = (math.cos(lo - phase), math.cos(hi - phase))
    low, high = min(ends), max(ends)
    if math.floor((hi - phase) / (2.0 * math.pi)) >= math.ceil((lo - phase) / (2.0 * math.pi)):
        high = 1.0  # a maximum at phase + 2 pi k inside
    if (math.floor((hi - phase - math.pi) / (2.0 * math.pi))
            >= math.ceil((lo - phase - math.pi) / (2.0 * math.pi))):
        low = -1.0
    return low, high


@dataclasses.dataclass(frozen=True)
class ReachBound:
    """The shoulder-to-wrist reach of the arm (module docstring).

    Attributes:
        elbow: Index e of the elbow joint.
        shoulder: S in the nominal-stance frame, shape (3,) [m].
        blade_P: The blade centre relative to the wrist W, in P, shape (3,) [m].
        r_min: Smallest |W - S| within the elbow's limits [m].
        r_max: Largest [m].

    """

    elbow: int
    shoulder: np.ndarray
    blade_P: np.ndarray
    r_min: float
    r_max: float

    @classmethod
    def from_chain(cls, chain: ArmChain, lower: np.ndarray, upper: np.ndarray,
                   samples: list[np.ndarray]) -> ReachBound | None:
        """The bound of ``chain`` (joint limits lower, upper (n,) [rad]), or None.

        ``samples`` (each (n,) [rad]) are the postures the shoulder, wrist and reach are
        checked at (besides q = 0).
        """
        n = chain.axes.shape[0]
        for e in range(2, n - 2):
            bound = cls._at_elbow(chain, e, lower[e] - _ANGLE_SLACK, upper[e] + _ANGLE_SLACK)
            if bound is not None and all(bound._fits(chain, q) for q in samples):
                return bound
        return None

    @classmethod
    def _at_elbow(cls, chain: ArmChain, e: int, lo: float, hi: float) -> ReachBound | None:
        """The bound with joint e as the elbow (read at q = 0), or None."""
        Rs, ps = joint_frames(*chain.arrays, np.zeros(chain.axes.shape[0]))
        axes_W = np.einsum("nij,nj->ni", Rs, chain.axes)
        S = _meeting_point(ps[:e], axes_W[:e])
        W = _meeting_point(ps[e + 1:], axes_W[e + 1:])
        if S is None or W is None:
            return None
        R_WP, p_WP, _ = chain.kinematics(np.zeros(chain.axes.shape[0]))
        s = Rs[e].T @ (S - ps[e])  # (at q = 0 the frames on both sides of joint e agree)
        w = Rs[e].T @ (W - ps[e])
        a = chain.axes[e]
        along = (s @ a) * (w @ a)
        B, C = s @ w - along, s @ np.cross(a, w)
        rho = math.hypot(B, C)
        low, high = _cos_range(lo, hi, math.atan2(C, B))
        base = s @ s + w @ w - 2.0 * along
        return cls(e, S, R_WP.T @ (p_WP - W), math.sqrt(max(base - 2.0 * rho * high, 0.0)),
                   math.sqrt(max(base - 2.0 * rho * low, 0.0)))

    def _fits(self, chain: ArmChain, q: np.ndarray) -> bool:
        """Whether S, the wrist's offset and the reach hold at posture q."""
        Rs, ps = joint_frames(*chain.arrays, np.ascontiguousarray(q, dtype=float))
        axes_W = np.einsum("nij,nj->ni", Rs, chain.axes)
        e = self.elbow
        S = _meeting_point(ps[:e], axes_W[:e])
        W = _meeting_point(ps[e + 1:], axes_W[e + 1:])
        if S is None or W is None:
            return False
        R_WP, p_WP, _ = chain.kinematics(np.ascontiguousarray(q, dtype=float))
        r = float(np.linalg.norm(W - S))
        return bool(np.linalg.norm(S - self.shoulder) <= _CHECK_TOLERANCE
                    and np.linalg.norm(R_WP.T @ (p_WP - W) - self.blade_P) <= _CHECK_TOLERANCE
                    and self.r_min - _CHECK_TOLERANCE <= r <= self.r_max + _CHECK_TOLERANCE)

    def gap(self, p_WP: np.ndarray, n_W: np.ndarray, sign: float) -> float:
        """How far the wrist lies outside its reach for this pose [m] (<= 0: maybe in reach).

        Args:
            p_WP: Blade centre, shape (3,) [m], nominal-stance frame.
            n_W: Outward normal of the striking face, shape (3,) (unit).
            sign: +1 for the forehand face (+z of P), -1 for the backhand.

        Returns:
            The distance of the wrist's circle (module docstring) from the shell
            r_min <= |W - S| <= r_max [m], or a negative number if the circle meets it.

        """
        z = sign * np.asarray(n_W, dtype=float)
        d = self.blade_P
        v = self.shoulder - (np.asarray(p_WP, dtype=float) - d[2] * z)
        along = float(v @ z)
        across = float(np.linalg.norm(v - along * z))
        radius = math.hypot(d[0], d[1])
        near = math.hypot(along, across - radius)
        far = math.hypot(along, across + radius)
        return max(near - self.r_max, self.r_min - far)

    def slack(self, position_tolerance: float, angle_tolerance: float) -> float:
        """How far the IK's tolerances and ``REACH_SLACK`` let the wrist move [m].

        The blade centre may be off by the position box's diagonal, and P's z axis tilted by
        the angle tolerance, which moves W by at most |d_P| times that angle.
        """
        return (math.sqrt(3.0) * position_tolerance
                + float(np.linalg.norm(self.blade_P)) * angle_tolerance + REACH_SLACK)


def pose_exclusion(reach: ReachBound | None, blade: BladeClash | None, p_WP: np.ndarray,
                   n_W: np.ndarray, sign: float, stance: np.ndarray,
                   tolerances: tuple[float, float], min_distance: float
                   ) -> tuple[float, str] | None:
    """Why no posture can reach a paddle pose, or None if the reach and blade tests allow it.

    Args:
        reach: The arm's reach (None: not tested).
        blade: The blade's clash test (`pingpong.robot._blade`; None: not tested).
        p_WP: Blade centre, shape (3,) [m], nominal-stance frame.
        n_W: Outward normal of the striking face, shape (3,) (unit).
        sign: +1 for the forehand face (+z of P), -1 for the backhand.
        stance: The base's offset (x, y of W), shape (2,) [m].
        tolerances: The pose's (position [m], angle [rad]) tolerances (the IK's, or a knot's
            own, which may exceed the IK options' ranges).
        min_distance: The IK's minimum distance [m].

    Returns:
        (how far the pose is out [m], why), or None.

    """
    tol = tolerances
    if reach is not None:
        gap = reach.gap(p_WP, n_W, sign)
        if gap > reach.slack(*tol):
            return gap, "the wrist is out of the arm's reach by this much; not solved"
    if blade is not None:
        distance = blade.distance_bound(p_WP, sign * np.asarray(n_W, dtype=float), stance)
        if distance < min_distance - blade.slack(*tol):
            return (min_distance - distance,
                    "the blade is this much closer to the table or the robot than the minimum "
                    "distance; not solved")
    return None
