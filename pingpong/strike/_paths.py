"""The paddle's Cartesian path of a swing: DMP rollout, knots, re-plan correction, face normals.

The swing is a moving-target DMP rollout from the swing start to the blade-centre goal p_WP*,
arriving with the paddle velocity v_WP_W at t_S (weights by the strike method). Its knots
``knot_dt`` apart end exactly at the goal; a re-plan adds a quintic correction that starts at the
current reference's paddle position and velocity and vanishes at t_S, so the reference stays
continuous in both. After the impact the paddle decelerates to rest in ``follow_through`` s on a
quintic (as in the demonstrations). The face normal turns from the current normal to n_W with
the swing's minimum-jerk timing, then part of the way back to the ready normal.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

import sadmp
from pingpong._compilation import inner
from pingpong.robot import Face
from sadmp import DMPSystem, StyleAdaptiveDMP
from sadmp.transformation import discretize, filter_start

from ._methods import StrikeMethod
from ._params import FollowThroughParams
from ._path_kernels import (
    approach_kernel,
    clip_concat,
    follow_through_kernel,
    interp_rows,
    replan_kernel,
    slerp_args,
    slerp_fill,
)

#: `sadmp.slerp`'s small angle [rad] (below it, and within it of pi, no sine formula).
_SLERP_SMALL_ANGLE = 1e-6

__all__ = ["DmpPath", "approach_knots", "dmp_path", "follow_through_knots", "normal_knots",
           "replan_correction"]


@dataclasses.dataclass(frozen=True)
class DmpPath:
    """A DMP rollout of the blade centre.

    Attributes:
        t: Times from the swing start, shape (T,) [s].
        x: Blade-centre positions, shape (T, 3) [m], W.
        xd: Their velocities, shape (T, 3) [m/s], W.

    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray

    def position(self, t: np.ndarray) -> np.ndarray:
        """Linear interpolation of the positions at times t (K,) [s], shape (K, 3) [m]."""
        return interp_rows(np.asarray(t, dtype=float).reshape(-1), self.t, self.x)

    def velocity(self, t: float) -> np.ndarray:
        """Linear interpolation of the velocity at time t [s], shape (3,) [m/s]."""
        return interp_rows(np.array([float(t)]), self.t, self.xd)[0]


def dmp_path(model: StyleAdaptiveDMP, method: StrikeMethod, p_goal_W: np.ndarray,
             v_goal_W: np.ndarray, x0: np.ndarray, tau: float, face: Face, dt_max: float,
             t_start: float = 0.0) -> DmpPath:
    """The swing's moving-target DMP rollout, on a grid that ends exactly at ``tau``.

    A moving-target model's rollout of a well-formed request runs in normalised time s = t/τ
    (`_moving_target_kernel`): τ²ë = −Ke − Dτė + Kr is e'' = −Ke − De' + Kr in s, so its exact
    discretisation, grid, phases and kernel bases depend on the number of steps n alone and
    are computed once per n (a re-plan after the swing starts has a new τ each time; in
    seconds it would discretise again). The positions are the rollout's in seconds
    (``model.system_.rollout``, sliced to t <= tau) to rounding, the velocities e'/τ. Anything
    else goes through the rollout itself (and its checks).

    Args:
        model: The strike model.
        method: The strike method (its weights for the goal).
        p_goal_W: Blade-centre goal, shape (3,) [m], W.
        v_goal_W: Paddle velocity at the goal, shape (3,) [m/s], W.
        x0: Blade centre at the swing start, shape (3,) [m], W.
        tau: Duration of the swing [s].
        face: The striking face.
        dt_max: Longest grid step [s].
        t_start: Time of the swing start [s] (added to the rollout's times).

    Returns:
        The rollout on [t_start, t_start + tau].

    Raises:
        SADMPError: A degenerate request (e.g. a NaN or a non-positive duration).

    """
    n = max(2, int(round(tau / dt_max)))
    w = method.weights(model, p_goal_W, face)
    system = model.system_
    rows = _kernel_rows(system, w, x0, p_goal_W, v_goal_W, tau, tau / n)
    if rows is None:
        r = system.rollout(w, x0, p_goal_W, tau, tau / n, goal_velocity=v_goal_W)
        t = r.t
        k = int(np.searchsorted(t, tau + 1e-9, side="right"))  # t increases: t <= tau + 1e-9
        return DmpPath(t[:k] + t_start, np.ascontiguousarray(r.x[:k]),
                       np.ascontiguousarray(r.xd[:k]))
    tau = float(tau)
    grid = system.grid(1.0, 1.0 / n)  # s_k = k/n (memoised per n, as the rest)
    disc = discretize(system.K, system.D, 1.0, 1.0 / n)
    f = system.forcing_rows(w[None], grid)  # (3, T)
    zero = np.zeros(system.n_dims)
    start = filter_start(disc, zero, zero, f[:, 0])
    t = grid.t  # (increasing: the samples <= 1 + 1e-9 are all of them, in practice)
    k = t.shape[0] if t[-1] <= 1.0 + 1e-9 else int(np.searchsorted(t, 1.0 + 1e-9, side="right"))
    x0_row, goal_row, v_goal_row = rows
    x, xd = _moving_target_kernel(f, start, disc.a, disc.b_e, disc.b_v, grid.t, x0_row,
                                  goal_row, v_goal_row * tau, 1.0, k)  # (velocities per unit s)
    xd /= tau
    return DmpPath(grid.t[:k] * tau + t_start, x, xd)


