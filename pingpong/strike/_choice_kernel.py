"""The candidate x face loop of `choose_strike_point`, compiled (numba).

One call scores every legal candidate plane for every face (the stance, the workspace margin,
the score, the hysteresis of `pingpong.strike.choose_strike_point`) and returns the winner's
numbers, or the code of the reason none is reachable (`REASONS`). Ties: the first of two equal
floats is kept by ``max``/``min``, a scalar's clip keeps the value, and the smaller of a
minimum is kept (the first on a tie); the helpers spell each out. The comfort distance is
``sqrt(dot(d, d))`` (numba's ``np.dot`` calls BLAS ``ddot``, as numpy's ``np.linalg.norm`` of a
vector does). Signatures are given, so the kernels compile (or load from numba's cache) at
import.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pingpong._compilation import inner
from pingpong.robot import Face, RobotDescription, SteppingParams, lean_offset

from ._footwork import lean_interval, lean_slack, lean_within, move_duration, reach_bound

__all__ = ["REASONS", "choice_kernel", "choice_arrays", "stance_kernel", "stepping_limits"]

#: The reasons `choice_kernel` reports by code (the index).
REASONS = ("no_crossing", "no_bounce", "double_bounce", "late", "wide", "deep", "high", "low")
MARGIN_CAP = 0.1  # m, a margin deeper than this scores no more
COMFORT_WEIGHT = 0.5  # -, score per metre from the comfortable point

_F = "float64"


def stepping_limits(step: SteppingParams) -> np.ndarray:
    """Per axis (x, y of W): [v_max m/s, a_max m/s^2, lo m, hi m], shape (2, 4)."""
    return np.array([[step.v_max_x, step.a_max_x, *step.x_range],
                     [step.v_max_y, step.a_max_y, *step.y_range]], dtype=float)


def choice_arrays(robot: RobotDescription, faces: tuple[Face, ...]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot as `choice_kernel` takes it.

    Returns:
        The faces' comfortable points, shape (n_faces, 3) [m]; the workspace box's
        [lo, hi] corners (x, y, z), shape (2, 3) [m]; the stepping limits
        (`stepping_limits`; zeros for a fixed base), shape (2, 4).

    """
    comfort = np.array([robot.comfort[f] for f in faces], dtype=float).reshape(len(faces), 3)
    ws = robot.workspace
    box = np.array([[ws.x_W[0], ws.y_range[0], ws.z_W[0]],
                    [ws.x_W[1], ws.y_range[1], ws.z_W[1]]], dtype=float)
    step = robot.stepping
    limits = np.zeros((2, 4)) if step is None else stepping_limits(step)
    return comfort, box, limits


@inner(f"{_F}({_F}, {_F}, {_F}, {_F}, {_F}, {_F}, {_F}, {_F}[::1], int64)")
def _bound(x0: float, v0: float, T: float, v_max: float, a_max: float, stop: float, end: float,
           sides: np.ndarray, side: int) -> float:
    """``reach_bound(x0, v0, T, v_max, a_max, stop, end)``, kept in sides[side] once computed.

    ``sides`` (4,) holds the lower and the upper side's bound and, in sides[2 + side], 1.0
    once that side's is there.
    """
    if sides[2 + side] == 0.0:
        sides[side] = reach_bound(x0, v0, T, v_max, a_max, stop, end)
        sides[2 + side] = 1.0
    return sides[side]


@inner(f"{_F}({_F}, {_F}, {_F}, {_F}, {_F}, {_F}, {_F}, {_F}, {_F}[::1])")
def _stance_axis(d: float, x0: float, v0: float, T: float, v_max: float, a_max: float,
                 lo: float, hi: float, sides: np.ndarray) -> float:
    """One axis of `stance_kernel`: d [m] clipped to what the axis reaches at rest in T [s].

    Only what the clip needs: d when the axis reaches it, else the bound on its side of the
    braking point; when the braking point is outside [lo, hi], the whole reach interval.
    The bounds do not depend on d: ``sides`` (`_bound`) keeps them for the next d of the
    same axis, start and T (zeros: none yet).
    """
    stop = x0 + v0 * abs(v0) / (2.0 * a_max)  # the braking point (reach_interval's start)
    if not (lo <= stop and stop <= hi):
        if not (math.isnan(stop) or stop >= lo):  # np.clip of a scalar
            stop = lo
        if not (math.isnan(stop) or stop <= hi):
            stop = hi
        a = _bound(x0, v0, T, v_max, a_max, stop, lo, sides, 0)
        b = _bound(x0, v0, T, v_max, a_max, stop, hi, sides, 1)
        if not (math.isnan(d) or d >= a):
            d = a
        if not (math.isnan(d) or d <= b):
            d = b
        return d
    if lo <= d and d <= hi and move_duration(x0, v0, d, v_max, a_max) <= T:
        return d
    if d <= stop:
        bound = _bound(x0, v0, T, v_max, a_max, stop, lo, sides, 0)
        return bound if bound > d else d  # max(d, bound)
    bound = _bound(x0, v0, T, v_max, a_max, stop, hi, sides, 1)
    return bound if bound < d else d  # min(d, bound)


