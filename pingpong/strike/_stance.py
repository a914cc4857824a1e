"""The stance of a strike and the base's move to it, in one compiled call (`stance_motion`).

`stance_motion` is the footwork of `pingpong.strike._footwork` composed: the offset the axes
reach at rest by the deadline (`reachable_box`), the desired stance clipped to it, each axis's
gentlest move there (`gentlest_motion`) and, with a lean, the lean and its move. `stance_kernel`
runs that composition compiled (``np.clip`` of a scalar and Python's ``max`` and ``sum`` spelt
out); Python then builds the `AxisMotion` and `BaseMotion` records from its numbers. Its
signature is given, so it compiles (or loads from numba's cache) at import.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner
from pingpong.robot import LeanGeometry, SteppingParams

from ._choice_kernel import stepping_limits
from ._footwork import (
    AxisMotion,
    BaseMotion,
    axis_profile,
    gentlest_acceleration,
    lean_angle,
    reach_interval_kernel,
)

__all__ = ["stance_kernel", "stance_motion"]

_F = "float64"
_PIECES = f"Tuple(({_F}, int64, UniTuple({_F}, 3), UniTuple({_F}, 3)))"


@inner(f"{_F}({_F}, {_F}, {_F})")
def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip`` of a scalar: a NaN anywhere gives NaN; max is a > b ? a : b, min a < b ? a : b.

    (numpy's own: the sign of a zero bound it returns is the bound's.)
    """
    if x != x:
        return x
    m = x if x > lo else lo  # (lo NaN: NaN)
    if m != m:
        return m
    return m if m < hi else hi


@inner(f"{_PIECES}({_F}, {_F}, {_F}, {_F}, {_F})")
def _axis_pieces(x0: float, v0: float, x1: float, v_max: float, a_max: float
                 ) -> tuple[float, int, tuple[float, float, float], tuple[float, float, float]]:
    """`axis_motion`'s numbers: (v0 clipped, pieces k, durations, accelerations), padded."""
    v0c, sigma, v_peak, coast = axis_profile(x0, v0, x1, v_max, a_max)
    if sigma == 0.0:
        return v0c, 1, (abs(v0c) / a_max, 0.0, 0.0), (-math.copysign(a_max, v0c), 0.0, 0.0)
    return (v0c, 3, ((v_peak - sigma * v0c) / a_max, coast, v_peak / a_max),
            (sigma * a_max, 0.0, -sigma * a_max))


@inner(f"{_PIECES}({_F}, {_F}, {_F}, {_F}, {_F}, {_F})")
def _gentlest_pieces(x0: float, v0: float, x1: float, v_max: float, a_max: float, T: float
                     ) -> tuple[float, int, tuple[float, float, float], tuple[float, float, float]]:
    """`gentlest_motion`'s numbers (`_axis_pieces`); its duration ``sum`` as Python sums it."""
    v0c, k, durations, accelerations = _axis_pieces(x0, v0, x1, v_max, a_max)
    duration = 0.0
    for i in range(k):
        duration += durations[i]
    if duration >= T or duration == 0.0:
        return v0c, k, durations, accelerations
    return _axis_pieces(x0, v0, x1, v_max, gentlest_acceleration(x0, v0, x1, v_max, a_max, T))


@inner("void(float64[::1], Tuple((float64, int64, UniTuple(float64, 3), UniTuple(float64, 3))))")
def _fill(row: np.ndarray, pieces: tuple[float, int, tuple[float, float, float],
                                         tuple[float, float, float]]) -> None:
    """Write `_axis_pieces`' numbers into a row (8,) of `stance_kernel`."""
    v0c, k, durations, accelerations = pieces
    row[0], row[1] = v0c, k
    for i in range(3):
        row[2 + i] = durations[i]
        row[5 + i] = accelerations[i]


@numba.njit(f"Tuple(({_F}, {_F}, {_F}, {_F}[:, ::1]))({_F}[:, ::1], {_F}[::1], {_F}, {_F}, "
            f"{_F}, boolean, {_F}[::1], {_F}, {_F}, {_F})", cache=True, nogil=True)
