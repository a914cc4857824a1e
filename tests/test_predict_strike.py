"""`predict_strike` and `cross_plane`: the unscented transform of the ball's flight to the plane.

Oracles: filterpy (its Merwe sigma points and its `unscented_transform`) and the ball's own
simulation (`pingpong.ball.simulate`, a finer fixed grid), not copies of former code.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform

from pingpong.ball import (
    DEFAULT_SUBSET,
    BallParams,
    load_ball_states,
    simulate,
    state_from_record,
)
from pingpong.perception import (
    BallEstimator,
    CameraParams,
    PredictorParams,
    cross_plane,
    fly_to_planes,
    measure,
    predict_strike,
)
from pingpong.perception._unscented import merwe_sigma_points, sigma_weights

_FAST = BallParams(max_substep=0.002)


def _points(dim: int, alpha: float) -> MerweScaledSigmaPoints:
    return MerweScaledSigmaPoints(dim, alpha=alpha, beta=2.0, kappa=0.0)


def _random_P(rng: np.random.Generator, dim: int) -> np.ndarray:
    kind = rng.integers(4)
    if kind == 0:
        return np.diag(10.0 ** rng.uniform(-8, -1, dim))
    L = rng.normal(size=(dim, dim)) * 10.0 ** rng.uniform(-5, -1, dim)
    P = L @ L.T
    if kind == 1:
        return P + np.diag(10.0 ** rng.uniform(-9, -4, dim))
    if kind == 2:
        return P + rng.normal(0.0, 1e-9, (dim, dim))  # slightly asymmetric
    return P


def _random_x(rng: np.random.Generator, dim: int = 9) -> np.ndarray:
    """A ball over the opponent's half or the net, flying towards the robot (y < 0)."""
    p = [rng.uniform(-0.5, 0.5), rng.uniform(0.0, 1.5), rng.uniform(0.15, 0.5)]
    v = [rng.uniform(-1.0, 1.0), rng.uniform(-7.0, -3.0), rng.uniform(-1.0, 1.5)]
    w = rng.uniform(-150.0, 150.0, 3)
    return np.concatenate([p, v, w])[:dim]


def test_sigma_points_match_filterpy() -> None:
    """`merwe_sigma_points` equals filterpy's `sigma_points` bit for bit (n 6 and 9)."""
    rng = np.random.default_rng(0)
    n_singular = 0
    for k in range(2000):
        dim = (6, 9)[k % 2]
        alpha = (1.0, 0.5, 1e-3, 0.7)[k % 4]
        x, P = rng.normal(size=dim) * 10.0 ** rng.uniform(-3, 2), _random_P(rng, dim)
        Ps = 0.5 * (P + P.T)
        w = sigma_weights(dim, alpha)
        try:
            ref = _points(dim, alpha).sigma_points(x, Ps)
        except np.linalg.LinAlgError:
            with pytest.raises(np.linalg.LinAlgError):
                merwe_sigma_points(x, Ps, w.scale, 9)
            n_singular += 1
            continue
        new = merwe_sigma_points(x, Ps, w.scale, 9)
        assert new[:, :dim].tobytes() == np.ascontiguousarray(ref).tobytes()
        assert not new[:, dim:].any()
        assert w.Wm.tobytes() == _points(dim, alpha).Wm.tobytes()
        assert w.Wc.tobytes() == _points(dim, alpha).Wc.tobytes()
    assert 0 < n_singular < 500


def test_sigma_point_errors_match_scipy() -> None:
    """Not positive definite: LinAlgError; infs or NaNs: ValueError (as scipy raises)."""
    w = sigma_weights(9, 1.0)
    with pytest.raises(np.linalg.LinAlgError):
        merwe_sigma_points(np.zeros(9), np.ones((9, 9)), w.scale, 9)
    for bad in (np.nan, np.inf, -np.inf):
        P = np.eye(9)
        P[2, 5] = P[5, 2] = bad
        with pytest.raises(ValueError, match="infs or NaNs"):
            merwe_sigma_points(np.zeros(9), P, w.scale, 9)
        with pytest.raises(ValueError, match="infs or NaNs"):
            predict_strike(_random_x(np.random.default_rng(2)), P * 1e-4, 0.0, _FAST)


