"""Striking requirement: the paddle normal and velocity that return the ball to a target.

The outgoing velocity v_out is found by shooting (`pingpong.ball.shoot`: Newton's method on the
landing point's x, y and the net-crossing height, through the drag/Magnus flight of
`pingpong.ball.fly_to_events`; `pingpong.ball.shoot_events` runs it compiled), then the
racket (mirror) law of DESIGN.md gives the paddle normal n = (v_out - v_in)/|v_out - v_in| and
the paddle speed along n, (v_out.n + eps v_in.n)/(1 + eps). With paddle friction the full
paddle velocity that makes `pingpong.ball.paddle_rebound` produce v_out is solved as well (or,
``face_rule: along_normal``, the face that gives v_out with the paddle moving along its normal:
see ``_contact``), and the spin it gives the ball (which bends the return flight) is iterated
with the shooting.

Two solvers share these equations: `fast_requirement` (coarse flight steps, warm-started from the
previous plan: the planner's) and `solve_strike` (fine steps, scipy least squares from a
drag-free guess, by Levenberg-Marquardt: robust and slow, the planner's fallback).

The paddle passes the impact with the velocity v_WP_W the requirement commands: the swing's C2
joint spline is made to pass its impact knot at it (`pingpong.robot.with_paddle_velocity`;
through its knots' chords alone the velocity there was 0.05-0.18 m/s off, mostly upward, and
the returns landed long). What the closed loop adds (the controller's tracking, the trunk's lean
joints giving way under the swing, the ball system's sampling of the paddle at the start of its
1 ms step) is ``StrikingParams.paddle_velocity_bias``, zero by default: `fast_requirement`
commands v_WP_W minus it, so that the velocity at contact is the one the rebound needs
(``FastRequirement.v_WP_W_contact``); `solve_strike` solves the physics alone.
``python tests/benchmarks/bench_aim.py --measure N`` measures it on N rally balls.
"""

from __future__ import annotations

import math

import numpy as np

from pingpong.ball import (
    NET_HEIGHT,
    TABLE_HALF_LENGTH,
    TABLE_HALF_WIDTH,
    BallParams,
    FlightEvents,
    ShootingError,
    ShootingOptions,
    ballistic_velocity,
    events_residual,
    fly_to_events,
    paddle_rebound,
    shoot,
    shoot_events,
)

from ._contact import (
    COS_MAX_FACE_TURN,
    check_face_rule,
    kernel_ball,
    kernel_vector,
    paddle_motion_lm,
    spin_update_kernel,
)
from ._params import ReturnShootingParams
from ._requirement_types import FastRequirement, StrikeError, StrikeRequirement, StrikingParams

__all__ = ["FastRequirement", "StrikeError", "StrikeRequirement", "StrikingParams",
           "fast_requirement", "solve_strike"]


#: The slow solver's shooting: Levenberg-Marquardt (a flight that misses the net plane or the
#: table counts as a 10 m residual), to 1e-12, at most 200 flights; it never raises (the
#: landing is checked afterwards).
_SLOW_SHOOTING = ShootingOptions(solver="lm", max_iterations=200, tolerance=1e-9,
                                 lm_tolerance=1e-12, invalid_residual=10.0)


_SPIN_UPDATE_STEP = 1.0  # m/s, longest Newton step of the shooting after a spin update
_SPIN_UPDATES = 3  # shootings again with the rebound's spin, at most


def _target_xy(target_W: np.ndarray) -> np.ndarray:
    """The landing target's (x, y) [m], checked to lie on the opponent's half."""
    target = np.asarray(target_W, dtype=float).ravel()[:2]
    if not (0.0 < target[1] <= TABLE_HALF_LENGTH and abs(target[0]) <= TABLE_HALF_WIDTH):
        raise StrikeError(f"target_W must lie on the opponent's half (y > 0), got {target}")
    return target


def _return_flights(p_WS: np.ndarray, w_out: np.ndarray, V: np.ndarray, ball_params: BallParams,
                    step: float, horizon: float, newton_iterations: int) -> FlightEvents:
    """Free flights from p_WS with the velocities V (N, 3) [m/s] and the spin w_out [rad/s]."""
    X0 = np.empty((V.shape[0], 9))
    X0[:, :3], X0[:, 3:6], X0[:, 6:] = p_WS, V, w_out
    return fly_to_events(X0, ball_params, step, horizon, newton_iterations)


