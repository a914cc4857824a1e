"""The compiled face solves (`pingpong.strike._contact`) find what the numpy solves found.

The references are the numpy Gauss-Newton loops the kernels replaced, on
`pingpong.ball.paddle_rebound`; the kernels run the same iterations on the compiled rebound,
so they agree to rounding (LAPACK's least squares in numba and in numpy).
"""

from __future__ import annotations

import math

import numpy as np

from pingpong.ball import BallParams, paddle_rebound
from pingpong.strike._contact import (
    _MAX_FACE_TURN,
    COS_MAX_FACE_TURN,
    along_kernel,
    mirror_kernel,
    racket_law,
)

PARAMS = BallParams()
H = 1e-4
BALL = (PARAMS.paddle_restitution, PARAMS.paddle_friction, PARAMS.radius)


def _mirror_reference(v_in, w_in, n, v_out, v_P):
    for _ in range(6):
        f0 = paddle_rebound(v_in, w_in, n, v_P, PARAMS)[0] - v_out
        if np.max(np.abs(f0)) < 1e-4:
            break
        Jp = np.column_stack([(paddle_rebound(v_in, w_in, n, v_P + H * e, PARAMS)[0] - v_out
                               - f0) / H for e in np.eye(3)])
        v_P = v_P - np.linalg.lstsq(Jp, f0, rcond=None)[0]
    return v_P


def _along_reference(v_in, w_in, v_out, n0, s0):
    x = np.array([*n0, s0])

    def residual(x):
        n = x[:3] / np.linalg.norm(x[:3])
        v = paddle_rebound(v_in, w_in, n, x[3] * n, PARAMS)[0]
        return np.array([*(v - v_out), float(x[:3] @ x[:3]) - 1.0])

    for _ in range(12):
        f0 = residual(x)
        if np.max(np.abs(f0)) < 1e-5:
            n = x[:3] / np.linalg.norm(x[:3])
            return (n, x[3] * n) if float(n @ n0) >= math.cos(_MAX_FACE_TURN) else None
        J = np.column_stack([(residual(x + H * e) - f0) / H for e in np.eye(4)])
        x = x - np.linalg.lstsq(J, f0, rcond=None)[0]
    return None


def test_compiled_face_solves_match_the_numpy_loops() -> None:
    """Over spinning incoming balls and returns: the same found / not found, within 1e-9."""
    rng = np.random.default_rng(8)
    found = 0
    for k in range(200):
        v_in = np.array([rng.normal(0.0, 0.5), rng.uniform(-7.0, -3.0), rng.normal(0.0, 1.0)])
        w_in = rng.normal(0.0, 300.0 if k % 4 == 0 else 100.0, 3)
        v_out = np.array([rng.normal(0.0, 0.7), rng.uniform(4.0, 8.0), rng.uniform(0.5, 2.5)])
        n0, s0 = racket_law(v_in, v_out, PARAMS.paddle_restitution)
        found_n, n, v_P = along_kernel(v_in, w_in, v_out, n0, float(s0), BALL, H,
                                       COS_MAX_FACE_TURN)
        got = (n, v_P) if found_n else None
        want = _along_reference(v_in, w_in, v_out, n0, s0)
        assert (got is None) == (want is None)
        if got is not None:
            found += 1
            np.testing.assert_allclose(got[0], want[0], rtol=0.0, atol=1e-9)
            np.testing.assert_allclose(got[1], want[1], rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(mirror_kernel(v_in, w_in, n0, v_out, s0 * n0, BALL, H),
                                   _mirror_reference(v_in, w_in, n0, v_out, s0 * n0),
                                   rtol=0.0, atol=1e-9)
    assert found >= 150  # (most returns have a solution along the normal)