def test_crossing_is_on_the_plane_and_on_the_simulated_flight() -> None:
    """Each valid crossing lies on y = y_strike, after a bounce, where `simulate` puts the ball.

    The simulation flies the same physics on a 1 ms grid; at the crossing time it is within
    0.5 mm and 5 mm/s of the located crossing.
    """
    rng = np.random.default_rng(4)
    records = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0][:40]
    X0 = np.stack([state_from_record(r) for r in records])
    y = -1.5 + 0.1 * rng.uniform(-1.0, 1.0, len(X0))
    crossing = cross_plane(X0, y, _FAST, 2.0, 0.08, True)
    assert crossing.valid.sum() >= 0.75 * len(X0)
    for i in np.flatnonzero(crossing.valid):
        assert crossing.bounced[i]
        assert crossing.X[i, 1] == pytest.approx(y[i], abs=25e-6)  # located to ~25 um
        t_grid, X_grid, _ = simulate(X0[i], round(crossing.t[i], 3), 0.001, _FAST)
        # the simulation stops on the grid: carry its last state to the crossing time
        dt = crossing.t[i] - t_grid[-1]
        p_end = X_grid[-1, 0:3] + dt * X_grid[-1, 3:6]
        np.testing.assert_allclose(p_end, crossing.X[i, 0:3], atol=5e-4)
        np.testing.assert_allclose(X_grid[-1, 3:6], crossing.X[i, 3:6], atol=5e-3 + 10 * abs(dt))
    invalid = ~crossing.valid
    assert np.isnan(crossing.t[invalid]).all() and np.isnan(crossing.X[invalid]).all()


def test_a_crossing_before_any_bounce_is_invalid_only_when_a_bounce_is_required() -> None:
    """A ball crossing the plane in flight is valid without `require_bounce`, not with it."""
    x = np.array([0.0, -0.5, 0.6, 0.0, -6.0, 1.0, 0.0, 0.0, 0.0])  # reaches y -1.5 before the table
    free = cross_plane(x[None], -1.5, _FAST, 2.0, 0.08, False)
    required = cross_plane(x[None], -1.5, _FAST, 2.0, 0.08, True)
    assert free.valid[0] and not free.bounced[0]
    assert not required.valid[0]


def test_equal_rows_fly_as_one_flight_to_many_planes() -> None:
    """Equal rows to several planes give, row by row, the crossing of each row flown alone."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = _random_x(rng)
        ys = rng.uniform(-1.7, -1.2, 6)
        many = cross_plane(np.tile(x, (6, 1)), ys, _FAST, 2.0, 0.08, True)
        planes = fly_to_planes(x, ys, _FAST, 2.0, 0.08, True)
        for k in range(6):
            alone = cross_plane(x[None], ys[k], _FAST, 2.0, 0.08, True)
            for a, b, c in zip(dataclasses.astuple(many), dataclasses.astuple(planes),
                               dataclasses.astuple(alone), strict=True):
                if a is None:
                    continue
                np.testing.assert_array_equal(a[k], c[0])
                np.testing.assert_array_equal(b[k], c[0])


def test_prediction_is_the_unscented_transform_of_the_sigma_flights() -> None:
    """Mean and covariance of [p, v, t] at the plane are filterpy's unscented transform.

    The sigma points are filterpy's; each is flown by `cross_plane`. Where some sigma point
    misses the plane, the prediction keeps the mean's crossing and counts the misses.
    """
    rng = np.random.default_rng(1)
    n_full = n_partial = 0
    for k in range(200):
        dim = 9 if k % 3 else 6
        params = PredictorParams(y_strike=float(rng.uniform(-1.7, -1.2)),
                                 sigma_alpha=(1.0, 0.5)[k % 2])
        x, P = _random_x(rng, dim), _random_P(rng, dim)
        pred = predict_strike(x, P, 0.25, _FAST, params)
        try:
            sigmas = _points(dim, params.sigma_alpha).sigma_points(x, 0.5 * (P + P.T))
        except np.linalg.LinAlgError:
            continue  # the mean only: the next test
        X = np.zeros((sigmas.shape[0], 9))
        X[:, :dim] = sigmas
        crossing = cross_plane(X, params.y_strike, _FAST, params.horizon, params.step,
                               params.require_bounce)
        if not crossing.valid[0]:
            assert pred is None
            continue
        assert pred is not None
        assert pred.n_sigma_failed == int((~crossing.valid).sum())
        np.testing.assert_array_equal(pred.w_in, crossing.X[0, 6:9])
        if pred.n_sigma_failed:
            np.testing.assert_array_equal(pred.p_WS, crossing.X[0, 0:3])
            assert pred.t_S == 0.25 + crossing.t[0]
            n_partial += 1
            continue
        Y = np.column_stack([crossing.X[:, 0:6], crossing.t])
        pts = _points(dim, params.sigma_alpha)
        mean, cov = unscented_transform(Y, pts.Wm, pts.Wc)
        np.testing.assert_allclose(pred.p_WS, mean[0:3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(pred.v_in, mean[3:6], rtol=0, atol=1e-11)
        assert pred.t_S == pytest.approx(0.25 + mean[6], abs=1e-12)
        np.testing.assert_allclose(pred.cov, cov, rtol=1e-9, atol=1e-15)
        np.testing.assert_array_equal(pred.cov, pred.cov.T)
        n_full += 1
    assert n_full > 40 and n_partial > 5


def test_a_covariance_that_is_not_positive_definite_predicts_the_mean_alone() -> None:
    """P not positive definite: the mean's own crossing, with a zero covariance."""
    x = _random_x(np.random.default_rng(6))
    pred = predict_strike(x, np.ones((9, 9)), 1.0, _FAST)
    alone = cross_plane(x[None], PredictorParams().y_strike, _FAST)
    assert pred is not None and alone.valid[0]
    np.testing.assert_array_equal(pred.p_WS, alone.X[0, 0:3])
    assert pred.t_S == 1.0 + alone.t[0]
    assert not pred.cov.any() and pred.n_sigma_failed == 0


