"""Trajectory IK: knot by knot along a Cartesian paddle path, then a C2 joint spline.

Each knot is refined by damped least squares (`ArmKinematics.refine_dls`) from a guess, with a
null-space pull toward a posture; a knot the refinement cannot reach (or that comes too close to
the table, the torso or, optionally, a joint limit) is solved by Drake's full IK
(`ArmKinematics.solve_pose`, warm-started from the previous knot, with the continuity cost), to
the IK's tolerances or, with `KnotRefinement.full_at_knot_tolerances`, to the knot's own.
A `GuideArrays` gives each knot its guess, pull and stop tolerances (the default,
`extrapolating_guide`, extrapolates the previous two knots); the refinements run in one compiled
loop (`pingpong.robot._guided_knots`).
"""

from __future__ import annotations

import dataclasses
import logging
from typing import TYPE_CHECKING

import numba
import numpy as np

from ._guided_knots import GuideArrays, extrapolating_guide, guided_knots
from ._model import Face
from ._spline import HermiteSpline

if TYPE_CHECKING:
    from ._kinematics import ArmKinematics

__all__ = [
    "JointTrajectory",
    "KnotRefinement",
    "extrapolating_guide",
    "clamped_slopes",
    "joint_spline",
    "solve_knots",
    "trajectory_ik",
    "with_paddle_velocity",
]

_LOGGER = logging.getLogger(__name__)


@dataclasses.dataclass
class JointTrajectory:
    """A joint trajectory from trajectory IK: knots and a C2 cubic spline through them.

    Attributes:
        times: Knot times, shape (K,) [s].
        q_knots: Joint angles at the knots, shape (K, 7) [rad].
        spline: q(t) (7 rows, `HermiteSpline`), continuous up to q-double-dot.
        full_solves: How many knots needed the full nonlinear solver.

    """

    times: np.ndarray
    q_knots: np.ndarray
    spline: HermiteSpline
    full_solves: int = 0

    def q(self, t: float) -> np.ndarray:
        """Joint angles at time t, shape (7,) [rad]."""
        return self.spline.value(t).ravel()

    def qd(self, t: float) -> np.ndarray:
        """Joint velocities at time t, shape (7,) [rad/s]."""
        return self.spline.EvalDerivative(t, 1).ravel()

    def qdd(self, t: float) -> np.ndarray:
        """Joint accelerations at time t, shape (7,) [rad/s^2]."""
        return self.spline.EvalDerivative(t, 2).ravel()

    @property
    def duration(self) -> float:
        """Duration of the trajectory [s]."""
        return float(self.times[-1] - self.times[0])


@dataclasses.dataclass(frozen=True)
class KnotRefinement:
    """How each knot is refined by damped least squares before the full IK.

    Attributes:
        limit_zone: Width of the band inside each joint limit that the joints are pushed out
            of [rad] (with ``limit_gain`` > 0).
        limit_gain: Fraction of the intrusion into that band removed per iteration [-].
        max_iterations: Iteration cap of one refinement (None: ``dls_max_iterations`` + 1).
        check_limit_margin: A refined knot closer than ``IkOptions.dls_limit_margin`` to a joint
            limit is re-solved by the full solver.
        full_at_knot_tolerances: The full solver of a knot solves to that knot's own stop
            tolerances (its guide's, where they are given) instead of the IK's: a knot far
            from the impact then keeps the slack its refinement had (e.g. a face normal that
            lags the path's by up to the approach's tolerance, near a joint limit), where the
            IK's tolerances may leave only a posture on another branch, or none.
        full_seeds: The full solver of a knot tries at most this many seeds (the previous
            knot first; None: all, `ArmKinematics.solve_pose`).
        clamp_iterations: A refinement short of its tolerances goes on this many iterations
            with the joints a step pushes beyond a limit held there, before the full IK
            (None: ``IkOptions.dls_clamp_iterations``).
        full_ik: False: a knot the refinement misses raises `UnreachablePoseError` instead of
            going to the full IK (a cheap try).

    """

    limit_zone: float = 0.0
    limit_gain: float = 0.0
    max_iterations: int | None = None
    check_limit_margin: bool = True
    full_at_knot_tolerances: bool = False
    full_seeds: int | None = None
    clamp_iterations: int | None = None
    full_ik: bool = True


