"""The strike planner: ball estimate -> striking requirement -> SADMP paddle path -> joint spline.

One plan (`StrikePlanner.plan`):

1. `pingpong.perception.predict_strike`: the virtual striking point p_WS (ball centre on the
   hitting plane), the time t_S and the incoming velocity v_in.
2. `fast_requirement`: the outgoing velocity to the scenario's landing target by shooting
   through the drag/Magnus flight (batched finite-difference Newton, warm-started from the
   previous plan), the racket law's paddle normal n_W and the paddle velocity v_WP_W that gives
   it through `pingpong.ball.paddle_rebound` (with friction). It solves the same equations as
   `pingpong.strike.solve_strike`, which takes ~0.16 s a call here, too slow for re-planning;
   `solve_strike` is the fallback when the fast Newton iteration finds no flight.
3. The face (`choose_face`): "sadmp" uses the paper's rule, the face of the principal style whose
   goal is nearer along the lateral axis x of W; "nearest_dmp" the face of the nearest style
   (Euclidean, as its weights); "forehand_only"/"backhand_only" a fixed face.
4. The blade-centre target p_WP* = p_WS - r_ball n_W (the ball touches the face at t_S), and a
   moving-target SADMP rollout from the swing start to p_WP* arriving with v_WP_W at t_S, with
   weights blended per DoF by eq. 13 ("sadmp"), the nearest style's weights ("nearest_dmp"),
   or one style's weights (fixed-face methods). A re-plan keeps the swing's start and phase
   and adds a quintic correction that starts at the current reference's paddle position and
   velocity and vanishes at t_S, so the reference stays continuous in position and velocity.
5. A follow-through (the paddle decelerates to rest in ``follow_through`` s, as in the
   demonstrations) and the face normal's path (slerp from the current normal to n_W with the
   demonstrations' minimum-jerk timing, then 40 % of the way back to the ready normal).
6. IK at knots ``knot_dt`` apart (the first knot is the current reference q itself; damped
   least squares from the extrapolated previous knot, Drake's full IK only where that fails),
   a C2 cubic joint spline, and a joint-space quintic back to the ready posture.

Before the swing starts (``swing_time`` before t_S) the arm holds the ready posture.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from pingpong.ball import (
    NET_HEIGHT,
    TABLE_HALF_LENGTH,
    TABLE_HALF_WIDTH,
    BallParams,
    paddle_rebound,
    rk4_step,
)
from pingpong.exceptions import PingpongError, UnreachablePoseError
from pingpong.perception import PredictorParams, StrikePrediction, predict_strike
from pingpong.robot import READY_N_FOREHAND_W, READY_P_WP, ArmKinematics, Face, face_normal_sign
from sadmp import SADMPError, StyleAdaptiveDMP
from sadmp.transformation import quintic

from ._params import PlannerParams
from ._requirement import StrikeError, StrikingParams, solve_strike

__all__ = [
    "FastRequirement",
    "PlanOutcome",
    "StrikePlan",
    "StrikePlanner",
    "APPROACH_ANGLE_TOL",
    "APPROACH_POSITION_TOL",
    "IK_ANGLE_TOL",
    "IK_POSITION_TOL",
    "IMPACT_WINDOW",
    "KNOT_SPEED_FACTOR",
    "LIMIT_GAIN",
    "LIMIT_ZONE",
    "WORKSPACE_X_W",
    "WORKSPACE_Z_W",
    "choose_face",
    "fast_requirement",
    "minimum_jerk",
    "quintic_coefficients",
]

_LOG = logging.getLogger(__name__)

WORKSPACE_X_W: tuple[float, float] = (-0.40, 0.80)
"""Lateral range of striking points on the hitting plane the arm reaches with a paddle normal
toward +y (an IK sweep at y = -1.52 m of W, both faces, heights 0.1-0.55 m) [m]."""
WORKSPACE_Z_W: tuple[float, float] = (0.08, 0.60)
"""Height range of that sweep (ball centre above the table surface) [m]."""
IK_POSITION_TOL: float = 5e-4
"""Blade-centre tolerance of a path knot's IK [m]."""
IK_ANGLE_TOL: float = 2e-3
"""Face-normal tolerance of a path knot's IK [rad]."""
APPROACH_POSITION_TOL: float = 2e-3
"""Blade-centre tolerance of knots farther than ``IMPACT_WINDOW`` from the impact [m]."""
APPROACH_ANGLE_TOL: float = 0.25
"""Face-normal tolerance of those knots [rad]: the backswing's normal is free-er, which keeps
the DLS on one IK branch where the wrist's pitch limit binds (instead of a full re-solve)."""
IMPACT_WINDOW: float = 0.045
"""Knots within this time of the impact use the tight tolerances [s]."""
LIMIT_ZONE: float = 0.3
"""A joint this close to a limit is pushed away from it in the IK's null space [rad]."""
KNOT_SPEED_FACTOR: float = 1.5
"""A plan whose knots need a joint faster than this times its velocity limit (an IK branch
jump) is refused; the previous plan, if any, stays in force [-]."""
LIMIT_GAIN: float = 0.5
"""Fraction of the intrusion into ``LIMIT_ZONE`` removed per IK iteration [-]."""


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk timing 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1] (clipped)."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def quintic_coefficients(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray,
                         v1: np.ndarray, a1: np.ndarray, T: float) -> np.ndarray:
    """Coefficients c (6, D) of p(t) = sum_k c_k t^k on [0, T] with the given end states.

    Args:
        p0: Start position, shape (D,).
        v0: Start velocity, shape (D,).
        a0: Start acceleration, shape (D,).
        p1: End position, shape (D,).
        v1: End velocity, shape (D,).
        a1: End acceleration, shape (D,).
        T: Duration [s], > 0.

    Returns:
        Shape (6, D).

    """
    return quintic(*(np.asarray(v, dtype=float) for v in (p0, v0, a0, p1, v1, a1)),
                   T).coefficients


