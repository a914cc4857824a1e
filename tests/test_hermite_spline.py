"""`HermiteSpline` evaluates the cubic Hermite spline Drake's ``CubicHermite`` builds.

On random breaks, values and slopes: the same values, first and second derivatives (to 1e-12
relative) as ``PiecewisePolynomial.CubicHermite`` inside the breaks, at them and outside them
(both evaluate at the nearer end), through each of its calls; `HermiteSpline.to_drake` is that
Drake spline; bad breaks, shapes and derivative orders are refused, naming what is wrong.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from pingpong.robot import HermiteSpline


def _random(K: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (np.cumsum(rng.uniform(0.005, 0.04, K)), rng.normal(size=(K, n)),
            rng.normal(size=(K, n)) * 10.0)


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.max(np.abs(a - b)) <= 1e-12 * (1.0 + np.max(np.abs(b))))


@pytest.mark.parametrize(("K", "n"), [(2, 1), (3, 7), (27, 7), (60, 2)])
def test_hermite_spline_matches_drakes_cubic_hermite(K: int, n: int) -> None:
    t, Y, M = _random(K, n, K * 10 + n)
    spline = HermiteSpline(t, Y, M)
    drake = PiecewisePolynomial.CubicHermite(t, Y.T, M.T)
    assert spline.rows() == n and spline.start_time() == t[0] and spline.end_time() == t[-1]
    times = np.concatenate([np.linspace(t[0] - 0.05, t[-1] + 0.05, 301), t])
    for x in times:
        for order in range(3):
            assert _close(spline.EvalDerivative(x, order), drake.EvalDerivative(x, order)), (
                x, order)
        assert spline.value(x).shape == (n, 1)
    assert _close(spline.vector_values(times), drake.vector_values(list(times)))
    np.testing.assert_array_equal(spline.vector_values(t[:-1]).T, Y[:-1])  # (each segment's c0)
    np.testing.assert_allclose(spline.value(t[-1]).ravel(), Y[-1], rtol=0.0, atol=1e-12)
    back = spline.to_drake()
    for x in times[::7]:
        np.testing.assert_array_equal(back.EvalDerivative(x, 1), drake.EvalDerivative(x, 1))


def test_hermite_spline_refuses_bad_input() -> None:
    t, Y, M = _random(5, 3, 0)
    with pytest.raises(ValueError, match="breaks must be strictly increasing"):
        HermiteSpline(t[::-1], Y, M)
    with pytest.raises(ValueError, match="breaks must be strictly increasing"):
        HermiteSpline(t[:1], Y[:1], M[:1])
    with pytest.raises(ValueError, match="breaks must be strictly increasing"):
        HermiteSpline(np.where(np.arange(5) == 2, np.nan, t), Y, M)  # (a NaN break)
    with pytest.raises(ValueError, match=r"values and slopes must be \(5, n\)"):
        HermiteSpline(t, Y[:4], M)
    with pytest.raises(ValueError, match=r"values and slopes must be \(5, n\)"):
        HermiteSpline(t, Y, M[:, :2])
    with pytest.raises(ValueError, match="derivative_order must be 0, 1 or 2, got 3"):
        HermiteSpline(t, Y, M).EvalDerivative(t[1], 3)
