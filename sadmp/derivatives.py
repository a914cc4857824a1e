"""Velocities and accelerations of sampled demonstrations, at any (non-uniform) sample rate."""

from __future__ import annotations

import numpy as np

__all__ = ["derivatives"]


def derivatives(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives of samples x(t).

    Second-order accurate central differences on the actual (possibly non-uniform) spacing,
    one-sided second-order at both ends (``numpy.gradient`` with ``edge_order=2``). Exact for
    quadratics whatever the spacing.

    Args:
        t: Time stamps, shape (T,), strictly increasing, in seconds.
        x: Samples, shape (T, D).

    Returns:
        (ẋ, ẍ), each shape (T, D), in units/s and units/s².
    """
    edge = 2 if t.shape[0] >= 3 else 1
    xd = np.gradient(x, t, axis=0, edge_order=edge)
    xdd = np.gradient(xd, t, axis=0, edge_order=edge)
    return xd, xdd
