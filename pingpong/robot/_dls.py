"""Damped-least-squares refinement of the paddle pose (`ArmKinematics.refine_dls`), compiled.

The task is the blade centre (3 rows, m) and the face normal (3 rows, the rotation error scaled
by a length, m), the rotation rows projected onto the plane normal to the current normal (the
roll about it stays free); a null-space motion (posture pull, joint-limit push) is added. The
whole loop runs in one numba kernel on the arm's compiled chain (`pingpong.robot._chain`);
`knots_kernel` runs it knot after knot along a swing (the guesses from the knots before, the
clearance bound of `pingpong.robot._clearance` on each), until a knot needs Python: its
refinement failed, or only Drake's distance query can tell whether it is clear.

Why compiled (``python tests/benchmarks/bench_kernels.py --count 3``): one iteration costs
12.5 us here, against 151 us for Drake's paddle pose and Jacobian alone from Python (the
plant's ``CalcRelativeTransform`` and ``CalcJacobianSpatialVelocity``); a rally ball refines
about 600 knots, so the kernel saves at least 83 ms of a ball's 0.38 s of CPU time, and a
plan's 12-27 knots at least 1.7-3.8 ms, about the whole 2 ms plan-latency budget.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

from ._chain import chain_kinematics
from ._clearance import CLEAR_SLACK, clearance_bound

__all__ = ["dls_loop", "knots_kernel"]


@inner("float64[::1](float64[:, ::1], float64[::1], float64[::1], float64)")
def _dls_solve(A: np.ndarray, e: np.ndarray, z: np.ndarray, damping: float) -> np.ndarray:
    """A^T M^-1 (e - A z) + z for A (m, n), M = A A^T + damping I (m, m), in plain loops.

    M is symmetric positive definite (damping > 0: the options refuse 0), so its Cholesky
    factor solves it; written out, without a BLAS or LAPACK call (whose overhead was most of a
    step's cost). The row count is read from A (6 here), not written as a constant: the
    compiler unrolls loops of a constant count, which made this function, and each caller
    that includes it, several times larger and slower to compile.
    """
    m, n = A.shape
    r = np.empty(m)
    for i in range(m):
        v = e[i]
        for c in range(n):
            v -= A[i, c] * z[c]
        r[i] = v
    L = np.zeros((m, m))  # M = L L^T, lower
    for i in range(m):
        for j in range(i + 1):
            v = damping if i == j else 0.0
            for c in range(n):
                v += A[i, c] * A[j, c]
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = math.sqrt(v) if i == j else v / L[j, j]
    for i in range(m):  # L y = r, then L^T x = y, in place
        v = r[i]
        for k in range(i):
            v -= L[i, k] * r[k]
        r[i] = v / L[i, i]
    for i in range(m - 1, -1, -1):
        v = r[i]
        for k in range(i + 1, m):
            v -= L[k, i] * r[k]
        r[i] = v / L[i, i]
    out = np.empty(n)
    for c in range(n):
        v = z[c]
        for i in range(m):
            v += A[i, c] * r[i]
        out[c] = v
    return out


@inner("float64[::1](float64[:, ::1], float64[::1], float64, float64[::1], float64[::1], float64, "
       "UniTuple(float64[::1], 3), boolean)")
def _joint_step(J: np.ndarray, n_now: np.ndarray, rotation_length: float, e: np.ndarray,
                null: np.ndarray, damping: float, bounds: tuple, clamp: bool) -> np.ndarray:
    """One damped-least-squares joint step (n,) [rad]; with ``clamp``, joints at a limit held.

    The task matrix A (6, n) is J's rotation rows projected onto the plane normal to n_now and
    scaled by rotation_length, over its translation rows. With A_f the free joints' columns and
    M = A_f A_f^T + damping I, the step is A_f^+ e + (I - A_f^+ A_f) z for z the free joints'
    null motion and A_f^+ = A_f^T M^-1, computed as A_f^T M^-1 (e - A_f z) + z (one solve; the
    same step). All joints start free; with ``clamp``, each joint at a limit (``bounds``: q,
    lower, upper (n,) [rad]) that the step pushes beyond is held (its column removed) and the
    step solved again, until no held joint is left (at most n + 1 solves).
    """
    q, lower, upper = bounds
    n = J.shape[1]
    A, A_f, z, free = np.empty((6, n)), np.empty((6, n)), np.empty(n), np.ones(n)
    for c in range(n):
        d = n_now[0] * J[0, c] + n_now[1] * J[1, c] + n_now[2] * J[2, c]
        for r in range(3):
            A[r, c] = rotation_length * (J[r, c] - n_now[r] * d)
            A[3 + r, c] = J[3 + r, c]
    for solve in range(n + 1):
        for c in range(n):
            z[c] = null[c] * free[c]
            for r in range(6):
                A_f[r, c] = A[r, c] * free[c]
        dq = _dls_solve(A_f, e, z, damping)
        held = False
        for j in range(n):
            dq[j] = dq[j] * free[j]
            if clamp and solve < n and free[j] > 0.0 and (
                    (q[j] <= lower[j] and dq[j] < 0.0) or (q[j] >= upper[j] and dq[j] > 0.0)):
                free[j] = 0.0
                held = True
        if not held:
            return dq
    return dq


@inner("float64(float64, float64)")
def _np_max(a: float, b: float) -> float:
    """``np.maximum`` of two floats (a NaN wins, the first one first)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@inner("float64(float64, float64, float64)")
def _np_clip(x: float, lo: float, hi: float) -> float:
    """``np.minimum(np.maximum(x, lo), hi)`` of floats (a NaN wins: x's, then lo's, then hi's).

    The minimum is taken as ``-_np_max(-a, -b)``: to the bit ``a if a <= b else b`` with the
    NaN rule, signed zeros included.
    """
    return -_np_max(-_np_max(x, lo), -hi)


@inner("void(float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], float64, "
       "float64)")
def _null_motion(null: np.ndarray, q: np.ndarray, target: np.ndarray, lo_zone: np.ndarray,
                 hi_zone: np.ndarray, posture_gain: float, limit_gain: float) -> None:
    """Fill null (n,) with the posture pull plus (limit_gain > 0) the limit push [rad]."""
    for i in range(q.shape[0]):
        v = posture_gain * (target[i] - q[i])
        if limit_gain > 0.0:
            v = v + limit_gain * (_np_max(lo_zone[i] - q[i], 0.0)
                                  - _np_max(q[i] - hi_zone[i], 0.0))
        null[i] = v


@numba.njit(cache=True, nogil=True)
def _refine(chain: tuple, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray, sign: float,
            stop: tuple, target: np.ndarray, limits: tuple, gains: tuple, iterations: tuple
            ) -> tuple[np.ndarray, bool, np.ndarray, float]:
    """The iterations of `dls_loop` (its arguments, grouped).

    iterations[0] plain ones, then, short of ``stop``, iterations[1] with the joints at a limit
    held (`_joint_step`): one loop, so that this kernel compiles once (a constant True or
    False argument would compile a copy for each).
    """
    R0, p0, axes, link_R, link_p = chain
    lower, upper, limit_zone = limits
    limit_gain, posture_gain, rotation_length, damping = gains
    n = q.shape[0]
    lo_zone, hi_zone = np.empty(n), np.empty(n)
    for i in range(n):
        lo_zone[i], hi_zone[i] = lower[i] + limit_zone, upper[i] - limit_zone
    q = q.copy()
    e, n_now, null = np.empty(6), np.empty(3), np.empty(n)
    e_p = np.full(3, np.inf)
    angle = np.inf
    for it in range(iterations[0] + max(iterations[1], 0)):
        R, p, J = chain_kinematics(R0, p0, axes, link_R, link_p, q)
        for r in range(3):
            n_now[r] = sign * R[r, 2]
            e_p[r] = p_WP[r] - p[r]
        a0 = n_now[1] * n_W[2] - n_now[2] * n_W[1]
        a1 = n_now[2] * n_W[0] - n_now[0] * n_W[2]
        a2 = n_now[0] * n_W[1] - n_now[1] * n_W[0]
        sin_a = math.sqrt(a0 ** 2 + a1 ** 2 + a2 ** 2)
        angle = math.atan2(sin_a, n_now[0] * n_W[0] + n_now[1] * n_W[1] + n_now[2] * n_W[2])
        # (max |e_p| <= stop, NaN failing, as np.max(np.abs(e_p)) has it)
        if (abs(e_p[0]) <= stop[0] and abs(e_p[1]) <= stop[0] and abs(e_p[2]) <= stop[0]
                and angle <= stop[1]):
            return q, True, e_p, angle
        if sin_a > 1e-12:
            ratio = angle / sin_a
            e[0], e[1], e[2] = (rotation_length * a0 * ratio, rotation_length * a1 * ratio,
                                rotation_length * a2 * ratio)
        else:
            e[0], e[1], e[2] = 0.0, 0.0, 0.0
        e[3], e[4], e[5] = e_p[0], e_p[1], e_p[2]
        _null_motion(null, q, target, lo_zone, hi_zone, posture_gain, limit_gain)
        step = _joint_step(J, n_now, rotation_length, e, null, damping, (q, lower, upper),
                           it >= iterations[0])
        for i in range(n):
            q[i] = _np_clip(q[i] + step[i], lower[i], upper[i])
    return q, False, e_p, angle


def dls_loop(chain: tuple[np.ndarray, ...], q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray,
             sign: float, stop: tuple[float, float], target: np.ndarray,
             limits: tuple[np.ndarray, np.ndarray, float],
             gains: tuple[float, float, float, float], n_iter: int, n_clamp: int
             ) -> tuple[np.ndarray, bool, np.ndarray, float]:
    """Damped least squares from q toward the paddle target, on the compiled chain.

    Args:
        chain: `pingpong.robot._chain.ArmChain.arrays`.
        q: Initial joint angles within the limits, shape (7,) [rad].
        p_WP: Target blade centre, shape (3,) [m].
        n_W: Target normal (unit), shape (3,).
        sign: The face's sign of the paddle's z axis (+1 forehand, -1 backhand).
        stop: (position [m], angle [rad]) at which to stop.
        target: Null-space posture target, shape (7,) [rad].
        limits: (lower (7,), upper (7,) [rad], width of the band inside them pushed out of
            [rad]).
        gains: (limit push per iteration [-], posture pull per iteration [-], length scaling
            the rotation rows [m], damping lambda^2 [-]).
        n_iter: Iteration cap.
        n_clamp: Iterations more if those fall short of ``stop``, holding the joints at a limit
            that a step pushes beyond it (0: none).

    Returns:
        (q (7,) [rad], whether ``stop`` was met, the last position error (3,) [m] and normal
        angle [rad]).

    """
    def f64(a: np.ndarray) -> np.ndarray:
        return np.array(a, dtype=float, order="C")

    q, done, e_p, angle = _refine(
        chain, f64(q), f64(p_WP), f64(n_W), float(sign), (float(stop[0]), float(stop[1])),
        f64(target), (f64(limits[0]), f64(limits[1]), float(limits[2])),
        tuple(float(g) for g in gains), (int(n_iter), int(n_clamp)))
    return q, bool(done), e_p, float(angle)


_CHAIN = ("Tuple((float64[:, ::1], float64[::1], float64[:, ::1], float64[:, :, ::1], "
          "float64[:, ::1]))")
_CLEARANCE = ("Tuple((boolean, float64[:, :, ::1], float64[:, ::1], int64[::1], int64[::1], "
              "float64[:, :, ::1], float64[:, ::1], float64[:, ::1], int64[:, ::1]))")
_KNOTS_SIGNATURE = (
    f"Tuple((int64, int64, float64[::1]))({_CHAIN}, {_CLEARANCE}, float64[:, ::1], int64, "
    "Tuple((float64[:, ::1], float64[:, ::1], float64)), "
    "Tuple((int64[::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])), "
    "Tuple((float64[::1], float64[::1], float64)), UniTuple(float64, 4), UniTuple(int64, 2), "
    "Tuple((boolean, float64, float64)))")


@numba.njit(_KNOTS_SIGNATURE, cache=True, nogil=True)
def knots_kernel(chain: tuple, clearance: tuple, q_knots: np.ndarray, k_from: int,
                 targets: tuple, guide: tuple, limits: tuple, gains: tuple,
                 iterations: tuple, checks: tuple) -> tuple[int, int, np.ndarray]:
    """Refine knots k_from, k_from + 1, ... in place until one needs Python.

    Knot k starts from ``bases[k] + (q[k-1] - bases[k-1])`` (mode 0) or ``2 q[k-1] - q[k-2]``
    (mode 1; q[0] for k = 1), clipped to the limits, and is refined (`dls_loop`, then
    ``iterations[1]`` clamped iterations if that falls short) to its stop tolerances, pulled
    toward its pull; short of them, its accepted tolerances accept it.

    Args:
        chain: `pingpong.robot._chain.ArmChain.arrays`.
        clearance: (has a bound, `ArmKinematics.placements`' two arrays, then
            `ClearanceBound`'s six arrays).
        q_knots: The knots, shape (K, 7) [rad]; those before k_from are given.
        k_from: The first knot to refine (>= 1).
        targets: (blade centres (K, 3) [m], unit normals (K, 3), the face's sign).
        guide: (modes (K,), bases (K, 7) [rad], pulls (K, 7) [rad], stop tolerances (K, 2)
            [m, rad], accepted tolerances (K, 2) [m, rad]: `GuideArrays`).
        limits: `dls_loop`'s limits.
        gains: `dls_loop`'s gains.
        iterations: (iteration cap, clamped iterations after it).
        checks: (check the limit margin, the margin [rad], the clearance threshold [m]).

    Returns:
        (the knot that needs Python, or K; why: 1 its refinement failed or left the margin,
        2 the bound does not show it clear; its refined q (7,) [rad]).

    """
    has_bound, place_R, place_p, kinds, carriers, R_CG, p_CG, dims, pairs = clearance
    check_margin, margin, threshold = checks
    p_WP, n_W, sign = targets
    modes, bases, pulls, tols, accepts = guide
    lower, upper = limits[0], limits[1]
    for k in range(k_from, q_knots.shape[0]):
        q_prev, q_prev2 = q_knots[k - 1], q_knots[max(k - 2, 0)]
        q = np.empty(q_prev.shape[0])
        for i in range(q.shape[0]):
            guess = (bases[k, i] + (q_prev[i] - bases[k - 1, i]) if modes[k] == 0
                     else 2.0 * q_prev[i] - q_prev2[i])
            q[i] = _np_clip(guess, lower[i], upper[i])
        q, done, e_p, angle = _refine(chain, q, p_WP[k], n_W[k], sign,
                                      (tols[k, 0], tols[k, 1]), pulls[k], limits, gains,
                                      iterations)
        if not done:  # (max |e_p| <= accepted, NaN failing, as np.max(np.abs(e_p)) has it)
            done = (abs(e_p[0]) <= accepts[k, 0] and abs(e_p[1]) <= accepts[k, 0]
                    and abs(e_p[2]) <= accepts[k, 0] and angle <= accepts[k, 1])
        if done and check_margin:
            for i in range(q.shape[0]):
                done = done and q[i] >= lower[i] + margin and q[i] <= upper[i] - margin
        if not done:
            return k, 1, q
        if not (has_bound and clearance_bound(chain[0], chain[1], chain[2], chain[3], chain[4],
                                              q, place_R, place_p, kinds, carriers, R_CG,
                                              p_CG, dims, pairs) >= threshold + CLEAR_SLACK):
            return k, 2, q
        for i in range(q.shape[0]):
            q_knots[k, i] = q[i]
    return q_knots.shape[0], 0, np.zeros(q_knots.shape[1])
