"""Predict the virtual striking point: where the ball crosses the hitting plane y = y_strike.

The estimate (mean, covariance) is rolled forward through the table bounce with the same
physics as the simulation (`pingpong.ball.advance`, compiled in `pingpong.ball.planes_kernel`),
for every unscented sigma point, giving p_WS, t_S and v_in with their covariance.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints

from pingpong.ball import BallModelError, BallParams, planes_kernel, planes_rows_kernel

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

    Each flight is `pingpong.ball.planes_kernel` (compiled; `planes_rows_kernel` for many
    flights); equal rows to several planes are flown once.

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
    X = np.array(X0, float, order="C")
    n = X.shape[0]
    ys = np.array(np.broadcast_to(np.asarray(y_strike, dtype=float), (n,)), order="C")
    phys = (float(params.k_magnus), float(params.k_drag), float(params.gravity),
            float(params.radius), float(params.table_restitution), float(params.table_friction))
    n_steps = int(math.ceil(horizon / step))
    args = (ys, float(step), n_steps, bool(require_bounce), phys)
    if n > 1 and np.all(X == X[:1]):  # one flight to many planes: fly it once
        return PlaneCrossing(*planes_kernel(X[0], *args))
    return PlaneCrossing(*planes_rows_kernel(X, *args))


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
