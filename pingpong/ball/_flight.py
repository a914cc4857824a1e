"""Ball flight: drag, Magnus lift and the RK4 step (batched)."""

from __future__ import annotations

import math

import numpy as np

from ._table import BallParams


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of arrays of shape (N, 3) (faster than np.cross for small N)."""
    out = np.empty_like(b)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def flight_derivative(X: np.ndarray, params: BallParams) -> np.ndarray:
    """Time derivative of ball states in flight.

    Args:
        X: States, shape (N, 9).
        params: Coefficients.

    Returns:
        dX/dt, shape (N, 9): [v, g - k_d |v| v + k_m w x v, 0].

    """
    v = X[:, 3:6]
    speed = np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
    dX = np.zeros_like(X)
    dX[:, 0:3] = v
    dX[:, 3:6] = -params.k_drag * speed * v + params.k_magnus * cross_rows(X[:, 6:9], v)
    dX[:, 5] -= params.gravity
    return dX


def flight_jacobian(x: np.ndarray, params: BallParams) -> np.ndarray:
    """Jacobian of `flight_derivative` for one state.

    Args:
        x: State, shape (9,).
        params: Coefficients.

    Returns:
        d(dx/dt)/dx, shape (9, 9).

    """
    v = x[3:6]
    w = x[6:9]
    speed = max(float(np.linalg.norm(v)), 1e-9)
    A = np.zeros((9, 9))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 3:6] = -params.k_drag * (speed * np.eye(3) + np.outer(v, v) / speed) + (
        params.k_magnus * skew(w)
    )
    A[3:6, 6:9] = -params.k_magnus * skew(v)
    return A


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix [a]x of shape (3, 3) with [a]x b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _skew_batch(w: np.ndarray) -> np.ndarray:
    """Skew matrices of rows, shape (N, 3, 3), from vectors of shape (N, 3)."""
    K = np.zeros((w.shape[0], 3, 3))
    K[:, 0, 1] = -w[:, 2]
    K[:, 0, 2] = w[:, 1]
    K[:, 1, 0] = w[:, 2]
    K[:, 1, 2] = -w[:, 0]
    K[:, 2, 0] = -w[:, 1]
    K[:, 2, 1] = w[:, 0]
    return K


_ROWWISE_MAX = 8  # up to this many states, RK4 runs row by row on Python floats (faster)


def rk4_step(X: np.ndarray, h: float | np.ndarray, params: BallParams) -> np.ndarray:
    """One classical Runge-Kutta step of the flight dynamics.

    The spin is constant in flight, so only [p, v] are integrated (same result as RK4 on the
    full state, fewer operations). A few states are stepped row by row on Python floats, many
    as arrays; both evaluate the same expressions in the same order (the same bits on this
    numpy; tests/test_speed_paths.py compares them).

    Args:
        X: States, shape (N, 9).
        h: Step, s; a scalar or an array of shape (N, 1) (one step per row).
        params: Coefficients.

    Returns:
        States after the step, shape (N, 9).

    """
    if X.shape[0] > _ROWWISE_MAX:
        return _rk4_arrays(X, h, params)
    out = X.copy()
    steps = np.broadcast_to(np.asarray(h, dtype=float).reshape(-1), (X.shape[0],)).tolist()
    coefficients = (params.k_magnus, params.k_drag, params.gravity)
    for row, (x, step) in enumerate(zip(X.tolist(), steps, strict=True)):
        out[row, 0:6] = _rk4_row(x, step, coefficients)
    return out


def _rk4_row(x: list[float], h: float, coefficients: tuple[float, float, float]
             ) -> list[float]:
    """[p, v] (6 floats) after one RK4 step of h [s] from one state x (9 floats).

    ``coefficients`` are (k_magnus, k_drag, gravity).
    """
    px, py, pz, vx, vy, vz, wx, wy, wz = x
    k_magnus, kd, g = coefficients
    wx, wy, wz = k_magnus * wx, k_magnus * wy, k_magnus * wz

    def acc(ux: float, uy: float, uz: float) -> tuple[float, float, float]:
        # (x^2 + z^2) + y^2: the order in which einsum sums |v|^2 for the batched path, so
        # that both paths give the same bits.
        s = kd * math.sqrt((ux * ux + uz * uz) + uy * uy)
        return ((wy * uz - wz * uy) - s * ux, (wz * ux - wx * uz) - s * uy,
                ((wx * uy - wy * ux) - s * uz) - g)

    half = 0.5 * h
    a1 = acc(vx, vy, vz)
    v2 = (vx + half * a1[0], vy + half * a1[1], vz + half * a1[2])
    a2 = acc(*v2)
    v3 = (vx + half * a2[0], vy + half * a2[1], vz + half * a2[2])
    a3 = acc(*v3)
    v4 = (vx + h * a3[0], vy + h * a3[1], vz + h * a3[2])
    a4 = acc(*v4)
    sixth = h / 6.0
    p, v = (px, py, pz), (vx, vy, vz)
    return ([p[k] + sixth * (v[k] + 2.0 * (v2[k] + v3[k]) + v4[k]) for k in range(3)]
            + [v[k] + sixth * (a1[k] + 2.0 * (a2[k] + a3[k]) + a4[k]) for k in range(3)])


def _rk4_arrays(X: np.ndarray, h: float | np.ndarray, params: BallParams) -> np.ndarray:
    """`rk4_step` on arrays (many states)."""
    v1 = X[:, 3:6]
    K = _skew_batch(params.k_magnus * X[:, 6:9])
    kd = params.k_drag
    g = np.array([0.0, 0.0, -params.gravity])

    def acc(v: np.ndarray) -> np.ndarray:
        a = np.einsum("nij,nj->ni", K, v)
        a -= (kd * np.sqrt(np.einsum("ij,ij->i", v, v)))[:, None] * v
        a += g
        return a

    a1 = acc(v1)
    v2 = v1 + (0.5 * h) * a1
    a2 = acc(v2)
    v3 = v1 + (0.5 * h) * a2
    a3 = acc(v3)
    v4 = v1 + h * a3
    a4 = acc(v4)
    out = X.copy()
    out[:, 0:3] += (h / 6.0) * (v1 + 2.0 * (v2 + v3) + v4)
    out[:, 3:6] += (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
    return out

