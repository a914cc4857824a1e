"""Camera model: rate, noise, latency, dropouts and outliers."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.perception import CameraError, CameraParams, measure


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
