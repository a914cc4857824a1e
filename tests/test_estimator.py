"""Ball EKF and striking-point predictor on real rally states flown in our physics."""

from __future__ import annotations

import logging

import numpy as np
from scipy.stats import chi2

from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, simulate, state_from_record
from pingpong.perception import (
    BallEstimator,
    CameraParams,
    EstimatorParams,
    PredictorParams,
    cross_plane,
    measure,
    predict_strike,
)

_FAST = BallParams(max_substep=0.002)
_CLEAN = CameraParams(dropout_prob=0.0, outlier_prob=0.0, latency=0.0)


def _incoming(n: int) -> list[dict]:
    return [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0][:n]


def _truth(record: dict, duration: float = 1.0):
    t, X, events = simulate(state_from_record(record), duration, 0.002, _FAST)
    return t, X, events


def _draws(est: BallEstimator, n: int, rng: np.random.Generator) -> np.ndarray:
    """n states (n, 9) drawn from the filter's Gaussian sum."""
    xs, Ps, w = est.components
    k = rng.choice(len(w), size=n, p=w)
    z = rng.standard_normal((n, 9))
    return xs[k] + np.einsum("kij,kj->ki", np.linalg.cholesky(Ps)[k], z)


def _interp(t: np.ndarray, X: np.ndarray, tq: float) -> np.ndarray:
    return np.array([np.interp(tq, t, X[:, j]) for j in range(X.shape[1])])


def test_nees_before_bounce_is_within_chi_square_band() -> None:
    """Average 9-state NEES after 30 samples over 40 seeded runs lies in the 99 % chi2 band."""
    rng = np.random.default_rng(11)
    params = EstimatorParams(accel_noise=1e-3, spin_noise=1e-3)
    nees = []
    for record in _incoming(40):
        t, X, _ = _truth(record, 0.4)
        m = measure(t, X[:, 0:3], rng, _CLEAN)
        est = BallEstimator(_FAST, params)
        for tc, z in zip(m.t_capture[:31], m.p_meas[:31], strict=True):
            est.update(tc, z)
        e = est.x - _interp(t, X, est.t)
        nees.append(float(e @ np.linalg.solve(est.P, e)))
    n = len(nees)
    lo, hi = chi2.ppf([0.005, 0.995], 9 * n) / n
    assert lo < np.mean(nees) < hi


def test_nan_is_rejected_and_counted_without_a_warning(caplog) -> None:
    """A NaN sample (a camera dropout, an expected event) is not used and is counted; it is
    logged at debug level only, so a run's log holds no warning per dropout."""
    est = BallEstimator()
    est.update(0.0, np.array([0.0, 1.0, 0.3]))
    with caplog.at_level(logging.DEBUG, logger="pingpong.perception._estimator"):
        assert est.update(0.01, np.array([np.nan, 1.0, 0.3])) is False
    assert est.n_nan == 1
    assert [r.levelno for r in caplog.records if "non-finite" in r.getMessage()] == [
        logging.DEBUG]


def test_outlier_is_gated_and_filter_tracks_through_bounce() -> None:
    """A 20 cm outlier is rejected and the estimate stays within 5 mm after the bounce."""
    record = _incoming(1)[0]
    t, X, events = _truth(record)
    t_bounce = next(e.t for e in events if e.kind == "table")
    m = measure(t, X[:, 0:3], np.random.default_rng(2), _CLEAN)
    est = BallEstimator(_FAST)
    k_out = 40
    for k, (tc, z) in enumerate(zip(m.t_capture, m.p_meas, strict=True)):
        if tc > t_bounce + 0.1:
            break
        if k == k_out:
            assert est.update(tc, z + np.array([0.2, 0.0, 0.0])) is False
            continue
        est.update(tc, z)
    assert est.n_rejected >= 1 and est.n_bounces == 1
    assert np.linalg.norm(est.x[0:3] - _interp(t, X, est.t)[0:3]) < 0.005


