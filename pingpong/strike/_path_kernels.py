"""Compiled kernels of the swing's knots (`pingpong.strike._paths`), float for float.

Each kernel performs the floating-point operations of the numpy code it replaces in the same
order (``np.linspace``, ``np.interp``, `sadmp.quintic` and its ``evaluate``, the arithmetic of
`sadmp.minimum_jerk` and `sadmp.slerp`), so the results are the same bytes; what numpy computes
with its own vectorised libraries (powers, arccos, sin, BLAS dot products) stays in numpy.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner

__all__ = ["approach_kernel", "clip_concat", "follow_through_kernel", "interp_rows",
           "replan_kernel", "slerp_args", "slerp_fill"]

_IN1 = "Array(float64, 1, 'A', readonly=True)"  # read-only (writable arrays pass too)
_IN2 = "Array(float64, 2, 'A', readonly=True)"
_POW = "float64, float64, float64, float64, float64"  # T, T**2, ..., T**5


@inner("float64[::1](float64, float64, int64)")
def _linspace(start: float, stop: float, num: int) -> np.ndarray:
    """``np.linspace(start, stop, num)`` for num >= 2, shape (num,)."""
    div = num - 1
    delta = stop - start
    step = delta / float(div)
    y = np.empty(num)
    if step == 0.0:  # numpy's denormal branch
        for i in range(num):
            y[i] = (float(i) / float(div)) * delta + start
    else:
        for i in range(num):
            y[i] = float(i) * step + start
    y[num - 1] = stop
    return y


@inner(f"void(float64, {_IN1}, {_IN2}, float64[::1])")
def _interp_into(x: float, xp: np.ndarray, fp: np.ndarray, out: np.ndarray) -> None:
    """``np.interp(x, xp, fp[:, k])`` for every column k into out (D,) (numpy's C loop)."""
    n = xp.shape[0]
    d = fp.shape[1]
    if n == 1:
        for k in range(d):
            out[k] = fp[0, k]
        return
    if math.isnan(x):
        for k in range(d):
            out[k] = x
        return
    if x > xp[n - 1]:
        j = n
    elif x < xp[0]:
        j = -1
    else:
        lo, hi = 0, n
        while lo < hi:
            mid = lo + ((hi - lo) >> 1)
            if x >= xp[mid]:
                lo = mid + 1
            else:
                hi = mid
        j = lo - 1
    for k in range(d):
        if j == -1:
            out[k] = fp[0, k]
        elif j >= n - 1:
            out[k] = fp[n - 1, k]
        elif xp[j] == x:
            out[k] = fp[j, k]
        else:
            slope = (fp[j + 1, k] - fp[j, k]) / (xp[j + 1] - xp[j])
            r = slope * (x - xp[j]) + fp[j, k]
            if math.isnan(r):
                r = slope * (x - xp[j + 1]) + fp[j + 1, k]
                if math.isnan(r) and fp[j, k] == fp[j + 1, k]:
                    r = fp[j, k]
            out[k] = r


@numba.njit(f"float64[:, ::1]({_IN1}, {_IN1}, {_IN2})", cache=True, nogil=True)
def interp_rows(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Column-wise ``np.interp``: x (K,), xp (T,) increasing, fp (T, D); shape (K, D)."""
    out = np.empty((x.shape[0], fp.shape[1]))
    for i in range(x.shape[0]):
        _interp_into(x[i], xp, fp, out[i])
    return out


@numba.njit(f"Tuple((float64[::1], float64[:, ::1]))(float64, float64, int64, {_IN1}, {_IN2})",
            cache=True, nogil=True)
def approach_kernel(t_first: float, t_S: float, num: int, t: np.ndarray, x: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``np.linspace(t_first, t_S, num)`` [s] and the rollout (t (T,), x (T, 3)) there (num, 3)."""
    times = _linspace(t_first, t_S, num)
    return times, interp_rows(times, t, x)


@inner(f"void(float64[:, ::1], {_IN1}, {_IN1}, {_IN1}, {_POW})")
def _quintic_rows(c: np.ndarray, p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, T: float,
                  T2: float, T3: float, T4: float, T5: float) -> None:
    """`sadmp.quintic` (p0, v0, 0) -> (p1, 0, 0) over T [s] into c (6, D); T2.. = T**2.. ."""
    for k in range(p0.shape[0]):
        c0, c1, c2 = p0[k], v0[k], 0.0 / 2.0
        dp = p1[k] - ((c0 + c1 * T) + c2 * T2)
        dv = 0.0 - (c1 + (2.0 * c2) * T)
        da = 0.0 - 2.0 * c2
        c[0, k], c[1, k], c[2, k] = c0, c1, c2
        c[3, k] = ((10.0 * dp - (4.0 * dv) * T) + (0.5 * da) * T2) / T3
        c[4, k] = ((-15.0 * dp + (7.0 * dv) * T) - da * T2) / T4
        c[5, k] = ((6.0 * dp - (3.0 * dv) * T) + (0.5 * da) * T2) / T5


@inner(f"float64[:, ::1](float64[:, ::1], {_IN1}, {_IN1}, float64)")
def _evaluate(c: np.ndarray, t: np.ndarray, p1: np.ndarray, T: float) -> np.ndarray:
    """``QuinticCoefficients.evaluate(t)[0]`` with end velocity 0: positions (K, D)."""
    p = np.empty((t.shape[0], c.shape[1]))
    for i in range(t.shape[0]):
        ti = t[i]
        s = ti if (ti < T or math.isnan(ti)) else T  # np.minimum
        for k in range(c.shape[1]):
            if ti > T:
                p[i, k] = p1[k] + 0.0 * (ti - T)
            else:
                p[i, k] = c[0, k] + s * (c[1, k] + s * (c[2, k] + s * (
                    c[3, k] + s * (c[4, k] + s * c[5, k]))))
    return p


@numba.njit(f"float64[:, ::1]({_IN1}, {_IN2}, {_IN1}, {_IN2}, {_IN1}, {_IN1}, {_POW})",
            cache=True, nogil=True)
def replan_kernel(times: np.ndarray, p_knots: np.ndarray, t_path: np.ndarray,
                  xd_path: np.ndarray, p_now: np.ndarray, v_now: np.ndarray, T: float,
                  T2: float, T3: float, T4: float, T5: float) -> np.ndarray:
    """`pingpong.strike.replan_correction`'s offsets (K, 3) [m]; T = times[-1] - times[0] [s].

    The quintic from (p_now - p_knots[0], v_now - the rollout's velocity (t_path (T,),
    xd_path (T, 3)) at times[0]) to rest at zero, evaluated at times (K,) - times[0].
    """
    v_path = np.empty(3)
    _interp_into(times[0], t_path, xd_path, v_path)
    p0 = np.empty(3)
    v0 = np.empty(3)
    for k in range(3):
        p0[k] = p_now[k] - p_knots[0, k]
        v0[k] = v_now[k] - v_path[k]
    c = np.empty((6, 3))
    zero = np.zeros(3)
    _quintic_rows(c, p0, v0, zero, T, T2, T3, T4, T5)
    t = np.empty(times.shape[0])
    for i in range(times.shape[0]):
        t[i] = times[i] - times[0]
    return _evaluate(c, t, zero, T)


@numba.njit(f"Tuple((float64[::1], float64[:, ::1]))(float64, float64, int64, {_IN1}, {_IN1}, "
            f"float64, float64, {_POW})", cache=True, nogil=True)
def follow_through_kernel(dt1: float, duration: float, n: int, p_goal: np.ndarray,
                          v: np.ndarray, travel_duration: float, pull_back: float, T: float,
                          T2: float, T3: float, T4: float, T5: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """`pingpong.strike.follow_through_knots`: times (n + 1,) [s], positions (n + 1, 3) [m].

    Times dt1, then ``np.linspace(dt1, duration, n + 1)[1:]``; the quintic from (p_goal (3,),
    v (3,)) to rest at p_goal + travel_duration v (x and z) - pull_back (y) over T [s].
    """
    times = _linspace(dt1, duration, n + 1)
    times[0] = dt1
    mask = (1.0, 0.0, 1.0)
    p_end = np.empty(3)
    for k in range(3):
        p_end[k] = (p_goal[k] + (travel_duration * v[k]) * mask[k]) - (pull_back if k == 1
                                                                        else 0.0)
    c = np.empty((6, 3))
    _quintic_rows(c, p_goal, v, p_end, T, T2, T3, T4, T5)
    return times, _evaluate(c, times, p_end, T)


@numba.njit(f"float64[::1]({_IN1}, {_IN1})", cache=True, nogil=True)
def clip_concat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.clip(np.concatenate((a, b)), 0.0, 1.0)`` (NaN stays NaN), shape (len(a) + len(b),)."""
    out = np.empty(a.shape[0] + b.shape[0])
    for i in range(out.shape[0]):
        x = a[i] if i < a.shape[0] else b[i - a.shape[0]]
        if not math.isnan(x):
            x = x if x > 0.0 else 0.0
            x = x if x < 1.0 else 1.0
        out[i] = x
    return out


@numba.njit(f"float64[::1]({_IN1}, {_IN1}, {_IN1}, int64, float64, float64)",
            cache=True, nogil=True)
def slerp_args(s3: np.ndarray, s4: np.ndarray, s5: np.ndarray, k: int, omega_a: float,
               omega_f: float) -> np.ndarray:
    """The sines' arguments of `pingpong.strike.normal_knots`' two slerps, shape (2 N + 2,).

    From the clipped phases' powers s**3, s**4, s**5 (N,) (the first k of the approach): the
    minimum-jerk fractions r (the approach's restarted at its first knot), then
    [(1 - r) omega, r omega] per slerp (approach with omega_a, then follow-through with
    omega_f) and [omega_a, omega_f] at the end.
    """
    n = s3.shape[0]
    m = np.empty(n)
    for i in range(n):
        m[i] = 10.0 * s3[i] - 15.0 * s4[i] + 6.0 * s5[i]
    den = 1.0 - m[0]
    if 1e-9 > den:  # max(1 - m[0], 1e-9)
        den = 1e-9
    out = np.empty(2 * n + 2)
    f = n - k
    for i in range(k):
        r = (m[i] - m[0]) / den
        out[i] = (1.0 - r) * omega_a
        out[k + i] = r * omega_a
    for j in range(f):
        r = m[k + j]
        out[2 * k + j] = (1.0 - r) * omega_f
        out[2 * k + f + j] = r * omega_f
    out[2 * n], out[2 * n + 1] = omega_a, omega_f
    return out


@numba.njit(f"void(float64[:, ::1], int64, {_IN1}, {_IN1}, {_IN1}, int64, int64, int64)",
            cache=True, nogil=True)
def slerp_fill(out: np.ndarray, row0: int, a: np.ndarray, b: np.ndarray, sines: np.ndarray,
               i0: int, n: int, i_omega: int) -> None:
    """out[row0 + i] = (sin((1 - s_i) w) a + sin(s_i w) b) / sin(w), i < n (`sadmp.slerp`).

    sines (.,) holds sin((1 - s_i) w) at i0 + i, sin(s_i w) at i0 + n + i and sin(w) at
    i_omega; a, b are the end vectors (3,); out is (R, 3).
    """
    den = sines[i_omega]
    for i in range(n):
        for k in range(a.shape[0]):
            out[row0 + i, k] = (sines[i0 + i] * a[k] + sines[i0 + n + i] * b[k]) / den
