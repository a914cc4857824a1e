"""The virtual striking point chosen on the predicted post-bounce flight (``strike_point: flight``).

The mean estimate is flown once to a set of candidate planes y = y_k of W, ``flight_dy`` apart,
spanning the robot's striking depth (`StrikingWorkspace.y_range`, widened by a stepping base's
y range): one vectorised rollout (`pingpong.perception.cross_plane`) gives each plane's
crossing point p_k and time t_k. A candidate is legal when the ball crosses after exactly one
bounce on the robot's half (a ball that would bounce twice before a plane is taken at an
earlier one), and at least ``min_time`` from now.

For each legal candidate and each face the method allows, the stance (`_footwork`) puts p_k
as near the face's comfortable point c_face as the base reaches in the time left; the rest,
r = p_k - b, must lie in the workspace box. The score prefers points near c_face and deep in
the box: score = min(margin(r), 0.1 m) - 0.5 |r - c_face|. The best candidate wins; a previous
choice is kept unless a new one scores ``hysteresis`` higher (so re-plans do not flip-flop).

When no candidate is legal and reachable the reason names what failed for the candidate that
came nearest: ``no_crossing`` (the ball crosses no candidate plane: it stops, or has passed
them), ``no_bounce`` (no crossing after a bounce on the robot's half), ``double_bounce``,
``late``, ``wide``, ``deep``, ``high`` or ``low``.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

from pingpong.ball import BallParams
from pingpong.perception import PredictorParams, cross_plane
from pingpong.robot import Face, RobotDescription, SteppingParams

from ._footwork import move_duration, reachable_box

__all__ = ["StrikePoint", "candidate_planes", "choose_strike_point"]

_MARGIN_CAP = 0.1  # m, a margin deeper than this scores no more
_COMFORT_WEIGHT = 0.5  # -, score per metre from the comfortable point


@dataclasses.dataclass(frozen=True)
class StrikePoint:
    """A chosen striking point.

    Attributes:
        y: Its plane y of W [m].
        t: Time of the crossing [s] (absolute).
        p_WS: The crossing point (ball centre), shape (3,) [m], W.
        face: The face the stance was chosen for.
        stance: Base offset (x, y of W) that puts it nearest the face's comfortable point,
            shape (2,) [m] (zeros for a fixed base).
        margin: Depth of p_WS - stance in the workspace box [m].
        score: The score (module docstring).

    """

    y: float
    t: float
    p_WS: np.ndarray
    face: Face
    stance: np.ndarray
    margin: float
    score: float


def candidate_planes(robot: RobotDescription, dy: float) -> np.ndarray:
    """The candidate planes' y of W, nearest the table first, shape (k,) [m]."""
    lo, hi = robot.workspace.y_range
    step = robot.stepping
    if step is not None:
        lo, hi = lo + step.y_range[0], hi + step.y_range[1]
    n = int(np.floor((hi - lo) / dy + 1e-9)) + 1
    return hi - dy * np.arange(n)


@numba.njit("float64(float64, float64, float64, float64, float64, float64, float64)",
           cache=True, nogil=True)