def _kernel_rows(system: DMPSystem, w: np.ndarray, x0: np.ndarray, goal: np.ndarray,
                 v_goal: np.ndarray, tau: float, dt: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(x0, goal, goal velocity) as float (D,) rows if `_moving_target_kernel` applies, else None.

    It applies to a moving-target system, weights (D, N_max), states (D,) and everything
    finite with tau and dt > 0; the rollout handles (or refuses, naming the argument) the rest.
    """
    if not system.final_velocity or not isinstance(w, np.ndarray) or w.dtype != np.float64:
        return None
    d = system.n_dims
    rows = (np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(goal, dtype=float),
            np.ascontiguousarray(v_goal, dtype=float))
    if (w.shape != (d, system.kernels.n_max) or rows[0].shape != (d,) or rows[1].shape != (d,)
            or rows[2].shape != (d,)):
        return None
    if not (math.isfinite(tau) and tau > 0.0 and math.isfinite(dt) and dt > 0.0
            and _all_finite(w, *rows)):
        return None
    return rows


def _all_finite(w: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    """Whether every entry of w (D, N) and of a, b, c (D,) is finite."""
    return bool(np.isfinite(w).all() and all(np.isfinite(v).all() for v in (a, b, c)))


@inner("UniTuple(float64, 2)(float64, float64, float64, float64, float64, float64, "
       "float64, float64)")
def _target_at(t: float, tau: float, p0: float, dp: float, v0T: float, v1T: float, p1: float,
               v1: float) -> tuple[float, float]:
    """The moving target g_m and its velocity at t [s] (`sadmp.transformation.quintic_mt`).

    The rest-to-(p1, v1) quintic over [0, tau], continued after tau at the velocity v1; dp =
    p1 - p0, v0T = v0 tau, v1T = v1 tau. The same operations in the same order as sadmp's basis
    (and so the same floats).
    """
    if t > tau:
        return p1 + v1 * (t - tau), v1
    s = t / tau
    s2 = s * s
    s3 = s * s * s
    h_p1 = s3 * (10.0 - 15.0 * s + 6.0 * s2)
    h_v0 = s * (1.0 - s2 * (6.0 - 8.0 * s + 3.0 * s2))
    h_v1 = s3 * (-4.0 + 7.0 * s - 3.0 * s2)
    one_minus = 1.0 - s
    dh_p1 = 30.0 * s2 * (one_minus * one_minus)
    dh_v0 = 1.0 - s2 * (18.0 - 32.0 * s + 15.0 * s2)
    dh_v1 = s2 * (-12.0 + 28.0 * s - 15.0 * s2)
    return (p0 + dp * h_p1 + v0T * h_v0 + v1T * h_v1,
            (dp * dh_p1 + v0T * dh_v0 + v1T * dh_v1) / tau)


_IN1 = "Array(float64, 1, 'C', readonly=True)"  # read-only (writable arrays pass too)
_IN2 = "Array(float64, 2, 'C', readonly=True)"


@numba.njit(f"UniTuple(float64[:, ::1], 2)({_IN2}, {_IN2}, {_IN1}, {_IN1}, {_IN1}, {_IN1}, "
            f"{_IN1}, {_IN1}, {_IN1}, float64, int64)", cache=True, nogil=True)
def _moving_target_kernel(f: np.ndarray, start: np.ndarray, a: np.ndarray, b_e: np.ndarray,
                          b_v: np.ndarray, t: np.ndarray, x0: np.ndarray, goal: np.ndarray,
                          v_goal: np.ndarray, tau: float, n_keep: int
                          ) -> tuple[np.ndarray, np.ndarray]:
    """The moving-target rollout's positions and velocities at the first ``n_keep`` samples.

    `sadmp.transformation.solve_stacked` from rest (scipy's lfilter recurrence, direct form II
    transposed with b = (1, 0, 0), then the numerators b_e, b_v) plus the moving target,
    operation for operation: the floats of ``DMPSystem.rollout`` on the same grid and
    discretisation. `dmp_path` runs it in normalised time (tau = 1, t = s, velocities per
    unit s).

    Args:
        f: Faded forcing terms, shape (D, T).
        start: The filter's (w_-1, w_-2) per DoF, shape (2, D) (`sadmp.transformation.
            filter_start`).
        a: The filter's denominator, shape (3,).
        b_e: Numerator of e, shape (3,).
        b_v: Numerator of de/dt, shape (3,).
        t: Grid times, shape (T,) [s].
        x0: Start positions, shape (D,).
        goal: Goal positions, shape (D,).
        v_goal: Goal velocities, shape (D,) [/s].
        tau: Duration [s].
        n_keep: Samples to return (<= T).

    Returns:
        (positions (n_keep, D), velocities (n_keep, D) [/s]).

    """
    n_dof = f.shape[0]
    x = np.empty((n_keep, n_dof))
    xd = np.empty((n_keep, n_dof))
    a1, a2 = a[1], a[2]
    for j in range(n_dof):
        w1, w2 = start[0, j], start[1, j]  # w_{k-1}, w_{k-2}
        z0 = -a1 * w1 - a2 * w2  # lfilter's initial state
        z1 = -a2 * w1
        dp, v0T, v1T = goal[j] - x0[j], 0.0 * tau, v_goal[j] * tau
        for k in range(n_keep):
            r = f[j, k]
            w0 = z0 + 1.0 * r
            z0 = z1 + r * 0.0 - w0 * a1
            z1 = r * 0.0 - w0 * a2
            e = w0 * b_e[0] + w1 * b_e[1] + w2 * b_e[2]
            ed = w0 * b_v[0] + w1 * b_v[1] + w2 * b_v[2]
            w2, w1 = w1, w0
            p, v = _target_at(t[k], tau, x0[j], dp, v0T, v1T, goal[j], v_goal[j])
            x[k, j] = p + e
            xd[k, j] = v + ed
    return x, xd


def approach_knots(path: DmpPath, t_first: float, t_S: float, knot_dt: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Knots from the spline start to the impact, at most ``knot_dt`` apart (at least 3).

    Args:
        path: The swing's rollout.
        t_first: Time of the first knot [s].
        t_S: Impact time [s].
        knot_dt: Longest time between knots [s].

    Returns:
        (times (K,) [s], blade-centre positions on the rollout (K, 3) [m]).

    """
    n = max(2, int(math.ceil((t_S - t_first) / knot_dt)))
    return approach_kernel(t_first, t_S, n + 1, path.t, path.x)


def replan_correction(times: np.ndarray, p_knots: np.ndarray, path: DmpPath, p_WP_now: np.ndarray,
                      v_WP_now: np.ndarray) -> np.ndarray:
    """Quintic offsets that move a re-plan's path onto the current reference at times[0].

    Args:
        times: Knot times from now to the impact, shape (K,) [s].
        p_knots: The new path's positions there, shape (K, 3) [m].
        path: The new rollout (its velocity now).
        p_WP_now: The current reference's blade centre, shape (3,) [m].
        v_WP_now: Its velocity, shape (3,) [m/s].

    Returns:
        Offsets, shape (K, 3) [m]: the reference's position and velocity now, zero offset,
        velocity and acceleration at the impact.

    """
    T = times[-1] - times[0]  # its powers as sadmp.quintic takes them
    return replan_kernel(times, p_knots, path.t, path.xd, p_WP_now, v_WP_now, T, T**2, T**3,
                         T**4, T**5)


def follow_through_knots(p_goal_W: np.ndarray, v_WP_W: np.ndarray, duration: float,
                         knot_dt: float, follow: FollowThroughParams
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Knots of the follow-through: the paddle from the impact to rest on a quintic.

    The first knot is ``knot_dt`` after the impact (it shapes the spline's velocity at t_S),
    the rest about twice as sparse (the arm decelerates).

    Args:
        p_goal_W: Blade centre at the impact, shape (3,) [m].
        v_WP_W: Paddle velocity at the impact, shape (3,) [m/s].
        duration: Length of the follow-through [s].
        knot_dt: Time between the approach's knots [s].
        follow: The follow-through's geometry.

    Returns:
        (times after the impact (F,) [s], blade-centre positions (F, 3) [m]).

    """
    dt1 = min(knot_dt, 0.5 * duration)
    n = max(1, int(math.ceil((duration - dt1) / (2.0 * knot_dt))))
    T = duration  # p_end = p_goal_W + travel T v_WP_W [1, 0, 1] - [0, pull_back, 0]
    return follow_through_kernel(dt1, duration, n, p_goal_W, v_WP_W, follow.travel * duration,
                                 follow.pull_back, T, T**2, T**3, T**4, T**5)


def normal_knots(n_first: np.ndarray, n_W: np.ndarray, n_ready: np.ndarray,
                 phase_approach: np.ndarray, phase_follow: np.ndarray, normal_return: float
                 ) -> np.ndarray:
    """Face normals at the knots of the approach and of the follow-through.

    The floats of `sadmp.minimum_jerk` and `sadmp.slerp`: numpy computes the dot products,
    powers, arccos and sines (batched), the kernels of `._path_kernels` the arithmetic around
    them; the small-angle and opposite-normal cases go through sadmp itself.

    Args:
        n_first: Face normal at the first knot (unit), shape (3,).
        n_W: Required normal at the impact (unit), shape (3,).
        n_ready: The face's normal in the ready posture (unit), shape (3,).
        phase_approach: Swing phase of the approach knots, (t - t_start) / tau, shape (K,).
        phase_follow: Phase of the follow-through knots, time after the impact / its length,
            shape (F,).
        normal_return: Fraction of the way back from n_W to n_ready at the end [-].

    Returns:
        Unit normals, shape (K + F, 3): slerp n_first -> n_W with the swing's minimum-jerk
        timing (restarted at the first knot), then n_W -> the end normal.

    """
    k = len(phase_approach)
    omegas = [_clip_dot(n_W, n_ready), _clip_dot(n_first, n_W)]
    omega_end, omega_a = (float(w) for w in np.arccos(np.array(omegas)))
    if k == 0 or not (_regular(omega_end) and _regular(omega_a)):
        return _normal_knots_numpy(n_first, n_W, n_ready, phase_approach, phase_follow,
                                   normal_return)
    w = normal_return * omega_end
    n_end = np.empty((1, 3))
    slerp_fill(n_end, 0, n_W, n_ready, np.sin(np.array([(1.0 - normal_return) * omega_end, w,
                                                       omega_end])), 0, 1, 2)
    omega_f = float(np.arccos(_clip_dot(n_W, n_end[0])))
    if not _regular(omega_f):
        return _normal_knots_numpy(n_first, n_W, n_ready, phase_approach, phase_follow,
                                   normal_return)
    s = clip_concat(phase_approach, phase_follow)
    sines = np.sin(slerp_args(s**3, s**4, s**5, k, omega_a, omega_f))
    n = len(s)
    out = np.empty((n, 3))
    slerp_fill(out, 0, n_first, n_W, sines, 0, k, 2 * n)
    slerp_fill(out, k, n_W, n_end[0], sines, 2 * k, n - k, 2 * n + 1)
    return out


def _clip_dot(a: np.ndarray, b: np.ndarray) -> float:
    """``np.clip(a @ b, -1.0, 1.0)`` of vectors (D,) (NaN stays NaN), as `sadmp.slerp` has it."""
    d = float(a @ b)
    return d if d != d else min(max(d, -1.0), 1.0)


def _regular(omega: float) -> bool:
    """Whether `sadmp.slerp` takes its sine formula at the angle omega [rad] (else nlerp/raise)."""
    return _SLERP_SMALL_ANGLE <= omega <= math.pi - _SLERP_SMALL_ANGLE


def _normal_knots_numpy(n_first: np.ndarray, n_W: np.ndarray, n_ready: np.ndarray,
                        phase_approach: np.ndarray, phase_follow: np.ndarray,
                        normal_return: float) -> np.ndarray:
    """`normal_knots` in numpy and `sadmp.slerp` (its small-angle and opposite cases)."""
    m = sadmp.minimum_jerk(phase_approach)
    s = (m - m[0]) / max(1.0 - m[0], 1e-9)
    n_end = sadmp.slerp(n_W, n_ready, normal_return)[0]
    return np.vstack([sadmp.slerp(n_first, n_W, s),
                      sadmp.slerp(n_W, n_end, sadmp.minimum_jerk(phase_follow))])