def _drag_free_guess(p_WS: np.ndarray, target: np.ndarray, z_aim: float,
                     ball_params: BallParams) -> np.ndarray:
    """Drag-free flight through (y = 0, z_aim) to the target, +10 % speed for the drag [m/s].

    alpha is the fraction of the horizontal distance to the net, T the flight time (a flight
    time of distance / 6 m/s if the net height cannot be reached that way).
    """
    R = ball_params.radius
    d = target - p_WS[:2]
    alpha = float(np.clip(-p_WS[1] / max(d[1], 1e-6), 0.1, 0.9))
    T2 = 2.0 * (z_aim - p_WS[2] - alpha * (R - p_WS[2])) / (ball_params.gravity * alpha
                                                            * (1.0 - alpha))
    T = math.sqrt(T2) if T2 > 0.04 else max(float(np.linalg.norm(d)) / 6.0, 0.2)
    return ballistic_velocity(p_WS, [target[0], target[1], R], T, ball_params.gravity) * 1.1


def _shooting_options(params: StrikingParams, shooting: ReturnShootingParams,
                      max_step: float) -> ShootingOptions:
    """The fast shooting's options; ``max_step`` [m/s] damps the Newton steps."""
    return ShootingOptions(fd_step=shooting.fd_step, max_iterations=shooting.max_iterations,
                           tolerance=0.5 * params.landing_tolerance, retries=4,
                           max_step=max_step)


def _fast_shoot(p_WS: np.ndarray, w_out: np.ndarray, v: np.ndarray, aim: np.ndarray,
                ball_params: BallParams, params: StrikingParams,
                shooting: ReturnShootingParams, options: ShootingOptions) -> np.ndarray:
    """The fast shooting of v_out [m/s] (`pingpong.ball.shoot_events`), failures as `StrikeError`.

    Flights from p_WS (3,) [m] with the spin w_out (3,) [rad/s] to aim = (target x, y, net
    height) [m], with the options of `_shooting_options`.
    """
    try:
        result = shoot_events(p_WS, w_out, v, aim, ball_params, shooting.step, params.horizon,
                              options)
    except ShootingError as err:
        raise StrikeError(f"shooting {_what(aim, p_WS)}: {err}") from err
    if not result.converged:
        miss = float(np.max(np.abs(result.residual)))
        if miss > params.landing_tolerance:
            raise StrikeError(f"shooting missed the target {_what(aim, p_WS)} by {miss:.4f} m")
    return result.v


def _what(aim: np.ndarray, p_WS: np.ndarray) -> str:
    """The shooting's target and start, for its error messages."""
    return f"to {aim[:2]} from p_WS={np.round(p_WS, 3)}"


def _spin_loop(p_WS: np.ndarray, v_in: np.ndarray, w_in: np.ndarray, v: np.ndarray,
               aim: np.ndarray, ball_params: BallParams, params: StrikingParams,
               shooting: ReturnShootingParams) -> tuple[np.ndarray, ...]:
    """The shootings and spin updates: (v_out, n, v_P, w_new, the spin w_out shot last).

    Raises:
        StrikeError: A shooting fails or misses the target.

    """
    w_out = np.array(w_in, dtype=float)
    face = (kernel_vector(v_in), kernel_vector(w_in))  # the face solve's and rebound's
    ball = kernel_ball(ball_params)
    options = _shooting_options(params, shooting, math.inf)
    for outer in range(_SPIN_UPDATES + 1):
        # The spin update corrects the last solution: damped steps stay on its branch.
        if outer == 1:
            options = _shooting_options(params, shooting, _SPIN_UPDATE_STEP)
        v = _fast_shoot(p_WS, w_out, v, aim, ball_params, params, shooting, options)
        check_face_rule(params.face_rule)
        n, v_P, w_new, settled = spin_update_kernel(
            *face, kernel_vector(v), kernel_vector(w_out), ball, params.face_rule == "along_normal",
            float(shooting.fd_step), COS_MAX_FACE_TURN)
        if settled:
            break
        w_out = w_new
    return v, n, v_P, w_new, w_out


