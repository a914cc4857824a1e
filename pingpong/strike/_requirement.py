"""Striking requirement: the paddle normal and velocity that return the ball to a target.

The outgoing velocity v_out is found by shooting through the drag/Magnus flight model
(scipy least squares on the landing point and the net-crossing height), then the racket
(mirror) law of DESIGN.md gives the paddle normal n = (v_out - v_in)/|v_out - v_in| and the
paddle speed along n, (v_out.n + eps v_in.n)/(1 + eps). With paddle friction the full paddle
velocity that makes `pingpong.ball.paddle_rebound` produce v_out is solved as well.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from pingpong.ball import (
    NET_HEIGHT,
    TABLE_HALF_LENGTH,
    TABLE_HALF_WIDTH,
    BallModelError,
    BallParams,
    locate_event,
    paddle_rebound,
    rk4_step,
)

__all__ = ["FlightToTable", "StrikeError", "StrikeRequirement", "StrikingParams", "fly_to_table",
           "solve_strike"]

_LOG = logging.getLogger(__name__)


class StrikeError(BallModelError):
    """No valid return was found (the message names the quantity and its value)."""


@dataclass
class StrikingParams:
    """Parameters of the return planning (each a scenario parameter)."""

    net_clearance: float = 0.25  # m, aimed height of the ball's bottom above the net top
    min_net_margin: float = 0.05  # m, required clearance of the ball's bottom over the net top
    horizon: float = 3.0  # s, longest flight searched
    step: float = 0.01  # s, RK4 step of the shooting flight
    landing_tolerance: float = 0.005  # m, accepted landing error of the shooting solution


@dataclass(frozen=True)
class FlightToTable:
    """Free flight (no net stop) from a state to the table plane z = radius.

    Attributes:
        t_land: Flight time to z = radius (descending), s; NaN if not reached.
        p_land: Ball centre at landing, shape (3,), m, frame W.
        z_net: Ball-centre height where it crosses y = 0, m; NaN if it does not cross.
    """

    t_land: float
    p_land: np.ndarray
    z_net: float


def fly_to_table(x0: np.ndarray, params: BallParams, horizon: float = 3.0,
                 step: float = 0.01) -> FlightToTable:
    """Fly one state (drag and Magnus, no net stop) until it descends through z = radius.

    Args:
        x0: State [p, v, w], shape (9,).
        params: Ball coefficients.
        horizon: Longest flight, s.
        step: RK4 step, s (crossings are located inside a step).

    Returns:
        The `FlightToTable`.
    """
    R = params.radius
    X = np.asarray(x0, float).reshape(1, 9)
    z_net = math.nan
    t = 0.0
    for _ in range(int(math.ceil(horizon / step))):
        Xn = rk4_step(X, step, params)
        if math.isnan(z_net) and (X[0, 1] < 0.0) != (Xn[0, 1] < 0.0):
            _, Xc = locate_event(X, step, X[:, 1], Xn[:, 1], lambda Y: (Y[:, 1], Y[:, 4]), params)
            z_net = float(Xc[0, 2])
        if X[0, 2] >= R > Xn[0, 2]:
            tau, Xc = locate_event(X, step, X[:, 2] - R, Xn[:, 2] - R,
                              lambda Y: (Y[:, 2] - R, Y[:, 5]), params)
            return FlightToTable(t + float(tau[0, 0]), Xc[0, 0:3].copy(), z_net)
        X = Xn
        t += step
    return FlightToTable(math.nan, np.full(3, np.nan), z_net)


@dataclass(frozen=True)
class StrikeRequirement:
    """What the paddle must do at the striking point.

    Attributes:
        v_out: Required outgoing ball velocity, shape (3,), m/s, frame W.
        paddle_normal_W: Unit paddle normal n (toward the outgoing ball), shape (3,).
        paddle_speed: Paddle speed along n by the racket law, m/s.
        v_WP_W_mirror: Paddle velocity of the racket law, paddle_speed * n, shape (3,), m/s.
        v_WP_W: Paddle velocity that gives v_out through `paddle_rebound` with the paddle
            friction (equals v_WP_W_mirror when the friction is zero), shape (3,), m/s.
        w_out: Ball spin after the rebound with v_WP_W, shape (3,), rad/s.
        flight_time: Time from the strike to the landing, s.
        landing_W: Predicted landing point (ball centre), shape (3,), m.
        net_margin: Clearance of the ball's bottom above the net top, m.
    """

    v_out: np.ndarray
    paddle_normal_W: np.ndarray
    paddle_speed: float
    v_WP_W_mirror: np.ndarray
    v_WP_W: np.ndarray
    w_out: np.ndarray
    flight_time: float
    landing_W: np.ndarray
    net_margin: float


def _shoot(p_WS: np.ndarray, w_out: np.ndarray, target: np.ndarray, ball_params: BallParams,
           params: StrikingParams, v_guess: np.ndarray) -> tuple[np.ndarray, FlightToTable]:
    """Outgoing velocity landing at target (x, y) and crossing the net at the aimed height."""
    R = ball_params.radius
    z_aim = NET_HEIGHT + R + params.net_clearance

    def residual(v: np.ndarray) -> np.ndarray:
        f = fly_to_table(np.concatenate([p_WS, v, w_out]), ball_params, params.horizon,
                         params.step)
        if math.isnan(f.t_land) or math.isnan(f.z_net):
            return np.array([10.0, 10.0, 10.0])
        return np.array([f.p_land[0] - target[0], f.p_land[1] - target[1], f.z_net - z_aim])

    sol = least_squares(residual, v_guess, method="lm", xtol=1e-12, ftol=1e-12, max_nfev=200)
    v = sol.x
    return v, fly_to_table(np.concatenate([p_WS, v, w_out]), ball_params, params.horizon,
                           params.step)


def _ballistic_guess(p_WS: np.ndarray, target: np.ndarray, ball_params: BallParams) -> np.ndarray:
    """Drag-free initial guess with a flight time of distance / 6 m/s (scaled up for drag)."""
    d = np.array([target[0] - p_WS[0], target[1] - p_WS[1]])
    T = max(float(np.linalg.norm(d)) / 6.0, 0.2)
    dz = ball_params.radius - p_WS[2]
    return np.array([d[0] / T, d[1] / T, (dz + 0.5 * ball_params.gravity * T * T) / T]) * 1.05


def solve_strike(
    p_WS: np.ndarray,
    v_in: np.ndarray,
    target_W: np.ndarray,
    w_in: np.ndarray | None = None,
    ball_params: BallParams | None = None,
    params: StrikingParams | None = None,
) -> StrikeRequirement:
    """Paddle normal and velocity at the striking point for a landing target.

    Args:
        p_WS: Striking point (ball centre), shape (3,), m, frame W.
        v_in: Incoming ball velocity, shape (3,), m/s.
        target_W: Landing target on the opponent's half, shape (2,) or (3,) (x, y[, ignored]), m.
        w_in: Incoming ball spin, shape (3,), rad/s (zero if None).
        ball_params: Ball coefficients, incl. paddle restitution/friction (defaults if None).
        params: Planning parameters (defaults if None).

    Returns:
        The `StrikeRequirement`.

    Raises:
        StrikeError: The target is not on the opponent's half of the table, the shooting does
            not converge, or the ball would not clear the net by ``min_net_margin``.
    """
    ball_params = ball_params or BallParams()
    params = params or StrikingParams()
    p_WS = np.asarray(p_WS, float).reshape(3)
    v_in = np.asarray(v_in, float).reshape(3)
    target = np.asarray(target_W, float).ravel()[:2]
    w_in = np.zeros(3) if w_in is None else np.asarray(w_in, float).reshape(3)
    if not (0.0 < target[1] <= TABLE_HALF_LENGTH and abs(target[0]) <= TABLE_HALF_WIDTH):
        raise StrikeError(f"target_W must lie on the opponent's half (y > 0), got {target}")
    eps = ball_params.paddle_restitution
    w_out = w_in.copy()
    v_guess = _ballistic_guess(p_WS, target, ball_params)
    v_P = np.zeros(3)
    for _ in range(4 if ball_params.paddle_friction > 0.0 else 1):
        v_out, flight = _shoot(p_WS, w_out, target, ball_params, params, v_guess)
        v_guess = v_out
        dv = v_out - v_in
        n = dv / np.linalg.norm(dv)
        speed = (v_out @ n + eps * (v_in @ n)) / (1.0 + eps)
        v_P = speed * n

        def rebound_error(vp: np.ndarray, n: np.ndarray = n, v_out: np.ndarray = v_out
                          ) -> np.ndarray:
            v_new, _ = paddle_rebound(v_in, w_in, n, vp, ball_params)
            return v_new - v_out

        if ball_params.paddle_friction > 0.0:
            v_P = least_squares(rebound_error, v_P, method="lm", xtol=1e-12).x
        _, w_new = paddle_rebound(v_in, w_in, n, v_P, ball_params)
        if np.allclose(w_new, w_out, atol=1e-3):
            w_out = w_new
            break
        w_out = w_new
    v_out, flight = _shoot(p_WS, w_out, target, ball_params, params, v_guess)
    if math.isnan(flight.t_land):
        raise StrikeError(f"shooting found no flight to the table for target {target}")
    err = float(np.hypot(flight.p_land[0] - target[0], flight.p_land[1] - target[1]))
    if err > params.landing_tolerance:
        raise StrikeError(f"shooting missed the target {target} by {err:.4f} m")
    margin = flight.z_net - ball_params.radius - NET_HEIGHT
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    dv = v_out - v_in
    n = dv / np.linalg.norm(dv)
    speed = float((v_out @ n + eps * (v_in @ n)) / (1.0 + eps))
    v_P_mirror = speed * n
    if ball_params.paddle_friction > 0.0:
        def rebound_error_final(vp: np.ndarray) -> np.ndarray:
            return paddle_rebound(v_in, w_in, n, vp, ball_params)[0] - v_out

        v_P = least_squares(rebound_error_final, v_P, method="lm", xtol=1e-12).x
    else:
        v_P = v_P_mirror
    _, w_final = paddle_rebound(v_in, w_in, n, v_P, ball_params)
    return StrikeRequirement(
        v_out=v_out, paddle_normal_W=n, paddle_speed=speed, v_WP_W_mirror=v_P_mirror,
        v_WP_W=v_P, w_out=w_final, flight_time=flight.t_land, landing_W=flight.p_land,
        net_margin=float(margin),
    )
