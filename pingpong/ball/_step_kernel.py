"""The ball's step with its events, compiled (numba): the one implementation of a step.

`step_row` advances one moving ball by one step: the RK4 flight, the table bounce located
inside the step (two Newton steps) and the table rebound, the net and the floor stopping the
ball. `paddle_contact_row` sweeps the ball against the paddle's blade plane over the step
(the blade moving with constant spatial velocity), so a fast stroke cannot pass through the
ball, and applies the paddle rebound. `pingpong.ball.advance` (batched, Python events),
`free_flight_kernel` (a whole period of the ball system) and the predictor's flights through
planes (`pingpong.ball.planes_kernel`) all call these two.

``phys`` is the ball's coefficients as `pingpong.ball.ball_phys` gives them: the flight's
(`pingpong.ball.flight_tuple`, phys[0:7]; the radius phys[5]), the table's and the paddle's
contact (`pingpong.ball.contact_tuple`, phys[7:11] and phys[11:15]), the blade radius
phys[15] [m]. The signatures of the kernels called from
Python are given, so they are compiled (or loaded from numba's cache) at import.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

from ._kernels import ROW, newton_row, rebound_kernel, rk4_row, uneventful_step
from ._table import FLOOR_Z, NET_HALF_LENGTH, NET_HEIGHT, TABLE_HALF_LENGTH, TABLE_HALF_WIDTH

__all__ = ["NET", "FLOOR", "free_flight_kernel", "paddle_contact_row", "sign", "step_row",
           "step_rows_kernel"]

NET = 1.0  # stop kind of `step_row`: the ball stopped in the net
FLOOR = 2.0  # ... on the floor

_VEC = "Array(float64, 1, 'C', readonly=True)"
_MAT = "Array(float64, 2, 'A', readonly=True)"  # any layout: Drake's matrices are Fortran's
_PHYS = "UniTuple(float64, 16)"


@inner("float64(float64)")
def sign(a: float) -> float:
    """Numpy's sign of a float (0 at 0)."""
    return 1.0 if a > 0.0 else (-1.0 if a < 0.0 else 0.0)


@inner(f"boolean({ROW}, float64, {_PHYS}, {ROW}, {ROW}, float64[::1])")
def step_row(x: np.ndarray, h: float, phys: tuple, xn: np.ndarray, work: np.ndarray,
             ev: np.ndarray) -> bool:
    """One moving ball x (1, 9) advanced by h [s] into xn (1, 9), with its events.

    ``ev`` (6,) is written: (time of a table bounce from the step start [s] or NaN, the ball
    centre there (3,) [m], stop kind (0, `NET` or `FLOOR`), the stop's time from the step
    start [s]). ``work`` (1, 9) is scratch. Returns whether the ball still moves.
    """
    coefficients = phys[0:7]
    g, R = phys[2], phys[5]
    ev[0], ev[4], ev[5] = math.nan, 0.0, math.nan
    rk4_row(x, 0, h, coefficients, xn)
    if uneventful_step(x[0], xn[0], R, FLOOR_Z):
        return True
    if x[0, 2] >= R and xn[0, 2] < R:
        g0, g1 = x[0, 2] - R, xn[0, 2] - R
        tau = newton_row(x, h * g0 / (g0 - g1), h, 2, R, 2, coefficients, work)
        if abs(work[0, 0]) <= TABLE_HALF_WIDTH and abs(work[0, 1]) <= TABLE_HALF_LENGTH:
            up, still = np.zeros(3), np.zeros(3)
            up[2] = 1.0
            v, w = rebound_kernel(work[0, 3:6].copy(), work[0, 6:9].copy(), up, still,
                                  phys[7:11], R)
            for k in range(3):
                work[0, 3 + k], work[0, 6 + k] = v[k], w[k]
            ev[0], ev[1], ev[2], ev[3] = tau, work[0, 0], work[0, 1], work[0, 2]
            rk4_row(work, 0, h - tau, coefficients, xn)
    if sign(x[0, 1]) != sign(xn[0, 1]) and x[0, 1] != 0.0:
        frac = x[0, 1] / (x[0, 1] - xn[0, 1])
        pc0, pc2 = x[0, 0] + frac * (xn[0, 0] - x[0, 0]), x[0, 2] + frac * (xn[0, 2] - x[0, 2])
        pc1 = x[0, 1] + frac * (xn[0, 1] - x[0, 1])
        if abs(pc2 - (NET_HEIGHT + R)) < 0.2 * g * h * h + 1e-3:
            frac = newton_row(x, h * frac, h, 1, 0.0, 2, coefficients, work) / h
            pc0, pc1, pc2 = work[0, 0], work[0, 1], work[0, 2]
        if abs(pc0) <= NET_HALF_LENGTH and pc2 < NET_HEIGHT + R and pc2 > -R:
            xn[0, 0], xn[0, 1], xn[0, 2] = pc0, pc1, pc2
            for k in range(3, 9):
                xn[0, k] = 0.0
            ev[4], ev[5] = NET, frac * h
            return False
    if xn[0, 2] < FLOOR_Z + R:
        xn[0, 2] = FLOOR_Z + R
        for k in range(3, 9):
            xn[0, k] = 0.0
        ev[4], ev[5] = FLOOR, h
        return False
    return True