def fast_requirement(
    p_WS: np.ndarray,
    v_in: np.ndarray,
    w_in: np.ndarray,
    target_W: np.ndarray,
    ball_params: BallParams,
    params: StrikingParams,
    v_out_guess: np.ndarray | None = None,
    shooting: ReturnShootingParams | None = None,
) -> FastRequirement:
    """Outgoing velocity by shooting, then the paddle normal and velocity (racket law).

    Same equations as `solve_strike` (landing at the target's x, y; crossing the net at
    ``net_clearance`` above it; the face and paddle velocity by ``params.face_rule``, friction
    solved through `paddle_rebound`), on flights of ``shooting.step``; the spin after the
    rebound is updated (up to three times) while it moves by more than 0.5 rad/s. The
    commanded paddle velocity is the contact's minus ``params.paddle_velocity_bias`` (module
    docstring).

    Args:
        p_WS: Striking point (ball centre), shape (3,) [m], W.
        v_in: Incoming ball velocity, shape (3,) [m/s].
        w_in: Incoming spin, shape (3,) [rad/s].
        target_W: Landing target, shape (2,) or (3,) [m] (x, y used).
        ball_params: Ball coefficients.
        params: Striking parameters (net clearance, margin, tolerance, horizon).
        v_out_guess: Warm start of v_out, shape (3,) [m/s] (a drag-free guess if None).
        shooting: Step, iterations and Jacobian step of the shooting (defaults if None).

    Returns:
        The requirement.

    Raises:
        StrikeError: No flight reaches the target, or the net margin is below the minimum.

    """
    shooting = shooting or ReturnShootingParams()
    target = _target_xy(target_W)
    z_aim = NET_HEIGHT + ball_params.radius + params.net_clearance
    aim = np.array([target[0], target[1], z_aim])
    v = (_drag_free_guess(p_WS, target, z_aim, ball_params) if v_out_guess is None
         else np.array(v_out_guess, dtype=float))
    v, n, v_P, w_new, w_out = _spin_loop(p_WS, v_in, w_in, v, aim, ball_params, params,
                                         shooting)
    # The margin of the last spin (after the last update this is not the spin shot for).
    events = _return_flights(p_WS, w_out, v[None], ball_params, shooting.step, params.horizon, 0)
    p_land, z_net = events.p_land[0], events.z_net[0]
    margin = float((z_net - z_aim) + params.net_clearance)
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    v_command = v_P - np.asarray(params.paddle_velocity_bias, dtype=float)
    return FastRequirement(v, n, v_command, p_land, margin, v_P, w_new)


def _slow_shoot(p_WS: np.ndarray, w_out: np.ndarray, target: np.ndarray,
                ball_params: BallParams, params: StrikingParams, v_guess: np.ndarray
                ) -> tuple[np.ndarray, FlightEvents]:
    """Outgoing velocity landing at target (x, y) and crossing the net at the aimed height."""
    z_aim = NET_HEIGHT + ball_params.radius + params.net_clearance

    residual = events_residual(p_WS, w_out, np.array([target[0], target[1], z_aim]),
                               ball_params, params.step, params.horizon, 2)
    v = shoot(residual, v_guess, _SLOW_SHOOTING).v
    return v, _return_flights(p_WS, w_out, v[None], ball_params, params.step, params.horizon, 2)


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
    target = _target_xy(target_W)
    w_in = np.zeros(3) if w_in is None else np.asarray(w_in, float).reshape(3)
    friction = ball_params.paddle_friction > 0.0
    w_out = w_in.copy()
    # Drag-free guess with a flight time of distance / 6 m/s (scaled up for drag).
    T = max(float(np.linalg.norm(target - p_WS[:2])) / 6.0, 0.2)
    v_guess = ballistic_velocity(p_WS, [*target, ball_params.radius], T,
                                 ball_params.gravity) * 1.05
    v_P = np.zeros(3)
    for _ in range(4 if friction else 1):
        v_out, _flight = _slow_shoot(p_WS, w_out, target, ball_params, params, v_guess)
        v_guess = v_out
        n, speed, v_P = paddle_motion_lm(v_in, w_in, v_out, ball_params, params.face_rule, None)
        w_new = paddle_rebound(v_in, w_in, n, v_P, ball_params)[1]
        done = np.allclose(w_new, w_out, atol=1e-3)
        w_out = w_new
        if done:
            break
    v_out, flight = _slow_shoot(p_WS, w_out, target, ball_params, params, v_guess)
    if math.isnan(flight.t_land[0]):
        raise StrikeError(f"shooting found no flight to the table for target {target}")
    p_land = flight.p_land[0]
    err = float(np.hypot(p_land[0] - target[0], p_land[1] - target[1]))
    if err > params.landing_tolerance:
        raise StrikeError(f"shooting missed the target {target} by {err:.4f} m")
    margin = float(flight.z_net[0] - ball_params.radius - NET_HEIGHT)
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    n, speed, v_P = paddle_motion_lm(v_in, w_in, v_out, ball_params, params.face_rule,
                                 v_P if friction else None)
    _, w_final = paddle_rebound(v_in, w_in, n, v_P, ball_params)
    return StrikeRequirement(
        v_out=v_out, paddle_normal_W=n, paddle_speed=speed, v_WP_W_mirror=speed * n,
        v_WP_W=v_P, w_out=w_final, flight_time=float(flight.t_land[0]), landing_W=p_land,
        net_margin=margin,
    )
