"""A simulated ball-tracking camera: rate, noise, latency, dropouts and outliers."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong._validation import Checked, param
from pingpong.exceptions import PingpongError

__all__ = ["CameraError", "CameraMeasurements", "CameraParams", "measure", "sample_camera"]


class CameraError(PingpongError, ValueError):
    """A camera parameter or input is invalid (the message names the field and value)."""


@dataclass
class CameraParams(Checked):
    """Parameters of the simulated 3-D ball tracker (each a scenario parameter)."""

    _error = CameraError

    # Hz; docs/design.md (a four-camera real system)
    rate_hz: float = param(150.0, gt=0.0, le=10000.0, unit="Hz")
    # m, standard deviation of the position noise per axis; docs/design.md
    sigma: float = param(0.002, ge=0.0, le=0.1, unit="m")
    # s, from capture to availability; assumption (typical vision pipeline)
    latency: float = param(0.01, ge=0.0, le=0.5, unit="s")
    # -, probability a sample fails (reported as NaN); assumption
    dropout_prob: float = param(0.02, ge=0.0, le=1.0)
    # -, probability a sample is a gross outlier; assumption
    outlier_prob: float = param(0.005, ge=0.0, le=1.0)
    # m, per-axis standard deviation of an outlier's error
    outlier_sigma: float = param(0.1, gt=0.0, le=10.0, unit="m")


@dataclass(frozen=True)
class CameraMeasurements:
    """Timestamped camera samples.

    Attributes:
        t_capture: Capture times, shape (K,), s.
        t_available: Times the samples reach the estimator (capture + latency), shape (K,), s.
        p_meas: Measured ball positions, shape (K, 3), m, frame W; NaN rows are failed samples.
        is_outlier: Ground-truth flags of the injected outliers, shape (K,) bool.

    """

    t_capture: np.ndarray
    t_available: np.ndarray
    p_meas: np.ndarray
    is_outlier: np.ndarray


def sample_camera(
    rng: np.random.Generator, t: np.ndarray | float, p_WB: np.ndarray, params: CameraParams
) -> CameraMeasurements:
    """Sample true ball positions like the camera would (the one camera noise model).

    The draws, in this order: the per-axis noise N(0, sigma^2) of every sample (K x 3 normals);
    the outlier test of every sample (K uniforms); the outlier errors N(0, outlier_sigma^2)
    (3 normals per outlier); the dropout test of every sample (K uniforms). With one sample
    (K = 1, as `pingpong.strike.StrikeSystem` samples at each capture) that is noise, outlier
    test, outlier error if any, dropout test; `measure` samples a whole trajectory at once.

    Args:
        rng: Seeded generator (advanced by the draws).
        t: Capture times, shape (K,) or a scalar [s].
        p_WB: True ball positions, shape (K, 3) or (3,) [m], frame W.
        params: Camera parameters (already validated).

    Returns:
        The K samples (NaN rows for failed samples).

    """
    t_cap = np.atleast_1d(np.asarray(t, float))
    p = np.asarray(p_WB, float).reshape(t_cap.size, 3)
    p = p + rng.normal(0.0, params.sigma, p.shape)
    outlier = rng.random(t_cap.size) < params.outlier_prob
    p[outlier] += rng.normal(0.0, params.outlier_sigma, (int(outlier.sum()), 3))
    dropped = rng.random(t_cap.size) < params.dropout_prob
    p[dropped] = np.nan
    return CameraMeasurements(t_cap, t_cap + params.latency, p, outlier & ~dropped)


def measure(
    t_true: np.ndarray,
    p_true: np.ndarray,
    rng: np.random.Generator,
    params: CameraParams | None = None,
    phase: float | None = None,
) -> CameraMeasurements:
    """Sample a true trajectory like the camera would (`sample_camera` at the capture times).

    Args:
        t_true: Increasing time stamps of the true trajectory, shape (T,), s.
        p_true: True ball positions, shape (T, 3), m, frame W (linearly interpolated).
        rng: Seeded generator for the phase, noise, dropouts and outliers.
        params: Camera parameters (defaults if None).
        phase: First capture time after t_true[0], s; drawn in [0, 1/rate) if None.

    Returns:
        The `CameraMeasurements` inside [t_true[0], t_true[-1]].

    Raises:
        CameraError: Invalid parameters or mismatched input shapes.

    """
    params = params or CameraParams()
    params.validate()
    t_true = np.asarray(t_true, float)
    p_true = np.asarray(p_true, float)
    if t_true.ndim != 1 or p_true.shape != (t_true.size, 3):
        raise CameraError(
            f"p_true must have shape (T, 3) with T = len(t_true) = {t_true.size}, "
            f"got {p_true.shape}"
        )
    period = 1.0 / params.rate_hz
    if phase is None:
        phase = float(rng.uniform(0.0, period))
    n = int(math.floor((t_true[-1] - t_true[0] - phase) / period + 1e-9)) + 1
    t_cap = t_true[0] + phase + period * np.arange(max(n, 0))
    p = np.column_stack([np.interp(t_cap, t_true, p_true[:, k]) for k in range(3)])
    return sample_camera(rng, t_cap, p, params)
