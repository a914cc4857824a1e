"""Compiled kernels of the ball (numba): the RK4 step, free flights to their events, a rebound.

These are the ball's one implementation of its flight and of an impulse rebound; the numpy
functions of `pingpong.ball` call them. Compiled once per machine (``cache``: numba keeps the
machine code beside this file's bytecode). The kernels called from Python have their
signatures given, so they are compiled (or loaded) when this module is imported, not in the
middle of the first plan. So have the kernels called only from kernels
(`pingpong._compilation.inner`: one compile each).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

__all__ = ["EVENTS", "FLIGHT", "ROW", "derivative", "events_finish", "events_rows",
           "fly_events_kernel", "new_events", "rebound_kernel", "rk4_kernel", "solve_kernel"]


FLIGHT = "UniTuple(float64, 7)"  # the flight coefficients (`pingpong.ball.flight_tuple`)
ROW = "float64[:, ::1]"  # one state (1, 9) or a batch (N, 9)
EVENTS = "Tuple((float64[::1], float64[:, ::1], float64[::1], int64[::1]))"  # `new_events`'
_F = FLIGHT


@inner(f"UniTuple(float64, 6)(float64, float64, float64, float64, float64, float64, {_F})")
def derivative(vx: float, vy: float, vz: float, wx: float, wy: float, wz: float,
               flight: tuple) -> tuple[float, float, float, float, float, float]:
    """(dv/dt [m/s^2] (3), dw/dt [rad/s^2] (3)) at velocity v and spin w: the flight model.

    ``flight`` = (k_magnus, k_drag, gravity, k_lift, s_half, radius, k_spin)
    (`pingpong.ball.flight_tuple`): dv/dt = k_L(S) w x v - k_drag |v| v - g z_hat with
    k_L(S) = k_magnus + k_lift / (1 + S / s_half) and the spin parameter S = r |w_perp| / |v|
    of the spin across the velocity, |w_perp| = |w x v| / |v|
    (the lift k_aero C_L(S) |v|^2 (w_hat x v_hat) of C_L(S) = C_L,max S / (S + s_half));
    dw/dt = -k_spin |v| w.
    """
    k_magnus, kd, g, k_lift, s_half, radius, k_spin = flight
    speed2 = vx * vx + vy * vy + vz * vz
    speed = math.sqrt(speed2)
    cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx
    # r |w_perp| / |v| with |w_perp| = |w x v| / |v|: the spin along v does not lift
    s_ratio = radius * math.sqrt(cx * cx + cy * cy + cz * cz) / (speed2 * s_half) \
        if speed > 1e-9 else 0.0
    km = k_magnus + k_lift / (1.0 + s_ratio)
    d = kd * speed
    ds = k_spin * speed
    return (km * cx - d * vx, km * cy - d * vy, km * cz - d * vz - g,
            -ds * wx, -ds * wy, -ds * wz)


_SIX = "UniTuple(float64, 6)"


@inner(f"{_SIX}({_SIX}, {_SIX}, float64)")
def _ahead(s: tuple, k: tuple, c: float) -> tuple:
    """The velocity and spin s (6,) moved by c [s] along their rates k (6,)."""
    return (s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2], s[3] + c * k[3],
            s[4] + c * k[4], s[5] + c * k[5])


@inner(f"void({ROW}, int64, float64, {_F}, {ROW})")
def rk4_row(X: np.ndarray, i: int, h: float, flight: tuple, out: np.ndarray) -> None:
    """Row i of out: row i of X (N, 9) [p, v, w] after one RK4 step of h [s] (`derivative`).

    (The position's rate is the velocity, which no rate depends on: the stages carry the
    velocity and spin only, in registers.)
    """
    s1 = (X[i, 3], X[i, 4], X[i, 5], X[i, 6], X[i, 7], X[i, 8])
    k1 = derivative(s1[0], s1[1], s1[2], s1[3], s1[4], s1[5], flight)
    s2 = _ahead(s1, k1, 0.5 * h)
    k2 = derivative(s2[0], s2[1], s2[2], s2[3], s2[4], s2[5], flight)
    s3 = _ahead(s1, k2, 0.5 * h)
    k3 = derivative(s3[0], s3[1], s3[2], s3[3], s3[4], s3[5], flight)
    s4 = _ahead(s1, k3, h)
    k4 = derivative(s4[0], s4[1], s4[2], s4[3], s4[4], s4[5], flight)
    sixth = h / 6.0
    for j in range(3):
        out[i, j] = X[i, j] + sixth * (s1[j] + 2.0 * (s2[j] + s3[j]) + s4[j])
    for j in range(6):
        out[i, 3 + j] = s1[j] + sixth * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])


@numba.njit(f"float64[:, ::1](float64[:, ::1], float64[::1], {_F})", cache=True, nogil=True)
def rk4_kernel(X: np.ndarray, h: np.ndarray, flight: tuple) -> np.ndarray:
    """States (N, 9) after one RK4 step of h[i] [s] each (h of shape (N,))."""
    out = np.empty_like(X)
    for i in range(X.shape[0]):
        rk4_row(X, i, h[i], flight, out)
    return out


@inner("boolean(float64[::1], float64[::1], float64, float64)")
def uneventful_step(x: np.ndarray, xn: np.ndarray, R: float, floor_z: float) -> bool:
    """No table-plane, net-plane or floor crossing from state x to xn (each (9,)) [m].

    R is the ball radius, floor_z the floor's height [m].
    """
    z0, zn, y0, yn = x[2], xn[2], x[1], xn[1]
    table = z0 >= R and zn < R
    net = (y0 > 0.0) != (yn > 0.0) or (y0 < 0.0) != (yn < 0.0)
    return not (table or (net and y0 != 0.0) or zn < floor_z + R)


@inner(f"float64({ROW}, float64, float64, int64, float64, int64, {_F}, {ROW})")
def newton_row(x: np.ndarray, tau: float, step: float, axis: int, offset: float,
               iterations: int, coefficients: tuple, work: np.ndarray
               ) -> float:
    """The time [s] where x[axis] = offset, for one state x (1, 9), from the guess tau [s].

    Newton steps on the RK4 step to tau toward x[axis] = offset, each clipped to [0, step];
    row 0 of work: the state at the returned time.
    """
    tau = min(max(tau, 0.0), step)
    rk4_row(x, 0, tau, coefficients, work)
    for _ in range(iterations):
        value, slope = work[0, axis] - offset, work[0, axis + 3]
        delta = -value / slope if abs(slope) > 1e-9 else 0.0
        tau = min(max(tau + delta, 0.0), step)
        rk4_row(x, 0, tau, coefficients, work)
    return tau


@inner(f"float64({ROW}, {ROW}, float64, int64, {_F}, {ROW})")
def _net_height(x: np.ndarray, xn: np.ndarray, step: float, iterations: int,
                coefficients: tuple, work: np.ndarray) -> float:
    """Height [m] where the flight crosses y = 0 in the step from x to xn (each (1, 9))."""
    if iterations > 0:
        newton_row(x, step * x[0, 1] / (x[0, 1] - xn[0, 1]), step, 1, 0.0, iterations,
                   coefficients, work)
        return work[0, 2]
    rk4_row(x, 0, step * (-x[0, 1] / (xn[0, 1] - x[0, 1])), coefficients, work)
    return work[0, 2] + (-work[0, 1] / work[0, 4]) * work[0, 5]


@inner(f"float64({ROW}, {ROW}, float64, float64, int64, {_F}, {ROW}, float64[::1])")
def _landing(x: np.ndarray, xn: np.ndarray, step: float, radius: float, iterations: int,
             coefficients: tuple, work: np.ndarray,
             p_land: np.ndarray) -> float:
    """Time [s] from the step start where the flight reaches z = radius; p_land (3,) set."""
    g0, g1 = x[0, 2] - radius, xn[0, 2] - radius
    if iterations > 0:
        tau = newton_row(x, step * g0 / (g0 - g1), step, 2, radius, iterations, coefficients,
                         work)
        for k in range(3):
            p_land[k] = work[0, k]
        return tau
    tau = step * g0 / (x[0, 2] - xn[0, 2])
    rk4_row(x, 0, tau, coefficients, work)
    dt = (radius - work[0, 2]) / work[0, 5]
    for k in range(3):
        p_land[k] = work[0, k] + dt * work[0, k + 3]
    return tau + dt


@inner(f"int64({ROW}, int64, int64, float64, float64, int64, {_F}, boolean, float64[::1], "
       f"{ROW}, float64[::1], int64)")
def _fly_row(x: np.ndarray, first: int, last: int, step: float, radius: float,
             iterations: int, coefficients: tuple, land: bool,
             t_land: np.ndarray, p_land: np.ndarray, z_net: np.ndarray, row: int) -> int:
    """Steps first..last of one flight x (1, 9, advanced in place); the step it lands in.

    Records its net crossing and (``land``) its landing, where it stops; returns ``last``
    if it does not land.
    """
    xn = np.empty((1, 9))
    work = np.empty((1, 9))
    for i in range(first, last + 1):
        rk4_row(x, 0, step, coefficients, xn)
        if math.isnan(z_net[row]) and x[0, 1] < 0.0 and xn[0, 1] >= 0.0:
            z_net[row] = _net_height(x, xn, step, iterations, coefficients, work)
        hit = land and x[0, 2] >= radius and xn[0, 2] < radius
        if hit:
            t_land[row] = i * step + _landing(x, xn, step, radius, iterations, coefficients,
                                              work, p_land[row])
        for k in range(9):
            x[0, k] = xn[0, k]
        if hit:
            return i
    return last


@inner(f"void({ROW}, int64, int64, float64, int64, float64, int64, {_F}, {EVENTS})")
def events_rows(X: np.ndarray, first: int, end: int, step: float, n_steps: int, radius: float,
                newton_iterations: int, coefficients: tuple,
                events: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> None:
    """Rows first..end-1 of X (N, 9) flown, in place, until each lands (`fly_events_kernel`).

    ``events`` is (t_land (N,), p_land (N, 3), z_net (N,), landed (N,)): their events, NaN
    before they are found, and the step each landed in. A row's flight does not depend on
    the other rows'; `events_finish` then flies on those that landed before the last.
    """
    t_land, p_land, z_net, landed = events
    for row in range(first, end):
        landed[row] = _fly_row(X[row:row + 1], 0, n_steps - 1, step, radius, newton_iterations,
                               coefficients, True, t_land, p_land, z_net, row)


@inner(f"void({ROW}, float64, float64, int64, {_F}, {EVENTS})")
def events_finish(X: np.ndarray, step: float, radius: float, newton_iterations: int,
                  coefficients: tuple,
                  events: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> None:
    """Fly on the rows of `events_rows` that landed before the last without a net crossing.

    They fly to the last one's landing step, for their net crossing only.
    """
    t_land, p_land, z_net, landed = events
    n = X.shape[0]
    last = 0
    for row in range(n):  # (landed.max(): a loop compiles less)
        last = max(last, landed[row])
    for row in range(n):
        if landed[row] < last and math.isnan(z_net[row]):
            _fly_row(X[row:row + 1], landed[row] + 1, last, step, radius, newton_iterations,
                     coefficients, False, t_land, p_land, z_net, row)


@inner(f"{EVENTS}(int64)")
def new_events(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`events_rows`' record of n flights: no event yet (NaN), landed at step 0."""
    return (np.full(n, np.nan), np.full((n, 3), np.nan), np.full(n, np.nan),
            np.zeros(n, dtype=np.int64))


