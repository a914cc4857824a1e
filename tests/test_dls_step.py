"""The damped-least-squares step in plain loops (`pingpong.robot._dls._dls_solve`) is the
normal-equations step A^T (A A^T + damping I)^-1 (e - A z) + z that numpy computes."""

from __future__ import annotations

import numpy as np

from pingpong.robot._dls import _clamped_step, _dls_solve, _step


def _numpy_step(A: np.ndarray, e: np.ndarray, z: np.ndarray, damping: float) -> np.ndarray:
    return A.T @ np.linalg.solve(A @ A.T + damping * np.eye(6), e - A @ z) + z


def test_the_step_is_numpys_to_rounding() -> None:
    """Random task matrices, near-singular ones included (the damping keeps M definite)."""
    rng = np.random.default_rng(11)
    for k in range(500):
        A = rng.normal(size=(6, 7)) * rng.choice([1e-3, 0.3, 1.0, 3.0])
        if k % 5 == 0:
            A[5] = A[4] * (1.0 + 1e-9)  # two rows almost the same
        e, z = rng.normal(size=6), rng.normal(size=7) * 0.01
        damping = float(rng.choice([1e-6, 1e-4, 1e-2]))
        want = _numpy_step(A, e, z, damping)
        got = _dls_solve(A, e, z, damping)
        assert np.all(np.isfinite(got))
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(want).max()))


def test_held_joints_do_not_move() -> None:
    """A joint at its limit that the step pushes past is held (its step exactly 0); the
    others take the step of the reduced problem."""
    rng = np.random.default_rng(12)
    lower, upper = -np.ones(7), np.ones(7)
    for _ in range(200):
        A, e, z = rng.normal(size=(6, 7)), rng.normal(size=6), rng.normal(size=7) * 0.01
        q = rng.uniform(-1.0, 1.0, 7)
        free_step = _step(A, e, z, 1e-6, np.ones(7))
        j = int(rng.integers(7))
        q[j] = upper[j] if free_step[j] > 0.0 else lower[j]
        dq = _clamped_step(A, e, z, 1e-6, q, lower, upper)
        assert dq[j] == 0.0
        held = np.zeros(7, dtype=bool)
        held[j] = True
        free = (~held).astype(float)
        reduced = _numpy_step(A * free, e, z * free, 1e-6) * free
        if not np.any(((q <= lower) & (reduced < 0.0)) | ((q >= upper) & (reduced > 0.0))):
            np.testing.assert_allclose(dq, reduced, rtol=1e-7, atol=1e-9)
