"""A cubic Hermite spline evaluated by compiled kernels: the planner's joint spline.

Drake's ``PiecewisePolynomial`` builds one general polynomial object per segment and joint.
``python tests/benchmarks/bench_kernels.py --count 3``: the planner's C2 spline of a swing
(`pingpong.robot.joint_spline`) is built in 110 us, Drake's
``CubicWithContinuousSecondDerivatives`` of the same knots in 821 us (27 splines a rally ball:
19 ms saved, and 0.7 ms of each plan's 2 ms budget); evaluated from Python at a stop's nine
plant steps it costs 98 us against Drake's 38 us (the dispatch of nine compiled calls), 8 ms a
ball more. `HermiteSpline` keeps the segments' coefficients in one array and evaluates q,
q-dot and q-double-dot in one compiled call. It offers
the part of ``PiecewisePolynomial``'s interface the planner and its tests use (same names,
shapes and extrapolation), and `HermiteSpline.to_drake` gives the Drake trajectory where a
Drake system needs one (a ``TrajectorySource``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numba
import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from pingpong._compilation import inner

__all__ = ["HermiteSpline"]


@numba.njit("float64[:, :, ::1](float64[::1], float64[:, ::1], float64[:, ::1])", cache=True,
            nogil=True)
def _coefficients(t: np.ndarray, Y: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Per segment k the local cubic's coefficients c0..c3 in s = t - t_k, shape (K-1, 4, n)."""
    K, n = Y.shape
    c = np.empty((K - 1, 4, n))
    for k in range(K - 1):
        h = t[k + 1] - t[k]
        for j in range(n):
            slope = (Y[k + 1, j] - Y[k, j]) / h
            c[k, 0, j] = Y[k, j]
            c[k, 1, j] = M[k, j]
            c[k, 2, j] = (3.0 * slope - 2.0 * M[k, j] - M[k + 1, j]) / h
            c[k, 3, j] = (M[k, j] + M[k + 1, j] - 2.0 * slope) / (h * h)
    return c


def _increasing(t: np.ndarray) -> bool:
    """Whether t (K,) strictly increases (a NaN fails)."""
    return bool(np.all(np.diff(t) > 0.0))


@inner("int64(float64[::1], float64)")
def _segment(t: np.ndarray, x: float) -> int:
    """The segment of time x: k with t_k <= x < t_k+1, clamped to the first and last one."""
    last = t.shape[0] - 2
    lo, hi = 0, last
    while lo < hi:  # the largest k in [0, last] with t_k <= x (0 if none)
        mid = (lo + hi + 1) // 2
        if t[mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    return lo


@numba.njit("void(float64[::1], float64[:, :, ::1], float64, int64, float64[::1])", cache=True,
            nogil=True)
def _evaluate(t: np.ndarray, c: np.ndarray, x: float, orders: int, out: np.ndarray) -> None:
    """The spline (and its first ``orders`` derivatives) at x, stacked in out (n (orders + 1),)."""
    x = min(max(x, t[0]), t[t.shape[0] - 1])  # (Drake evaluates at the nearest end)
    k = _segment(t, x)
    s = x - t[k]
    n = c.shape[2]
    for j in range(n):
        c0, c1, c2, c3 = c[k, 0, j], c[k, 1, j], c[k, 2, j], c[k, 3, j]
        out[j] = ((c3 * s + c2) * s + c1) * s + c0
        if orders >= 1:
            out[n + j] = (3.0 * c3 * s + 2.0 * c2) * s + c1
        if orders >= 2:
            out[2 * n + j] = 6.0 * c3 * s + 2.0 * c2


#: The compiled evaluation of a spline's breaks and coefficients, for other kernels.


@numba.njit("float64[:, ::1](float64[::1], float64[:, :, ::1], float64[::1], int64)",
            cache=True, nogil=True)
def _evaluate_many(t: np.ndarray, c: np.ndarray, x: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th derivative at each time x (M,), shape (n, M)."""
    n = c.shape[2]
    out = np.empty((n, x.shape[0]))
    row = np.empty(3 * n)
    for i in range(x.shape[0]):
        _evaluate(t, c, x[i], order, row)
        for j in range(n):  # (elementwise: a slice assignment compiles numba's error message)
            out[j, i] = row[order * n + j]
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class HermiteSpline:
    """A piecewise cubic through values with given slopes at its breaks (n rows).

    Outside [start_time, end_time] it is evaluated at the nearer end, like Drake's
    ``PiecewisePolynomial``.

    Attributes:
        breaks: Break times, strictly increasing, shape (K,) [s], K >= 2.
        values: The spline's values at the breaks, shape (K, n).
        slopes: Its first derivatives there, shape (K, n) [/s].
        coefficients: Segment k's local cubic c0 + c1 s + c2 s^2 + c3 s^3 (s = t - t_k),
            shape (K - 1, 4, n) (computed from the above).

    """

    breaks: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    coefficients: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        t = np.array(self.breaks, dtype=float, order="C")
        Y = np.array(self.values, dtype=float, order="C")
        M = np.array(self.slopes, dtype=float, order="C")
        if t.ndim != 1 or t.shape[0] < 2 or not _increasing(t):
            raise ValueError(f"HermiteSpline: breaks must be strictly increasing, >= 2 of them, "
                             f"got {t}")
        if Y.ndim != 2 or Y.shape[0] != t.shape[0] or M.shape != Y.shape:
            raise ValueError(f"HermiteSpline: values and slopes must be ({t.shape[0]}, n), got "
                             f"{Y.shape} and {M.shape}")
        for name, a in (("breaks", t), ("values", Y), ("slopes", M)):  # (own copies)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "coefficients", _coefficients(t, Y, M))

    def rows(self) -> int:
        """Number of rows n (joints)."""
        return self.values.shape[1]

    def start_time(self) -> float:
        """First break [s]."""
        return float(self.breaks[0])

    def end_time(self) -> float:
        """Last break [s]."""
        return float(self.breaks[-1])

    def value(self, t: float) -> np.ndarray:
        """The spline at time t [s], shape (n, 1)."""
        return self.EvalDerivative(t, 0)

    def EvalDerivative(self, t: float, derivative_order: int = 1) -> np.ndarray:  # noqa: N802
        """Its ``derivative_order``-th derivative (0, 1 or 2) at time t [s], shape (n, 1)."""
        order = int(derivative_order)
        if order not in (0, 1, 2):
            raise ValueError(f"HermiteSpline: derivative_order must be 0, 1 or 2, got "
                             f"{derivative_order}")
        n = self.rows()
        out = np.empty(3 * n)
        _evaluate(self.breaks, self.coefficients, float(t), order, out)
        return out[order * n:(order + 1) * n].reshape(n, 1)

    def vector_values(self, times: Sequence[float] | np.ndarray) -> np.ndarray:
        """The spline at each of the times (M,) [s], shape (n, M)."""
        x = np.array(times, dtype=float, order="C").reshape(-1)
        return _evaluate_many(self.breaks, self.coefficients, x, 0)


    def reference(self, t: float) -> np.ndarray:
        """[q, q-dot, q-double-dot] at time t [s], shape (3 n,)."""
        out = np.empty(3 * self.rows())
        _evaluate(self.breaks, self.coefficients, float(t), 2, out)
        return out

    def to_drake(self) -> PiecewisePolynomial:
        """The same spline as Drake's ``PiecewisePolynomial.CubicHermite`` (e.g. for a source)."""
        return PiecewisePolynomial.CubicHermite(self.breaks, self.values.T, self.slopes.T)
