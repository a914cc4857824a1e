"""Footwork: moves of the stepping base's axes, and the stance of a strike.

Each prismatic axis moves as a double integrator with |v| <= v_max and |a| <= a_max, and comes
to rest at its target: the time-optimal profile accelerates at a_max toward the target (after
braking if it was moving away), coasts at v_max if it gets there, and brakes at a_max
(piecewise-constant acceleration; the inverse-dynamics controller feeds it forward). A
stance's move is the same profile at the least acceleration that still brings the axis to
rest by its deadline (`gentlest_motion`): the arm rides on the base, and every m/s^2 of the
base is torque its shoulder must add (over 100 rally balls the commanded torque exceeded a
limit on 38 % of the balls against 43 % with time-optimal moves, hits and returns per ball
unchanged).

The stance of a strike is the base offset b (x, y of W, from the nominal stance) that puts the
striking point p_WS at the chosen face's comfortable point c_face of the robot (forehand in
front of the right shoulder, backhand in front of the chest): b = p_WS - c_face, within the
axes' ranges and what they reach at rest by ``settle_time`` before the impact. The arm covers
the rest (the relative goal p_WS - b is where SADMP blends).

With a lean (`pingpong.robot.LeanGeometry`) the trunk leans only as far as the arm needs: for
the forward part of what the step leaves of the desired stance, beyond what the arm covers
itself (the box's front less ``LEAN_MARGIN``, in front of the comfortable point: `lean_slack`),
theta = asin(d_f / h) (upright below ``LEAN_DEADBAND``),
within the lean's range and what it reaches at rest by the same deadline (`lean_angle`); its
move is the same gentlest profile, in radians. The arm's mount then stands at
b + offset(theta) (`BaseMotion.offset_W`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numba
import numpy as np

from pingpong._compilation import inner
from pingpong.robot import SteppingParams, lean_offset

__all__ = ["LEAN_MARGIN", "AxisMotion", "BaseMotion", "axis_motion", "axis_profile",
           "base_state", "gentlest_acceleration", "gentlest_motion", "lean_angle", "lean_interval",
           "lean_slack", "lean_within", "move_duration", "reach_bound", "reach_interval",
           "reach_interval_kernel", "reachable_box"]

_BISECTIONS = 20  # of the gentlest acceleration: to 1e-6 of a_max
LEAN_DEADBAND = 0.005  # m, the lean stays upright for less forward than this
LEAN_MARGIN = 0.05  # m, the lean keeps the point this far inside the front of the arm's box


@dataclasses.dataclass(frozen=True)
class AxisMotion:
    """One axis's move: constant-acceleration pieces from ``t0``, then rest at the target.

    Attributes:
        t0: Start time [s].
        x0: Start position [m].
        v0: Start velocity [m/s].
        durations: Durations of the pieces, shape (k,) [s].
        accelerations: Acceleration of each piece, shape (k,) [m/s^2].

    """

    t0: float
    x0: float
    v0: float
    durations: tuple[float, ...]
    accelerations: tuple[float, ...]

    @property
    def duration(self) -> float:
        """Time to reach the target [s]."""
        return float(sum(self.durations))

    def state(self, t: float) -> tuple[float, float, float]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] at time t."""
        x, v, s = self.x0, self.v0, max(t - self.t0, 0.0)
        for d, a in zip(self.durations, self.accelerations, strict=True):
            if s < d:
                return x + v * s + 0.5 * a * s * s, v + a * s, a
            x, v, s = x + v * d + 0.5 * a * d * d, v + a * d, s - d
        return x, 0.0, 0.0


@numba.njit("UniTuple(float64, 4)(float64, float64, float64, float64, float64)", cache=True,
           nogil=True)
def axis_profile(x0: float, v0: float, x1: float, v_max: float, a_max: float
                 ) -> tuple[float, float, float, float]:
    """(v0 clipped, sigma, v_peak, coast) of the time-optimal move; sigma 0: only braking.

    sigma is the direction of the first piece (+-1), v_peak the speed reached [m/s], coast
    the time at v_max [s] (the pieces: (v_peak - sigma v0) / a_max, coast, v_peak / a_max).
    """
    v0 = min(max(v0, -v_max), v_max)
    d = x1 - x0
    stop = v0 * abs(v0) / (2.0 * a_max)  # displacement of braking at once
    if abs(d - stop) < 1e-12:
        return v0, 0.0, 0.0, 0.0
    sigma = math.copysign(1.0, d - stop)
    v_peak = math.sqrt(max((2.0 * a_max * sigma * d + v0 * v0) / 2.0, 0.0))
    coast = 0.0
    if v_peak > v_max:
        v_peak = v_max
        coast = (sigma * d - (2.0 * v_max**2 - v0 * v0) / (2.0 * a_max)) / v_max
    return v0, sigma, v_peak, max(coast, 0.0)


