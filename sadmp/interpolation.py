"""Small interpolation primitives shared by every caller: minimum-jerk timing and slerp.

The fifth-order polynomial between two end states is :func:`sadmp.quintic`
(:mod:`.transformation`); minimum-jerk timing is its rest-to-rest special case on [0, 1].
"""

from __future__ import annotations

import numpy as np

__all__ = ["minimum_jerk", "slerp"]

#: Below this angle between the end vectors [rad] slerp falls back to normalised lerp.
_SLERP_SMALL_ANGLE = 1e-6


def minimum_jerk(s: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk timing 10 s³ − 15 s⁴ + 6 s⁵ of a normalised time s (clipped to [0, 1]).

    Args:
        s: Normalised time(s), any shape [-].

    Returns:
        The fraction of the way travelled, same shape as ``s``, in [0, 1].

    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    # The expanded form (not Horner's): the rounding every caller's stored results were made with.
    return 10.0 * s**3 - 15.0 * s**4 + 6.0 * s**5


def slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Spherical linear interpolation of unit vectors a → b at fractions s.

    Where a and b are (nearly) the same direction the normalised linear interpolation is
    returned, its limit, so the result is continuous in a, b and s. Antipodal a, b have no
    unique great circle and are refused.

    Args:
        a: Start unit vector, shape (D,).
        b: End unit vector, shape (D,).
        s: Fractions, shape (S,) or a scalar [-] (0 gives a, 1 gives b).

    Returns:
        Shape (S, D) (one row for a scalar s), unit vectors.

    Raises:
        ValueError: a and b are (nearly) opposite.

    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s = np.atleast_1d(np.asarray(s, dtype=float))[:, None]
    omega = float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
    if omega > np.pi - _SLERP_SMALL_ANGLE:
        raise ValueError(f"slerp: a and b are opposite (angle {omega:.6f} rad); "
                         "the great circle is undefined")
    if omega < _SLERP_SMALL_ANGLE:
        v = (1.0 - s) * a + s * b
        return v / np.linalg.norm(v, axis=1, keepdims=True)
    return (np.sin((1.0 - s) * omega) * a + np.sin(s * omega) * b) / np.sin(omega)
