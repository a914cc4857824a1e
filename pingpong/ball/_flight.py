"""Ball flight: the RK4 step (batched), on the compiled kernels."""

from __future__ import annotations

import numpy as np

from ._kernels import rk4_kernel
from ._table import BallParams, flight_tuple


def skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix [a]x of shape (3, 3) with [a]x b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rk4_step(X: np.ndarray, h: float | np.ndarray, params: BallParams) -> np.ndarray:
    """One classical Runge-Kutta step of the flight dynamics (a compiled kernel).

    The flight model of `pingpong.ball._kernels.derivative` (drag, lift C_L(S), spin decay).

    Args:
        X: States, shape (N, 9).
        h: Step, s; a scalar or an array of shape (N, 1) (one step per row).
        params: Coefficients.

    Returns:
        States after the step, shape (N, 9).

    """
    X = np.ascontiguousarray(X, dtype=float)
    flight = flight_tuple(params)
    if isinstance(h, np.ndarray) and h.size != 1:
        if h.size != X.shape[0]:
            raise ValueError(f"rk4_step: h has {h.size} steps for {X.shape[0]} states")
        return rk4_kernel(X, np.ascontiguousarray(h, dtype=float).reshape(-1), flight)
    step = h.item() if isinstance(h, np.ndarray) else float(h)
    return rk4_kernel(X, np.full(X.shape[0], step), flight)
