"""The compiled flight to planes computes what the batched numpy loop computed, bit for bit.

The reference below is the numpy `cross_plane` the kernel (`pingpong.ball.planes_kernel`)
replaced, on `pingpong.ball.advance`: many flights at once, or one flight to many planes. Bit
equality matters: the closed loop can amplify a rounding difference into another re-plan.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pingpong.ball import BallEvent, BallModelError, BallParams, advance, locate_event, rk4_step
from pingpong.perception import PlaneCrossing, cross_plane, fly_to_planes

PARAMS = BallParams()


def _reference(X0: np.ndarray, y_strike: float | np.ndarray, params: BallParams,
               horizon: float, step: float, require_bounce: bool) -> PlaneCrossing:
    """`cross_plane` as the batched numpy loop computed it (same arguments and result)."""
    X = np.array(X0, float, copy=True)
    n = X.shape[0]
    if n > 1 and np.all(X == X[:1]):  # one flight to many planes: fly it once
        return _reference_one(X[:1], y_strike, params, horizon, step, require_bounce)
    alive = np.ones(n, dtype=bool)
    pending = np.ones(n, dtype=bool)
    bounced = np.zeros(n, dtype=bool)
    n_bounces = np.zeros(n, dtype=int)
    y_strike = np.broadcast_to(np.asarray(y_strike, dtype=float), (n,))
    valid = np.zeros(n, dtype=bool)
    t_cross = np.full(n, np.nan)
    X_cross = np.full((n, 9), np.nan)
    t = 0.0
    events: list[BallEvent] = []
    n_steps = int(math.ceil(horizon / step))
    for _ in range(n_steps):
        events.clear()
        was_alive = alive.copy()
        Xn = advance(X, step, params, alive, t0=t, events=events)
        for e in events:
            if e.kind == "table":
                bounced[e.row] = True
                n_bounces[e.row] += pending[e.row] and e.p_WB[1] < 0.0
        g0 = X[:, 1] - y_strike
        g1 = Xn[:, 1] - y_strike
        crossed = pending & (np.sign(g0) != np.sign(g1)) & (g0 != 0.0)
        if np.any(crossed):
            idx = np.flatnonzero(crossed)
            _reference_locate(idx, X, Xn, g0, g1, events, was_alive, alive, t, step, y_strike,
                              params, t_cross, X_cross)
            pending[idx] = False
            valid[idx] = bounced[idx] | (not require_bounce)
        X = Xn
        t += step
        pending &= alive
        if not np.any(pending):
            break
    t_cross[~valid] = np.nan
    X_cross[~valid] = np.nan
    return PlaneCrossing(valid, t_cross, X_cross, bounced, n_bounces)


def _reference_one(X: np.ndarray, y_strike: float | np.ndarray, params: BallParams,
                         horizon: float, step: float, require_bounce: bool) -> PlaneCrossing:
    """`cross_plane` of N equal states (the first, X shape (1, 9)) to N planes y_strike (N,).

    The same steps as `cross_plane` on one row: every row's flight is this row's (to rounding
    of the batched arithmetic, ~1e-16), its crossings and bounces counted for every plane.
    """
    y_strike = np.asarray(y_strike, dtype=float).reshape(-1)
    n = y_strike.size
    alive = np.ones(1, dtype=bool)
    pending = np.ones(n, dtype=bool)
    bounced = np.zeros(n, dtype=bool)
    n_bounces = np.zeros(n, dtype=int)
    valid = np.zeros(n, dtype=bool)
    t_cross = np.full(n, np.nan)
    X_cross = np.full((n, 9), np.nan)
    t = 0.0
    events: list[BallEvent] = []
    for _ in range(int(math.ceil(horizon / step))):
        events.clear()
        was_alive = alive.copy()
        Xn = advance(X, step, params, alive, t0=t, events=events)
        for e in events:
            if e.kind == "table":
                bounced[:] = True
                n_bounces += pending & (e.p_WB[1] < 0.0)
        g0 = X[0, 1] - y_strike
        g1 = Xn[0, 1] - y_strike
        crossed = pending & (np.sign(g0) != np.sign(g1)) & (g0 != 0.0)
        if np.any(crossed):
            idx = np.flatnonzero(crossed)
            rows = [BallEvent(e.kind, e.t, e.p_WB, row=int(i)) for e in events for i in idx]
            _reference_locate(idx, np.repeat(X, n, axis=0), np.repeat(Xn, n, axis=0), g0, g1, rows,
                    np.repeat(was_alive, n), np.repeat(alive, n), t, step, y_strike, params,
                    t_cross, X_cross)
            pending[idx] = False
            valid[idx] = bounced[idx] | (not require_bounce)
        X = Xn
        t += step
        pending &= alive[0]
        if not np.any(pending):
            break
    t_cross[~valid] = np.nan
    X_cross[~valid] = np.nan
    return PlaneCrossing(valid, t_cross, X_cross, bounced, n_bounces)


def _reference_locate(idx: np.ndarray, X: np.ndarray, Xn: np.ndarray, g0: np.ndarray,
                      g1: np.ndarray, events: list[BallEvent], was_alive: np.ndarray,
                      alive: np.ndarray, t: float, step: float, y_strike: np.ndarray,
                      params: BallParams, t_cross: np.ndarray, X_cross: np.ndarray) -> None:
    """Locate the crossings of rows ``idx`` in the step from t [s] (fills t_cross, X_cross)."""
    # Locate from the state at the step start; a bounce inside this step is rare (the
    # plane is off the table) and then the end state is used with a backward search.
    bounced_now = {e.row for e in events if e.kind == "table"}
    plain = np.array([i not in bounced_now for i in idx], dtype=bool)
    plain |= was_alive[idx] & ~alive[idx]  # stopped at the end of the step: go forward
    if np.any(plain):
        ip = idx[plain]
        # y(t) is nearly linear: one Newton step after the secant is sub-micrometre.
        tau, Xc = locate_event(X[ip], step, g0[ip], g1[ip],
                               lambda Y, ys=y_strike[ip]: (Y[:, 1] - ys, Y[:, 4]),
                               params, iterations=1)
        t_cross[ip] = t + tau[:, 0]
        X_cross[ip] = Xc
    if np.any(~plain):
        # Bounce and crossing in the same step: search backward from the step end
        # (the plane lies beyond the table, so the crossing follows the bounce).
        ib = idx[~plain]
        Xe = Xn[ib]
        back = np.zeros((ib.size, 1))
        Xc = Xe
        for _ in range(3):
            back = back + ((Xc[:, 1] - y_strike[ib]) / Xc[:, 4])[:, None]
            Xc = rk4_step(Xe, -back, params)
        t_cross[ib] = t + step - back[:, 0]
        X_cross[ib] = Xc




def _incoming(rng: np.random.Generator, n: int) -> np.ndarray:
    """Balls (n, 9) from the opponent's side: some bounce short, some long, some in the net."""
    X = np.zeros((n, 9))
    X[:, 0:3] = rng.uniform([-0.6, 0.6, 0.05], [0.6, 1.6, 0.5], (n, 3))
    X[:, 3:6] = rng.uniform([-1.5, -9.0, -3.0], [1.5, -2.0, 2.5], (n, 3))
    X[:, 6:9] = rng.uniform(-250.0, 250.0, (n, 3))
    return X


