"""The virtual striking point chosen on the predicted post-bounce flight (``strike_point: flight``).

The mean estimate is flown once to a set of candidate planes y = y_k of W, ``flight_dy`` apart,
spanning the robot's striking depth (`StrikingWorkspace.y_range`, widened by a stepping base's
y range): one compiled rollout (`pingpong.perception.fly_to_planes`) gives each plane's
crossing point p_k and time t_k. A candidate is legal when the ball crosses after exactly one
bounce on the robot's half (a ball that would bounce twice before a plane is taken at an
earlier one), and at least ``min_time`` from now.

For each legal candidate and each face the method allows, the stance (`_footwork`) puts p_k
as near the face's comfortable point c_face as the base reaches in the time left; the rest,
r = p_k - b, must lie in the workspace box. The score prefers points near c_face and deep in
the box: score = min(margin(r), 0.1 m) - 0.5 |r - c_face|. The best candidate wins; a previous
choice is kept unless a new one scores ``hysteresis`` higher (so re-plans do not flip-flop).
The loop over candidates and faces is one compiled kernel (`pingpong.strike.choice_kernel`,
module ``_choice_kernel``).

When no candidate is legal and reachable the reason names what failed for the candidate that
came nearest: ``no_crossing`` (the ball crosses no candidate plane: it stops, or has passed
them), ``no_bounce`` (no crossing after a bounce on the robot's half), ``double_bounce``,
``late``, ``wide``, ``deep``, ``high`` or ``low``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from pingpong.ball import BallParams
from pingpong.perception import PredictorParams, StrikePrediction, fly_to_planes, predict_strike
from pingpong.robot import Face, RobotDescription

from ._choice_kernel import REASONS, choice_arrays, choice_kernel

if TYPE_CHECKING:
    from pingpong.perception import BallEstimator

    from ._planner import StrikePlanner

__all__ = ["ChoiceGeometry", "StrikePoint", "candidate_planes", "choose_on_estimate",
           "choose_strike_point", "predict_on_estimate"]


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
        lean: The lean that takes the rest, forward [rad] (0 without one).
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
    lean: float = 0.0


def candidate_planes(robot: RobotDescription, dy: float) -> np.ndarray:
    """The candidate planes' y of W, nearest the table first, shape (k,) [m]."""
    lo, hi = robot.workspace.y_range
    step = robot.stepping
    if step is not None:
        lo, hi = lo + step.y_range[0], hi + step.y_range[1]
        lean = robot.lean
        if lean is not None:  # the lean's farthest reach, in whole steps (the same grid)
            hi += dy * np.ceil(max(0.0, float(lean.offset_W(lean.hi)[1])) / dy - 1e-9)
    n = int(np.floor((hi - lo) / dy + 1e-9)) + 1
    return hi - dy * np.arange(n)


@dataclasses.dataclass(frozen=True)
class ChoiceGeometry:
    """What `choose_strike_point` reads from the robot, as its kernel takes it.

    The same for every estimate of one robot, faces and plane spacing: a planner builds it
    once (`StrikePlanner.choice_geometry`).

    Attributes:
        ys: The candidate planes' y of W (`candidate_planes`), shape (k,) [m].
        comfort: The faces' comfortable points, shape (n_faces, 3) [m].
        box: The workspace box's [lo, hi] corners, shape (2, 3) [m].
        limits: The stepping limits (zeros for a fixed base), shape (2, 4).
        lean: `pingpong.robot.LeanGeometry.arrays` (zeros without a lean), shape (11,).
        settle: The stepping base's settle time [s] (0 for a fixed base).

    """

    ys: np.ndarray
    comfort: np.ndarray
    box: np.ndarray
    limits: np.ndarray
    lean: np.ndarray
    settle: float

    @classmethod
    def of(cls, robot: RobotDescription, faces: tuple[Face, ...], dy: float) -> ChoiceGeometry:
        """The geometry of a robot, the faces a method may use and the planes' spacing [m]."""
        comfort, box, limits = choice_arrays(robot, faces)
        lean, step = robot.lean, robot.stepping
        return cls(np.ascontiguousarray(candidate_planes(robot, dy)), comfort, box, limits,
                   np.zeros(11) if lean is None else lean.arrays(),
                   0.0 if step is None else float(step.settle_time))


