"""Shooting: batched flights to their events, and the project's shooters.

The Newton shooting runs compiled (`pingpong.ball._shoot_kernel`: Newton's method on a
three-dimensional residual with a forward-difference Jacobian, the iterate and its three
perturbations flown together) on one of two residuals:

- `shoot_events`: free flights (drag and Magnus, no table) to their first descent through the
  table plane z = radius and their crossing of the net plane y = 0 (the return of a strike);
- `shoot_position`: flights of a fixed duration, with or without the table, net and floor
  events, to a position (the balls a launcher sends).

`shoot` is scipy's Levenberg-Marquardt on any residual (the strike planner's robust, slow
fallback). `fly_to_events` flies a batch of free flights to their events;
`ballistic_velocity` is the drag-free first guess of every shooting.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ._kernels import fly_events_kernel
from ._shoot_kernel import (
    CONVERGED,
    NO_EVENT,
    SINGULAR,
    shoot_events_kernel,
    shoot_position_kernel,
)
from ._table import BallModelError, BallParams, ball_phys, flight_tuple

__all__ = [
    "FlightEvents",
    "ShootingError",
    "ShootingOptions",
    "ShootingResult",
    "ballistic_velocity",
    "events_residual",
    "fly_to_events",
    "shoot",
    "shoot_events",
    "shoot_kernel_options",
    "shoot_position",
]


class ShootingError(BallModelError):
    """The shooting met a velocity without the flight event it aims at, or a singular Jacobian."""


@dataclass(frozen=True)
class FlightEvents:
    """Events of a batch of free flights (NaN where the flight does not reach the event).

    Attributes:
        t_land: Time of the first descent through z = radius, shape (N,) [s].
        p_land: Ball centre there, shape (N, 3) [m], W.
        z_net: Ball-centre height where the flight first crosses y = 0 forward, shape (N,) [m].

    """

    t_land: np.ndarray
    p_land: np.ndarray
    z_net: np.ndarray


def fly_to_events(X0: np.ndarray, params: BallParams, step: float, horizon: float,
                  newton_iterations: int = 0) -> FlightEvents:
    """Fly free flights (no table) to their landing on z = radius and their net crossing.

    A crossing inside an RK4 step is located by a secant guess and either (no Newton steps) one
    RK4 step to it and a first-order correction, within a millimetre for steps of tens of
    milliseconds, or ``newton_iterations`` Newton steps (a compiled kernel,
    `pingpong.ball._kernels.fly_events_kernel`).

    Args:
        X0: Initial states [p_WB, v_WB_W, w_WB], shape (N, 9) [m, m/s, rad/s].
        params: Ball coefficients.
        step: RK4 step [s].
        horizon: Longest flight [s].
        newton_iterations: Newton steps of the event location (0: the secant guess only).

    Returns:
        The `FlightEvents` of each flight.

    """
    X = np.ascontiguousarray(X0, dtype=float)
    t_land, p_land, z_net = fly_events_kernel(
        X, float(step), int(math.ceil(horizon / step)), params.radius, int(newton_iterations),
        flight_tuple(params))
    return FlightEvents(t_land, p_land, z_net)


def ballistic_velocity(p_W0: np.ndarray, p_W1: np.ndarray, duration: float,
                       gravity: float) -> np.ndarray:
    """Drag-free velocity that flies from ``p_W0`` to ``p_W1`` in ``duration`` (a first guess).

    Args:
        p_W0: Start, shape (3,) [m], W.
        p_W1: End, shape (3,) [m], W.
        duration: Flight time [s] (> 0).
        gravity: Gravitational acceleration [m/s^2].

    Returns:
        v_WB_W at the start, shape (3,) [m/s].

    """
    d = np.asarray(p_W1, float) - p_W0
    return np.array([d[0] / duration, d[1] / duration,
                     (d[2] + 0.5 * gravity * duration * duration) / duration])


@dataclass(frozen=True)
class ShootingOptions:
    """Settings of the shootings (`shoot_events`, `shoot_position`, `shoot`).

    Attributes:
        fd_step: Forward-difference step of the Jacobian [m/s].
        max_iterations: Newton steps at most.
        tolerance: The shooting stops once the residual's norm is below this [residual units].
        norm_ord: Order of that norm (``numpy.linalg.norm``'s ``ord``: inf or 2).
        retries: On a non-finite residual, the velocity moves on by half the last Newton step,
            then a quarter, ... up to this many times; 0 gives up at once.
        solver: ``"newton"``, or ``"lm"``: scipy's Levenberg-Marquardt on the same residual
            (its own Jacobian; a non-finite residual counts as ``invalid_residual`` per
            component, a large residual it steps away from where valid flights are near: the
            robust, slow fallback; it never raises).
        lm_tolerance: ``xtol`` and ``ftol`` of ``"lm"`` [-].
        invalid_residual: The residual ``"lm"`` sees for a flight without the event.
        max_step: A Newton step longer than this [m/s] is shortened to it (a damped Newton
            for guesses far from the solution; inf: full steps).

    With ``"lm"``, ``max_iterations`` caps the residual evaluations and ``tolerance`` only
    decides ``converged``.

    """

    fd_step: float = 1e-3
    max_iterations: int = 8
    tolerance: float = 2.5e-3
    norm_ord: float = math.inf
    retries: int = 0
    solver: str = "newton"
    lm_tolerance: float = 1e-12
    invalid_residual: float = 10.0
    max_step: float = math.inf


@dataclass(frozen=True)
class ShootingResult:
    """Outcome of `shoot`.

    Attributes:
        v: The velocity, shape (3,) [m/s]: where the residual converged, else the velocity after
            the last Newton step.
        residual: The last residual evaluated, shape (3,): at ``v`` if converged, else at the
            velocity before the last step.
        converged: The residual's norm fell below the tolerance.
        iterations: Residual evaluations (batches of four flights) made.

    """

    v: np.ndarray
    residual: np.ndarray
    converged: bool
    iterations: int


def shoot(residuals: Callable[[np.ndarray], np.ndarray], v_guess: np.ndarray,
          options: ShootingOptions) -> ShootingResult:
    """Levenberg-Marquardt (scipy) on a three-dimensional residual (``options.solver "lm"``).

    The Newton solver runs compiled on the project's two residuals: `shoot_events` and
    `shoot_position`.

    Args:
        residuals: Maps velocities, shape (1, 3) [m/s], to their residuals, shape (1, 3) (NaN
            where the flight misses the event aimed at: it counts as
            ``options.invalid_residual``).
        v_guess: First guess, shape (3,) [m/s].
        options: Evaluations at most, tolerances.

    Returns:
        The `ShootingResult` (never raises for a missed event).

    Raises:
        ValueError: ``options.solver`` is not ``"lm"``.

    """
    if options.solver != "lm":
        raise ValueError(f"shoot: solver must be 'lm' (Newton runs compiled in shoot_events "
                         f"and shoot_position), got {options.solver!r}")
    return _levenberg_marquardt(residuals, v_guess, options)


def _levenberg_marquardt(residuals: Callable[[np.ndarray], np.ndarray], v_guess: np.ndarray,
                         options: ShootingOptions) -> ShootingResult:
    """The ``"lm"`` solver of `shoot` (scipy ``least_squares``, one flight per evaluation)."""

    def residual(v: np.ndarray) -> np.ndarray:
        r = residuals(v[None])[0]
        return r if np.all(np.isfinite(r)) else np.full(3, options.invalid_residual)

    sol = least_squares(residual, v_guess, method="lm", xtol=options.lm_tolerance,
                        ftol=options.lm_tolerance, max_nfev=options.max_iterations)
    converged = bool(np.linalg.norm(sol.fun, options.norm_ord) < options.tolerance)
    return ShootingResult(sol.x, sol.fun, converged, int(sol.nfev))


def events_residual(p_W0: np.ndarray, w: np.ndarray, aim: np.ndarray, params: BallParams,
                    step: float, horizon: float, newton_iterations: int = 0
                    ) -> Callable[[np.ndarray], np.ndarray]:
    """The residual of a free flight's landing point and net height, for `shoot`.

    Args:
        p_W0: Start of the flights, shape (3,) [m], W.
        w: Their spin w_WB, shape (3,) [rad/s].
        aim: Landing x, y (on z = radius) and height of the crossing of y = 0 aimed at, shape
            (3,) [m].
        params: Ball coefficients.
        step: RK4 step of `fly_to_events` [s].
        horizon: Longest flight [s].
        newton_iterations: Newton steps of its event location.

    Returns:
        The map from velocities V, shape (N, 3) [m/s], to (landing x - aim[0], landing y -
        aim[1], net height - aim[2]), shape (N, 3) [m] (NaN where the event is missed).

    """

    def residual(V: np.ndarray) -> np.ndarray:
        X0 = np.empty((V.shape[0], 9))
        X0[:, :3], X0[:, 3:6], X0[:, 6:] = p_W0, V, w
        events = fly_to_events(X0, params, step, horizon, newton_iterations)
        land = events.p_land
        return np.column_stack([land[:, 0] - aim[0], land[:, 1] - aim[1],
                                events.z_net - aim[2]])

    return residual


def shoot_events(p_W0: np.ndarray, w: np.ndarray, v_guess: np.ndarray, aim: np.ndarray,
                 params: BallParams, step: float, horizon: float, options: ShootingOptions
                 ) -> ShootingResult:
    """The Newton shooting (compiled) on `events_residual` (no Newton steps of the events).

    Options with ``solver == "lm"`` run `shoot` on ``events_residual`` instead.

    Args:
        p_W0: Start of the flights, shape (3,) [m], W.
        w: Their spin w_WB, shape (3,) [rad/s].
        v_guess: First guess of the velocity, shape (3,) [m/s].
        aim: Landing x, y and net-crossing height aimed at, shape (3,) [m].
        params: Ball coefficients.
        step: RK4 step of the flights [s].
        horizon: Longest flight [s].
        options: Step, iterations, tolerance, retries, damping.

    Returns:
        The `ShootingResult`.

    Raises:
        ShootingError: A non-finite residual after the retries, or a singular (or
            non-finite) Jacobian.
        ValueError: A norm other than inf or 2.

    """
    if options.solver == "lm":
        return shoot(events_residual(p_W0, w, aim, params, step, horizon), v_guess, options)
    _check_newton(options)
    return _result(shoot_events_kernel(
        _vector(p_W0), _vector(w), _vector(v_guess), _vector(aim),
        *shoot_kernel_options(params, step, horizon, options), float(options.max_step)))


def shoot_position(p_W0: np.ndarray, w: np.ndarray, v_guess: np.ndarray, goal: np.ndarray,
                   duration: float, params: BallParams, with_table: bool,
                   options: ShootingOptions, max_step: float = 0.001) -> ShootingResult:
    """The Newton shooting (compiled) of a flight that reaches ``goal`` after ``duration``.

    Args:
        p_W0: Start, shape (3,) [m], W.
        w: Spin w_WB, shape (3,) [rad/s].
        v_guess: First guess of the velocity, shape (3,) [m/s].
        goal: Position to reach, shape (3,) [m], W.
        duration: Flight time [s] (> 0), in equal RK4 steps of at most ``max_step`` [s].
        params: Ball coefficients.
        with_table: Fly through the table, net and floor events (else free flight).
        options: Newton options (``solver`` "newton").
        max_step: Longest RK4 step [s].

    Returns:
        The `ShootingResult`.

    Raises:
        ShootingError: As `shoot_events`.

    """
    _check_newton(options)
    n = max(1, math.ceil(duration / max_step))
    return _result(shoot_position_kernel(
        _vector(p_W0), _vector(w), _vector(v_guess), _vector(goal), duration / n, n,
        ball_phys(params), bool(with_table), float(options.fd_step),
        int(options.max_iterations), float(options.tolerance), options.norm_ord == math.inf,
        int(options.retries), float(options.max_step)))


def _check_newton(options: ShootingOptions) -> None:
    """ValueError unless ``options`` is a Newton shooting of the max or the 2-norm."""
    if options.solver != "newton":
        raise ValueError(f"solver must be 'newton' or 'lm', got {options.solver!r}")
    if options.norm_ord not in (math.inf, 2):
        raise ValueError(f"norm_ord must be inf or 2, got {options.norm_ord!r}")


def _result(out: tuple) -> ShootingResult:
    """The `ShootingResult` of a shooting kernel's output; its failures as `ShootingError`."""
    status, v, residual, iterations, _ = out
    if status == NO_EVENT:
        raise ShootingError(f"no flight event (non-finite residual) at v={np.round(v, 2)}")
    if status == SINGULAR:
        raise ShootingError(f"singular Jacobian at v={np.round(v, 2)}")
    if status > SINGULAR:
        raise ShootingError(f"non-finite Jacobian at v={np.round(v, 2)}")
    return ShootingResult(v, residual, status == CONVERGED, int(iterations))


def shoot_kernel_options(params: BallParams, step: float, horizon: float,
                         options: ShootingOptions) -> tuple:
    """`shoot_events_kernel`'s arguments between the aim and the longest step.

    Returns:
        (step [s], RK4 steps of the horizon, the flight's coefficients (`flight_tuple`),
        fd_step [m/s], max_iterations, tolerance [m], the norm is the max norm, retries), for
        a Newton ``options`` of the max or the 2-norm.

    """
    return (float(step), int(math.ceil(horizon / step)), flight_tuple(params),
            float(options.fd_step), int(options.max_iterations), float(options.tolerance),
            options.norm_ord == math.inf, int(options.retries))


def _vector(a: np.ndarray) -> np.ndarray:
    """A (3,) float64 C-contiguous copy of a (for the kernel)."""
    return np.array(a, dtype=float).reshape(3)
