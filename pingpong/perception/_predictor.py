"""Predict the virtual striking point: where the ball crosses the hitting plane y = y_strike.

The estimate (mean, covariance) is rolled forward through the table bounce with the same
physics as the simulation (`pingpong.ball.advance`, compiled in `pingpong.ball.planes_kernel`),
for every unscented sigma point, giving p_WS, t_S and v_in with their covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong._validation import Checked, param
from pingpong.ball import (
    BallModelError,
    BallParams,
    ball_phys,
    planes_kernel,
    planes_rows_kernel,
)
from pingpong.exceptions import ScenarioError

from ._gaussian_sum import as_components, moments, reduce_components
from ._unscented import sigma_points, sigma_weights, unscented_moments

__all__ = ["PlaneCrossing", "PredictorParams", "StrikePrediction", "cross_plane", "fly_to_planes",
           "predict_strike"]

# Sums of fewer components are flown as they are: merging them cost about what it saved (CPU
# time per prediction on 295 logged rally predictions, docs/physics.md).
_MERGE_FROM = 10


@dataclass
class PredictorParams(Checked):
    """Parameters of the striking-point prediction (each a scenario parameter)."""

    _error = ScenarioError

    # m, virtual hitting plane y = y_strike in W; docs/design.md (Muelling 2011)
    y_strike: float = param(-1.5, ge=-3.0, lt=0.0, unit="m")
    horizon: float = param(2.0, gt=0.0, le=10.0, unit="s")  # longest prediction
    # s, RK4 step of the prediction (events located inside; ~25 um)
    step: float = param(0.08, gt=0.0, le=0.5, at_most="horizon", unit="s")
    require_bounce: bool = param(True)  # the crossing must come after a bounce on the table
    # plane: strike where the ball crosses y_strike (Muelling 2011; the paper's experiment);
    # flight: the point of the post-bounce flight the robot reaches best (planes dy apart).
    strike_point: str = param("plane", choices=("plane", "flight"))
    # m between the candidate planes of strike_point: flight
    flight_dy: float = param(0.05, gt=0.0, le=0.5, unit="m")
    # -, Merwe sigma-point spread alpha (with beta 2, kappa 0)
    sigma_alpha: float = param(1.0, gt=0.0, le=1.0)
    # nats, in a sum of 10 or more, the components that merge for less are flown merged
    # (`reduce_components`, moments kept; 0: each component flown). 0.03 cut the prediction's
    # p95 time to 0.44x but lost a rally return and the short serve 5509 (docs/benchmarks.md)
    merge_cost: float = param(0.0, ge=0.0, le=1.0, unit="nats")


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

    Raises:
        BallModelError: X0 is not (N, 9).

    """
    X = np.array(X0, float, order="C")
    if X.ndim != 2 or X.shape[1] != 9:
        raise BallModelError(f"cross_plane: X0 must be states (N, 9) [p, v, w], got shape "
                             f"{X.shape}")
    n = X.shape[0]
    ys = np.array(np.broadcast_to(np.asarray(y_strike, dtype=float), (n,)), order="C")
    return _fly(X, ys, params, horizon, step, require_bounce)


def fly_to_planes(x: np.ndarray, ys: np.ndarray, params: BallParams, horizon: float = 2.0,
                  step: float = 0.08, require_bounce: bool = True) -> PlaneCrossing:
    """One flight through many planes: `cross_plane` of x repeated once per plane.

    The flight is flown once (`pingpong.ball.planes_kernel`), as `cross_plane` flies equal
    rows: the same bits.

    Args:
        x: Start state [p, v, w], shape (9,) (or longer: the first 9 entries).
        ys: The planes' y of W, shape (N,) [m].
        params: Ball coefficients.
        horizon: Longest flight, s.
        step: RK4 step, s.
        require_bounce: If True a crossing before any table bounce is not valid.

    Returns:
        The `PlaneCrossing`, one row per plane.

    Raises:
        BallModelError: x has fewer than 9 entries.

    """
    x0 = np.asarray(x, dtype=float).ravel()
    if x0.size < 9:
        raise BallModelError(f"fly_to_planes: x must hold [p, v, w] (9 entries), got shape "
                             f"{np.shape(x)}")
    return PlaneCrossing(*planes_kernel(
        np.array(x0[:9], order="C"), np.ascontiguousarray(ys, dtype=float).reshape(-1),
        *_flight_args(params, horizon, step, require_bounce)))


def _flight_args(params: BallParams, horizon: float, step: float, require_bounce: bool
                 ) -> tuple[float, int, bool, tuple]:
    """The planes kernels' arguments after the planes: step, steps, bounce flag, physics."""
    return float(step), int(math.ceil(horizon / step)), bool(require_bounce), ball_phys(params)