def _reach_bound(x0: float, v0: float, T: float, v_max: float, a_max: float, stop: float,
                 end: float) -> float:
    """One side of `reach_interval` [m].

    How far from the braking point ``stop`` toward ``end`` the axis reaches at rest within T
    [s]: the same 30-step bisection.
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


def _stance(step: SteppingParams, base: np.ndarray, T: float, desired: np.ndarray,
            box: list[np.ndarray]) -> np.ndarray:
    """``desired`` clipped to the base's reachable box within T [s] (`reachable_box`).

    Per axis only what the clip needs: nothing when the base reaches ``desired`` (2,) [m]
    there within T (a reachable target lies inside the box up to the bisection's resolution,
    ~1e-9 m), else the bound on its side of the braking point (`_reach_bound`). Should the
    braking point lie outside an axis range, the whole box is computed once, kept in ``box``.
    """
    limits = ((step.v_max_x, step.a_max_x, *step.x_range),
              (step.v_max_y, step.a_max_y, *step.y_range))
    T = max(T, 0.0)
    stance = np.array(desired, dtype=float)
    for k, (v_max, a_max, lo, hi) in enumerate(limits):
        d, x0, v0 = float(desired[k]), float(base[k]), float(base[2 + k])
        stop = x0 + v0 * abs(v0) / (2.0 * a_max)  # the braking point (reach_interval's start)
        if not lo <= stop <= hi:
            if not box:
                box.append(reachable_box(step, base, T))
            stance[k] = np.clip(d, box[0][k, 0], box[0][k, 1])
        elif lo <= d <= hi and move_duration(x0, v0, d, v_max, a_max) <= T:
            continue
        elif d <= stop:
            stance[k] = max(d, _reach_bound(x0, v0, T, v_max, a_max, stop, lo))
        else:
            stance[k] = min(d, _reach_bound(x0, v0, T, v_max, a_max, stop, hi))
    return stance


def _reason(r: np.ndarray, robot: RobotDescription) -> str:
    """What puts a relative point r (3,) outside the box: wide, deep, high or low."""
    ws = robot.workspace
    lo = np.array([ws.x_W[0], ws.y_range[0], ws.z_W[0]])
    hi = np.array([ws.x_W[1], ws.y_range[1], ws.z_W[1]])
    out = np.maximum(lo - r, r - hi)
    k = int(np.argmax(out))
    if k == 2:
        return "high" if r[2] > hi[2] else "low"
    return ("wide", "deep")[k]


def choose_strike_point(
    x: np.ndarray, t_now: float, bounced_near: bool, robot: RobotDescription,
    faces: tuple[Face, ...], base: np.ndarray, ball_params: BallParams,
    predictor: PredictorParams, min_time: float, t_base_free: float = -np.inf,
    previous: StrikePoint | None = None, hysteresis: float = 0.02,
) -> StrikePoint | str:
    """Choose the striking point of a ball estimate (module docstring).

    Args:
        x: Ball state [p, v, w] at ``t_now``, shape (9,).
        t_now: Time of the state [s].
        bounced_near: The ball has already bounced on the robot's half.
        robot: The robot (workspace, comfortable points, stepping limits).
        faces: The faces the strike method may use.
        base: Current base reference [b (2) m, b-dot (2) m/s] (ignored for a fixed base).
        ball_params: Ball coefficients.
        predictor: Horizon, step and ``flight_dy``.
        min_time: Shortest time to the crossing [s].
        t_base_free: The base may not move before this time [s] (a reaction time).
        previous: The previous choice (kept unless beaten by ``hysteresis``).
        hysteresis: Score margin a new choice needs over the previous one [m].

    Returns:
        The choice, or the reason none is reachable.

    """
    ys = candidate_planes(robot, predictor.flight_dy)
    X0 = np.repeat(np.asarray(x, dtype=float)[None, :9], ys.size, axis=0)
    cross = cross_plane(X0, ys, ball_params, predictor.horizon, predictor.step,
                        require_bounce=False)
    need = 0 if bounced_near else 1
    step = robot.stepping
    found: list[StrikePoint] = []
    worst_reason = "no_bounce" if np.any(cross.valid) else "no_crossing"
    nearest = -np.inf
    for k in range(ys.size):
        if not cross.valid[k] or cross.n_bounces[k] < need:
            continue
        if cross.n_bounces[k] > need:
            worst_reason = "double_bounce" if nearest == -np.inf else worst_reason
            continue
        t_k = t_now + float(cross.t[k])
        p_k = cross.X[k, 0:3]
        if t_k - t_now < min_time:
            worst_reason, nearest = "late", max(nearest, -1.0)
            continue
        T_k = 0.0 if step is None else t_k - step.settle_time - max(t_now, t_base_free)
        box: list[np.ndarray] = []  # the reachable box, once it is needed (same for every face)
        for face in faces:
            c = robot.comfort[face]
            stance = np.zeros(2)
            if step is not None:
                stance = _stance(step, base, T_k, p_k[:2] - c[:2], box)
            r = p_k - np.array([stance[0], stance[1], 0.0])
            margin = float(robot.workspace.margin(r))
            if margin < 0.0:
                if margin > nearest:
                    worst_reason, nearest = _reason(r, robot), margin
                continue
            score = min(margin, _MARGIN_CAP) - _COMFORT_WEIGHT * float(np.linalg.norm(r - c))
            found.append(StrikePoint(float(ys[k]), t_k, p_k.copy(), face, stance, margin, score))
    if not found:
        return worst_reason
    best = max(found, key=lambda c: c.score)
    if previous is not None:
        same = [c for c in found if abs(c.y - previous.y) < 1e-9 and c.face is previous.face]
        if same and best.score < same[0].score + hysteresis:
            return same[0]
    return best
