"""Damped-least-squares refinement of the paddle pose (`ArmKinematics.refine_dls`), compiled.

The task is the blade centre (3 rows, m) and the face normal (3 rows, the rotation error scaled
by a length, m), the rotation rows projected onto the plane normal to the current normal (the
roll about it stays free); a null-space motion (posture pull, joint-limit push) is added. The
whole loop runs in one numba kernel on the arm's compiled chain (`pingpong.robot._chain`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._chain import chain_kinematics

__all__ = ["dls_loop"]


@numba.njit(cache=True, nogil=True)
def _task_matrix(J: np.ndarray, n_now: np.ndarray, rotation_length: float) -> np.ndarray:
    """The task Jacobian (6, 7): projected, scaled rotation rows over the translation rows."""
    n = J.shape[1]
    A = np.empty((6, n))
    for c in range(n):
        d = n_now[0] * J[0, c] + n_now[1] * J[1, c] + n_now[2] * J[2, c]
        for r in range(3):
            A[r, c] = rotation_length * (J[r, c] - n_now[r] * d)
            A[3 + r, c] = J[3 + r, c]
    return A


@numba.njit(cache=True, nogil=True)
def _step(A: np.ndarray, e: np.ndarray, null: np.ndarray, damping: float, free: np.ndarray
          ) -> np.ndarray:
    """One damped-least-squares joint step with only the ``free`` (1) joints moving."""
    Af = A * free
    M = Af @ Af.T + damping * np.eye(6)
    pinv = Af.T @ np.linalg.inv(M)
    return (pinv @ e + (np.eye(A.shape[1]) - pinv @ Af) @ (null * free)) * free


@numba.njit(cache=True, nogil=True)
def _clamped_step(A: np.ndarray, e: np.ndarray, null: np.ndarray, damping: float,
                  q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """`_step` with every joint at a limit that the step pushes beyond held there.

    Such a joint's column is removed and the step solved again, until no held joint is left
    (at most seven times).
    """
    free = np.ones(A.shape[1])
    dq = _step(A, e, null, damping, free)
    for _ in range(A.shape[1]):
        held = False
        for j in range(A.shape[1]):
            if free[j] > 0.0 and ((q[j] <= lower[j] and dq[j] < 0.0)
                                  or (q[j] >= upper[j] and dq[j] > 0.0)):
                free[j] = 0.0
                held = True
        if not held:
            break
        dq = _step(A, e, null, damping, free)
    return dq


@numba.njit(cache=True, nogil=True)
def _loop(chain: tuple, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray, sign: float,
          stop: tuple, target: np.ndarray, limits: tuple, gains: tuple, n_iter: int,
          clamp: bool) -> tuple[np.ndarray, bool, np.ndarray, float]:
    """The iterations of `dls_loop` (its arguments, grouped)."""
    R0, p0, axes, link_R, link_p = chain
    lower, upper, limit_zone = limits
    limit_gain, posture_gain, rotation_length, damping = gains
    lo_zone, hi_zone = lower + limit_zone, upper - limit_zone
    ones = np.ones(q.shape[0])
    e = np.empty(6)
    e_p = np.full(3, np.inf)
    angle = np.inf
    for _ in range(n_iter):
        R, p, J = chain_kinematics(R0, p0, axes, link_R, link_p, q)
        n_now = sign * R[:, 2]
        e_p = p_WP - p
        axis = np.array([n_now[1] * n_W[2] - n_now[2] * n_W[1],
                         n_now[2] * n_W[0] - n_now[0] * n_W[2],
                         n_now[0] * n_W[1] - n_now[1] * n_W[0]])
        sin_a = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
        angle = math.atan2(sin_a, n_now[0] * n_W[0] + n_now[1] * n_W[1] + n_now[2] * n_W[2])
        if np.max(np.abs(e_p)) <= stop[0] and angle <= stop[1]:
            return q, True, e_p, angle
        if sin_a > 1e-12:
            e[:3] = rotation_length * axis * (angle / sin_a)
        else:
            e[:3] = 0.0
        e[3:] = e_p
        null = posture_gain * (target - q)
        if limit_gain > 0.0:
            null = null + limit_gain * (np.maximum(lo_zone - q, 0.0)
                                        - np.maximum(q - hi_zone, 0.0))
        A = _task_matrix(J, n_now, rotation_length)
        step = (_clamped_step(A, e, null, damping, q, lower, upper) if clamp
                else _step(A, e, null, damping, ones))
        q = np.minimum(np.maximum(q + step, lower), upper)
    return q, False, e_p, angle


def dls_loop(chain: tuple[np.ndarray, ...], q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray,
             sign: float, stop: tuple[float, float], target: np.ndarray,
             limits: tuple[np.ndarray, np.ndarray, float],
             gains: tuple[float, float, float, float], n_iter: int, clamp: bool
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
        clamp: Hold the joints at a limit that a step pushes beyond it.

    Returns:
        (q (7,) [rad], whether ``stop`` was met, the last position error (3,) [m] and normal
        angle [rad]).

    """
    def f64(a: np.ndarray) -> np.ndarray:
        return np.array(a, dtype=float, order="C")

    q, done, e_p, angle = _loop(
        chain, f64(q), f64(p_WP), f64(n_W), float(sign), (float(stop[0]), float(stop[1])),
        f64(target), (f64(limits[0]), f64(limits[1]), float(limits[2])),
        tuple(float(g) for g in gains), int(n_iter), bool(clamp))
    return q, bool(done), e_p, float(angle)