def axis_motion(t0: float, x0: float, v0: float, x1: float, v_max: float, a_max: float
                ) -> AxisMotion:
    """The time-optimal move from (x0, v0) to rest at x1 (module docstring).

    Args:
        t0: Start time [s].
        x0: Start position [m].
        v0: Start velocity [m/s] (clipped to +-v_max).
        x1: Target [m].
        v_max: Speed limit [m/s] (> 0).
        a_max: Acceleration limit [m/s^2] (> 0).

    Returns:
        The move.

    """
    v0, sigma, v_peak, coast = axis_profile(float(x0), float(v0), float(x1), v_max, a_max)
    if sigma == 0.0:
        return AxisMotion(t0, x0, v0, (abs(v0) / a_max,), (-math.copysign(a_max, v0),))
    return AxisMotion(t0, x0, v0, ((v_peak - sigma * v0) / a_max, coast, v_peak / a_max),
                      (sigma * a_max, 0.0, -sigma * a_max))


@numba.njit("float64(float64, float64, float64, float64, float64)", cache=True, nogil=True)
def move_duration(x0: float, v0: float, x1: float, v_max: float, a_max: float) -> float:
    """``axis_motion(t0, x0, v0, x1, v_max, a_max).duration`` [s], without building the move."""
    v0, sigma, v_peak, coast = axis_profile(x0, v0, x1, v_max, a_max)
    if sigma == 0.0:
        return abs(v0) / a_max
    return (v_peak - sigma * v0) / a_max + coast + v_peak / a_max


@inner("float64(float64, float64, float64, float64, float64, float64, float64)")
def reach_bound(x0: float, v0: float, T: float, v_max: float, a_max: float, stop: float,
                end: float) -> float:
    """One side of `reach_interval` [m].

    How far from the braking point ``stop`` toward ``end`` the axis reaches at rest within T
    [s]: ``end`` if it reaches it, else a 30-step bisection between them.
    """
    if move_duration(x0, v0, end, v_max, a_max) <= T:
        return end
    near, far = stop, end
    for _ in range(30):
        mid = 0.5 * (near + far)
        if move_duration(x0, v0, mid, v_max, a_max) <= T:
            near = mid
        else:
            far = mid
    return near


@numba.njit("UniTuple(float64, 2)(float64, float64, float64, float64, float64, float64, "
           "float64)", cache=True, nogil=True)
def reach_interval_kernel(x0: float, v0: float, T: float, v_max: float, a_max: float,
                          lo: float, hi: float) -> tuple[float, float]:
    """`reach_interval`, compiled (the braking point clipped as ``np.clip`` clips a scalar)."""
    stop = x0 + v0 * abs(v0) / (2.0 * a_max)
    if not (math.isnan(stop) or stop >= lo):
        stop = lo
    if not (math.isnan(stop) or stop <= hi):
        stop = hi
    return (reach_bound(x0, v0, T, v_max, a_max, stop, lo),
            reach_bound(x0, v0, T, v_max, a_max, stop, hi))


def reach_interval(x0: float, v0: float, T: float, v_max: float, a_max: float,
                   lo: float, hi: float) -> tuple[float, float]:
    """The targets in [lo, hi] an axis reaches at rest within T seconds [m].

    The braking point is always in it (clipped to [lo, hi]); bisection finds how far either
    side the minimum time (`move_duration`, which is ``axis_motion(...).duration``) stays
    <= T (`reach_bound`, compiled).
    """
    return reach_interval_kernel(float(x0), float(v0), float(T), float(v_max), float(a_max),
                                 float(lo), float(hi))


@inner("UniTuple(float64, 2)(float64[::1], float64, float64, float64)")
def lean_interval(lean: np.ndarray, theta0: float, theta_dot0: float, T: float
                  ) -> tuple[float, float]:
    """The leans [rad] `lean_angle` may take: what the lean reaches at rest in T [s].

    It does not depend on the desired stance: a caller trying several (the faces of
    `pingpong.strike.choose_strike_point`) computes it once.
    """
    return reach_interval_kernel(theta0, theta_dot0, max(T, 0.0), lean[9], lean[10], lean[7],
                                 lean[8])


@inner("float64(float64[::1], float64, float64, float64, float64)")
def lean_within(lean: np.ndarray, d_x: float, d_y: float, lo: float, hi: float) -> float:
    """`lean_angle` of the rest (d_x, d_y) [m], its `lean_interval` [lo, hi] [rad] given."""
    h = lean[0]
    forward = d_x * lean[1] + d_y * lean[2]
    want = math.asin(min(forward / h, 1.0)) if forward > LEAN_DEADBAND else 0.0
    return min(max(want, lo), hi) + 0.0  # (no -0.0)


@numba.njit("float64(float64[::1], float64, float64, float64, float64, float64)", cache=True,
           nogil=True)
def lean_angle(lean: np.ndarray, theta0: float, theta_dot0: float, T: float, d_x: float,
               d_y: float) -> float:
    """The lean [rad] toward the rest (d_x, d_y) [m] of the desired stance (module docstring).

    Args:
        lean: `pingpong.robot.LeanGeometry.arrays`, shape (11,).
        theta0: The lean now [rad].
        theta_dot0: Its rate now [rad/s].
        T: Time it has [s].
        d_x: What the step leaves of the desired stance, x of W [m].
        d_y: The same, y of W [m].

    """
    lo, hi = lean_interval(lean, theta0, theta_dot0, T)
    return lean_within(lean, d_x, d_y, lo, hi)