@numba.njit(f"Tuple((float64[:, ::1], float64[:, ::1]))(float64[:, ::1], float64, "
            f"boolean[::1], {_PHYS})", cache=True, nogil=True)
def step_rows_kernel(X: np.ndarray, h: float, alive: np.ndarray, phys: tuple
                     ) -> tuple[np.ndarray, np.ndarray]:
    """`step_row` of each moving row of X (N, 9) by h [s]; ``alive`` (N,) updated in place.

    Returns (the states after the step (N, 9), the events (N, 6) as `step_row`'s ``ev``; a
    row not moving is copied, its events NaN and 0).
    """
    n = X.shape[0]
    out = X.copy()
    events = np.full((n, 6), math.nan)
    xn = np.empty((1, 9))
    work = np.empty((1, 9))
    for i in range(n):
        events[i, 4] = 0.0
        if alive[i]:
            alive[i] = step_row(X[i:i + 1], h, phys, xn, work, events[i])
            for k in range(9):
                out[i, k] = xn[0, k]
    return out, events


@inner(f"float64[:, ::1]({_MAT}, {_VEC}, float64)")
def _rotate(R_WP: np.ndarray, w: np.ndarray, s: float) -> np.ndarray:
    """R_WP (3, 3) turned for s [s] at the angular velocity w (3,) [rad/s] (Rodrigues).

    (I + sin(a) K + (1 - cos(a)) K K) R_WP for K the skew matrix of w / |w| and a = |w| s,
    written per element: no array expression or BLAS call to compile.
    """
    w_norm = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    angle = w_norm * s
    out = np.empty((3, 3))
    if angle < 1e-12:
        for i in range(3):
            for j in range(3):
                out[i, j] = R_WP[i, j]
        return out
    k = np.empty((3, 3))
    k[0, 0], k[0, 1], k[0, 2] = 0.0, -w[2] / w_norm, w[1] / w_norm
    k[1, 0], k[1, 1], k[1, 2] = w[2] / w_norm, 0.0, -w[0] / w_norm
    k[2, 0], k[2, 1], k[2, 2] = -w[1] / w_norm, w[0] / w_norm, 0.0
    sin_a, cos_1 = math.sin(angle), 1.0 - math.cos(angle)
    rot = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            kk = k[i, 0] * k[0, j] + k[i, 1] * k[1, j] + k[i, 2] * k[2, j]
            rot[i, j] = (1.0 if i == j else 0.0) + sin_a * k[i, j] + cos_1 * kk
    for i in range(3):
        for j in range(3):
            out[i, j] = rot[i, 0] * R_WP[0, j] + rot[i, 1] * R_WP[1, j] + rot[i, 2] * R_WP[2, j]
    return out