def solve_knots(
    kin: ArmKinematics,
    p_WP: np.ndarray,
    n_W: np.ndarray,
    face: Face,
    q_first: np.ndarray,
    guide: GuideArrays | None = None,
    refinement: KnotRefinement | None = None,
    use_dls: bool = True,
) -> tuple[np.ndarray, int]:
    """IK of the knots after the first (which is given), in order.

    Args:
        kin: The arm's kinematics.
        p_WP: Blade-centre targets in W, shape (K, 3) [m].
        n_W: Outward normals of the striking face in W, shape (K, 3).
        face: The striking face.
        q_first: Joint angles of the first knot, shape (7,) [rad].
        guide: Start, pull and tolerances of each knot's refinement (None:
            `extrapolating_guide`).
        refinement: The refinement's settings (defaults if None).
        use_dls: Refine at all; False calls the full solver at every knot.

    Returns:
        (the knots, shape (K, 7) [rad], how many needed the full solver).

    Raises:
        UnreachablePoseError: Naming the first knot that cannot be reached.

    """
    refinement = refinement or KnotRefinement()
    K = p_WP.shape[0]
    if use_dls:
        guide = extrapolating_guide(kin, K) if guide is None else guide
        return guided_knots(kin, p_WP, n_W, face, q_first, guide, refinement)
    q_knots = np.zeros((K, 7))
    q_knots[0] = q_first
    for k in range(1, K):
        q_prev = q_knots[k - 1]
        tolerances = (tuple(guide.tolerances[k]) if guide is not None
                      and refinement.full_at_knot_tolerances else None)
        q_knots[k] = kin.solve_pose(p_WP[k], n_W[k], face, q_seed=q_prev, q_previous=q_prev,
                                    knot_index=k, tolerances=tolerances,
                                    max_seeds=refinement.full_seeds)
    return q_knots, K - 1


@numba.njit("float64[:, ::1](float64[::1], float64[:, ::1], float64[::1], float64[::1])",
            cache=True, nogil=True)