def _quintic_eval(c: np.ndarray, t: np.ndarray | float, order: int = 0) -> np.ndarray:
    """Evaluate a quintic (6, D) or its derivative of ``order`` at times t, shape (len(t), D)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    powers = np.arange(6)
    coef = np.ones(6)
    for k in range(order):
        coef = coef * np.maximum(powers - k, 0)
    exps = np.maximum(powers - order, 0)
    V = coef[None, :] * t[:, None] ** exps[None, :]
    return V @ c


def _slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit vectors a -> b at fractions s, shape (len(s), 3)."""
    omega = float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
    s = np.asarray(s, dtype=float)[:, None]
    if omega < 1e-6:
        return np.tile(b, (s.shape[0], 1))
    return (np.sin((1 - s) * omega) * a + np.sin(s * omega) * b) / np.sin(omega)


@dataclasses.dataclass(frozen=True)
class FastRequirement:
    """What the paddle must do at the striking point (see `pingpong.strike.StrikeRequirement`).

    Attributes:
        v_out: Outgoing ball velocity, shape (3,) [m/s], W.
        paddle_normal_W: Unit normal of the striking face toward the outgoing ball, shape (3,).
        v_WP_W: Paddle velocity at impact, shape (3,) [m/s], W.
        landing_W: Predicted landing point (ball centre), shape (3,) [m].
        net_margin: Clearance of the ball's bottom over the net top [m].

    """

    v_out: np.ndarray
    paddle_normal_W: np.ndarray
    v_WP_W: np.ndarray
    landing_W: np.ndarray
    net_margin: float


