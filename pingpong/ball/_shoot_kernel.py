"""The project's Newton shooting, compiled (numba): one loop, two residuals.

`shoot_events_kernel` shoots a free flight to a landing point and a net height: the residual
is the landing point's x and y on z = radius and the height where the flight crosses y = 0
(the net plane), minus their aims, of the free flights of `pingpong.ball.fly_to_events` (no
Newton steps of the event location, `fly_events_kernel`). `shoot_position_kernel` shoots a
flight of a fixed duration (with or without the table, net and floor: `step_row`) to a
position. Both run `shoot_kernel`: the flights of the iterate and its three forward-difference
perturbations, the retries on a non-finite residual (the last step halved), the tolerance,
the Jacobian, its 3x3 solve and the damping of the step. The iterate is flown first: where
its residual is below the tolerance the loop ends and the perturbations are not flown. Every
kernel's signature is given, so each is compiled once, with the residuals of both (or loaded
from numba's cache), at import.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

from ._kernels import (
    FLIGHT,
    ROW,
    events_finish,
    events_rows,
    new_events,
    rk4_row,
    solve_kernel,
)
from ._step_kernel import step_row

__all__ = ["CONVERGED", "NONFINITE_JACOBIAN", "NOT_CONVERGED", "NO_EVENT", "SINGULAR",
           "newton_step_kernel", "shoot_events_kernel", "shoot_kernel", "shoot_position_kernel"]

CONVERGED = 0  # the residual's norm fell below the tolerance
NOT_CONVERGED = 1  # max_iterations Newton steps did not reach the tolerance
NO_EVENT = 2  # a non-finite residual after the retries (a flight without its event)
SINGULAR = 3  # the Jacobian is singular (a zero pivot of its elimination)
NONFINITE_JACOBIAN = 4  # the Jacobian overflowed (inf or NaN)

_PHYS = "UniTuple(float64, 16)"  # `pingpong.ball.ball_phys`
_MODE = f"Tuple((int64, {_PHYS}, boolean))"  # `_residuals`' flight: (mode, phys, with_table)
_RESULT = "Tuple((int64, float64[::1], float64[::1], int64, float64[::1]))"


@inner("boolean(float64[:, ::1], int64, boolean, float64)")
def _converged(r: np.ndarray, row: int, norm_inf: bool, tolerance: float) -> bool:
    """Whether r[row] (3,) is finite with a norm below ``tolerance``.

    The max norm, else the 2-norm (sqrt(r . r), summed in order).
    """
    a, b, c = r[row, 0], r[row, 1], r[row, 2]
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return False
    if norm_inf:
        return max(abs(a), abs(b), abs(c)) < tolerance
    return math.sqrt(a * a + b * b + c * c) < tolerance


@inner("boolean(float64[:, ::1])")
def _finite(r: np.ndarray) -> bool:
    """Whether every element of r (4, 3) is finite."""
    for i in range(r.shape[0]):
        for j in range(r.shape[1]):
            if not math.isfinite(r[i, j]):
                return False
    return True


@inner(f"boolean({ROW}, float64[::1], float64, float64[::1], float64, int64, {FLIGHT}, {ROW}, "
       "float64, boolean, float64[::1])")
def _event_residuals(X0: np.ndarray, v: np.ndarray, h: float, aim: np.ndarray, step: float,
               n_steps: int, coefficients: tuple,
               r: np.ndarray, tolerance: float, norm_inf: bool, landing: np.ndarray) -> bool:
    """Residuals r (4, 3) of v (3,) [m/s] and of v + h e_k (k = 0, 1, 2); True if v converged.

    X0 (4, 9) holds the start point and spin of the flights (its velocities are overwritten);
    a row of r is (landing x - aim[0], landing y - aim[1], net height - aim[2]) [m], NaN where
    the flight misses the event. coefficients: `pingpong.ball.flight_tuple`. The
    iterate is flown first: where its residual is finite with a norm below ``tolerance``
    (True) only r[0] is set, with its flight's landing point and net height in ``landing``
    (4,), and the perturbations are not flown. (Alone, the iterate's flight
    is the batch's wherever its residual is finite: a flight is flown on past its landing only
    while it has not crossed the net.)
    """
    radius = coefficients[5]
    for row in range(4):
        for j in range(3):
            X0[row, 3 + j] = v[j] + h * (1.0 if row - 1 == j else 0.0)  # v + h eye(3)
    X = X0.copy()
    events = new_events(4)
    _, p_land, z_net, _ = events
    fly = (step, n_steps, radius, 0, coefficients, events)
    events_rows(X, 0, 1, *fly)
    r[0, 0], r[0, 1], r[0, 2] = p_land[0, 0] - aim[0], p_land[0, 1] - aim[1], z_net[0] - aim[2]
    if _converged(r, 0, norm_inf, tolerance):
        landing[0], landing[1], landing[2], landing[3] = (p_land[0, 0], p_land[0, 1],
                                                          p_land[0, 2], z_net[0])
        return True
    events_rows(X, 1, 4, *fly)
    events_finish(X, step, radius, 0, coefficients, events)
    for row in range(4):
        r[row, 0] = p_land[row, 0] - aim[0]
        r[row, 1] = p_land[row, 1] - aim[1]
        r[row, 2] = z_net[row] - aim[2]
    return False


@inner(f"boolean({ROW}, float64[::1], float64, float64[::1], float64, int64, {_PHYS}, boolean, "
       f"{ROW}, float64, boolean)")
def _position_residuals(X0: np.ndarray, v: np.ndarray, h: float, goal: np.ndarray,
                        step: float, n_steps: int, phys: tuple, with_table: bool,
                        r: np.ndarray, tolerance: float, norm_inf: bool) -> bool:
    """Residuals r (4, 3) [m] of v (3,) and v + h e_k: position after n_steps steps - goal.

    X0 (4, 9) as `_event_residuals`'; each flight is n_steps RK4 steps of ``step`` [s] (with
    ``with_table``, steps of `step_row`: a ball stopped by the net or floor stays there).
    True if v's own residual converged (then only r[0] is set).
    """
    flight = phys[0:7]
    x, xn, work, ev = np.empty((1, 9)), np.empty((1, 9)), np.empty((1, 9)), np.empty(6)
    for row in range(4):
        for j in range(9):
            x[0, j] = X0[row, j]
        for j in range(3):
            x[0, 3 + j] = v[j] + h * (1.0 if row - 1 == j else 0.0)  # v + h eye(3)
        alive = True
        for _ in range(n_steps):
            if with_table:
                alive = step_row(x, step, phys, xn, work, ev)
            else:
                rk4_row(x, 0, step, flight, xn)
            for j in range(9):
                x[0, j] = xn[0, j]
            if not alive:
                break
        for j in range(3):
            r[row, j] = x[0, j] - goal[j]
        if row == 0 and _converged(r, 0, norm_inf, tolerance):
            return True
    return False


@inner(f"boolean({ROW}, float64[::1], float64, float64[::1], float64, int64, {_MODE}, {ROW}, "
       "float64, boolean, float64[::1])")
def _residuals(X0: np.ndarray, v: np.ndarray, h: float, aim: np.ndarray, step: float,
               n_steps: int, flight: tuple, r: np.ndarray, tolerance: float, norm_inf: bool,
               landing: np.ndarray) -> bool:
    """The residuals of `shoot_kernel`: ``flight`` is (mode, phys, with_table).

    Mode 0: `_event_residuals` (phys[0:7]: `pingpong.ball.flight_tuple`); mode 1:
    `_position_residuals` (phys: `pingpong.ball.ball_phys`).
    """
    mode, phys, with_table = flight
    if mode == 0:
        return _event_residuals(X0, v, h, aim, step, n_steps,
                                phys[0:7], r, tolerance, norm_inf,
                                landing)
    return _position_residuals(X0, v, h, aim, step, n_steps, phys, with_table, r, tolerance,
                               norm_inf)


@inner("Tuple((int64, float64[::1]))(float64[:, ::1], float64, float64)")
def newton_step_kernel(r: np.ndarray, h: float, max_step: float) -> tuple[int, np.ndarray]:
    """(status, dv): `shoot`'s Newton step (3,) [m/s] from the residuals r (4, 3).

    dv = -J^-1 r[0] with J[i, k] = (r[k + 1, i] - r[0, i]) / h (the forward differences of
    the perturbations by h [m/s]), shortened to max_step [m/s] if longer (its length
    sqrt(dv . dv)); J solved by `pingpong.ball._kernels.solve_kernel`. The status is
    CONVERGED (here: "solved"), SINGULAR (a zero pivot, or a solution beyond the floats) or
    NONFINITE_JACOBIAN (dv zero then).
    """
    J, r0 = np.empty((3, 3)), np.empty(3)
    for i in range(3):
        for k in range(3):
            J[i, k] = (r[k + 1, i] - r[0, i]) / h
            if not math.isfinite(J[i, k]):
                return NONFINITE_JACOBIAN, np.zeros(3)
        r0[i] = -r[0, i]
    dv = solve_kernel(J, r0)
    if not (math.isfinite(dv[0]) and math.isfinite(dv[1]) and math.isfinite(dv[2])):
        return SINGULAR, np.zeros(3)
    length = math.sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2])
    if length > max_step:
        for i in range(3):
            dv[i] = dv[i] * (max_step / length)
    return CONVERGED, dv


@numba.njit(f"{_RESULT}(float64[::1], float64[::1], float64[::1], float64[::1], float64, int64, "
            f"{_MODE}, float64, int64, float64, boolean, int64, float64)", cache=True, nogil=True)
def shoot_kernel(p0: np.ndarray, w: np.ndarray, v_guess: np.ndarray, aim: np.ndarray,
                 step: float, n_steps: int, flight: tuple, fd_step: float, max_iterations: int,
                 tolerance: float, norm_inf: bool, retries: int, max_step: float
                 ) -> tuple[int, np.ndarray, np.ndarray, int, np.ndarray]:
    """The Newton loop on `_residuals` (``flight``) from v_guess (3,) [m/s] (module docstring).

    The flights start at p0 (3,) [m] with the spin w (3,) [rad/s]; the arguments and the
    result are `shoot_events_kernel`'s, ``flight`` `_residuals`' (mode, phys, with_table).
    """
    X0 = np.zeros((4, 9))  # the four flights' start states (their velocities set per flight)
    for row in range(4):
        for j in range(3):
            X0[row, j] = p0[j]
            X0[row, 6 + j] = w[j]
    h = fd_step
    v = v_guess.copy()
    dv = np.zeros(3)
    r = np.full((4, 3), np.nan)
    landing = np.full(4, np.nan)
    residual = (h, aim, step, n_steps, flight, r, tolerance, norm_inf, landing)
    for iteration in range(max_iterations):
        if _residuals(X0, v, *residual):
            return CONVERGED, v, r[0].copy(), iteration + 1, landing
        for _ in range(retries):
            if _finite(r):
                break
            v = v.copy()
            for j in range(3):
                dv[j] = 0.5 * dv[j]
                v[j] = v[j] + dv[j]
            if _residuals(X0, v, *residual):
                return CONVERGED, v, r[0].copy(), iteration + 1, landing
        if not _finite(r):
            return NO_EVENT, v, r[0].copy(), iteration + 1, landing
        r0 = r[0].copy()
        if _converged(r, 0, norm_inf, tolerance):  # (the batch's r[0]: _residuals checked v's)
            return CONVERGED, v, r0, iteration + 1, landing
        status, dv = newton_step_kernel(r, h, max_step)
        if status != CONVERGED:
            return status, v, r0, iteration + 1, landing
        v = v.copy()
        for j in range(3):
            v[j] = v[j] + dv[j]
    return NOT_CONVERGED, v, r[0].copy(), max_iterations, landing


def shoot_events_kernel(p0: np.ndarray, w: np.ndarray, v_guess: np.ndarray, aim: np.ndarray,
                        step: float, n_steps: int,
                        coefficients: tuple, fd_step: float,
                        max_iterations: int, tolerance: float, norm_inf: bool, retries: int,
                        max_step: float) -> tuple[int, np.ndarray, np.ndarray, int, np.ndarray]:
    """Newton on the landing and net-height residual of free flights (module docstring).

    Args:
        p0: Start of the flights, shape (3,) [m], W.
        w: Their spin, shape (3,) [rad/s].
        v_guess: First guess of the velocity, shape (3,) [m/s].
        aim: Landing x, y and net-crossing height aimed at, shape (3,) [m].
        step: RK4 step of the flights [s].
        n_steps: RK4 steps at most (the horizon).
        coefficients: The flight's (`pingpong.ball.flight_tuple`).
        fd_step: Forward-difference step of the Jacobian [m/s].
        max_iterations: Newton steps at most.
        tolerance: Convergence bound of the residual's norm [m].
        norm_inf: The norm is the max norm (else the 2-norm).
        retries: Halvings of the last step on a non-finite residual.
        max_step: Longest Newton step [m/s] (inf: full steps).

    Returns:
        (status, v (3,) [m/s], residual (3,) [m], residual evaluations, landing (4,)): the
        velocity and the residual for CONVERGED and NOT_CONVERGED; for NO_EVENT and SINGULAR
        the velocity where it failed; NONFINITE_JACOBIAN: the Jacobian overflowed. ``landing``
        is the landing point (3,) [m] and the net height [m] of v's own flight where it
        converged alone (`_event_residuals`), else NaN.

    """
    phys = (*(float(c) for c in coefficients), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return shoot_kernel(p0, w, v_guess, aim, step, n_steps, (0, phys, False), fd_step,
                        max_iterations, tolerance, norm_inf, retries, max_step)


def shoot_position_kernel(p0: np.ndarray, w: np.ndarray, v_guess: np.ndarray,
                          goal: np.ndarray, step: float, n_steps: int, phys: tuple,
                          with_table: bool, fd_step: float, max_iterations: int,
                          tolerance: float, norm_inf: bool, retries: int, max_step: float
                          ) -> tuple[int, np.ndarray, np.ndarray, int, np.ndarray]:
    """Newton on the position reached after n_steps steps of ``step`` [s] (module docstring).

    As `shoot_events_kernel`, with ``goal`` (3,) [m] the position aimed at, ``phys`` the
    coefficients of `pingpong.ball.ball_phys` and ``with_table`` the table, net and floor
    events in the flights; ``landing`` is NaN.
    """
    return shoot_kernel(p0, w, v_guess, goal, step, n_steps, (1, phys, with_table), fd_step,
                        max_iterations, tolerance, norm_inf, retries, max_step)
