"""The compiled flight kernels compute what the batched numpy formulation computes, bit for bit.

Bit-equality matters: the closed loop (EKF, SNOPT) can amplify a rounding difference into
another re-plan. The references below are the numpy formulation the kernels replaced (no
timing asserted here).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pingpong.ball import BallParams, locate_event, rk4_step
from pingpong.ball._shooting import fly_to_events

PARAMS = BallParams()


def _rk4_reference(X: np.ndarray, h: float | np.ndarray) -> np.ndarray:
    """RK4 of [p, v] on arrays (spin constant): a = K v - k_d |v| v + g, K = [k_m w]x."""
    w = PARAMS.k_magnus * X[:, 6:9]
    K = np.zeros((X.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    g = np.array([0.0, 0.0, -PARAMS.gravity])

    def acc(v: np.ndarray) -> np.ndarray:
        a = np.einsum("nij,nj->ni", K, v)
        a -= (PARAMS.k_drag * np.sqrt(np.einsum("ij,ij->i", v, v)))[:, None] * v
        return a + g

    v1 = X[:, 3:6]
    a1 = acc(v1)
    v2 = v1 + (0.5 * h) * a1
    a2 = acc(v2)
    v3 = v1 + (0.5 * h) * a2
    a3 = acc(v3)
    v4 = v1 + h * a3
    a4 = acc(v4)
    out = X.copy()
    out[:, 0:3] += (h / 6.0) * (v1 + 2.0 * (v2 + v3) + v4)
    out[:, 3:6] += (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
    return out


def _crossing(X: np.ndarray, Xn: np.ndarray, step: float, axis: int, offset: float,
              iterations: int) -> tuple[np.ndarray, np.ndarray]:
    """(time from the step start (M,), state (M, 9)) where X[:, axis] = offset in the step."""
    if iterations > 0:
        tau, Xc = locate_event(X, step, X[:, axis] - offset, Xn[:, axis] - offset,
                               lambda Y: (Y[:, axis] - offset, Y[:, axis + 3]), PARAMS,
                               iterations)
        return tau[:, 0], Xc
    if axis == 1:  # the net plane: the secant as a fraction of the step
        tau = step * (-X[:, 1] / (Xn[:, 1] - X[:, 1]))
    else:
        tau = step * (X[:, axis] - offset) / (X[:, axis] - Xn[:, axis])
    return tau, _rk4_reference(X, tau[:, None])


def _fly_reference(X0: np.ndarray, step: float, horizon: float, iterations: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The batched loop: all flights step together until the last lands (t, p, z_net)."""
    R, X, n = PARAMS.radius, X0.copy(), X0.shape[0]
    t_land, p_land, z_net = np.full(n, np.nan), np.full((n, 3), np.nan), np.full(n, np.nan)
    pending = np.ones(n, dtype=bool)
    for i in range(math.ceil(horizon / step)):
        Xn = _rk4_reference(X, step)
        cross = np.isnan(z_net) & (X[:, 1] < 0.0) & (Xn[:, 1] >= 0.0)
        if cross.any():
            _, Xc = _crossing(X[cross], Xn[cross], step, 1, 0.0, iterations)
            z_net[cross] = Xc[:, 2] if iterations else Xc[:, 2] - Xc[:, 1] / Xc[:, 4] * Xc[:, 5]
        hit = pending & (X[:, 2] >= R) & (Xn[:, 2] < R)
        if hit.any():
            tau, Xc = _crossing(X[hit], Xn[hit], step, 2, R, iterations)
            dt = np.zeros_like(tau) if iterations else (R - Xc[:, 2]) / Xc[:, 5]
            t_land[hit] = i * step + (tau + dt)
            p_land[hit] = Xc[:, 0:3] + dt[:, None] * Xc[:, 3:6]
            pending &= ~hit
        X = Xn
        if not pending.any():
            break
    return t_land, p_land, z_net


