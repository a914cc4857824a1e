"""`joint_spline` is Drake's C2 clamped cubic spline, built from compiled knot slopes.

Against ``PiecewisePolynomial.CubicWithContinuousSecondDerivatives`` (what it replaced): the
same values, velocities and accelerations to 1e-10 (relative) on random knots, two knots to
forty; the end velocities are met and the acceleration is continuous at every inner knot.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from pingpong.robot import joint_spline


@pytest.mark.parametrize("K", [2, 3, 7, 40])
def test_joint_spline_is_drakes_c2_spline(K: int) -> None:
    rng = np.random.default_rng(K)
    for _ in range(20):
        times = np.cumsum(rng.uniform(0.005, 0.04, K))
        q = rng.normal(size=(K, 7))
        qd0, qd1 = rng.normal(size=7), rng.normal(size=7)
        ref = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            times, q.T, qd0.reshape(7, 1), qd1.reshape(7, 1))
        spline = joint_spline(times, q, qd0, qd1)
        for t in np.linspace(times[0], times[-1], 41):
            for order in range(3):
                a, b = ref.EvalDerivative(t, order).ravel(), spline.EvalDerivative(t, order).ravel()
                assert np.max(np.abs(a - b)) <= 1e-10 * (1.0 + np.max(np.abs(a))), (t, order)
        np.testing.assert_allclose(spline.EvalDerivative(times[0], 1).ravel(), qd0, atol=1e-12)
        np.testing.assert_allclose(spline.EvalDerivative(times[-1], 1).ravel(), qd1, atol=1e-12)
        for t in times[1:-1]:
            before = spline.EvalDerivative(t - 1e-9, 2).ravel()
            after = spline.EvalDerivative(t + 1e-9, 2).ravel()
            assert np.max(np.abs(before - after)) <= 1e-4 * (1.0 + np.max(np.abs(before)))
