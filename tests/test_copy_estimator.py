"""`copy_estimator` copies the ball filter as ``copy.deepcopy`` does, sharing only parameters.

After the filter has run on camera samples: every attribute of the copy equals the original's
(arrays bit for bit), no array is shared, the parameter objects are, and the copy and a deep
copy then filter the same samples to the same bits while the original stays as it was.
"""

from __future__ import annotations

import copy

import numpy as np

from pingpong.perception import BallEstimator
from pingpong.strike._system_state import copy_estimator


def _samples(rng: np.random.Generator, n: int, t0: float = 0.0) -> list[tuple[float, np.ndarray]]:
    """Noisy positions of a ball flying toward the robot, 150 Hz from t0 [s]."""
    t = t0 + np.arange(n) / 150.0
    p = np.column_stack([0.1 + 0.2 * t, 1.2 - 5.0 * t, 0.3 + 1.5 * t - 4.9 * t**2])
    return [(float(ti), pi + rng.normal(scale=1e-3, size=3)) for ti, pi in zip(t, p, strict=True)]


def _equal(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.tobytes() == b.tobytes() and a.shape == b.shape
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(_equal, a, b))
    return a == b or (a != a and b != b)


def test_the_copy_is_a_deep_copy_sharing_the_parameters() -> None:
    rng = np.random.default_rng(2)
    est = BallEstimator()
    for t, z in _samples(rng, 12):
        est.update(t, z)
    est._first = (0.5, np.array([1.0, 2.0, 3.0]))  # a pending first sample is copied too
    new = copy_estimator(est)
    assert new.ball_params is est.ball_params and new.params is est.params
    for owner, copied in ((est, new), (est.ekf, new.ekf)):
        for name, value in vars(owner).items():
            if name in ("ekf", "ball_params", "params"):
                continue
            other = getattr(copied, name)
            assert _equal(value, other), name
            if isinstance(value, np.ndarray):
                assert not np.shares_memory(value, other), name
    assert not np.shares_memory(est._first[1], new._first[1])


def test_the_copy_filters_as_a_deep_copy_and_leaves_the_original() -> None:
    rng = np.random.default_rng(5)
    est = BallEstimator()
    for t, z in _samples(rng, 10):
        est.update(t, z)
    x0, P0 = est.x, est.P
    ours, deep = copy_estimator(est), copy.deepcopy(est)
    for t, z in _samples(rng, 8, t0=10 / 150.0):
        ours.update(t, z)
        deep.update(t, z)
    assert ours.x.tobytes() == deep.x.tobytes() and ours.P.tobytes() == deep.P.tobytes()
    assert ours.t == deep.t and ours.n_rejected == deep.n_rejected
    assert est.x.tobytes() == x0.tobytes() and est.P.tobytes() == P0.tobytes()