def _fly(X: np.ndarray, ys: np.ndarray, params: BallParams, horizon: float, step: float,
         require_bounce: bool) -> PlaneCrossing:
    """`cross_plane` of C-ordered float states X (N, 9) to the planes ys (N,) [m]."""
    args = (ys, *_flight_args(params, horizon, step, require_bounce))
    # One flight to many planes: fly it once. (Rows 0 and 1 differ: not all rows are equal.)
    if X.shape[0] > 1 and not X[1, 0] != X[0, 0] and np.all(X == X[:1]):
        return PlaneCrossing(*planes_kernel(X[0], *args))
    return PlaneCrossing(*planes_rows_kernel(X, *args))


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
    y_strike: float | None = None,
    weights: np.ndarray | None = None,
) -> StrikePrediction | None:
    """Roll an estimate forward through the bounce to the virtual hitting plane.

    The estimate is one Gaussian, or a weighted sum of K (the `BallEstimator`'s
    ``components``): in a sum of 10 or more, the components that merge for less than
    ``params.merge_cost`` are merged (`reduce_components`, the moments kept), each one's
    sigma points are flown (all in one call), and the prediction is the sum's mean and
    covariance (the components' spread included) over the components whose mean reaches the
    plane, their weights renormalised.

    Args:
        x: Estimated state [p, v, w] at ``t_now``, shape (9,) (or (6,): spin taken as zero),
            or the components' means (K, 9).
        P: Its covariance, shape (9, 9) (or (6, 6)), or the components' (K, 9, 9).
        t_now: Time of the estimate, s.
        ball_params: Ball coefficients (defaults if None).
        params: Predictor parameters (defaults if None).
        bounced_before: The ball has already bounced on the table (e.g. the estimator's
            ``n_bounces > 0``), so the crossing needs no further bounce.
        y_strike: The hitting plane's y [m] (None: ``params.y_strike``), e.g. a striking
            point chosen on the flight.
        weights: The components' weights (K,) (None: one Gaussian, or equal weights).

    Returns:
        The `StrikePrediction` (``w_in`` the spin of the components' means flown, weighted),
        or None if no component's mean reaches the plane (after a bounce, if required) within
        the horizon, or less than half of the weight does.

    Raises:
        BallModelError: x, P or weights have the wrong shape.

    """
    ball_params = ball_params or BallParams()
    params = params or PredictorParams()
    xs, Ps, w = as_components(x, P, weights)
    if len(w) >= _MERGE_FROM and params.merge_cost > 0.0:
        xs, Ps, w = reduce_components(xs, Ps, w, params.merge_cost)
    k, dim = xs.shape
    sw = sigma_weights(dim, params.sigma_alpha)
    width = 2 * dim + 1
    sigmas, single = sigma_points(xs, Ps, sw.scale)
    y = params.y_strike if y_strike is None else y_strike
    flown = sigmas.reshape(k * width, 9)
    if single.any():  # their means alone
        rows = np.flatnonzero(np.repeat(~single, width) | (np.arange(k * width) % width == 0))
        flown = flown[rows]
    crossing = _fly(flown, np.full(len(flown), y, dtype=float), ball_params, params.horizon,
                    params.step, params.require_bounce and not bounced_before)
    Y_flown = np.empty((len(flown), 10))  # [p, v, t, w] at the plane (NaN if not reached)
    Y_flown[:, 0:6], Y_flown[:, 6], Y_flown[:, 7:10] = (crossing.X[:, 0:6], crossing.t,
                                                        crossing.X[:, 6:9])
    Y, valid = Y_flown, crossing.valid
    if single.any():
        Y, valid = np.full((k * width, 10), np.nan), np.zeros(k * width, dtype=bool)
        Y[rows], valid[rows] = Y_flown, crossing.valid
    Y, valid = Y.reshape(k, width, 10), valid.reshape(k, width)
    ok = valid[:, 0]  # the components whose mean reaches the plane
    if not ok.any() or w[ok].sum() < 0.5:
        return None
    means, covs = unscented_moments(Y[..., 0:7], valid, single, sw, dim)
    w_ok = w[ok] / w[ok].sum()
    mean, cov = (means[0], covs[0]) if k == 1 else moments(means[ok], covs[ok], w_ok)
    cov_sym = cov + cov.T
    cov_sym *= 0.5  # 0.5 (cov + cov^T), in place
    spread = ok & ~single
    return StrikePrediction(
        t_S=t_now + float(mean[6]), p_WS=mean[0:3].copy(), v_in=mean[3:6].copy(),
        w_in=w_ok @ Y[ok, 0, 7:10], cov=cov_sym,
        n_sigma_failed=int(width * np.count_nonzero(spread) - np.count_nonzero(valid[spread])))