@inner(f"UniTuple({_F}, 2)({_F}[:, ::1], {_F}[::1], {_F}, {_F}, {_F}, {_F}[:, ::1])")
def _stance(limits: np.ndarray, base: np.ndarray, T: float, d_x: float, d_y: float,
            sides: np.ndarray) -> tuple[float, float]:
    """`stance_kernel`, each axis's bounds kept in its row of ``sides`` (2, 4) (`_stance_axis`)."""
    if 0.0 > T:
        T = 0.0
    s_x = _stance_axis(d_x, base[0], base[2], T, limits[0, 0], limits[0, 1], limits[0, 2],
                       limits[0, 3], sides[0])
    s_y = _stance_axis(d_y, base[1], base[3], T, limits[1, 0], limits[1, 1], limits[1, 2],
                       limits[1, 3], sides[1])
    return s_x, s_y


@numba.njit(f"UniTuple({_F}, 2)({_F}[:, ::1], {_F}[::1], {_F}, {_F}, {_F})", cache=True,
           nogil=True)
def stance_kernel(limits: np.ndarray, base: np.ndarray, T: float, d_x: float, d_y: float
                  ) -> tuple[float, float]:
    """The desired stance (d_x, d_y) [m] clipped to what the base reaches at rest in T [s].

    Args:
        limits: `stepping_limits`, shape (2, 4).
        base: [b (2) m, b-dot (2) m/s].
        T: Time the base has [s] (at least 0).
        d_x: Desired offset along x of W [m].
        d_y: Desired offset along y of W [m].

    Returns:
        The stance (x, y) [m]: ``desired`` clipped to `pingpong.strike.reachable_box`, up to
        the bisection's resolution (~1e-9 m).

    """
    return _stance(limits, base, T, d_x, d_y, np.zeros((2, 4)))


@inner(f"{_F}({_F}[::1], {_F}[:, ::1])")
def _margin(r: np.ndarray, box: np.ndarray) -> float:
    """`StrikingWorkspace.margin` of r (3,) [m]: ``np.minimum(r - lo, hi - r).min()``."""
    out = 0.0
    for i in range(3):
        a, b = r[i] - box[0, i], box[1, i] - r[i]
        m = a if (math.isnan(a) or a < b) else b
        if i == 0 or not (math.isnan(out) or out < m):
            out = m
    return out


@inner(f"int64({_F}[::1], {_F}[:, ::1])")
def _reason(r: np.ndarray, box: np.ndarray) -> int:
    """Code (`REASONS`) of what puts r (3,) outside the box: wide, deep, high or low."""
    k, worst = 0, -math.inf
    for i in range(3):
        a, b = box[0, i] - r[i], r[i] - box[1, i]
        out = a if (math.isnan(a) or a > b) else b  # np.maximum
        if math.isnan(out):  # np.argmax: the first NaN
            k = i
            break
        if out > worst:
            k, worst = i, out
    if k == 2:
        return 6 if r[2] > box[1, 2] else 7
    return 4 + k


@inner(f"{_F}({_F}[::1], {_F}[::1], {_F}, {_F}[::1])")
def _score(r: np.ndarray, c: np.ndarray, margin: float, d: np.ndarray) -> float:
    """``min(margin, MARGIN_CAP) - COMFORT_WEIGHT * np.linalg.norm(r - c)`` (d: scratch, (3,))."""
    for i in range(3):
        d[i] = r[i] - c[i]
    capped = MARGIN_CAP if MARGIN_CAP < margin else margin  # min(margin, MARGIN_CAP)
    return capped - COMFORT_WEIGHT * math.sqrt(np.dot(d, d))


_KERNEL = (f"Tuple((int64, int64, int64, {_F}, {_F}, {_F}, {_F}, {_F}))(boolean[::1], "
           f"{_F}[::1], {_F}[:, ::1], int64[::1], {_F}[::1], {_F}, int64, {_F}, {_F}, {_F}, "
           f"boolean, {_F}[:, ::1], {_F}[::1], {_F}[:, ::1], {_F}[:, ::1], {_F}, boolean[::1], "
           f"{_F}, {_F}[::1])")