def test_prediction_through_bounce_matches_truth_within_its_covariance() -> None:
    """Before the bounce the filter's sum predicts where the ball crosses the plane (the truth
    within the 3-sigma-equivalent quantiles of 2,000 states drawn from it and flown there, in
    x and z); 80 ms after the bounce the predicted striking point is within 3 sigma and 3 cm,
    and its time within what the ball flies in 1 cm (3 ms at 3.3 m/s: the slower balls
    after the measured table's bounce are timed by a shorter track per ms).

    Before the bounce the crossing is a sharply nonlinear function of the spin (the bounce
    turns topspin into speed and the spin along v, which does not lift, into sideways speed),
    so its distribution is skewed and can be two-humped: the draws, not a 3-sigma box of
    one Gaussian, are its distribution. The balls are those of the first 12 whose true flight
    crosses the plane above the table after one table bounce (under the measured physics
    ball 2748 bounces twice on the robot's half and crosses the plane under the table, at
    1.39 s: no striking point).
    """
    rng = np.random.default_rng(5)
    pp = PredictorParams()
    checked = 0
    for record in _incoming(12):
        x0 = state_from_record(record)
        truth = cross_plane(x0[None], pp.y_strike, BallParams(), step=0.002)
        if not truth.valid[0] or truth.X[0, 2] <= 0.0:
            continue
        t, X, events = _truth(record, float(truth.t[0]))
        if sum(e.kind == "table" for e in events) != 1:
            continue
        t_bounce = next(e.t for e in events if e.kind == "table")
        m = measure(t, X[:, 0:3], rng, _CLEAN)
        est = BallEstimator(_FAST)
        samples = iter(zip(m.t_capture, m.p_meas, strict=True))
        for tc, z in samples:
            est.update(tc, z)
            if tc > 0.2:
                break
        flown = cross_plane(_draws(est, 2000, rng), pp.y_strike, BallParams(), step=0.002)
        assert flown.valid.mean() > 0.5
        lo, hi = np.quantile(flown.X[flown.valid][:, [0, 2]], [0.00135, 0.99865], axis=0)
        assert np.all(lo < truth.X[0, [0, 2]]) and np.all(truth.X[0, [0, 2]] < hi), (
            record["id"], lo, hi, truth.X[0, [0, 2]])
        for tc, z in samples:
            est.update(tc, z)
            if tc > t_bounce + 0.08:
                break
        if est.t >= truth.t[0]:
            continue
        assert est.n_bounces == 1
        xs, Ps, w = est.components
        pred = predict_strike(xs, Ps, est.t, BallParams(), pp, bounced_before=True, weights=w)
        err = pred.p_WS - truth.X[0, 0:3]
        sd = np.sqrt(np.diag(pred.cov_p))
        assert abs(err[0]) < 3 * sd[0] + 1e-3 and abs(err[2]) < 3 * sd[2] + 1e-3
        assert np.linalg.norm(err) < 0.03
        # the timing error as the distance the ball flies in it: under 1 cm (3 ms at 3.3 m/s)
        assert abs(pred.t_S - float(truth.t[0])) * abs(truth.X[0, 4]) < 0.01
        checked += 1
    assert checked >= 8


def test_propagate_state_compiled_flight_has_the_bits_of_advance() -> None:
    """An uneventful flight goes through the compiled kernel; any flight gives the bits and the
    bounce flag of `advance`'s steps (the Python path), bounces and net or floor stops included."""
    import pingpong.perception._estimator as estimator_module

    params = BallParams()
    rng = np.random.default_rng(17)
    n_fast = n_bounced = 0
    for _ in range(400):
        x = np.concatenate([rng.uniform([-0.8, -1.4, 0.025], [0.8, 1.4, 0.2]),
                            rng.uniform([-2, -7, -5], [2, 7, 2]), rng.uniform(-80, 80, 3)])
        duration = float(rng.choice([0.0, 0.001, 1 / 150, 0.013, 0.05]))
        fast, bounced = estimator_module.propagate_state(x, duration, params)
        X, ref_bounced = estimator_module._propagate_batch(x[None], duration, params, 0.01)
        assert fast.tobytes() == X[0].tobytes()
        assert bounced == ref_bounced[0]
        n_bounced += bounced
        n_fast += not bounced
    assert n_bounced > 20 and n_fast > 200
