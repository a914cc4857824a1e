"""One ball's flight, with the table, net and floor, through planes y = const (a numba kernel).

The flight is the steps of `pingpong.ball._step_kernel.step_row` (the ball's one step, as the
simulation flies it); each plane's crossing is located by one Newton step from the step start,
or by a backward search from the step end when the ball bounced in that step. Its signature
is given, so it is compiled (or loaded from numba's cache) when `pingpong.ball` is imported.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

from ._kernels import FLIGHT, ROW, newton_row, rk4_row
from ._step_kernel import sign as _sign
from ._step_kernel import step_row

__all__ = ["planes_kernel", "planes_rows_kernel"]

# The kernels' signature: (valid, t, X, bounced, n_bounces) from (flights, ys, step, n_steps,
# require_bounce, phys); the flights are one state (9,) or one per plane (N, 9).
_CROSSINGS = "Tuple((boolean[::1], float64[::1], float64[:, ::1], boolean[::1], int64[::1]))"
_ARGS = "float64[::1], float64, int64, boolean, UniTuple(float64, 16))"
_SCRATCH = f"Tuple((boolean[::1], {ROW}, {ROW}, {ROW}, {ROW}))"  # pending (n,), four (1, 9) rows


@inner(f"float64({ROW}, {ROW}, float64, float64, float64, float64, float64, boolean, {FLIGHT}, "
       f"{ROW})")
def _locate(x: np.ndarray, xn: np.ndarray, y: float, t: float, step: float, tau_bounce: float,
            y_bounce: float, forward: bool, coefficients: tuple, out: np.ndarray) -> float:
    """The crossing of y = y in the step from t [s]: its time [s]; row 0 of out its state.

    ``forward``: one Newton step from the step start. Else the ball bounced ``tau_bounce`` [s]
    into the step, at y = ``y_bounce`` [m]: a crossing before the bounce is one Newton step
    from the step start within [0, tau_bounce]; one after it a backward search of three steps
    from the step end, each clipped to the part after the bounce (a ball slow along y after
    the bounce was otherwise searched seconds outside the step).
    """
    g0 = x[0, 1] - y
    if forward:
        g1 = xn[0, 1] - y
        tau = newton_row(x, step * g0 / (g0 - g1), step, 1, y, 1, coefficients, out)
        return t + tau
    gb = y_bounce - y
    if _sign(g0) != _sign(gb):
        tau = newton_row(x, tau_bounce * g0 / (g0 - gb), tau_bounce, 1, y, 1, coefficients, out)
        return t + tau
    span = step - tau_bounce
    back = 0.0
    for j in range(9):
        out[0, j] = xn[0, j]
    for _ in range(3):
        slope = out[0, 4]
        delta = (out[0, 1] - y) / slope if abs(slope) > 1e-9 else 0.0
        back = min(max(back + delta, 0.0), span)
        rk4_row(xn, 0, -back, coefficients, out)
    return t + step - back


@inner(f"void(float64[::1], float64[::1], float64, int64, boolean, UniTuple(float64, 16), "
       f"{_CROSSINGS}, {_SCRATCH})")
def _planes_into(x0: np.ndarray, ys: np.ndarray, step: float, n_steps: int,
                 require_bounce: bool, phys: tuple, crossings: tuple, scratch: tuple) -> None:
    """`planes_kernel` writing into ``crossings``, its five outputs before any crossing.

    (None valid, NaN times.) ``scratch`` (pending (n,) and four (1, 9) rows) is written
    before it is read.
    """
    valid, t_cross, X_cross, bounced, n_bounces = crossings
    pending, x, xn, work, out = scratch
    ev = np.empty(6)
    n = ys.shape[0]
    for k in range(n):
        pending[k] = True
    coefficients = phys[0:7]
    for j in range(9):
        x[0, j] = x0[j]
    alive, any_bounce, t = True, False, 0.0
    for _ in range(n_steps):
        was_alive = alive
        alive = step_row(x, step, phys, xn, work, ev)
        bounce_now, y_bounce = not math.isnan(ev[0]), ev[2]
        bounced_before = any_bounce
        if bounce_now:
            any_bounce = True
        forward = not bounce_now or (was_alive and not alive)
        for k in range(n):
            g0, g1 = x[0, 1] - ys[k], xn[0, 1] - ys[k]
            crosses = pending[k] and _sign(g0) != _sign(g1) and g0 != 0.0
            # (crossed in this step before its bounce: the bounce comes after the crossing)
            early = crosses and not forward and _sign(g0) != _sign(y_bounce - ys[k])
            if bounce_now and pending[k] and y_bounce < 0.0 and not early:
                n_bounces[k] += 1
            if crosses:
                t_cross[k] = _locate(x, xn, ys[k], t, step, ev[0], ev[2], forward,
                                     coefficients, out)
                for j in range(9):
                    X_cross[k, j] = out[0, j]
                pending[k] = False
                bounced[k] = bounced_before or (bounce_now and not early)
                valid[k] = bounced[k] or not require_bounce
            elif pending[k] and any_bounce:
                bounced[k] = True
        for j in range(9):
            x[0, j] = xn[0, j]
        t += step
        left = False  # (per element: numba's any() and slice fills compile more)
        for k in range(n):
            pending[k] = pending[k] and alive
            left = left or pending[k]
        if not left:
            break
    for k in range(n):
        if not valid[k]:
            t_cross[k] = np.nan
            for j in range(9):
                X_cross[k, j] = np.nan


@numba.njit(f"{_CROSSINGS}(float64[:, ::1], {_ARGS}", cache=True, nogil=True)
def _crossings_kernel(X0: np.ndarray, ys: np.ndarray, step: float, n_steps: int,
                      require_bounce: bool, phys: tuple
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`planes_kernel` (X0 of one row (1, 9)) or `planes_rows_kernel` (X0 (N, 9), N planes)."""
    n = ys.shape[0]
    crossings = (np.zeros(n, dtype=np.bool_), np.full(n, np.nan), np.full((n, 9), np.nan),
                 np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.int64))
    one_flight = X0.shape[0] == 1
    scratch = (np.ones(n if one_flight else 1, dtype=np.bool_), np.empty((1, 9)),
               np.empty((1, 9)), np.empty((1, 9)), np.empty((1, 9)))
    if one_flight:
        _planes_into(X0[0], ys, step, n_steps, require_bounce, phys, crossings, scratch)
        return crossings
    valid, t_cross, X_cross, bounced, n_bounces = crossings
    for k in range(n):
        _planes_into(X0[k], ys[k:k + 1], step, n_steps, require_bounce, phys,
                     (valid[k:k + 1], t_cross[k:k + 1], X_cross[k:k + 1], bounced[k:k + 1],
                      n_bounces[k:k + 1]), scratch)
    return crossings


def planes_kernel(x0: np.ndarray, ys: np.ndarray, step: float, n_steps: int,
                  require_bounce: bool, phys: tuple
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One flight from x0 (9,) through the planes y = ys (n,) (`cross_plane`'s outputs).

    ``phys``: `pingpong.ball.ball_phys`; x0 and ys float64 C-contiguous. Returns (valid (n,),
    t (n,) [s], X (n, 9) at the crossings, bounced (n,): a table bounce before the crossing,
    n_bounces (n,): bounces on the robot's half (y < 0) before it); t and X NaN where not
    valid.
    """
    return _crossings_kernel(x0.reshape(1, 9), ys, step, n_steps, require_bounce, phys)


def planes_rows_kernel(X0: np.ndarray, ys: np.ndarray, step: float, n_steps: int,
                       require_bounce: bool, phys: tuple
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`planes_kernel` of each flight X0[k] (N, 9) through its own plane y = ys[k] (N,).

    The outputs are `planes_kernel`'s, one row per flight (each flight written in place, one
    scratch for all). N = 1 is `planes_kernel`'s flight (the same steps).
    """
    return _crossings_kernel(X0, ys, step, n_steps, require_bounce, phys)