def stance_kernel(limits: np.ndarray, base: np.ndarray, d_x: float, d_y: float, T: float,
                  leans: bool, lean: np.ndarray, lean_v_max: float, lean_a_max: float,
                  slack: float) -> tuple[float, float, float, np.ndarray]:
    """`stance_motion`'s numbers (module docstring).

    Args:
        limits: `stepping_limits`: per axis (x, y of W) [v_max m/s, a_max m/s^2, lo m,
            hi m], shape (2, 4).
        base: [b (2) m, b-dot (2) m/s] and, with a lean, [theta rad, theta-dot rad/s].
        d_x: The desired stance, x of W [m].
        d_y: The same, y of W [m].
        T: Time to the deadline [s] (may be negative).
        leans: The robot leans (``lean`` and the two limits are read).
        lean: `pingpong.robot.LeanGeometry.arrays`, shape (11,).
        lean_v_max: The lean's speed limit [rad/s].
        lean_a_max: Its acceleration limit [rad/s^2].
        slack: What of the rest the arm covers forward itself [m] (`lean_slack`).

    Returns:
        (stance x [m], stance y [m], the lean theta [rad] (0 without one), the moves' rows
        (3, 8): x, y and the lean's [v0 clipped, pieces, 3 durations, 3 accelerations]).

    """
    T_box = 0.0 if 0.0 > T else T  # (reachable_box: Python's max(T, 0.0))
    desired = (d_x, d_y)
    stance = np.empty(2)
    rows = np.zeros((3, 8))
    for k in range(2):
        v_max, a_max, lo, hi = limits[k, 0], limits[k, 1], limits[k, 2], limits[k, 3]
        box_lo, box_hi = reach_interval_kernel(base[k], base[2 + k], T_box, v_max, a_max, lo, hi)
        stance[k] = _clip(desired[k], box_lo, box_hi)
    for k in range(2):
        _fill(rows[k], _gentlest_pieces(base[k], base[2 + k], stance[k], limits[k, 0],
                                        limits[k, 1], T))
    theta = 0.0
    if leans:
        theta0, rate0 = (base[4], base[5]) if base.shape[0] >= 6 else (0.0, 0.0)
        theta = lean_angle(lean, theta0, rate0, T, d_x - stance[0], (d_y - stance[1]) - slack)
        _fill(rows[2], _gentlest_pieces(theta0, rate0, theta, lean_v_max, lean_a_max, T))
    return stance[0], stance[1], theta, rows


def _move(t0: float, x0: float, row: np.ndarray) -> AxisMotion:
    """The `AxisMotion` of a `stance_kernel` row from (t0 [s], x0)."""
    k = int(row[1])
    return AxisMotion(t0, x0, float(row[0]), tuple(row[2:2 + k].tolist()),
                      tuple(row[5:5 + k].tolist()))


def stance_motion(step: SteppingParams, t_now: float, base: np.ndarray, desired: np.ndarray,
                  t_deadline: float, lean: LeanGeometry | None = None, slack: float = 0.0
                  ) -> BaseMotion:
    """The move to the stance nearest ``desired`` that the axes reach by ``t_deadline``.

    Args:
        step: The axes' limits.
        t_now: Now [s].
        base: Current base reference [b (2) m, b-dot (2) m/s], and with a lean
            [theta rad, theta-dot rad/s] after them: shape (4,) or (6,).
        desired: Desired stance offset, shape (2,) [m].
        t_deadline: Time by which the base must be at rest [s].
        lean: The robot's lean, or None.
        slack: What of the rest the arm covers forward itself (`lean_slack`) [m].

    Returns:
        The move (its ``stance`` is the clipped target; the lean takes the rest, forward).

    """
    base = np.ascontiguousarray(base, dtype=float)
    desired = np.asarray(desired, dtype=float)
    limits = stepping_limits(step)
    arrays = np.zeros(11) if lean is None else lean.arrays()
    s_x, s_y, _, rows = stance_kernel(
        limits, base, float(desired[0]), float(desired[1]), float(t_deadline - t_now),
        lean is not None, arrays, 0.0 if lean is None else float(lean.v_max),
        0.0 if lean is None else float(lean.a_max), float(slack))
    axes = (_move(t_now, base[0], rows[0]), _move(t_now, base[1], rows[1]))
    if lean is None:
        return BaseMotion(np.array([s_x, s_y]), axes)
    theta0 = float(base[4]) if len(base) >= 6 else 0.0
    return BaseMotion(np.array([s_x, s_y]), axes, _move(t_now, theta0, rows[2]), arrays)
