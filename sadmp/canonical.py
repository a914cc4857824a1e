"""The canonical system (paper eq. 3) and the integer-step time grid."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import positive
from .exceptions import InvalidParameterError

__all__ = ["CanonicalSystem", "time_grid", "DEFAULT_ALPHA"]

#: Default α: the phase has decayed to 1 % at t = τ (u(τ) = exp(−α) = 0.01).
DEFAULT_ALPHA = -math.log(0.01)


@dataclass(frozen=True)
class CanonicalSystem:
    """Phase variable u(t) shared by every DoF (and by orientation).

    Eq. 3: τ u̇ = −α u, u(0) = 1, solved in closed form u(t) = exp(−α t / τ), with τ the
    movement duration in seconds.

    Attributes:
        alpha: α (dimensionless), > 0.
    """

    alpha: float = DEFAULT_ALPHA

    def __post_init__(self) -> None:
        positive(self.alpha, "alpha")

    def phase(self, t: np.ndarray | float, tau: float) -> np.ndarray:
        """Return u(t) = exp(−α t/τ) (eq. 3), same shape as ``t``."""
        return np.exp(-self.alpha * np.asarray(t, dtype=float) / tau)


def time_grid(duration: float, dt: float) -> np.ndarray:
    """Integer-step grid t_i = i·dt, i = 0..n with n = round(duration/dt).

    Never a float ``arange``: the number of samples is exactly n + 1 and the last sample is
    n·dt (equal to ``duration`` when it is a multiple of ``dt``).

    Args:
        duration: Length in seconds, > 0.
        dt: Step in seconds, > 0.

    Returns:
        Time stamps, shape (n + 1,), in seconds.
    """
    positive(duration, "duration")
    positive(dt, "dt")
    n = int(round(duration / dt))
    if n < 1:
        raise InvalidParameterError(f"duration {duration!r} is shorter than one step dt={dt!r}")
    return np.arange(n + 1, dtype=float) * dt
