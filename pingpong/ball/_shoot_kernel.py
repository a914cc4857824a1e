"""Compiled Newton shooting of a free flight to a landing point and a net height (numba).

`shoot_events_kernel` is the Newton branch of `pingpong.ball.shoot` with one residual built in:
the landing point's x and y on z = radius and the height where the flight crosses y = 0 (the
net plane), minus their aims, of the free flights of `pingpong.ball.fly_to_events` (no Newton
steps of the event location, `fly_events_kernel`). The whole loop (the four flights of the
iterate and its forward-difference perturbations, the retries on a non-finite residual, the
tolerance, the Jacobian, its 3x3 solve and the damping of the step) runs compiled, with the
expressions of `shoot` in its order, so it gives the same bits: numba's ``np.linalg.solve``
and ``np.dot`` call the LAPACK ``dgesv`` and BLAS ``ddot`` that numpy's ``solve`` and ``norm``
call (tests/test_shoot_kernel.py compares the two on many cases). The iterate is flown first:
where its residual is below the tolerance the loop ends, as `shoot`'s does whatever the
perturbations' residuals, and they are not flown (a converged shooting's last iteration costs
one flight, not four). Its signature is given, so it is compiled (or loaded from numba's
cache) when this module is imported.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._kernels import events_finish, events_rows, new_events

__all__ = ["CONVERGED", "NONFINITE_JACOBIAN", "NOT_CONVERGED", "NO_EVENT", "SINGULAR",
           "newton_step_kernel", "shoot_events_kernel"]

CONVERGED = 0  # the residual's norm fell below the tolerance
NOT_CONVERGED = 1  # max_iterations Newton steps did not reach the tolerance
NO_EVENT = 2  # a non-finite residual after the retries (a flight without its event)
SINGULAR = 3  # LAPACK found the Jacobian singular
NONFINITE_JACOBIAN = 4  # the Jacobian overflowed (numba's solve refuses what numpy's accepts)


@numba.njit(cache=True, nogil=True)
def _residuals(X0: np.ndarray, v: np.ndarray, h: float, aim: np.ndarray, step: float,
               n_steps: int, coefficients: tuple[float, float, float, float],
               r: np.ndarray, tolerance: float, norm_inf: bool, landing: np.ndarray) -> bool:
    """Residuals r (4, 3) of v (3,) [m/s] and of v + h e_k (k = 0, 1, 2); True if v converged.

    X0 (4, 9) holds the start point and spin of the flights (its velocities are overwritten);
    a row of r is (landing x - aim[0], landing y - aim[1], net height - aim[2]) [m], NaN where
    the flight misses the event. coefficients = (radius, k_magnus, k_drag, gravity). The
    iterate is flown first: where its residual is finite with a norm below ``tolerance``
    (True) only r[0] is set, with its flight's landing point and net height in ``landing``
    (4,), and the perturbations are not flown. (Alone, the iterate's flight
    is the batch's wherever its residual is finite: a flight is flown on past its landing only
    while it has not crossed the net.)
    """
    radius, k_magnus, kd, g = coefficients
    for row in range(4):
        for j in range(3):
            X0[row, 3 + j] = v[j] + h * (1.0 if row - 1 == j else 0.0)  # v + h eye(3)
    X = X0.copy()
    events = new_events(4)
    _, p_land, z_net, _ = events
    fly = (step, n_steps, radius, 0, (k_magnus, kd, g), events)
    events_rows(X, 0, 1, *fly)
    r0 = np.array([p_land[0, 0] - aim[0], p_land[0, 1] - aim[1], z_net[0] - aim[2]])
    if np.all(np.isfinite(r0)) and _norm(r0, norm_inf) < tolerance:
        r[0] = r0
        landing[0], landing[1], landing[2], landing[3] = (p_land[0, 0], p_land[0, 1],
                                                          p_land[0, 2], z_net[0])
        return True
    events_rows(X, 1, 4, *fly)
    events_finish(X, step, radius, 0, (k_magnus, kd, g), events)
    for row in range(4):
        r[row, 0] = p_land[row, 0] - aim[0]
        r[row, 1] = p_land[row, 1] - aim[1]
        r[row, 2] = z_net[row] - aim[2]
    return False


@numba.njit(cache=True, nogil=True)
def _norm(r0: np.ndarray, norm_inf: bool) -> float:
    """The residual's norm: the max norm, else the 2-norm (numpy's ``norm``, sqrt(r . r))."""
    return np.max(np.abs(r0)) if norm_inf else math.sqrt(np.dot(r0, r0))


@numba.njit("Tuple((int64, float64[::1]))(float64[:, ::1], float64, float64)", cache=True,
            nogil=True)
def newton_step_kernel(r: np.ndarray, h: float, max_step: float) -> tuple[int, np.ndarray]:
    """(status, dv): `shoot`'s Newton step (3,) [m/s] from the residuals r (4, 3).

    dv = -J^-1 r[0] with J[i, k] = (r[k + 1, i] - r[0, i]) / h (the forward differences of
    the perturbations by h [m/s]), shortened to max_step [m/s] if longer (its length as
    ``np.linalg.norm``'s, sqrt(dv . dv)). The status is CONVERGED (here: "solved"), SINGULAR
    or NONFINITE_JACOBIAN (dv zero then).
    """
    J = np.empty((3, 3))
    for i in range(3):
        for k in range(3):
            J[i, k] = (r[k + 1, i] - r[0, i]) / h
    if not np.all(np.isfinite(J)):
        return NONFINITE_JACOBIAN, np.zeros(3)
    try:
        dv = -np.linalg.solve(J, r[0].copy())
    except Exception:  # numba raises LinAlgError on a singular matrix
        return SINGULAR, np.zeros(3)
    length = math.sqrt(np.dot(dv, dv))
    if length > max_step:
        dv = dv * (max_step / length)
    return CONVERGED, dv


@numba.njit("Tuple((int64, float64[::1], float64[::1], int64, float64[::1]))(float64[::1], "
            "float64[::1], "
            "float64[::1], float64[::1], float64, int64, UniTuple(float64, 4), float64, int64, "
            "float64, boolean, int64, float64)", cache=True, nogil=True)
def shoot_events_kernel(p0: np.ndarray, w: np.ndarray, v_guess: np.ndarray, aim: np.ndarray,
                        step: float, n_steps: int,
                        coefficients: tuple[float, float, float, float], fd_step: float,
                        max_iterations: int, tolerance: float, norm_inf: bool, retries: int,
                        max_step: float) -> tuple[int, np.ndarray, np.ndarray, int, np.ndarray]:
    """`pingpong.ball.shoot`'s Newton on the landing and net-height residual (module docstring).

    Args:
        p0: Start of the flights, shape (3,) [m], W.
        w: Their spin, shape (3,) [rad/s].
        v_guess: First guess of the velocity, shape (3,) [m/s].
        aim: Landing x, y and net-crossing height aimed at, shape (3,) [m].
        step: RK4 step of the flights [s].
        n_steps: RK4 steps at most (the horizon).
        coefficients: (radius [m], k_magnus, k_drag, gravity [m/s^2]).
        fd_step: Forward-difference step of the Jacobian [m/s].
        max_iterations: Newton steps at most.
        tolerance: Convergence bound of the residual's norm [m].
        norm_inf: The norm is the max norm (else the 2-norm).
        retries: Halvings of the last step on a non-finite residual.
        max_step: Longest Newton step [m/s] (inf: full steps).

    Returns:
        (status, v (3,) [m/s], residual (3,) [m], residual evaluations, landing (4,)):
        `shoot`'s v, residual and iterations for CONVERGED and NOT_CONVERGED; for NO_EVENT
        and SINGULAR the v that `shoot` names in its error; NONFINITE_JACOBIAN: nothing usable
        (run `shoot`). ``landing`` is the landing point (3,) [m] and the net height [m] of v's
        own flight where it converged alone (`_residuals`), else NaN.

    """
    X0 = np.empty((4, 9))
    for row in range(4):
        for j in range(3):
            X0[row, j] = p0[j]
            X0[row, 6 + j] = w[j]
    h = fd_step
    v = v_guess.copy()
    dv = np.zeros(3)
    r = np.full((4, 3), np.nan)
    landing = np.full(4, np.nan)
    residual = (h, aim, step, n_steps, coefficients, r, tolerance, norm_inf, landing)
    for iteration in range(max_iterations):
        if _residuals(X0, v, *residual):
            return CONVERGED, v, r[0].copy(), iteration + 1, landing
        for _ in range(retries):
            if np.all(np.isfinite(r)):
                break
            dv = 0.5 * dv
            v = v + dv
            if _residuals(X0, v, *residual):
                return CONVERGED, v, r[0].copy(), iteration + 1, landing
        if not np.all(np.isfinite(r)):
            return NO_EVENT, v, r[0].copy(), iteration + 1, landing
        r0 = r[0].copy()
        if _norm(r0, norm_inf) < tolerance:  # (the batch's r[0]: _residuals checked the iterate's)
            return CONVERGED, v, r0, iteration + 1, landing
        status, dv = newton_step_kernel(r, h, max_step)
        if status != CONVERGED:
            return status, v, r0, iteration + 1, landing
        v = v + dv
    return NOT_CONVERGED, v, r[0].copy(), max_iterations, landing
