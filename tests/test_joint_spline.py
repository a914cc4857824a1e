"""`joint_spline` is Drake's C2 clamped cubic spline, built from compiled knot slopes.

Against ``PiecewisePolynomial.CubicWithContinuousSecondDerivatives`` (what it replaced): the
same values, velocities and accelerations to 1e-10 (relative) on random knots, two knots to
forty; the end velocities are met and the acceleration is continuous at every inner knot.
Through a given velocity at an inner knot it is the two clamped splines either side of it.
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


@pytest.mark.parametrize("K", [3, 8, 40])
def test_a_spline_through_an_inner_knots_velocity_is_two_clamped_splines(K: int) -> None:
    """With ``through=(k, qd_k)`` the spline passes every knot, has velocity qd_k at knot k and
    the end velocities, and on each side of k is the C2 clamped spline of that side's knots."""
    rng = np.random.default_rng(100 + K)
    for k in (1, K // 2, K - 2):
        times = np.cumsum(rng.uniform(0.005, 0.04, K))
        q = rng.normal(size=(K, 7))
        qd0, qd1, qd_k = rng.normal(size=(3, 7))
        spline = joint_spline(times, q, qd0, qd1, through=(k, qd_k))
        for i, t in enumerate(times):
            np.testing.assert_allclose(spline.value(t).ravel(), q[i], atol=1e-12)
        np.testing.assert_allclose(spline.EvalDerivative(times[k], 1).ravel(), qd_k, atol=1e-12)
        np.testing.assert_allclose(spline.EvalDerivative(times[0], 1).ravel(), qd0, atol=1e-12)
        np.testing.assert_allclose(spline.EvalDerivative(times[-1], 1).ravel(), qd1, atol=1e-12)
        before = joint_spline(times[:k + 1], q[:k + 1], qd0, qd_k)
        after = joint_spline(times[k:], q[k:], qd_k, qd1)
        # (at knot k itself the acceleration is the after side's: it may jump there)
        samples = ((before, np.linspace(times[0], times[k], 17)[:-1]),
                   (after, np.linspace(times[k], times[-1], 17)))
        for side, ts in samples:
            for t in ts:
                for order in range(3):
                    a = side.EvalDerivative(t, order).ravel()
                    b = spline.EvalDerivative(t, order).ravel()
                    assert np.max(np.abs(a - b)) <= 1e-10 * (1.0 + np.max(np.abs(a))), (t, order)


@pytest.mark.parametrize("k", [0, 4])
def test_through_must_name_an_inner_knot(k: int) -> None:
    """A ``through`` knot at either end is refused, naming the knot."""
    times, q = np.linspace(0.0, 0.1, 5), np.zeros((5, 7))
    with pytest.raises(ValueError, match=f"knot {k} is not an inner knot"):
        joint_spline(times, q, through=(k, np.zeros(7)))
