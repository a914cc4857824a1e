"""Velocities and accelerations of sampled demonstrations, at any (non-uniform) sample rate."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_smoothing_spline

from .exceptions import InvalidParameterError

__all__ = ["derivatives", "Smoothing"]

#: ``None``: second-order finite differences on the samples as they are (exact for smooth
#: data, fast); ``"auto"``: a cubic smoothing spline per DoF with its penalty chosen by
#: generalised cross-validation (for noisy motion capture; ~0.1 s per DoF for 500 samples);
#: a number: that smoothing-spline penalty λ ≥ 0.
Smoothing = float | str | None


def derivatives(
    t: np.ndarray, x: np.ndarray, smoothing: Smoothing = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, first and second time derivatives of samples x(t).

    Args:
        t: Time stamps, shape (T,), strictly increasing, in seconds.
        x: Samples, shape (T, D).
        smoothing: See :data:`Smoothing`. Without smoothing: second-order accurate central
            differences on the actual spacing, one-sided second-order at both ends
            (``numpy.gradient`` with ``edge_order=2``), and ``x`` is returned unchanged.

    Returns:
        (x, ẋ, ẍ), each shape (T, D), in units, units/s and units/s² — x smoothed if asked.
    """
    if smoothing is None:
        edge = 2 if t.shape[0] >= 3 else 1
        xd = np.gradient(x, t, axis=0, edge_order=edge)
        xdd = np.gradient(xd, t, axis=0, edge_order=edge)
        return x, xd, xdd
    if isinstance(smoothing, str):
        if smoothing != "auto":
            raise InvalidParameterError(f"smoothing must be None, 'auto' or a number >= 0, "
                                        f"got {smoothing!r}")
        lam = None
    else:
        lam = float(smoothing)
        if not lam >= 0.0:
            raise InvalidParameterError(f"smoothing must be >= 0, got {smoothing!r}")
    if t.shape[0] < 5:
        raise InvalidParameterError(f"smoothing needs at least 5 samples, got {t.shape[0]}")
    out = np.empty((3,) + x.shape)
    for d in range(x.shape[1]):
        spline = make_smoothing_spline(t, x[:, d], lam=lam)
        out[0, :, d] = spline(t)
        out[1, :, d] = spline.derivative(1)(t)
        out[2, :, d] = spline.derivative(2)(t)
    return out[0], out[1], out[2]
