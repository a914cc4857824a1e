"""Predict the virtual striking point: where the ball crosses the hitting plane y = y_strike.

The estimate (mean, covariance) is rolled forward through the table bounce with the same
physics as the simulation (`pingpong.ball.advance`), for all unscented sigma points at once (one
vectorised rollout), giving p_WS, t_S and v_in with their covariance.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints

from pingpong.ball import BallEvent, BallModelError, BallParams, advance, locate_event, rk4_step

__all__ = ["PlaneCrossing", "PredictorParams", "StrikePrediction", "cross_plane", "predict_strike"]

_LOG = logging.getLogger(__name__)


@dataclass
class PredictorParams:
    """Parameters of the striking-point prediction (each a scenario parameter)."""

    y_strike: float = -1.5  # m, virtual hitting plane y = y_strike in W; DESIGN.md (Muelling 2011)
    horizon: float = 2.0  # s, longest prediction
    step: float = 0.08  # s, RK4 step of the prediction (events located inside; ~25 um)
    require_bounce: bool = True  # the crossing must come after a bounce on the table
    # plane: strike where the ball crosses y_strike (Muelling 2011; the paper's experiment);
    # flight: the point of the post-bounce flight the robot reaches best (planes dy apart).
    strike_point: str = "plane"
    flight_dy: float = 0.05  # m between the candidate planes of strike_point: flight
    sigma_alpha: float = 1.0  # -, Merwe sigma-point spread alpha (with beta 2, kappa 0)


@dataclass(frozen=True)
class PlaneCrossing:
    """Crossing of the plane y = y_strike for a batch of states.

    Attributes:
        valid: Rows that crossed (after a bounce if required), shape (N,) bool.
        t: Crossing times relative to the start, shape (N,), s (NaN if not valid).
        X: States at the crossing, shape (N, 9) (NaN rows if not valid).
        bounced: Rows that bounced on the table before crossing, shape (N,) bool.
        n_bounces: Table bounces on the robot's half (y < 0 of W) of each row before its
            crossing (or the horizon), shape (N,).

    """

    valid: np.ndarray
    t: np.ndarray
    X: np.ndarray
    bounced: np.ndarray
    n_bounces: np.ndarray | None = None


def cross_plane(
    X0: np.ndarray,
    y_strike: float | np.ndarray,
    params: BallParams,
    horizon: float = 2.0,
    step: float = 0.08,
    require_bounce: bool = True,
) -> PlaneCrossing:
    """Fly ball states until each crosses the plane y = y_strike (either direction).

    Args:
        X0: Start states, shape (N, 9).
        y_strike: Plane offset, m; or one per row, shape (N,).
        params: Ball coefficients.
        horizon: Longest flight, s.
        step: RK4 step, s (bounces and the crossing are located inside a step).
        require_bounce: If True a crossing before any table bounce makes the row invalid.

    Returns:
        The `PlaneCrossing`.

    """
    X = np.array(X0, float, copy=True)
    n = X.shape[0]
    if n > 1 and np.all(X == X[:1]):  # one flight to many planes: fly it once
        return _cross_planes_of_one(X[:1], y_strike, params, horizon, step, require_bounce)
    alive = np.ones(n, dtype=bool)
    pending = np.ones(n, dtype=bool)
    bounced = np.zeros(n, dtype=bool)
    n_bounces = np.zeros(n, dtype=int)
    y_strike = np.broadcast_to(np.asarray(y_strike, dtype=float), (n,))
    valid = np.zeros(n, dtype=bool)
    t_cross = np.full(n, np.nan)
    X_cross = np.full((n, 9), np.nan)
    t = 0.0
    events: list[BallEvent] = []
    n_steps = int(math.ceil(horizon / step))
    for _ in range(n_steps):
        events.clear()
        was_alive = alive.copy()
        Xn = advance(X, step, params, alive, t0=t, events=events)
        for e in events:
            if e.kind == "table":
                bounced[e.row] = True
                n_bounces[e.row] += pending[e.row] and e.p_WB[1] < 0.0
        g0 = X[:, 1] - y_strike
        g1 = Xn[:, 1] - y_strike
        crossed = pending & (np.sign(g0) != np.sign(g1)) & (g0 != 0.0)
        if np.any(crossed):
            idx = np.flatnonzero(crossed)
            _locate(idx, X, Xn, g0, g1, events, was_alive, alive, t, step, y_strike, params,
                    t_cross, X_cross)
            pending[idx] = False
            valid[idx] = bounced[idx] | (not require_bounce)
        X = Xn
        t += step
        pending &= alive
        if not np.any(pending):
            break
    t_cross[~valid] = np.nan
    X_cross[~valid] = np.nan
    return PlaneCrossing(valid, t_cross, X_cross, bounced, n_bounces)


def _cross_planes_of_one(X: np.ndarray, y_strike: float | np.ndarray, params: BallParams,
                         horizon: float, step: float, require_bounce: bool) -> PlaneCrossing:
    """`cross_plane` of N equal states (the first, X shape (1, 9)) to N planes y_strike (N,).

    The same steps as `cross_plane` on one row: every row's flight is this row's (to rounding
    of the batched arithmetic, ~1e-16), its crossings and bounces counted for every plane.
    """
    y_strike = np.asarray(y_strike, dtype=float).reshape(-1)
    n = y_strike.size
    alive = np.ones(1, dtype=bool)
    pending = np.ones(n, dtype=bool)
    bounced = np.zeros(n, dtype=bool)
    n_bounces = np.zeros(n, dtype=int)
    valid = np.zeros(n, dtype=bool)
    t_cross = np.full(n, np.nan)
    X_cross = np.full((n, 9), np.nan)
    t = 0.0
    events: list[BallEvent] = []
    for _ in range(int(math.ceil(horizon / step))):
        events.clear()
        was_alive = alive.copy()
        Xn = advance(X, step, params, alive, t0=t, events=events)
        for e in events:
            if e.kind == "table":
                bounced[:] = True
                n_bounces += pending & (e.p_WB[1] < 0.0)
        g0 = X[0, 1] - y_strike
        g1 = Xn[0, 1] - y_strike
        crossed = pending & (np.sign(g0) != np.sign(g1)) & (g0 != 0.0)
        if np.any(crossed):
            idx = np.flatnonzero(crossed)
            rows = [BallEvent(e.kind, e.t, e.p_WB, row=int(i)) for e in events for i in idx]
            _locate(idx, np.repeat(X, n, axis=0), np.repeat(Xn, n, axis=0), g0, g1, rows,
                    np.repeat(was_alive, n), np.repeat(alive, n), t, step, y_strike, params,
                    t_cross, X_cross)
            pending[idx] = False
            valid[idx] = bounced[idx] | (not require_bounce)
        X = Xn
        t += step
        pending &= alive[0]
        if not np.any(pending):
            break
    t_cross[~valid] = np.nan
    X_cross[~valid] = np.nan
    return PlaneCrossing(valid, t_cross, X_cross, bounced, n_bounces)


def _locate(idx: np.ndarray, X: np.ndarray, Xn: np.ndarray, g0: np.ndarray, g1: np.ndarray,
            events: list[BallEvent], was_alive: np.ndarray, alive: np.ndarray, t: float,
            step: float, y_strike: np.ndarray, params: BallParams, t_cross: np.ndarray,
            X_cross: np.ndarray) -> None:
    """Locate the crossings of rows ``idx`` in the step from t [s] (fills t_cross, X_cross)."""
    # Locate from the state at the step start; a bounce inside this step is rare (the
    # plane is off the table) and then the end state is used with a backward search.
    bounced_now = {e.row for e in events if e.kind == "table"}
    plain = np.array([i not in bounced_now for i in idx], dtype=bool)
    plain |= was_alive[idx] & ~alive[idx]  # stopped at the end of the step: go forward
    if np.any(plain):
        ip = idx[plain]
        # y(t) is nearly linear: one Newton step after the secant is sub-micrometre.
        tau, Xc = locate_event(X[ip], step, g0[ip], g1[ip],
                               lambda Y, ys=y_strike[ip]: (Y[:, 1] - ys, Y[:, 4]),
                               params, iterations=1)
        t_cross[ip] = t + tau[:, 0]
        X_cross[ip] = Xc
    if np.any(~plain):
        # Bounce and crossing in the same step: search backward from the step end
        # (the plane lies beyond the table, so the crossing follows the bounce).
        ib = idx[~plain]
        Xe = Xn[ib]
        back = np.zeros((ib.size, 1))
        Xc = Xe
        for _ in range(3):
            back = back + ((Xc[:, 1] - y_strike[ib]) / Xc[:, 4])[:, None]
            Xc = rk4_step(Xe, -back, params)
        t_cross[ib] = t + step - back[:, 0]
        X_cross[ib] = Xc


@functools.lru_cache(maxsize=8)
def _sigma_points(dim: int, alpha: float) -> MerweScaledSigmaPoints:
    """Cached Merwe sigma-point generator (beta 2, kappa 0); weights depend only on dim, alpha."""
    return MerweScaledSigmaPoints(dim, alpha=alpha, beta=2.0, kappa=0.0)


@dataclass(frozen=True)
class StrikePrediction:
    """Predicted virtual striking point.

    Attributes:
        t_S: Absolute time of the crossing, s.
        p_WS: Striking point (ball centre), shape (3,), m, frame W.
        v_in: Ball velocity at the striking point, shape (3,), m/s, frame W.
        w_in: Ball angular velocity at the striking point, shape (3,), rad/s.
        cov: Covariance of [p_WS (3), v_in (3), t_S], shape (7, 7), SI units.
        n_sigma_failed: Sigma points that did not reach the plane (excluded from cov).

    """

    t_S: float
    p_WS: np.ndarray
    v_in: np.ndarray
    w_in: np.ndarray
    cov: np.ndarray
    n_sigma_failed: int = 0

    @property
    def cov_p(self) -> np.ndarray:
        """Covariance of p_WS, shape (3, 3), m^2."""
        return self.cov[0:3, 0:3]

    @property
    def cov_v(self) -> np.ndarray:
        """Covariance of v_in, shape (3, 3), (m/s)^2."""
        return self.cov[3:6, 3:6]

    @property
    def var_t(self) -> float:
        """Variance of t_S, s^2."""
        return float(self.cov[6, 6])


def predict_strike(
    x: np.ndarray,
    P: np.ndarray,
    t_now: float,
    ball_params: BallParams | None = None,
    params: PredictorParams | None = None,
    bounced_before: bool = False,
) -> StrikePrediction | None:
    """Roll an estimate forward through the bounce to the virtual hitting plane.

    Args:
        x: Estimated state [p, v, w] at ``t_now``, shape (9,) (or (6,): spin taken as zero).
        P: Its covariance, shape (9, 9) (or (6, 6)).
        t_now: Time of the estimate, s.
        ball_params: Ball coefficients (defaults if None).
        params: Predictor parameters (defaults if None).
        bounced_before: The ball has already bounced on the table (e.g. the estimator's
            ``n_bounces > 0``), so the crossing needs no further bounce.

    Returns:
        The `StrikePrediction`, or None if the mean does not reach the plane (after a bounce,
        if required) within the horizon.

    Raises:
        BallModelError: x or P has the wrong shape.

    """
    ball_params = ball_params or BallParams()
    params = params or PredictorParams()
    x = np.asarray(x, float).ravel()
    P = np.asarray(P, float)
    if x.size not in (6, 9) or P.shape != (x.size, x.size):
        raise BallModelError(f"x must have 6 or 9 entries and P match, got {x.shape}, {P.shape}")
    dim = x.size
    points = _sigma_points(dim, params.sigma_alpha)
    try:
        sigmas = points.sigma_points(x, 0.5 * (P + P.T))
    except np.linalg.LinAlgError:
        _LOG.warning("predict_strike: covariance is not positive definite; using the mean only")
        sigmas = x[None]
    if dim == 6:
        sigmas = np.hstack([sigmas, np.zeros((sigmas.shape[0], 3))])
    crossing = cross_plane(sigmas, params.y_strike, ball_params, params.horizon, params.step,
                           params.require_bounce and not bounced_before)
    if not crossing.valid[0]:
        return None
    Y = np.hstack([crossing.X[:, 0:6], crossing.t[:, None]])
    wc = points.Wc if sigmas.shape[0] > 1 else np.ones(1)
    wm = points.Wm if sigmas.shape[0] > 1 else np.ones(1)
    n_failed = int((~crossing.valid).sum())
    if n_failed == 0:
        mean = wm @ Y
        dev = Y - mean
        cov = (wc[:, None] * dev).T @ dev
    else:
        mean = Y[0]
        ok = crossing.valid.copy()
        if sigmas.shape[0] > 1:
            half = dim
            pair = ok[1:1 + half] & ok[1 + half:]
            ok[1:1 + half] = pair
            ok[1 + half:] = pair
        dev = Y[ok] - mean
        cov = (wc[ok][:, None] * dev).T @ dev
    return StrikePrediction(
        t_S=t_now + float(mean[6]),
        p_WS=mean[0:3].copy(),
        v_in=mean[3:6].copy(),
        w_in=crossing.X[0, 6:9].copy(),
        cov=0.5 * (cov + cov.T),
        n_sigma_failed=n_failed,
    )