def choose_strike_point(
    x: np.ndarray, t_now: float, bounced_near: bool, robot: RobotDescription,
    faces: tuple[Face, ...], base: np.ndarray, ball_params: BallParams,
    predictor: PredictorParams, min_time: float, t_base_free: float = -np.inf,
    previous: StrikePoint | None = None, hysteresis: float = 0.02,
    geometry: ChoiceGeometry | None = None,
) -> StrikePoint | str:
    """Choose the striking point of a ball estimate (module docstring).

    Args:
        x: Ball state [p, v, w] at ``t_now``, shape (9,).
        t_now: Time of the state [s].
        bounced_near: The ball has already bounced on the robot's half.
        robot: The robot (workspace, comfortable points, stepping limits).
        faces: The faces the strike method may use.
        base: Current base reference [b (2) m, b-dot (2) m/s], and with a lean [theta rad,
            theta-dot rad/s] after them (ignored for a fixed base).
        ball_params: Ball coefficients.
        predictor: Horizon, step and ``flight_dy``.
        min_time: Shortest time to the crossing [s].
        t_base_free: The base may not move before this time [s] (a reaction time).
        previous: The previous choice (kept unless beaten by ``hysteresis``).
        hysteresis: Score margin a new choice needs over the previous one [m].
        geometry: ``ChoiceGeometry.of(robot, faces, predictor.flight_dy)``, if already built
            (None: built here).

    Returns:
        The choice, or the reason none is reachable.

    """
    g = ChoiceGeometry.of(robot, faces, predictor.flight_dy) if geometry is None else geometry
    cross = fly_to_planes(x, g.ys, ball_params, predictor.horizon, predictor.step,
                          require_bounce=False)
    stepping = robot.stepping is not None
    base_arr = np.zeros(6)
    if stepping:
        base_arr[:min(len(base), 6)] = np.asarray(base, dtype=float)[:6]
    previous_face = np.array([previous is not None and f is previous.face for f in faces],
                             dtype=bool)
    code, k, f, s_x, s_y, margin, score, theta = choice_kernel(
        cross.valid, cross.t, cross.X, cross.n_bounces, g.ys, float(t_now),
        0 if bounced_near else 1, float(min_time), float(t_base_free), g.settle, stepping,
        g.limits, base_arr, g.comfort, g.box,
        np.nan if previous is None else float(previous.y), previous_face, float(hysteresis),
        g.lean)
    if code >= 0:
        return REASONS[code]
    stance = np.array([s_x, s_y]) if stepping else np.zeros(2)
    return StrikePoint(float(g.ys[k]), t_now + float(cross.t[k]), cross.X[k, 0:3].copy(),
                       faces[f], stance, margin, score, float(theta))


def choose_on_estimate(planner: StrikePlanner, predictor: PredictorParams, est: BallEstimator,
                       base: np.ndarray, t_first: float, previous: StrikePoint | None
                       ) -> StrikePoint | str:
    """The striking point on a ball filter's flight (`choose_strike_point`), for a planner.

    A ball the estimate saw bounce twice on the robot's half is no longer playable. The base
    (as ``choose_strike_point``'s) may move from the first prediction's time ``t_first`` [s]
    plus the robot's reaction time.
    """
    if est.n_bounces_near > 1:
        return "double_bounce"
    return choose_strike_point(
        est.x, float(est.t), est.n_bounces_near > 0, planner.robot, planner.method.faces(),
        base, planner.ball_params, predictor, planner.params.min_swing_time,
        t_base_free=t_first + planner.robot.reaction_time, previous=previous,
        geometry=planner.choice_geometry(predictor.flight_dy))


def predict_on_estimate(planner: StrikePlanner, predictor: PredictorParams, est: BallEstimator,
                        base: np.ndarray, t_first: float, previous: StrikePoint | None
                        ) -> tuple[StrikePrediction | None, StrikePoint | None, str | None]:
    """The striking point's prediction: on the flight (`choose_on_estimate`) or on the plane.

    Args:
        planner: The strike planner (robot, workspace, ball coefficients).
        predictor: The predictor parameters.
        est: The ball filter (started).
        base: The stepping base's state (4,) [x m, y m, x-dot m/s, y-dot m/s].
        t_first: The ball's first prediction time [s].
        previous: The flight's previous choice (None before one).

    Returns:
        (the prediction, or None; the flight's choice to keep (``previous`` when none was
        found, None on the plane); the reason when there is no prediction, else None).
    """
    choice, bounced = None, est.n_bounces > 0
    if predictor.strike_point == "flight":
        found = choose_on_estimate(planner, predictor, est, base, t_first, previous)
        if isinstance(found, str):
            return None, previous, f"unreachable: no striking point on the flight ({found})"
        choice, bounced = found, est.n_bounces_near > 0
    xs, Ps, w = est.components
    pred = predict_strike(xs, Ps, est.t, planner.ball_params, predictor, bounced_before=bounced,
                          y_strike=None if choice is None else choice.y, weights=w)
    if pred is None:
        return None, choice, ("no_crossing: the predicted ball does not cross the hitting "
                              "plane after a bounce")
    return pred, choice, None
