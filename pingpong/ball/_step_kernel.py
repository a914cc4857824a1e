"""The ball's common period in one compiled call: flight clear of everything (numba).

`pingpong.ball.BallSystem` advances its state by one period (the plant's step) with sub-steps
of `pingpong.ball.advance`. In most periods nothing happens: each sub-step is an uneventful
flight (no table, net or floor crossing: `uneventful_step`, the test `advance` itself uses)
and the paddle cannot touch the ball, so `advance` returns its RK4 step unchanged. This
kernel does those sub-steps in one call, with the same RK4 row and the same crossing test in
the same floating-point order (the same bits), and gives up as soon as a sub-step may not be
uneventful; the caller then runs the Python `advance` for the whole period, which stays the
reference.

The paddle tests are conservative: `advance` computes the blade's reach (``math.dist``,
norms) and its plane's distance (rotation matrices) with other roundings than the plain
sums here, so each test decides only with a margin (``REACH_MARGIN`` relative to the terms)
that dominates those rounding differences by orders of magnitude: a sub-step called clear
is one where the reference's own tests (``_out_of_reach``, then the swept blade test's early
returns) find no contact. The signatures are given, so the kernels are compiled (or loaded
from numba's cache) when `pingpong.ball` is imported.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._kernels import rk4_row, uneventful_step
from ._table import FLOOR_Z

__all__ = ["REACH_MARGIN", "blade_clear", "free_flight_kernel", "paddle_far"]

#: Relative margin of the conservative reach test: far above the ~1e-15 relative difference
#: between plain sums of squares and ``math.dist`` / ``math.hypot`` / ``np.linalg.norm``.
REACH_MARGIN: float = 1e-9

# A read-only contiguous vector (the context's state and the ports' values are read-only
# views); writable arrays are accepted too.
_VEC = "Array(float64, 1, 'C', readonly=True)"
_MAT = "Array(float64, 2, 'A', readonly=True)"  # any layout: Drake's matrices are Fortran's


@numba.njit(f"boolean({_VEC}, {_VEC}, {_VEC}, float64, float64, float64)", cache=True,
            nogil=True)
def paddle_far(x: np.ndarray, p_WP: np.ndarray, v_WP_W: np.ndarray, dt0: float, h: float,
               reach: float) -> bool:
    """Whether ball x stays clearly farther than ``reach`` [m] from the blade centre in a step.

    The bound of `pingpong.ball.advance`'s reach test (the centres' relative speed and
    1000 m/s^2 for the ball's acceleration over the step h [s]), with the paddle origin
    ``p_WP`` (3,) [m] moved by ``v_WP_W`` (3,) [m/s] for ``dt0`` [s] as there, required to
    clear ``reach + 1e-3`` by ``REACH_MARGIN`` times the terms: True implies the reference
    test's True. Any NaN or overflow gives False.

    Args:
        x: Ball state [p, v, w], shape (9,) or longer [m, m/s, rad/s].
        p_WP: Paddle origin at the sample time, shape (3,) [m].
        v_WP_W: Paddle origin's velocity, shape (3,) [m/s].
        dt0: Time from the sample to the step start [s].
        h: Step [s].
        reach: Ball radius plus blade radius [m].

    Returns:
        True if the paddle provably cannot touch the ball in the step.
    """
    dx = x[0] - (p_WP[0] + v_WP_W[0] * dt0)
    dy = x[1] - (p_WP[1] + v_WP_W[1] * dt0)
    dz = x[2] - (p_WP[2] + v_WP_W[2] * dt0)
    gap = math.sqrt(dx * dx + dy * dy + dz * dz)
    speed = (math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
             + math.sqrt(v_WP_W[0] * v_WP_W[0] + v_WP_W[1] * v_WP_W[1]
                         + v_WP_W[2] * v_WP_W[2]))
    bound = gap - speed * h - 500.0 * h * h
    return bound > reach + 1e-3 + REACH_MARGIN * (1.0 + gap + speed * h)


@numba.njit(cache=True, nogil=True)
def _blade_distance(x: np.ndarray, p_WP: np.ndarray, v_WP_W: np.ndarray, R_WP: np.ndarray,
                    w_WP_W: np.ndarray, s: float) -> tuple[float, float]:
    """Signed distance [m] of the centre of x from the blade plane s [s] after the sample.

    The blade moved with constant spatial velocity as `advance`'s (Rodrigues' rotation of
    its normal, column 2 of R_WP (3, 3)); with the margin [m] that bounds the difference
    from the reference's value (``REACH_MARGIN`` times 1 plus the 1-norm of the offset).
    """
    nx, ny, nz = R_WP[0, 2], R_WP[1, 2], R_WP[2, 2]
    w_norm = math.sqrt(w_WP_W[0] * w_WP_W[0] + w_WP_W[1] * w_WP_W[1] + w_WP_W[2] * w_WP_W[2])
    angle = w_norm * s
    if angle >= 1e-12:
        kx, ky, kz = w_WP_W[0] / w_norm, w_WP_W[1] / w_norm, w_WP_W[2] / w_norm
        ax, ay, az = ky * nz - kz * ny, kz * nx - kx * nz, kx * ny - ky * nx  # k x n
        bx, by, bz = ky * az - kz * ay, kz * ax - kx * az, kx * ay - ky * ax  # k x (k x n)
        sin_a, cos_a = math.sin(angle), 1.0 - math.cos(angle)
        nx, ny, nz = (nx + sin_a * ax + cos_a * bx, ny + sin_a * ay + cos_a * by,
                      nz + sin_a * az + cos_a * bz)
    dx = x[0] - (p_WP[0] + v_WP_W[0] * s)
    dy = x[1] - (p_WP[1] + v_WP_W[1] * s)
    dz = x[2] - (p_WP[2] + v_WP_W[2] * s)
    return (nx * dx + ny * dy + nz * dz,
            REACH_MARGIN * (1.0 + abs(dx) + abs(dy) + abs(dz)))


@numba.njit(f"boolean({_VEC}, {_VEC}, {_VEC}, {_VEC}, {_MAT}, {_VEC}, float64, float64, "
            "float64)", cache=True, nogil=True)
def blade_clear(x: np.ndarray, xn: np.ndarray, p_WP: np.ndarray, v_WP_W: np.ndarray,
                R_WP: np.ndarray, w_WP_W: np.ndarray, dt0: float, h: float,
                radius: float) -> bool:
    """Whether `advance`'s swept blade test provably finds no contact in a step x -> xn.

    The test returns the flight unchanged if the ball already overlaps the blade plane at
    the step start (``|d0| < radius (1 - 1e-9)``), or if it is still on its side of the
    plane by its radius at the end (``side d1 - radius >= 0``); each decided here only
    with the margin of `_blade_distance` to spare (NaN: False).

    Args:
        x: Ball state at the step start, shape (9,) or longer [m, m/s, rad/s].
        xn: Its flight to the step end, the same shape.
        p_WP: Paddle origin at the sample time, shape (3,) [m].
        v_WP_W: Its velocity, shape (3,) [m/s].
        R_WP: Paddle rotation at the sample time, shape (3, 3).
        w_WP_W: Its angular velocity, shape (3,) [rad/s].
        dt0: Time from the sample to the step start [s].
        h: Step [s].
        radius: Ball radius [m].

    Returns:
        True if the reference finds no contact (the step's flight is its result).
    """
    d0, m0 = _blade_distance(x, p_WP, v_WP_W, R_WP, w_WP_W, dt0)
    inner = radius * (1.0 - 1e-9)
    if abs(d0) < inner - m0:
        return True
    if not abs(d0) >= inner + m0:
        return False
    d1, m1 = _blade_distance(xn, p_WP, v_WP_W, R_WP, w_WP_W, dt0 + h)
    side = 1.0 if d0 > 0.0 else -1.0
    return side * d1 - radius >= m1


@numba.njit(f"float64[::1]({_VEC}, int64, float64, UniTuple(float64, 5), int64, {_VEC}, "
            f"{_VEC}, {_MAT}, {_VEC})", cache=True, nogil=True)
def free_flight_kernel(xd: np.ndarray, n_sub: int, h: float, phys: tuple, paddle: int,
                       p_WP: np.ndarray, v_WP_W: np.ndarray, R_WP: np.ndarray,
                       w_WP_W: np.ndarray) -> np.ndarray:
    """One period of a moving ball as ``n_sub`` uneventful sub-steps of h [s], if they are.

    Sub-step j is the RK4 step of `pingpong.ball.advance` followed by its `uneventful_step`
    test and, with a paddle, the reach test `paddle_far` at ``dt0 = j h`` (and, for
    ``paddle == 2``, where that fails, the blade-plane test `blade_clear`).

    Args:
        xd: The ball's discrete state [p, v, w, moving flag], shape (10,) (moving).
        n_sub: Sub-steps of the period.
        h: Sub-step [s].
        phys: (k_magnus, k_drag [1/m], gravity [m/s^2], ball radius [m], blade radius [m]).
        paddle: 0: no paddle (the paddle arrays are ignored); 1: the reach test only
            (R_WP and w_WP_W ignored); 2: the reach test, then the blade-plane test.
        p_WP: Paddle origin at the period start, shape (3,) [m].
        v_WP_W: Its velocity, shape (3,) [m/s].
        R_WP: Its rotation, shape (3, 3).
        w_WP_W: Its angular velocity, shape (3,) [rad/s].

    Returns:
        The state after the period [p, v, w, 1.0], shape (10,); or shape (0,) when a sub-step
        may touch the table, net, floor or paddle (the caller runs `advance` instead).
    """
    k_magnus, kd, g, R, blade_radius = phys
    x = np.empty((1, 9))
    xn = np.empty((1, 9))
    for k in range(9):
        x[0, k] = xd[k]
    for j in range(n_sub):
        rk4_row(x, 0, h, k_magnus, kd, g, xn)
        if not uneventful_step(x[0], xn[0], R, FLOOR_Z):
            return np.empty(0)
        if paddle > 0 and not paddle_far(x[0], p_WP, v_WP_W, j * h, h, R + blade_radius):
            if paddle == 1 or not blade_clear(x[0], xn[0], p_WP, v_WP_W, R_WP, w_WP_W,
                                              j * h, h, R):
                return np.empty(0)
        x, xn = xn, x
    out = np.empty(10)
    for k in range(9):
        out[k] = x[0, k]
    out[9] = 1.0
    return out