def test_ekf_estimates_predict_the_true_striking_point() -> None:
    """From the filter after noisy camera samples, the predicted point nears the true crossing.

    Bundled real balls flown in the simulation, the default camera (150 Hz, 2 mm, dropouts),
    predictions from 200 ms to 20 ms before the crossing: the median within 1 cm of the true
    striking point and 90 % inside their own 4-sigma ellipse (x, z); once the filter has seen
    20 ms of flight after the bounce, every one within 3 cm; before, every one inside its
    4-sigma ellipse. (The
    spin along the velocity does not lift, so the flight does not tell it, and the bounce
    turns it into sideways speed: before the bounce the predicted x has a standard deviation
    of 4-11 cm on these balls, and 3 cm cannot be asked there.)
    """
    rng = np.random.default_rng(3)
    records = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0][:12]
    params = PredictorParams()
    errors, inside, seen = [], [], []
    for record in records:
        x0 = state_from_record(record)
        truth = cross_plane(x0[None], params.y_strike, _FAST)
        if not truth.valid[0]:
            continue
        t, X, events = simulate(x0, 1.0, 0.002, _FAST)
        t_bounce = min((e.t for e in events if e.kind == "table"), default=np.inf)
        m = measure(t, X[:, 0:3], rng, CameraParams())
        est = BallEstimator(_FAST)
        for tc, z in zip(m.t_capture, m.p_meas, strict=True):
            if not est.update(tc, z) or est.t is None or not 0.02 < truth.t[0] - est.t < 0.2:
                continue
            xs, Ps, w = est.components
            pred = predict_strike(xs, Ps, est.t, _FAST, params,
                                  bounced_before=est.n_bounces > 0, weights=w)
            assert pred is not None
            d = pred.p_WS - truth.X[0, 0:3]
            errors.append(float(np.linalg.norm(d)))
            xz = [0, 2]  # on the plane: y has no variance
            inside.append(float(d[xz] @ np.linalg.solve(pred.cov_p[np.ix_(xz, xz)], d[xz])) < 16.0)
            seen.append(est.t > t_bounce + 0.02)
    errors, inside, seen = np.array(errors), np.array(inside), np.array(seen)
    assert len(errors) > 100 and seen.sum() > 50
    assert np.median(errors) < 0.01 and np.mean(inside) > 0.9
    assert errors[seen].max() < 0.03
    assert inside[~seen].all()