@inner(f"float64(float64[::1], {_VEC}, {_VEC}, {_MAT}, {_VEC}, float64)")
def _distance(x: np.ndarray, p_WP: np.ndarray, v_WP_W: np.ndarray, R_WP: np.ndarray,
              w_WP_W: np.ndarray, s: float) -> float:
    """Signed distance [m] of the centre of x (9,) from the blade plane s [s] after the sample."""
    R = _rotate(R_WP, w_WP_W, s)
    d = 0.0
    for k in range(3):
        d += R[k, 2] * (x[k] - (p_WP[k] + v_WP_W[k] * s))
    return d


@inner(f"boolean(float64[::1], {_VEC}, {_VEC}, float64, float64, float64)")
def _far(x: np.ndarray, p_WP: np.ndarray, v_WP_W: np.ndarray, dt0: float, h: float,
         reach: float) -> bool:
    """Whether ball x (9,) stays farther than ``reach`` [m] from the blade centre over h [s].

    A conservative bound: the relative speed of the two centres, 1000 m/s^2 for the ball's
    acceleration.
    """
    gap2, speed2, paddle2 = 0.0, 0.0, 0.0
    for k in range(3):
        d = x[k] - (p_WP[k] + v_WP_W[k] * dt0)
        gap2 += d * d
        speed2 += x[3 + k] * x[3 + k]
        paddle2 += v_WP_W[k] * v_WP_W[k]
    speed = math.sqrt(speed2) + math.sqrt(paddle2)
    return math.sqrt(gap2) - speed * h - 500.0 * h * h > reach + 1e-3


@numba.njit(f"boolean({ROW}, {ROW}, float64, float64, {_VEC}, {_VEC}, {_MAT}, {_VEC}, {_PHYS}, "
            "float64[::1])", cache=True, nogil=True)
def paddle_contact_row(x: np.ndarray, xn: np.ndarray, h: float, dt0: float, p_WP: np.ndarray,
                       v_WP_W: np.ndarray, R_WP: np.ndarray, w_WP_W: np.ndarray, phys: tuple,
                       contact: np.ndarray) -> bool:
    """The swept ball-versus-blade test over one step x (1, 9) -> xn (1, 9); the rebound.

    The paddle (origin p_WP (3,) [m], velocity v_WP_W (3,) [m/s], rotation R_WP (3, 3),
    angular velocity w_WP_W (3,) [rad/s]) was sampled dt0 [s] before the step start. If the
    ball's surface crosses the blade plane inside the blade disc, the crossing time is located
    (secant, then two Newton steps on a forward difference), the paddle rebound applied
    relative to the contact point's velocity, and xn replaced by the flight of the rest of the
    step. ``contact`` is then (time from the step start [s], the contact offset in the
    blade plane (2,) [m] in P, the face (+1 forehand, -1 backhand), the ball centre at contact
    (3,) [m]); ``contact`` has shape (7,). Returns whether the ball was struck.
    """
    flight, R, blade = phys[0:7], phys[5], phys[15]
    x0 = x[0]
    if _far(x0, p_WP, v_WP_W, dt0, h, R + blade):
        return False
    d0 = _distance(x0, p_WP, v_WP_W, R_WP, w_WP_W, dt0)
    if abs(d0) < R * (1.0 - 1e-9):
        return False  # already touching/overlapping at the start: no new contact
    side = 1.0 if d0 > 0.0 else -1.0
    g0 = side * d0 - R
    g1 = side * _distance(xn[0], p_WP, v_WP_W, R_WP, w_WP_W, dt0 + h) - R
    if g1 >= 0.0:
        return False
    tau = h * g0 / (g0 - g1)
    xc = np.empty((1, 9))
    for _ in range(2):
        rk4_row(x, 0, tau, flight, xc)
        gc = side * _distance(xc[0], p_WP, v_WP_W, R_WP, w_WP_W, dt0 + tau) - R
        eps = 1e-7
        rk4_row(x, 0, tau + eps, flight, xc)
        g_eps = side * _distance(xc[0], p_WP, v_WP_W, R_WP, w_WP_W, dt0 + tau + eps) - R
        slope = (g_eps - gc) / eps
        if abs(slope) > 1e-9:
            tau = min(max(tau - gc / slope, 0.0), h)
    rk4_row(x, 0, tau, flight, xc)
    s = dt0 + tau
    R_now = _rotate(R_WP, w_WP_W, s)
    d_W, n_W, arm, v_surface = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):
        p_now = p_WP[k] + v_WP_W[k] * s
        d_W[k] = xc[0, k] - p_now
        n_W[k] = side * R_now[k, 2]
        arm[k] = xc[0, k] - R * n_W[k] - p_now
    q_P0 = R_now[0, 0] * d_W[0] + R_now[1, 0] * d_W[1] + R_now[2, 0] * d_W[2]  # R_now^T d_W
    q_P1 = R_now[0, 1] * d_W[0] + R_now[1, 1] * d_W[1] + R_now[2, 1] * d_W[2]
    if math.hypot(q_P0, q_P1) > blade:
        return False
    v_surface[0] = v_WP_W[0] + (w_WP_W[1] * arm[2] - w_WP_W[2] * arm[1])
    v_surface[1] = v_WP_W[1] + (w_WP_W[2] * arm[0] - w_WP_W[0] * arm[2])
    v_surface[2] = v_WP_W[2] + (w_WP_W[0] * arm[1] - w_WP_W[1] * arm[0])
    v, w = rebound_kernel(xc[0, 3:6].copy(), xc[0, 6:9].copy(), n_W, v_surface, phys[11:15],
                          R)
    contact[0], contact[1], contact[2], contact[3] = tau, q_P0, q_P1, side
    contact[4], contact[5], contact[6] = xc[0, 0], xc[0, 1], xc[0, 2]
    for k in range(3):
        xc[0, 3 + k], xc[0, 6 + k] = v[k], w[k]
    rk4_row(xc, 0, h - tau, flight, xn)
    return True