def clamped_slopes(t: np.ndarray, Y: np.ndarray, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """The knot slopes of the C2 cubic spline through Y with end slopes m0 and m1.

    Continuity of the second derivative at each inner knot i (h the knot spacings):
    h_i m_i-1 + 2 (h_i-1 + h_i) m_i + h_i-1 m_i+1 = 3 (h_i dY_i-1 / h_i-1 + h_i-1 dY_i / h_i),
    a strictly diagonally dominant tridiagonal system, solved by the Thomas algorithm.

    Args:
        t: Knot times, strictly increasing, shape (K,) [s].
        Y: Values at the knots, shape (K, n).
        m0: Slope at the first knot, shape (n,) [/s].
        m1: Slope at the last knot, shape (n,) [/s].

    Returns:
        The slopes, shape (K, n) [/s].

    """
    K, n = Y.shape[0], Y.shape[1]
    M = np.empty((K, n))
    for col in range(n):
        M[0, col], M[K - 1, col] = m0[col], m1[col]
    N = K - 2
    c = np.empty(max(N, 0))
    d = np.empty((max(N, 0), n))
    for j in range(N):  # (loops, not array expressions: each of those compiles a loop)
        i = j + 1
        h0, h1 = t[i] - t[i - 1], t[i + 1] - t[i]
        denom = 2.0 * (h0 + h1) - (h1 * c[j - 1] if j > 0 else 0.0)
        c[j] = h0 / denom
        for col in range(n):
            rhs = 3.0 * (h1 * (Y[i, col] - Y[i - 1, col]) / h0
                         + h0 * (Y[i + 1, col] - Y[i, col]) / h1)
            if j == 0:
                rhs = rhs - h1 * m0[col]
            if j == N - 1:
                rhs = rhs - h0 * m1[col]
            d[j, col] = (rhs - h1 * d[j - 1, col]) / denom if j > 0 else rhs / denom
    for j in range(N - 1, -1, -1):
        for col in range(n):
            M[j + 1, col] = d[j, col] - c[j] * M[j + 2, col] if j < N - 1 else d[j, col]
    return M


def joint_spline(times: np.ndarray, q_knots: np.ndarray, qd_start: np.ndarray | None = None,
                 qd_end: np.ndarray | None = None,
                 through: tuple[int, np.ndarray] | None = None) -> HermiteSpline:
    """C2 cubic spline through joint knots with end velocities (zero if None).

    The knot velocities of the C2 spline come from `clamped_slopes` (compiled), and the cubic
    Hermite spline through the knots with them is the spline of Drake's
    ``PiecewisePolynomial.CubicWithContinuousSecondDerivatives`` (to ~1e-13), as a
    `HermiteSpline` (`HermiteSpline.to_drake` gives the Drake trajectory). With ``through``
    the velocity at an inner knot is given too: the spline is the two clamped C2 splines on
    either side of it (C1 there, its acceleration may jump).

    Args:
        times: Knot times, shape (K,) [s].
        q_knots: Joint angles, shape (K, 7) [rad].
        qd_start: Velocity at the first knot, shape (7,) [rad/s].
        qd_end: Velocity at the last knot, shape (7,) [rad/s].
        through: (inner knot index k, 0 < k < K - 1; its velocity (7,) [rad/s]), or None.

    Returns:
        The spline (7 rows), continuous up to q-double-dot (but at ``through``'s knot).

    Raises:
        ValueError: ``through``'s knot is not an inner knot.

    """
    qd0 = np.zeros(7) if qd_start is None else np.array(qd_start, dtype=float).reshape(7)
    qd1 = np.zeros(7) if qd_end is None else np.array(qd_end, dtype=float).reshape(7)
    t = np.array(times, dtype=float)
    Y = np.array(q_knots, dtype=float, order="C")
    if through is None:
        return HermiteSpline(t, Y, clamped_slopes(t, Y, qd0, qd1))
    k, qd_k = int(through[0]), np.array(through[1], dtype=float).reshape(7)
    if not 0 < k < t.shape[0] - 1:
        raise ValueError(f"through: knot {k} is not an inner knot of {t.shape[0]}")
    before = clamped_slopes(t[:k + 1], np.ascontiguousarray(Y[:k + 1]), qd0, qd_k)
    after = clamped_slopes(t[k:], np.ascontiguousarray(Y[k:]), qd_k, qd1)
    return HermiteSpline(t, Y, np.vstack([before, after[1:]]))


def trajectory_ik(
    kin: ArmKinematics,
    times: np.ndarray,
    p_WP: np.ndarray,
    n_W: np.ndarray,
    face: Face,
    *,
    q_seed: np.ndarray | None = None,
    use_dls: bool = True,
    qd_start: np.ndarray | None = None,
    qd_end: np.ndarray | None = None,
    q_first: np.ndarray | None = None,
    guide: GuideArrays | None = None,
    refinement: KnotRefinement | None = None,
) -> JointTrajectory:
    """Solve IK knot by knot along a Cartesian paddle path and fit a C2 spline.

    Args:
        kin: The arm's kinematics.
        times: Knot times, strictly increasing, shape (K,) [s], K >= 2.
        p_WP: Blade-centre targets in W, shape (K, 3) [m].
        n_W: Outward normals of the striking face in W, shape (K, 3) or (3,).
        face: The striking face.
        q_seed: Initial guess of the first knot's full IK, shape (7,) [rad].
        use_dls: Refine each knot by damped least squares (from the guess of ``guide``) and
            call the full solver only when that fails; False calls the full solver at every
            knot (warm-started from the previous knot, with the continuity cost).
        qd_start: Joint velocity at the first knot, shape (7,) [rad/s]; zero if None.
        qd_end: Joint velocity at the last knot, shape (7,) [rad/s]; zero if None.
        q_first: The first knot's joint angles, shape (7,) [rad] (e.g. the current
            reference); None solves it by the full IK from ``q_seed``.
        guide: Guess, null-space pull and stop tolerances of each later knot's refinement
            (None: `extrapolating_guide`).
        refinement: Joint-limit push, iteration cap and limit-margin check of the refinement
            (defaults if None).

    Returns:
        The knots and the C2 spline through them (`joint_spline`).

    Raises:
        UnreachablePoseError: Naming the first knot that cannot be reached.
        ValueError: Times not increasing, or targets of the wrong shape.

    """
    times = np.asarray(times, dtype=float)
    p_WP = np.asarray(p_WP, dtype=float)
    K = times.shape[0]
    if times.ndim != 1 or K < 2 or np.any(np.subtract(times[1:], times[:-1]) <= 0.0):
        raise ValueError(f"times must be strictly increasing with >= 2 knots, got {times}")
    if p_WP.shape != (K, 3):
        raise ValueError(f"p_WP must have shape ({K}, 3), got {p_WP.shape}")
    n_all = np.asarray(n_W, dtype=float)
    if n_all.shape != (K, 3):  # (one normal for every knot)
        n_all = np.broadcast_to(n_all, (K, 3))
    full = 0
    if q_first is None:
        q_first = kin.solve_pose(p_WP[0], n_all[0], face, q_seed=q_seed, knot_index=0)
        full += 1
    q_knots, n_full = solve_knots(kin, p_WP, n_all, face, q_first, guide, refinement, use_dls)
    full += n_full
    spline = joint_spline(times, q_knots, qd_start, qd_end)
    _LOGGER.debug("trajectory IK: %d knots, %d full solves", K, full)
    return JointTrajectory(times, q_knots, spline, full)


#: Damping of the least-squares joint-velocity correction of `with_paddle_velocity`, in the
#: units of the Jacobian's rows (m and rad per rad).
_VELOCITY_DAMPING = 1e-3


def with_paddle_velocity(kin: ArmKinematics, trajectory: JointTrajectory, t: float,
                         v_WP_W: np.ndarray) -> JointTrajectory:
    """The trajectory with the blade centre moving at v_WP_W at its knot nearest t.

    A C2 spline's knot velocities come from the knots' positions, so at a knot its blade centre
    moves at the velocity the chords give, not the Cartesian path's: at a swing's impact
    0.05-0.18 m/s off (the rally's balls), mostly upward. The joint velocity there is
    corrected by the damped least-squares solution of J dq = [0 (angular, rad/s),
    v_WP_W - J_v qd (m/s)] (J the blade's Jacobian at the knot, `ArmChain.kinematics`; the
    angular velocity kept) and the spline rebuilt C2 on each side of the knot through that
    velocity (`joint_spline`'s ``through``). The knots and the ends' velocities stay.

    Args:
        kin: The arm's kinematics.
        trajectory: The trajectory; a knot at either end is left as it is.
        t: Time of the knot [s] (the nearest knot).
        v_WP_W: Blade-centre velocity wanted there, shape (3,) [m/s], in the chain's frame.

    Returns:
        The corrected trajectory (the same knots), or ``trajectory`` for an end knot.

    """
    times, q_knots = trajectory.times, trajectory.q_knots
    k = int(np.argmin(np.abs(times - t)))
    if not 0 < k < times.shape[0] - 1:
        return trajectory
    qd = trajectory.qd(float(times[k]))
    _, _, J = kin.chain.kinematics(q_knots[k])
    error = np.concatenate([np.zeros(3), np.asarray(v_WP_W, dtype=float) - J[3:] @ qd])
    JJt = J @ J.T + _VELOCITY_DAMPING ** 2 * np.eye(6)
    qd_k = qd + J.T @ np.linalg.solve(JJt, error)
    spline = joint_spline(times, q_knots, trajectory.qd(float(times[0])),
                          trajectory.qd(float(times[-1])), through=(k, qd_k))
    return JointTrajectory(times, q_knots, spline, trajectory.full_solves)