def _fly_batch(X0: np.ndarray, params: BallParams, step: float, horizon: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Free flights of states (N, 9): landing points (N, 3) on z = radius and net heights (N,).

    A crossing inside an RK4 step is located by a secant guess, one RK4 step to it and a
    first-order correction (sub-millimetre for steps of tens of ms); NaN where not reached.
    """
    R = params.radius
    X = np.array(X0, dtype=float)
    n = X.shape[0]
    land = np.full((n, 3), np.nan)
    z_net = np.full(n, np.nan)
    pending = np.ones(n, dtype=bool)
    for _ in range(int(math.ceil(horizon / step))):
        Xn = rk4_step(X, step, params)
        cross = np.isnan(z_net) & (X[:, 1] < 0.0) & (Xn[:, 1] >= 0.0)
        if np.any(cross):
            tau = step * (-X[cross, 1] / (Xn[cross, 1] - X[cross, 1]))
            Xc = rk4_step(X[cross], tau[:, None], params)
            dt = -Xc[:, 1] / Xc[:, 4]
            z_net[cross] = Xc[:, 2] + dt * Xc[:, 5]
        hit = pending & (X[:, 2] >= R) & (Xn[:, 2] < R)
        if np.any(hit):
            tau = step * (X[hit, 2] - R) / (X[hit, 2] - Xn[hit, 2])
            Xc = rk4_step(X[hit], tau[:, None], params)
            dt = (R - Xc[:, 2]) / Xc[:, 5]
            land[hit] = Xc[:, 0:3] + dt[:, None] * Xc[:, 3:6]
            pending &= ~hit
        X = Xn
        if not np.any(pending):
            break
    return land, z_net


def fast_requirement(
    p_WS: np.ndarray,
    v_in: np.ndarray,
    w_in: np.ndarray,
    target_W: np.ndarray,
    ball_params: BallParams,
    params: StrikingParams,
    v_out_guess: np.ndarray | None = None,
    step: float = 0.06,
    max_iterations: int = 8,
) -> FastRequirement:
    """Outgoing velocity by shooting, then the paddle normal and velocity (racket law).

    Same equations as `pingpong.strike.solve_strike` (landing at the target's x, y; crossing
    the net at ``net_clearance`` above it; mirror law for the normal; friction solved through
    `paddle_rebound`), solved by Newton steps with a batched finite-difference Jacobian.

    Args:
        p_WS: Striking point (ball centre), shape (3,) [m], W.
        v_in: Incoming ball velocity, shape (3,) [m/s].
        w_in: Incoming spin, shape (3,) [rad/s].
        target_W: Landing target, shape (2,) or (3,) [m] (x, y used).
        ball_params: Ball coefficients.
        params: Striking parameters (net clearance, margin, tolerance).
        v_out_guess: Warm start of v_out, shape (3,) [m/s] (a drag-free guess if None).
        step: RK4 step of the shooting flights [s].
        max_iterations: Newton iterations per shooting.

    Returns:
        The requirement.

    Raises:
        StrikeError: No flight reaches the target, or the net margin is below the minimum.

    """
    target = np.asarray(target_W, dtype=float).ravel()[:2]
    if not (0.0 < target[1] <= TABLE_HALF_LENGTH and abs(target[0]) <= TABLE_HALF_WIDTH):
        raise StrikeError(f"target_W must lie on the opponent's half (y > 0), got {target}")
    R = ball_params.radius
    z_aim = NET_HEIGHT + R + params.net_clearance
    eps = ball_params.paddle_restitution
    if v_out_guess is None:
        # Drag-free flight through (y = 0, z_aim) to the target: alpha is the fraction of the
        # horizontal distance to the net, T the flight time; +10 % speed for the drag.
        d = target - p_WS[:2]
        g = ball_params.gravity
        alpha = float(np.clip(-p_WS[1] / max(d[1], 1e-6), 0.1, 0.9))
        T2 = 2.0 * (z_aim - p_WS[2] - alpha * (R - p_WS[2])) / (g * alpha * (1.0 - alpha))
        T = math.sqrt(T2) if T2 > 0.04 else max(float(np.linalg.norm(d)) / 6.0, 0.2)
        v = np.array([d[0] / T, d[1] / T, (R - p_WS[2] + 0.5 * g * T * T) / T]) * 1.1
    else:
        v = np.array(v_out_guess, dtype=float)
    w_out = np.array(w_in, dtype=float)
    h = 1e-3
    horizon = params.horizon

    def residuals(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X0 = np.hstack([np.tile(p_WS, (V.shape[0], 1)), V, np.tile(w_out, (V.shape[0], 1))])
        land, z_net = _fly_batch(X0, ball_params, step, horizon)
        r = np.column_stack([land[:, 0] - target[0], land[:, 1] - target[1], z_net - z_aim])
        return r, land

    v_P = np.zeros(3)
    n = np.array([0.0, 1.0, 0.0])
    for _outer in range(2):
        dv_step = np.zeros(3)
        for _ in range(max_iterations):
            V = np.vstack([v, v + h * np.eye(3)])
            r, lands = residuals(V)
            for _halving in range(4):  # backtrack a Newton step that left the valid flights
                if np.all(np.isfinite(r)):
                    break
                dv_step = 0.5 * dv_step
                v = v + dv_step
                V = np.vstack([v, v + h * np.eye(3)])
                r, lands = residuals(V)
            if not np.all(np.isfinite(r)):
                raise StrikeError(f"shooting found no flight to the target {target} from "
                                  f"p_WS={np.round(p_WS, 3)} with v_out={np.round(v, 2)}")
            if np.max(np.abs(r[0])) < 0.5 * params.landing_tolerance:
                break
            J = ((r[1:] - r[0]) / h).T
            try:
                dv_step = -np.linalg.solve(J, r[0])
            except np.linalg.LinAlgError as err:
                raise StrikeError(f"shooting Jacobian is singular at v_out={np.round(v, 2)} "
                                  f"for p_WS={np.round(p_WS, 3)}") from err
            v = v + dv_step
        else:
            if np.max(np.abs(r[0])) > params.landing_tolerance:
                raise StrikeError(f"shooting missed the target {target} by "
                                  f"{np.max(np.abs(r[0])):.4f} m")
        dv = v - v_in
        n = dv / np.linalg.norm(dv)
        speed = (v @ n + eps * (v_in @ n)) / (1.0 + eps)
        v_P = speed * n
        if ball_params.paddle_friction > 0.0:
            for _ in range(6):
                f0 = paddle_rebound(v_in, w_in, n, v_P, ball_params)[0] - v
                if np.max(np.abs(f0)) < 1e-4:
                    break
                Jp = np.column_stack([
                    (paddle_rebound(v_in, w_in, n, v_P + h * e, ball_params)[0] - v - f0) / h
                    for e in np.eye(3)])
                v_P = v_P - np.linalg.lstsq(Jp, f0, rcond=None)[0]  # (SVD: never singular)
        w_new = paddle_rebound(v_in, w_in, n, v_P, ball_params)[1]
        if np.allclose(w_new, w_out, atol=0.5):
            break
        w_out = w_new
    r, lands = residuals(v[None])
    margin = float(r[0, 2] + params.net_clearance)
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    return FastRequirement(v, n, v_P, lands[0], margin)


def choose_face(method: str, model: StyleAdaptiveDMP, p_goal_W: np.ndarray) -> Face:
    """The striking face for a blade-centre goal.

    Args:
        method: One of ``pingpong.scenario.METHODS``.
        model: The strike model (``style_faces_``: one face per principal style).
        p_goal_W: The blade-centre goal, shape (3,) [m], W.

    Returns:
        "sadmp": the face of the style whose principal goal is nearer along x of W (the
        paper's rule: decided by the impact point); "nearest_dmp": the face of the nearest
        style (Euclidean); otherwise the method's fixed face.

    Raises:
        PingpongError: Unknown method.

    """
    faces = model.style_faces_
    goals = model.principal_goals
    if method == "sadmp":
        return faces[int(np.argmin(np.abs(goals[:, 0] - p_goal_W[0])))]
    if method == "nearest_dmp":
        return faces[int(model.nearest_style(p_goal_W))]
    if method == "forehand_only":
        return Face.FOREHAND
    if method == "backhand_only":
        return Face.BACKHAND
    raise PingpongError(f"method: {method!r} is not a strike method")


@dataclasses.dataclass
class StrikePlan:
    """A joint reference: hold, swing spline (to the end of the follow-through), return, hold.

    Attributes:
        t_start: Start of the swing spline [s].
        t_hit: Planned impact time t_S [s].
        t_end: End of the follow-through (start of the return) [s].
        spline: Joint spline on [t_start, t_end] (7 rows).
        q_hold: Posture held before ``t_start``, shape (7,) [rad].
        return_coefficients: Joint quintic (6, 7) of the return, time from ``t_end``.
        return_time: Duration of the return [s].
        q_ready: Posture held after the return, shape (7,) [rad].
        p_WS: Predicted striking point (ball centre), shape (3,) [m].
        p_WP_target: Blade-centre goal at t_S, shape (3,) [m].
        v_WP_W: Paddle velocity required at t_S, shape (3,) [m/s].
        n_W: Required face normal at t_S, shape (3,).
        face: The striking face.
        p_WP_path: Planned blade-centre path at the knots, shape (K, 3) [m].
        t_knots: Knot times, shape (K,) [s].
        swing_start: The swing's start (DMP phase 0) [s] and blade centre there, shape (3,).
        style_coefficients: Eq. 13 coefficients of the goal, shape (D, M).
        v_out_guess: The outgoing velocity found (warm start of the next plan), shape (3,).
        q_hit: Joint angles at the impact knot (warm start of the next plan), shape (7,) [rad].

    """

    t_start: float
    t_hit: float
    t_end: float
    spline: PiecewisePolynomial
    q_hold: np.ndarray
    return_coefficients: np.ndarray
    return_time: float
    q_ready: np.ndarray
    p_WS: np.ndarray
    p_WP_target: np.ndarray
    v_WP_W: np.ndarray
    n_W: np.ndarray
    face: Face
    p_WP_path: np.ndarray
    t_knots: np.ndarray
    swing_start: tuple[float, np.ndarray]
    style_coefficients: np.ndarray
    v_out_guess: np.ndarray
    q_hit: np.ndarray | None = None

    def reference(self, t: float) -> np.ndarray:
        """Joint reference [q (7) rad, q-dot (7) rad/s, q-double-dot (7) rad/s^2] at time t."""
        if t < self.t_start:
            return np.concatenate([self.q_hold, np.zeros(14)])
        if t <= self.t_end:
            return np.concatenate([self.spline.value(t).ravel(),
                                   self.spline.EvalDerivative(t, 1).ravel(),
                                   self.spline.EvalDerivative(t, 2).ravel()])
        s = t - self.t_end
        if s <= self.return_time:
            c = self.return_coefficients
            return np.concatenate([_quintic_eval(c, s, k)[0] for k in range(3)])
        return np.concatenate([self.q_ready, np.zeros(14)])


@dataclasses.dataclass
class PlanOutcome:
    """Result of one planning attempt.

    Attributes:
        plan: The new plan, or None.
        reason: Why no plan was made (None if planned).
        latency_s: Wall-clock time of the attempt [s].
        prediction: The prediction used, or None.

    """

    plan: StrikePlan | None
    reason: str | None
    latency_s: float
    prediction: StrikePrediction | None = None


class StrikePlanner:
    """Plans and re-plans strikes for one ball (holds the warm starts between plans).

    Args:
        model: Strike model from `pingpong.learning.learn_strike_model`.
        kinematics: The arm's kinematics (shared; made if None).
        method: One of ``pingpong.scenario.METHODS``.
        planner: Planner parameters.
        ball_params: Ball coefficients.
        predictor: Predictor parameters.
        striking: Return-planning parameters.

    """

    def __init__(
        self,
        model: StyleAdaptiveDMP,
        kinematics: ArmKinematics | None = None,
        method: str = "sadmp",
        planner: PlannerParams | None = None,
        ball_params: BallParams | None = None,
        predictor: PredictorParams | None = None,
        striking: StrikingParams | None = None,
    ) -> None:
        if not hasattr(model, "style_faces_"):
            raise PingpongError("model.style_faces_: missing; learn the model with "
                                "pingpong.learning.learn_strike_model, or after "
                                "sadmp.load_model call demonstrations.attach_style_faces")
        self.model = model
        self.kin = kinematics or ArmKinematics()
        self.method = method
        self.params = planner or PlannerParams()
        self.ball_params = ball_params or BallParams()
        self.predictor = predictor or PredictorParams()
        self.striking = striking or StrikingParams()
        self.q_ready = self.kin.solve_pose(READY_P_WP, READY_N_FOREHAND_W, Face.FOREHAND)
        self._style_index = {face: k for k, face in enumerate(model.style_faces_)}

    # -- the pieces ------------------------------------------------------------------------
    def _dmp_path(self, goal: np.ndarray, v_goal: np.ndarray, x0: np.ndarray, tau: float,
                  face: Face) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """SADMP rollout on a grid ending exactly at tau: (t (T,), x (T, 3), xd (T, 3))."""
        n = max(2, int(round(tau / self.params.dmp_dt)))
        dt = tau / n
        method = self.method
        if method in ("sadmp", "nearest_dmp"):
            r = self.model.rollout(goal, x0=x0, duration=tau, dt=dt,
                                   method="sadmp" if method == "sadmp" else "nearest",
                                   goal_velocity=v_goal)
        else:
            w = self.model.principal_weights_[self._style_index[face]]
            r = self.model.system_.rollout(w, x0, goal, tau, dt, goal_velocity=v_goal)
        t, x, xd = np.asarray(r.t), np.asarray(r.x), np.asarray(r.xd)
        keep = t <= tau + 1e-9
        return t[keep], x[keep], xd[keep]

    def _normal(self, q: np.ndarray, face: Face) -> np.ndarray:
        return face_normal_sign(face) * self.kin.forward_kinematics(q).rotation().col(2)

    def plan(
        self,
        t_now: float,
        x_ball: np.ndarray,
        P_ball: np.ndarray,
        bounced: bool,
        reference: np.ndarray,
        previous: StrikePlan | None = None,
    ) -> PlanOutcome:
        """Plan (or re-plan) a strike from a ball estimate and the current joint reference.

        Args:
            t_now: Time of the estimate and of the reference [s].
            x_ball: Ball estimate [p, v, w] at t_now, shape (9,).
            P_ball: Its covariance, shape (9, 9).
            bounced: The ball has already bounced on our side.
            reference: Current joint reference [q, q-dot, q-double-dot], shape (21,).
            previous: The plan being executed (its swing start is kept), or None.

        Returns:
            The outcome (a plan, or the reason there is none); never raises for a ball that
            cannot be struck.

        """
        t0 = time.perf_counter()

        def done(plan: StrikePlan | None, reason: str | None,
                 pred: StrikePrediction | None = None) -> PlanOutcome:
            return PlanOutcome(plan, reason, time.perf_counter() - t0, pred)

        pred = predict_strike(x_ball, P_ball, t_now, self.ball_params, self.predictor,
                              bounced_before=bounced)
        if pred is None:
            return done(None, "no_crossing: the predicted ball does not cross the hitting "
                              "plane after a bounce")
        out = self.plan_from_prediction(t_now, pred, reference, previous)
        out.latency_s = time.perf_counter() - t0
        return out

    def plan_from_prediction(
        self,
        t_now: float,
        pred: StrikePrediction,
        reference: np.ndarray,
        previous: StrikePlan | None = None,
    ) -> PlanOutcome:
        """Plan a strike for a given striking-point prediction (the steps after 1.).

        Args:
            t_now: Current time [s].
            pred: The striking point, time and incoming ball velocity/spin.
            reference: Current joint reference [q, q-dot, q-double-dot], shape (21,).
            previous: The plan being executed, or None.

        Returns:
            The outcome (its latency covers this call only).

        """
        t0 = time.perf_counter()

        def done(plan: StrikePlan | None, reason: str | None,
                 pred: StrikePrediction | None = pred) -> PlanOutcome:
            return PlanOutcome(plan, reason, time.perf_counter() - t0, pred)

        p = self.params
        remaining = pred.t_S - t_now
        started = previous is not None and previous.swing_start[0] < t_now
        if remaining < p.min_swing_time and not started:
            return done(None, f"too_late: {remaining:.3f} s to impact < min_swing_time "
                              f"{p.min_swing_time} s", pred)
        try:
            req = fast_requirement(pred.p_WS, pred.v_in, pred.w_in, p.landing_target,
                                   self.ball_params, self.striking,
                                   None if previous is None else previous.v_out_guess)
        except StrikeError:
            try:  # the robust (slow) solver of pingpong.striking, then the fast one from it
                slow = solve_strike(pred.p_WS, pred.v_in, p.landing_target, pred.w_in,
                                    self.ball_params, self.striking)
                req = fast_requirement(pred.p_WS, pred.v_in, pred.w_in, p.landing_target,
                                       self.ball_params, self.striking, slow.v_out)
            except StrikeError as err:
                return done(None, f"no_return: {err}", pred)
        n_W = req.paddle_normal_W
        goal = pred.p_WS - self.ball_params.radius * n_W
        face = choose_face(self.method, self.model, goal)
        q_now, qd_now = reference[:7], reference[7:14]
        if started:
            t_start, x_start = previous.swing_start
        else:
            t_start = max(t_now, pred.t_S - p.swing_time)
            x_start = self.kin.forward_kinematics(self.q_ready).translation()
        tau = pred.t_S - t_start
        try:
            t_dmp, x_dmp, xd_dmp = self._dmp_path(goal, req.v_WP_W, x_start, tau, face)
        except (SADMPError, ValueError) as err:  # a degenerate request
            return done(None, f"dmp_failed: {err}", pred)
        t_dmp = t_dmp + t_start
        # Knots from the spline start to the impact, then the follow-through.
        t_first = max(t_now, t_start)
        n_app = max(2, int(math.ceil((pred.t_S - t_first) / p.knot_dt)))
        t_app = np.linspace(t_first, pred.t_S, n_app + 1)
        p_app = np.column_stack([np.interp(t_app, t_dmp, x_dmp[:, k]) for k in range(3)])
        if started:
            J = self.kin.paddle_jacobian(q_now)
            p_ref = self.kin.forward_kinematics(q_now).translation()
            v_ref = J[3:] @ qd_now
            x_now = p_app[0]
            xd_now = np.array([np.interp(t_now, t_dmp, xd_dmp[:, k]) for k in range(3)])
            c = quintic_coefficients(p_ref - x_now, v_ref - xd_now, np.zeros(3), np.zeros(3),
                                     np.zeros(3), np.zeros(3), pred.t_S - t_now)
            p_app = p_app + _quintic_eval(c, t_app - t_now)
        p_app[-1] = goal
        T_f = p.follow_through
        # Follow-through knots: knot_dt after the impact (which shapes the spline's velocity
        # at t_S), then about twice as sparse (the arm decelerates).
        dt1 = min(p.knot_dt, 0.5 * T_f)
        n_ft = max(1, int(math.ceil((T_f - dt1) / (2.0 * p.knot_dt))))
        t_ft = np.concatenate([[dt1], np.linspace(dt1, T_f, n_ft + 1)[1:]])
        p_F = goal + 0.3 * T_f * req.v_WP_W * np.array([1.0, 0.0, 1.0]) - np.array(
            [0.0, 0.05, 0.0])
        c_ft = quintic_coefficients(goal, req.v_WP_W, np.zeros(3), p_F, np.zeros(3),
                                    np.zeros(3), T_f)
        p_ftk = _quintic_eval(c_ft, t_ft)
        times = np.concatenate([t_app, pred.t_S + t_ft])
        p_knots = np.vstack([p_app, p_ftk])
        # Face normal: from the current one to n_W with the swing's minimum-jerk timing.
        q_first = q_now if started else self.q_ready
        n_first = self._normal(q_first, face)
        sigma = (t_app - t_start) / tau
        m = minimum_jerk(sigma)
        s_app = (m - m[0]) / max(1.0 - m[0], 1e-9)
        n_app_path = _slerp(n_first, n_W, s_app)
        n_ready = face_normal_sign(face) * READY_N_FOREHAND_W
        n_end = _slerp(n_W, n_ready, np.array([0.4]))[0]
        n_ft_path = _slerp(n_W, n_end, minimum_jerk(t_ft / T_f))
        n_knots = np.vstack([n_app_path, n_ft_path])
        try:
            q_hit = self._solve_hit(goal, n_W, face, previous)
            q_knots = self._solve_knots(q_first, q_hit, times, p_knots, n_knots, face,
                                        pred.t_S)
        except UnreachablePoseError as err:
            return done(None, f"unreachable: {err}", pred)
        speed = np.abs(np.diff(q_knots, axis=0)) / np.diff(times)[:, None]
        ratio = speed / self.kin.limits.velocity
        if np.max(ratio) > KNOT_SPEED_FACTOR:
            k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            return done(None, f"ik_jump: joint {j} moves {speed[k, j]:.1f} rad/s between knots "
                              f"{k} and {k + 1} (> {KNOT_SPEED_FACTOR} x its velocity limit)",
                        pred)
        qd0 = qd_now if started else np.zeros(7)
        spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            times, q_knots.T, qd0.reshape(7, 1), np.zeros((7, 1)))
        q_end = q_knots[-1]
        qdd_end = spline.EvalDerivative(times[-1], 2).ravel()
        c_ret = quintic_coefficients(q_end, np.zeros(7), qdd_end, self.q_ready, np.zeros(7),
                                     np.zeros(7), p.return_time)
        plan = StrikePlan(
            t_start=float(times[0]), t_hit=float(pred.t_S), t_end=float(times[-1]),
            spline=spline, q_hold=q_first.copy(), return_coefficients=c_ret,
            return_time=p.return_time, q_ready=self.q_ready.copy(), p_WS=pred.p_WS.copy(),
            p_WP_target=goal, v_WP_W=req.v_WP_W.copy(), n_W=n_W.copy(), face=face,
            p_WP_path=p_knots, t_knots=times, swing_start=(t_start, x_start),
            style_coefficients=self.model.style_coefficients(goal), v_out_guess=req.v_out,
            q_hit=q_hit,
        )
        return done(plan, None, pred)

    def _solve_hit(self, goal: np.ndarray, n_W: np.ndarray, face: Face,
                   previous: StrikePlan | None) -> np.ndarray:
        """Joint angles at the impact: DLS from the previous plan's, else Drake's full IK.

        Otherwise (first plan, or a face change) the candidates are Drake's full IK (seeded at
        and pulled toward the ready posture) and a DLS straight from the ready posture; the one
        nearest the ready posture (largest joint difference) is used.
        """
        if previous is not None and previous.face is face and previous.q_hit is not None:
            q, ok = self._refine(previous.q_hit, goal, n_W, face, pull=previous.q_hit)
            if ok and self.kin.min_distance(q) >= self.kin.options.min_distance:
                return q
            return self.kin.solve_pose(goal, n_W, face, q_seed=previous.q_hit,
                                       q_previous=previous.q_hit)
        kin = self.kin
        candidates = [kin.solve_pose(goal, n_W, face, q_seed=self.q_ready,
                                     q_previous=self.q_ready)]
        q = self.q_ready
        for _ in range(4):  # DLS straight from the ready posture: often a nearer branch
            q, ok = self._refine(q, goal, n_W, face)
            if ok:
                if kin.min_distance(q) >= kin.options.min_distance:
                    candidates.append(q)
                break
        return min(candidates, key=lambda c: float(np.max(np.abs(c - self.q_ready))))

    def _solve_knots(self, q_first: np.ndarray, q_hit: np.ndarray, times: np.ndarray,
                     p_knots: np.ndarray, n_knots: np.ndarray, face: Face, t_hit: float
                     ) -> np.ndarray:
        """IK of the knots after the first (fixed to q_first).

        Up to the impact, each knot is refined by DLS from a joint-space minimum-jerk blend of
        q_first to q_hit plus the previous knot's offset from that blend (and pulled toward
        the blend in the null space), so the joint path stays on one IK branch; after the
        impact, from the extrapolated previous knots (pulled toward q_hit). Knots within
        ``IMPACT_WINDOW`` of ``t_hit`` [s] use the tight tolerances; a knot the DLS cannot
        reach is solved by Drake's full IK.
        """
        kin = self.kin
        q_knots = np.zeros((times.size, 7))
        q_knots[0] = q_first
        span = max(t_hit - times[0], 1e-6)
        blend = q_first + np.outer(minimum_jerk((times - times[0]) / span), q_hit - q_first)
        for k in range(1, times.size):
            q_prev = q_knots[k - 1]
            if times[k] <= t_hit + 1e-9:
                guess = blend[k] + (q_prev - blend[k - 1])
                pull = blend[k]
            else:
                guess = 2.0 * q_prev - q_knots[k - 2]
                pull = q_hit
            near_hit = abs(times[k] - t_hit) <= IMPACT_WINDOW
            tol_p, tol_a = ((IK_POSITION_TOL, IK_ANGLE_TOL) if near_hit
                            else (APPROACH_POSITION_TOL, APPROACH_ANGLE_TOL))
            q, ok = self._refine(guess, p_knots[k], n_knots[k], face, tol_p, tol_a, pull)
            ok = ok and kin.min_distance(q) >= kin.options.min_distance
            if not ok:
                q = kin.solve_pose(p_knots[k], n_knots[k], face, q_seed=q_prev,
                                   q_previous=q_prev, knot_index=k)
            q_knots[k] = q
        return q_knots

    def _refine(self, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray, face: Face,
                tol_p: float = IK_POSITION_TOL, tol_a: float = IK_ANGLE_TOL,
                pull: np.ndarray | None = None) -> tuple[np.ndarray, bool]:
        """Damped least squares to a knot, stopping at the planner's (looser) tolerances.

        `ArmKinematics.refine_dls` with a null-space pull toward ``pull`` (the ready posture
        if None) and a push away from the joint limits (the wrist's pitch limit binds in
        right-side forehands); it stops once the blade centre is within ``tol_p`` [m] and the
        normal within ``tol_a`` [rad] (not at 2 % of the full IK's tolerance).
        """
        kin = self.kin
        return kin.refine_dls(q, p_WP, n_W, face, stop_tolerances=(tol_p, tol_a),
                              q_pull=self.q_ready if pull is None else pull,
                              limit_zone=LIMIT_ZONE, limit_gain=LIMIT_GAIN,
                              max_iterations=kin.options.dls_max_iterations)