@numba.njit(f"float64[::1]({_VEC}, int64, float64, {_PHYS}, int64, {_VEC}, {_VEC}, {_MAT}, "
            f"{_VEC})", cache=True, nogil=True)
def free_flight_kernel(xd: np.ndarray, n_sub: int, h: float, phys: tuple, paddle: int,
                       p_WP: np.ndarray, v_WP_W: np.ndarray, R_WP: np.ndarray,
                       w_WP_W: np.ndarray) -> np.ndarray:
    """One period of a moving ball as ``n_sub`` steps of h [s] of `step_row`, if uneventful.

    Args:
        xd: The ball's discrete state [p, v, w, moving flag], shape (10,) (moving).
        n_sub: Sub-steps of the period.
        h: Sub-step [s].
        phys: The coefficients (module docstring).
        paddle: 0: no paddle (the paddle arrays are ignored); 1: the paddle's reach only
            (R_WP and w_WP_W ignored: a sub-step the paddle may reach gives up); 2: the
            swept blade test `paddle_contact_row`.
        p_WP: Paddle origin at the period start, shape (3,) [m].
        v_WP_W: Its velocity, shape (3,) [m/s].
        R_WP: Its rotation, shape (3, 3).
        w_WP_W: Its angular velocity, shape (3,) [rad/s].

    Returns:
        The state after the period [p, v, w, 1.0], shape (10,); or shape (0,) when a sub-step
        has a table, net, floor or paddle event (the caller runs `pingpong.ball.advance`,
        which records it).
    """
    R, blade = phys[5], phys[15]
    x = np.empty((1, 9))
    xn = np.empty((1, 9))
    work = np.empty((1, 9))
    ev = np.empty(6)
    contact = np.empty(7)
    for k in range(9):
        x[0, k] = xd[k]
    for j in range(n_sub):
        if not step_row(x, h, phys, xn, work, ev) or not math.isnan(ev[0]):
            return np.empty(0)
        if paddle == 1 and not _far(x[0], p_WP, v_WP_W, j * h, h, R + blade):
            return np.empty(0)
        if paddle == 2 and paddle_contact_row(x, xn, h, j * h, p_WP, v_WP_W, R_WP, w_WP_W,
                                              phys, contact):
            return np.empty(0)
        x, xn = xn, x
    out = np.empty(10)
    for k in range(9):
        out[k] = x[0, k]
    out[9] = 1.0
    return out
