"""Camera model: rate, noise, latency, dropouts and outliers."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.perception import CameraError, CameraParams, measure, sample_camera


def _line() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0, 1001) * 0.001
    return t, np.column_stack([t, -2 * t, 0.3 + 0 * t])


def test_rate_noise_and_latency() -> None:
    """Samples come at the rate, with the configured noise sigma and latency."""
    t, p = _line()
    params = CameraParams(dropout_prob=0.0, outlier_prob=0.0, latency=0.02)
    m = measure(t, p, np.random.default_rng(0), params, phase=0.0)
    assert np.allclose(np.diff(m.t_capture), 1 / 150)
    assert np.allclose(m.t_available - m.t_capture, 0.02)
    err = m.p_meas - np.column_stack([m.t_capture, -2 * m.t_capture, 0.3 + 0 * m.t_capture])
    assert np.std(err) == pytest.approx(0.002, rel=0.15)


def test_dropouts_are_nan_and_seeded() -> None:
    """Dropouts appear as NaN rows at the configured rate; the same seed gives the same data."""
    t, p = _line()
    params = CameraParams(dropout_prob=0.3, outlier_prob=0.1)
    a = measure(t, p, np.random.default_rng(5), params)
    b = measure(t, p, np.random.default_rng(5), params)
    assert np.array_equal(a.p_meas, b.p_meas, equal_nan=True)
    nan_rows = np.isnan(a.p_meas).any(axis=1)
    assert 0.15 < nan_rows.mean() < 0.45
    assert not np.any(a.is_outlier & nan_rows)


def test_invalid_parameter_is_named() -> None:
    """A negative sigma raises CameraError naming the field."""
    t, p = _line()
    with pytest.raises(CameraError, match="sigma"):
        measure(t, p, np.random.default_rng(0), CameraParams(sigma=-1.0))


def test_one_sample_draws_noise_outlier_test_outlier_error_dropout_test() -> None:
    """One sample draws, in this order: 3 noise normals, the outlier uniform, 3 outlier normals
    (only for an outlier), the dropout uniform — the per-capture order of StrikeSystem."""
    params = CameraParams(outlier_prob=0.5, dropout_prob=0.0)
    p_WB = np.array([0.1, -1.0, 0.3])
    outliers = 0
    for seed in range(20):
        ref = np.random.default_rng(seed)
        z = p_WB + ref.normal(0.0, params.sigma, 3)
        outlier = ref.random() < params.outlier_prob
        if outlier:
            z = z + ref.normal(0.0, params.outlier_sigma, 3)
        ref.random()
        rng = np.random.default_rng(seed)
        m = sample_camera(rng, 0.5, p_WB, params)
        np.testing.assert_array_equal(m.p_meas, z[None])
        assert m.is_outlier.tolist() == [outlier]
        assert m.t_available[0] == 0.5 + params.latency
        assert rng.random() == ref.random()  # no other draw was made
        outliers += outlier
    assert 0 < outliers < 20


def test_dropped_samples_are_nan_and_not_outliers() -> None:
    """A failed sample is NaN and is not flagged as an outlier."""
    params = CameraParams(outlier_prob=1.0, dropout_prob=1.0)
    m = sample_camera(np.random.default_rng(0), np.array([0.0, 0.01]), np.zeros((2, 3)), params)
    assert np.all(np.isnan(m.p_meas)) and not np.any(m.is_outlier)


def test_camera_draws_in_chunks_give_the_samples_of_sample_camera() -> None:
    """The strike system's camera draws its captures' noise 32 at a time; each capture is the
    sample `sample_camera` gives from the same stream, outliers and dropouts included."""
    from pingpong.strike._system_state import DRAW_CHUNK, CameraState

    camera = CameraParams(outlier_prob=0.2, dropout_prob=0.15)
    camera.validate()
    period = 1.0 / camera.rate_hz
    reference_rng = np.random.default_rng(42)
    state = CameraState(np.random.default_rng(42), 0.0, 0, ())
    rng_seen = np.random.default_rng(5)
    n_nan = n_outlier = 0
    for k in range(3 * DRAW_CHUNK + 5):
        t = k * period
        p = rng_seen.uniform(-1.0, 1.0, 3)
        expected = sample_camera(reference_rng, t, p, camera)
        state, delivered = state.captured(t, p, camera, period)
        got = state.queue[-1] if state.queue else delivered[-1]
        assert got[0] == float(expected.t_available[0]) and got[1] == t
        assert got[2].tobytes() == expected.p_meas[0].tobytes()
        n_nan += bool(np.isnan(got[2]).any())
        n_outlier += bool(expected.is_outlier[0])
    assert n_nan > 5 and n_outlier > 5