def _same(got: PlaneCrossing, want: PlaneCrossing) -> None:
    np.testing.assert_array_equal(got.valid, want.valid)
    np.testing.assert_array_equal(got.t, want.t)
    np.testing.assert_array_equal(got.X, want.X)
    np.testing.assert_array_equal(got.bounced, want.bounced)
    np.testing.assert_array_equal(got.n_bounces, want.n_bounces)


@pytest.mark.parametrize("require_bounce", [False, True])
def test_many_flights_match_the_batched_loop(require_bounce: bool) -> None:
    """Sigma-point-like batches, one plane each (the predictor's case), across steps."""
    rng = np.random.default_rng(21)
    for step in (0.08, 0.02):
        X = _incoming(rng, 40)
        ys = rng.uniform(-1.9, -1.1, 40)
        _same(cross_plane(X, ys, PARAMS, 2.0, step, require_bounce),
              _reference(X, ys, PARAMS, 2.0, step, require_bounce))


def test_one_flight_to_many_planes_matches_the_batched_loop() -> None:
    """The striking-point choice's case: equal rows, the candidate planes; the events seen
    (bounces before and between the planes, net and floor stops) are exercised."""
    rng = np.random.default_rng(22)
    ys = -0.6 - 0.05 * np.arange(30)
    n_short = n_net = 0
    for x in _incoming(rng, 120):
        X = np.repeat(x[None], ys.size, axis=0)
        want = _reference(X, ys, PARAMS, 2.0, 0.08, False)
        _same(cross_plane(X, ys, PARAMS, 2.0, 0.08, False), want)
        _same(fly_to_planes(x, ys, PARAMS, 2.0, 0.08, False), want)
        n_short += int(np.any(want.n_bounces > 1))
        n_net += int(not np.any(want.valid))
    assert n_short > 0 and n_net > 0


def test_states_of_the_wrong_size_are_refused_by_name() -> None:
    """A state without its spin is an error naming the argument and shape, not a kernel's."""
    with pytest.raises(BallModelError, match=r"fly_to_planes: x .*\(6,\)"):
        fly_to_planes(np.zeros(6), np.array([-1.0]), PARAMS)
    with pytest.raises(BallModelError, match=r"cross_plane: X0 .*\(2, 6\)"):
        cross_plane(np.zeros((2, 6)), -1.0, PARAMS)
    # Planes given as a list are taken as an array.
    assert fly_to_planes(np.zeros(9), [-1.0, -1.2], PARAMS).valid.shape == (2,)
