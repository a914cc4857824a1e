"""Ball flight: drag, Magnus lift and the RK4 step (batched)."""

from __future__ import annotations

import numpy as np

from ._kernels import jacobian_kernel, rk4_kernel, rk4_rows_kernel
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
    x = np.array(x, dtype=float)  # (a contiguous, writable copy for the kernel)
    v = x[3:6]
    speed = max(float(np.linalg.norm(v)), 1e-9)
    return jacobian_kernel(v, x[6:9], speed, float(params.k_drag), float(params.k_magnus))


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix [a]x of shape (3, 3) with [a]x b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rk4_step(X: np.ndarray, h: float | np.ndarray, params: BallParams) -> np.ndarray:
    """One classical Runge-Kutta step of the flight dynamics (a compiled kernel).

    The spin is constant in flight, so only [p, v] are integrated (same result as RK4 on the
    full state, fewer operations).

    Args:
        X: States, shape (N, 9).
        h: Step, s; a scalar or an array of shape (N, 1) (one step per row).
        params: Coefficients.

    Returns:
        States after the step, shape (N, 9).

    """
    X = np.ascontiguousarray(X, dtype=float)
    coefficients = (params.k_magnus, params.k_drag, params.gravity)
    if isinstance(h, np.ndarray):
        if h.size == 1:
            return rk4_kernel(X, h.item(), *coefficients)
        if h.size != X.shape[0]:
            raise ValueError(f"rk4_step: h has {h.size} steps for {X.shape[0]} states")
        return rk4_rows_kernel(X, np.ascontiguousarray(h, dtype=float).reshape(-1),
                               *coefficients)
    return rk4_kernel(X, float(h), *coefficients)
