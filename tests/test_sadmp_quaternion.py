"""Properties of the unit-quaternion orientation DMP."""

from __future__ import annotations

import numpy as np

import sadmp
from sadmp.quaternion import quat_exp, quat_log, quat_multiply


def _demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0, 1, 300)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    r = np.outer(s, [0.8, -0.4, 1.2]) + np.outer(np.sin(np.pi * t) ** 2, [0.0, 0.3, 0.0])
    return t, quat_multiply(quat_exp(r), np.array([0.9, 0.1, 0.3, -0.3]) / np.linalg.norm(
        [0.9, 0.1, 0.3, -0.3]))


def _angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation angle between unit quaternions (rad), insensitive to their signs."""
    rel = quat_multiply(p, q * np.array([1.0, -1.0, -1.0, -1.0]))
    return 2 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), np.abs(rel[..., 0]))


def test_reproduces_orientation_demo():
    """The orientation demonstration is reproduced within 0.1°."""
    t, q = _demo()
    r = sadmp.QuaternionDMP().fit(t, q).rollout(dt=t[1] - t[0])
    assert np.degrees(_angle(r.q, q).max()) < 0.1


def test_sign_flip_invariance():
    """q and −q demonstrations (even a mixed-sign one), starts and goals give the same result."""
    t, q = _demo()
    a = sadmp.QuaternionDMP().fit(t, q)
    flipped = q.copy()
    flipped[::2] *= -1  # every other sample with the other sign
    b = sadmp.QuaternionDMP().fit(t, flipped)
    np.testing.assert_allclose(a.weights_, b.weights_, atol=1e-9)
    goal = quat_multiply(quat_exp(np.array([0.2, 0.1, -0.3])), q[-1])
    ra, rb = a.rollout(goal=goal), b.rollout(q0=-q[0], goal=-goal)
    assert _angle(ra.q, rb.q).max() < 1e-9


def test_reaches_new_goal_orientation():
    """A new goal orientation is reached within 0.1° once settled, at near-zero ω."""
    t, q = _demo()
    dmp = sadmp.QuaternionDMP().fit(t, q)
    goal = quat_multiply(quat_exp(np.array([1.0, -0.5, 0.2])), q[-1])
    r = dmp.rollout(goal=goal, extra_time=2.0)
    assert np.degrees(_angle(r.q[-1], goal)) < 0.1
    assert np.linalg.norm(r.omega[-1]) < 1e-2


def test_log_exp_inverse():
    """exp(log q) = ±q for rotations below π."""
    rng = np.random.default_rng(0)
    v = rng.normal(size=(100, 3))
    v *= (rng.uniform(0, 3.0, 100) / np.linalg.norm(v, axis=1))[:, None]
    np.testing.assert_allclose(quat_log(quat_exp(v)), v, atol=1e-12)


def test_takes_the_position_dmps_learning_options():
    """The moving-target form, batch LMS and smoothed derivatives (the options every sadmp
    learner shares) also reproduce the orientation demonstration, within 0.2° (the smoothing
    spline's natural ends cost about 0.1° at the ends; the others stay under 0.1°)."""
    t, q = _demo()
    for options in ({"final_velocity": True}, {"learning": "lms"}, {"smoothing": "auto"}):
        r = sadmp.QuaternionDMP(20, **options).fit(t, q).rollout(dt=t[1] - t[0])
        assert np.degrees(_angle(r.q, q).max()) < (0.2 if "smoothing" in options else 0.1)
