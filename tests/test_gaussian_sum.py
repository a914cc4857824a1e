"""The ball filter's Gaussian sums: the update, the reduction before a prediction, and its use.

Oracles: filterpy's `KalmanFilter.update` (one component's update), the moments of the sum
(which every merge keeps), and `predict_strike` of one Gaussian.
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

from pingpong.ball import BallParams
from pingpong.perception import PredictorParams, predict_strike
from pingpong.perception._gaussian_sum import measure_components, moments, reduce_components

_FAST = BallParams(max_substep=0.002)


def _spd(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    a = rng.normal(size=(n, n)) * scale
    return a @ a.T + np.eye(n) * scale**2


def test_one_component_update_is_filterpys_kalman_update() -> None:
    """A single component's position update is the Kalman filter's (filterpy, H = [I 0])."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, P = rng.normal(size=9), _spd(rng, 9, 0.05)
        z, R = x[0:3] + rng.normal(0.0, 0.01, 3), np.eye(3) * 1e-4
        kf = KalmanFilter(dim_x=9, dim_z=3)
        kf.x, kf.P, kf.R = x.copy(), P.copy(), R
        kf.H = np.hstack([np.eye(3), np.zeros((3, 6))])
        kf.update(z)
        xs, Ps, w = measure_components(x[None], P[None], np.ones(1), z, R)
        np.testing.assert_allclose(xs[0], kf.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Ps[0], kf.P, rtol=0, atol=1e-12)
        assert w.tolist() == [1.0]


def test_reduction_keeps_the_moments_and_merges_light_far_components_first() -> None:
    """Merging keeps the sum's mean and covariance; at the same distance a light component
    merges into a heavy one and two heavy ones stay apart; no cost merges nothing."""
    rng = np.random.default_rng(1)
    P = _spd(rng, 9, 0.1)
    step = np.linalg.cholesky(P) @ np.eye(9)[0] * 2.0  # 2 standard deviations apart
    xs = np.stack([np.zeros(9), step, -step])
    Ps = np.stack([P, P, P])
    w = np.array([0.5, 0.49, 0.01])  # cost of merging 2 into 0: 0.5 * 0.0098 * 4 = 0.0196
    rx, rP, rw = reduce_components(xs, Ps, w, 0.03)
    assert len(rw) == 2 and np.isclose(rw, [0.51, 0.49]).all()
    mean, cov = moments(xs, Ps, w)
    mean_r, cov_r = moments(rx, rP, rw)
    np.testing.assert_allclose(mean_r, mean, rtol=0, atol=1e-14)
    np.testing.assert_allclose(cov_r, cov, rtol=1e-12, atol=1e-15)
    assert len(reduce_components(xs, Ps, w, 0.0)[2]) == 3
    assert len(reduce_components(xs, Ps, w, 1.0)[2]) == 1  # 0.5 * 0.2475 * 4 = 0.495


def test_a_sum_merged_into_one_predicts_as_its_moments() -> None:
    """With a merge cost that joins every component of a sum of 12, the sum's prediction is
    the prediction of the one Gaussian of its mean and covariance; with none it is not."""
    rng = np.random.default_rng(2)
    x = np.array([0.1, 1.2, 0.3, -0.2, -5.0, 0.8, 0.0, 0.0, 0.0])
    P = np.diag([1e-6] * 3 + [1e-4] * 3 + [50.0**2] * 3)
    xs = x + rng.normal(0.0, 1.0, (12, 9)) * np.sqrt(np.diag(P)) * 0.3
    Ps = np.stack([P] * 12)
    w = rng.uniform(0.5, 1.0, 12)
    w /= w.sum()
    joined = predict_strike(xs, Ps, 0.0, _FAST, PredictorParams(merge_cost=1.0), weights=w)
    mean, cov = moments(xs, Ps, w)
    single = predict_strike(mean, cov, 0.0, _FAST, PredictorParams())
    assert joined is not None and single is not None
    np.testing.assert_allclose(joined.p_WS, single.p_WS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(joined.cov, single.cov, rtol=1e-9, atol=1e-15)
    apart = predict_strike(xs, Ps, 0.0, _FAST, PredictorParams(merge_cost=0.0), weights=w)
    assert apart is not None and not np.array_equal(apart.p_WS, single.p_WS)