@dataclasses.dataclass(frozen=True)
class BaseMotion:
    """Both axes' moves to a stance (x, y offsets of W from the nominal stance), and the lean's.

    Attributes:
        stance: The target offset, shape (2,) [m].
        axes: The x and y moves.
        lean: The lean's move [rad], or None (no lean).
        lean_arrays: `pingpong.robot.LeanGeometry.arrays` of the lean, shape (11,), or None.

    """

    stance: np.ndarray
    axes: tuple[AxisMotion, AxisMotion]
    lean: AxisMotion | None = None
    lean_arrays: np.ndarray | None = None

    def reference(self, t: float) -> np.ndarray:
        """The base's reference at time t, shape (6,) or (9,).

        [b (2) m, b-dot (2) m/s, b-double-dot (2) m/s^2], and with a lean its [theta rad,
        theta-dot rad/s, theta-double-dot rad/s^2] after them.
        """
        (x, vx, ax), (y, vy, ay) = (a.state(t) for a in self.axes)
        if self.lean is None:
            return np.array([x, y, vx, vy, ax, ay])
        return np.array([x, y, vx, vy, ax, ay, *self.lean.state(t)])

    @functools.cached_property
    def lean_angle(self) -> float:
        """The lean at the stance [rad] (0 without one)."""
        return 0.0 if self.lean is None else self.lean.state(math.inf)[0]

    @property
    def offset_W(self) -> np.ndarray:
        """Where the stance puts the arm's mount: a translation of W, shape (3,) [m] (a copy)."""
        return self._offset_W.copy()

    @functools.cached_property
    def _offset_W(self) -> np.ndarray:
        out = np.array([self.stance[0], self.stance[1], 0.0])
        if self.lean is not None and self.lean_arrays is not None:
            out = out + lean_offset(self.lean_arrays, self.lean_angle)
        return out

    @property
    def t_arrive(self) -> float:
        """Time both axes (and the lean) are at rest at the stance [s]."""
        moves = self.axes if self.lean is None else (*self.axes, self.lean)
        return max(a.t0 + a.duration for a in moves)


@numba.njit("float64(float64, float64)", cache=True, nogil=True)
def lean_slack(box_front_y: float, comfort_y: float) -> float:
    """How far forward of the comfortable point y [m] the arm reaches without a lean [m].

    The workspace box's front ``box_front_y`` [m] less ``LEAN_MARGIN`` (at least 0).
    """
    return max(box_front_y - LEAN_MARGIN - comfort_y, 0.0)


def base_state(base_ref: np.ndarray) -> np.ndarray:
    """The base's state of a base reference (`BaseMotion.reference`), shape (4,) or (6,).

    [b (2), b-dot (2)] and, with a lean, [theta, theta-dot] after them.
    """
    if len(base_ref) > 6:
        return np.concatenate([base_ref[:4], base_ref[6:8]])
    return np.asarray(base_ref[:4])


def _limits(step: SteppingParams) -> tuple[tuple[float, float, float, float], ...]:
    return ((step.v_max_x, step.a_max_x, *step.x_range), (step.v_max_y, step.a_max_y,
                                                          *step.y_range))


def reachable_box(step: SteppingParams, base: np.ndarray, T: float) -> np.ndarray:
    """Offsets each axis reaches at rest within T [s] from ``base`` = [b (2), b-dot (2)].

    Returns:
        [[x_lo, x_hi], [y_lo, y_hi]], shape (2, 2) [m].

    """
    T = max(T, 0.0)
    return np.array([reach_interval(base[k], base[2 + k], T, *lim)
                     for k, lim in enumerate(_limits(step))])


def gentlest_motion(t0: float, x0: float, v0: float, x1: float, v_max: float, a_max: float,
                    T: float) -> AxisMotion:
    """The move of `axis_motion` with the least acceleration <= a_max that ends within T [s].

    The arm rides on the base: the less the base accelerates, the less torque the arm needs
    to hold its swing. When even a_max ends later than T, the time-optimal move.
    """
    fast = axis_motion(t0, x0, v0, x1, v_max, a_max)
    if fast.duration >= T or fast.duration == 0.0:
        return fast
    return axis_motion(t0, x0, v0, x1, v_max,
                       gentlest_acceleration(float(x0), float(v0), float(x1), float(v_max),
                                              float(a_max), float(T)))


@numba.njit("float64(float64, float64, float64, float64, float64, float64)", cache=True,
           nogil=True)
def gentlest_acceleration(x0: float, v0: float, x1: float, v_max: float, a_max: float,
                           T: float) -> float:
    """The least acceleration in (0, a_max] whose move ends within T [s] [m/s^2].

    duration(a) decreases with a: a bisection (``_BISECTIONS`` steps) for duration(a) <= T.
    """
    lo, hi = 0.0, a_max
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid > 0.0 and move_duration(x0, v0, x1, v_max, mid) <= T:
            hi = mid
        else:
            lo = mid
    return hi