def _returns(rng: np.random.Generator, n: int) -> np.ndarray:
    """Returned balls (n, 9) leaving the robot's half toward the net, some too short."""
    X = np.zeros((n, 9))
    X[:, 0:3] = rng.uniform([-0.6, -1.6, 0.0], [0.6, -0.8, 0.5], (n, 3))
    X[:, 3:6] = rng.uniform([-1.5, 1.0, -2.0], [1.5, 9.0, 4.0], (n, 3))
    X[:, 6:9] = rng.uniform(-200.0, 200.0, (n, 3))
    return X


@pytest.mark.parametrize("n", [1, 3, 9, 40])
def test_rk4_kernel_matches_the_arrays(n: int) -> None:
    """A scalar step and one step per row give the numpy formulation's bits."""
    rng = np.random.default_rng(n)
    X = _returns(rng, n)
    for h in (0.001, 0.08, rng.uniform(0.0, 0.01, (n, 1))):
        np.testing.assert_array_equal(rk4_step(X, h, PARAMS), _rk4_reference(X, h))


def test_rk4_step_rejects_a_step_array_of_the_wrong_length() -> None:
    """Three steps for two states are an error, not a silent broadcast."""
    with pytest.raises(ValueError, match="3 steps for 2 states"):
        rk4_step(np.zeros((2, 9)), np.full((3, 1), 0.01), PARAMS)


@pytest.mark.parametrize("iterations", [0, 2])
def test_flights_to_events_match_the_batched_loop(iterations: int) -> None:
    """Landings and net crossings of batches (flights that land short fly on while the batch
    does, so their net crossing below the table is recorded as the loop records it)."""
    rng = np.random.default_rng(10 + iterations)
    n_short = 0
    for _ in range(40):
        n = int(rng.choice([1, 2, 5, 12]))
        X0 = _returns(rng, n)
        step = float(rng.choice([0.001, 0.02, 0.05]))
        horizon = float(rng.uniform(0.2, 2.0))
        ev = fly_to_events(X0, PARAMS, step, horizon, iterations)
        t, p, z = _fly_reference(X0, step, horizon, iterations)
        np.testing.assert_array_equal(ev.t_land, t)
        np.testing.assert_array_equal(ev.p_land, p)
        np.testing.assert_array_equal(ev.z_net, z)
        n_short += int(np.sum((p[:, 1] < 0.0) & np.isfinite(z)))
    assert n_short > 0  # the fly-on case was exercised


def test_rebound_kernel_matches_the_batched_rebound() -> None:
    """One ball's compiled rebound gives `impulse_rebound`'s bits (sliding and rolling)."""
    from pingpong.ball import impulse_rebound, rebound_kernel

    rng = np.random.default_rng(3)
    for _ in range(500):
        v, w, v_s = rng.normal(0.0, 5.0, 3), rng.normal(0.0, 150.0, 3), rng.normal(0.0, 3.0, 3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        friction = float(rng.choice([0.0, 0.1, 0.4, 5.0]))
        got = rebound_kernel(v, w, n, v_s, 0.75, friction, 0.02)
        want = impulse_rebound(v[None], w[None], n[None], v_s[None], 0.75, friction, 0.02)
        np.testing.assert_array_equal(got[0], want[0][0])
        np.testing.assert_array_equal(got[1], want[1][0])


def test_flight_jacobian_kernel_has_the_bits_of_its_numpy_expression() -> None:
    """`flight_jacobian` (compiled) against the numpy expression it replaced, zero speed too."""
    from pingpong.ball import flight_jacobian
    from pingpong.ball._flight import skew

    params = BallParams()
    rng = np.random.default_rng(8)
    states = [rng.normal(0.0, [1, 1, 1, 4, 4, 4, 60, 60, 60]) for _ in range(300)]
    states.append(np.zeros(9))
    for x in states:
        v, w = x[3:6], x[6:9]
        speed = max(float(np.linalg.norm(v)), 1e-9)
        A = np.zeros((9, 9))
        A[0:3, 3:6] = np.eye(3)
        A[3:6, 3:6] = -params.k_drag * (speed * np.eye(3) + np.outer(v, v) / speed) + (
            params.k_magnus * skew(w))
        A[3:6, 6:9] = -params.k_magnus * skew(v)
        assert flight_jacobian(x, params).tobytes() == A.tobytes()