@numba.njit(_KERNEL, cache=True, nogil=True)
def choice_kernel(valid: np.ndarray, t: np.ndarray, X: np.ndarray, n_bounces: np.ndarray,
                  ys: np.ndarray, t_now: float, need: int, min_time: float, t_base_free: float,
                  settle: float, stepping: bool, limits: np.ndarray, base: np.ndarray,
                  comfort: np.ndarray, box: np.ndarray, previous_y: float,
                  previous_face: np.ndarray, hysteresis: float, lean: np.ndarray
                  ) -> tuple[int, int, int, float, float, float, float, float]:
    """The striking point among the candidate planes' crossings (`choose_strike_point`).

    Args:
        valid: The planes the flight crosses, shape (k,).
        t: Crossing times from ``t_now`` [s], shape (k,).
        X: Crossing states, shape (k, 9).
        n_bounces: Bounces on the robot's half before each crossing, shape (k,).
        ys: The planes' y of W, shape (k,) [m].
        t_now: Now [s].
        need: Bounces a crossing needs (0 or 1).
        min_time: Shortest time to the crossing [s].
        t_base_free: The base may not move before this time [s].
        settle: The stance is reached this long before the impact [s].
        stepping: The base steps (else it is fixed: zero stance).
        limits: `stepping_limits`, shape (2, 4).
        base: [b (2) m, b-dot (2) m/s, theta rad, theta-dot rad/s] (the lean's zero
            without one), shape (6,).
        comfort: The faces' comfortable points, shape (n_faces, 3) [m].
        box: The workspace's [lo, hi] corners, shape (2, 3) [m].
        previous_y: The previous choice's plane y [m] (NaN for none).
        previous_face: Per face, it is the previous choice's face, shape (n_faces,).
        hysteresis: Score margin a new choice needs over the previous one [m].
        lean: `pingpong.robot.LeanGeometry.arrays`, shape (11,); h = lean[0] = 0: no lean.

    Returns:
        (-1, plane index, face index, stance x [m], stance y [m], margin [m], score, lean
        [rad]) of the choice, or (reason code (`REASONS`), -1, -1, 0, 0, 0, 0, 0) when none
        is reachable.

    """
    best = (-1, -1, 0.0, 0.0, 0.0, 0.0, 0.0)  # plane, face, stance x, y, margin, score, lean
    same = best  # the first point on the previous choice's plane and face
    reason = 1 if valid.any() else 0
    nearest = -math.inf
    free = t_base_free if t_base_free > t_now else t_now  # max(t_now, t_base_free)
    r, d, sides = np.empty(3), np.empty(3), np.zeros((2, 4))
    for k in range(t.shape[0]):
        if not valid[k] or n_bounces[k] < need:
            continue
        if n_bounces[k] > need:
            reason = 2 if nearest == -math.inf else reason
            continue
        t_k = t_now + t[k]
        if t_k - t_now < min_time:
            reason = 3
            nearest = -1.0 if -1.0 > nearest else nearest  # max(nearest, -1.0)
            continue
        T_k = t_k - settle - free if stepping else 0.0
        # (The base's and the lean's reach at T_k hold for every face: computed once.)
        sides[:] = 0.0
        lean_lo, lean_hi = (lean_interval(lean, base[4], base[5], T_k)
                            if stepping and lean[0] > 0.0 else (0.0, 0.0))
        for f in range(comfort.shape[0]):
            s_x, s_y, theta = 0.0, 0.0, 0.0
            if stepping:
                d_x, d_y = X[k, 0] - comfort[f, 0], X[k, 1] - comfort[f, 1]
                s_x, s_y = _stance(limits, base, T_k, d_x, d_y, sides)
                if lean[0] > 0.0:
                    theta = lean_within(lean, d_x - s_x,
                                        d_y - s_y - lean_slack(box[1, 1], comfort[f, 1]),
                                        lean_lo, lean_hi)
            if theta != 0.0:
                o = lean_offset(lean, theta)
                r[0], r[1], r[2] = X[k, 0] - (s_x + o[0]), X[k, 1] - (s_y + o[1]), X[k, 2] - o[2]
            else:
                r[0], r[1], r[2] = X[k, 0] - s_x, X[k, 1] - s_y, X[k, 2] - 0.0
            margin = _margin(r, box)
            if margin < 0.0:
                if margin > nearest:
                    reason, nearest = _reason(r, box), margin
                continue
            point = (k, f, s_x, s_y, margin, _score(r, comfort[f], margin, d), theta)
            if best[0] < 0 or point[5] > best[5]:  # max(): the first of the best
                best = point
            if same[0] < 0 and abs(ys[k] - previous_y) < 1e-9 and previous_face[f]:
                same = point
    if best[0] < 0:
        return reason, -1, -1, 0.0, 0.0, 0.0, 0.0, 0.0
    if same[0] >= 0 and best[5] < same[5] + hysteresis:
        best = same
    return -1, best[0], best[1], best[2], best[3], best[4], best[5], best[6]
