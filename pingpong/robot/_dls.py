"""Damped-least-squares steps of the paddle refinement (`ArmKinematics.refine_dls`).

The task is the blade centre (3 rows, m) and the face normal (3 rows, the rotation error scaled
by a length, m), the rotation rows projected onto the plane normal to the current normal (the
roll about it stays free); a null-space motion (posture pull, joint-limit push) is added.
"""

from __future__ import annotations

import numpy as np

__all__ = ["clamped_dls_step", "dls_step"]

_EYE3, _EYE7 = np.eye(3), np.eye(7)


def _task_matrix(J: np.ndarray, n_now: np.ndarray, rotation_length: float) -> np.ndarray:
    """The task Jacobian (6, 7): projected, scaled rotation rows over the translation rows."""
    A = np.empty((6, 7))
    A[:3] = rotation_length * ((_EYE3 - np.outer(n_now, n_now)) @ J[:3])
    A[3:] = J[3:]
    return A


def dls_step(J: np.ndarray, n_now: np.ndarray, e: np.ndarray, null: np.ndarray,
             damping: np.ndarray, rotation_length: float) -> np.ndarray:
    """One damped-least-squares joint step.

    Args:
        J: Paddle Jacobian [w; v] in W, shape (6, 7).
        n_now: The face's current normal in W (unit), shape (3,).
        e: Task error [scaled rotation (3) m, position (3) m], shape (6,).
        null: Null-space joint motion, shape (7,) [rad].
        damping: lambda^2 times the identity, shape (6, 6).
        rotation_length: Length scaling the rotation rows [m].

    Returns:
        The joint step, shape (7,) [rad].
    """
    A = _task_matrix(J, n_now, rotation_length)
    A_pinv = A.T @ np.linalg.inv(A @ A.T + damping)
    return A_pinv @ e + (_EYE7 - A_pinv @ A) @ null


def clamped_dls_step(J: np.ndarray, n_now: np.ndarray, e: np.ndarray, null: np.ndarray,
                     damping: np.ndarray, rotation_length: float, q: np.ndarray,
                     lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """`dls_step` with every joint at a limit that the step pushes beyond held there.

    Such a joint's column is removed and the step solved again, until no held joint is left
    (at most seven times). Shapes as `dls_step`; q, lower and upper (7,) [rad].
    """
    A = _task_matrix(J, n_now, rotation_length)
    free = np.ones(7)
    for _ in range(7):
        A_free = A * free
        A_pinv = A_free.T @ np.linalg.inv(A_free @ A_free.T + damping)
        dq = (A_pinv @ e + (_EYE7 - A_pinv @ A_free) @ (null * free)) * free
        out = (free > 0.0) & (((q <= lower) & (dq < 0.0)) | ((q >= upper) & (dq > 0.0)))
        if not out.any():
            break
        free[out] = 0.0
    return dq