@numba.njit("Tuple((float64[::1], float64[:, ::1], float64[::1]))(float64[:, ::1], float64, "
            f"int64, float64, int64, {_F})", cache=True, nogil=True)
def fly_events_kernel(X0: np.ndarray, step: float, n_steps: int, radius: float,
                      newton_iterations: int, flight: tuple
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free flights of X0 (N, 9) to z = radius and through y = 0 (`fly_to_events`).

    A flight that has landed flies on (for its net crossing only) until the last of the batch
    lands or the steps run out (`events_rows`, then `events_finish`); ``flight`` as
    `derivative`'s.

    Returns:
        (t_land (N,) [s], p_land (N, 3) [m], z_net (N,) [m]); NaN where a flight has no such
        event.

    """
    X = X0.copy()
    events = new_events(X.shape[0])
    events_rows(X, 0, X.shape[0], step, n_steps, radius, newton_iterations, flight, events)
    events_finish(X, step, radius, newton_iterations, flight, events)
    return events[0], events[1], events[2]


@numba.njit("UniTuple(float64[::1], 2)(float64[::1], float64[::1], float64[::1], float64[::1], "
            "UniTuple(float64, 4), float64)", cache=True, nogil=True)
def rebound_kernel(v: np.ndarray, w: np.ndarray, n: np.ndarray, v_surface: np.ndarray,
                   contact: tuple, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The impulse rebound of one ball on a surface: (v', w') (3,) each [m/s, rad/s].

    Relative to the surface point's velocity v_surface (3,), normal n (3,) toward the ball.
    ``contact`` = (e0, e1 [s/m], mu, grip) (`pingpong.ball.contact_tuple`): the normal
    impulse gives v_n' = -e v_n with e = e0 - e1 |v_n| (clipped to [0, 1]); the tangential
    impulse opposes the contact point's slip s and would leave -grip s (grip 0: rolling;
    > 0: the elastic tangential rebound of grippy rubber, which reverses and adds spin),
    capped by Coulomb sliding mu J_n. A thin shell (I = 2/3 m r^2): an impulse j per unit mass
    changes the slip by 2.5 j and the spin by 1.5 r x j / r^2. Written per component (dot
    products summed as (x + z) + y, numpy einsum's order): no array expression to compile.
    """
    e0, e1, friction, grip = contact
    vx, vy, vz = v[0] - v_surface[0], v[1] - v_surface[1], v[2] - v_surface[2]
    rx, ry, rz = -radius * n[0], -radius * n[1], -radius * n[2]
    v_n = min((vx * n[0] + vz * n[2]) + vy * n[1], 0.0)
    e = min(max(e0 + e1 * v_n, 0.0), 1.0)  # (v_n <= 0: e0 - e1 |v_n|)
    j_n = -(1.0 + e) * v_n
    sx = vx + (w[1] * rz - w[2] * ry)  # the slip v_rel + w x r
    sy = vy + (w[2] * rx - w[0] * rz)
    sz = vz + (w[0] * ry - w[1] * rx)
    s_n = (sx * n[0] + sz * n[2]) + sy * n[1]
    sx, sy, sz = sx - s_n * n[0], sy - s_n * n[1], sz - s_n * n[2]
    slip_speed = math.sqrt((sx * sx + sz * sz) + sy * sy)
    j_t_mag = min(friction * j_n, (1.0 + grip) * slip_speed / 2.5)
    if slip_speed > 1e-12:
        jx = -j_t_mag * (sx / slip_speed)
        jy = -j_t_mag * (sy / slip_speed)
        jz = -j_t_mag * (sz / slip_speed)
    else:
        jx, jy, jz = -j_t_mag * 0.0, -j_t_mag * 0.0, -j_t_mag * 0.0
    k = 1.5 / radius**2
    v_new, w_new = np.empty(3), np.empty(3)
    v_new[0] = v[0] + j_n * n[0] + jx
    v_new[1] = v[1] + j_n * n[1] + jy
    v_new[2] = v[2] + j_n * n[2] + jz
    w_new[0] = w[0] + k * (ry * jz - rz * jy)
    w_new[1] = w[1] + k * (rz * jx - rx * jz)
    w_new[2] = w[2] + k * (rx * jy - ry * jx)
    return v_new, w_new


@inner("float64[::1](float64[:, ::1], float64[::1])")
def solve_kernel(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The solution x (n,) of A x = b, A (n, n): Gaussian elimination with partial pivoting.

    LAPACK ``gesv``'s method, written out for the small systems of the kernels (a Newton
    step): numba's ``np.linalg.solve`` and ``lstsq`` compile LAPACK's bindings and their error
    messages, several seconds. A zero pivot (A singular) gives NaN everywhere.
    """
    n = b.shape[0]
    M = np.empty((n, n + 1))  # [A | b]
    for i in range(n):
        for k in range(n):
            M[i, k] = A[i, k]
        M[i, n] = b[i]
    x = np.empty(n)
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(M[i, c]) > abs(M[p, c]):
                p = i
        if M[p, c] == 0.0:
            for i in range(n):
                x[i] = math.nan
            return x
        for k in range(c, n + 1):
            M[c, k], M[p, k] = M[p, k], M[c, k]
        for i in range(c + 1, n):
            f = M[i, c] / M[c, c]
            for k in range(c, n + 1):
                M[i, k] -= f * M[c, k]
    for i in range(n - 1, -1, -1):
        v = M[i, n]
        for k in range(i + 1, n):
            v -= M[i, k] * x[k]
        x[i] = v / M[i, i]
    return x
