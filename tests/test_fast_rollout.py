"""The fast rollout path solves the DMP equations exactly, and its shortcuts change no bit.

`sadmp`'s rollout (scalar eq. 13 coefficients, memoised grids and quintic bases, stacked
solves, expm on a one-thread BLAS) is checked by what it must satisfy, not against a copy of
older code: eq. 13's coefficients interpolate the goal between its two neighbouring principal
goals and clamp outside them; the discretisation is exact for an input linear between grid
points (compared with an independent high-order ODE integration); the moving target's quintic
meets its boundary conditions; a rollout is the solution of eq. 1–3 (or the moving-target
form) for its forcing term on the grid; and the memoised, batched, chunked and single paths
give the same bytes. `pingpong.strike.dmp_path` (its compiled moving-target kernel) runs the
same system in normalised time s = t/tau, whose discretisation depends on the number of steps
alone: its positions and velocities must match `DMPSystem.rollout` in seconds to rounding
(`_close`).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sadmp
from pingpong.robot import Face
from pingpong.strike import METHODS, dmp_path
from sadmp import DMPSystem, InvalidParameterError, SADMPError
from sadmp.system import forcing_fade
from sadmp.transformation import discretize, quintic_mt, serial_blas, solve


# -- independent references -----------------------------------------------------------------
def ode_solution(K: float, D: float, tau: float, t: np.ndarray, r: np.ndarray,
                 e0: np.ndarray, ed0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """e and ė of τ²ë = −Ke − Dτė + K r(t) on ``t``, r (M, T) linear between the samples.

    Integrated by scipy's DOP853 at tight tolerances from sample to sample, where the input is
    smooth (independent of the discretisation under test)."""
    m = e0.shape[0]
    out = np.empty((2 * m, t.shape[0]))
    out[:, 0] = np.concatenate([e0, ed0])
    for k in range(t.shape[0] - 1):
        h = t[k + 1] - t[k]
        slope = (r[:, k + 1] - r[:, k]) / h

        def rhs(time: float, y: np.ndarray, k: int = k, slope: np.ndarray = slope
                ) -> np.ndarray:
            rt = r[:, k] + slope * (time - t[k])
            return np.concatenate([y[m:], (K * (rt - y[:m]) - D * tau * y[m:]) / tau**2])

        sol = solve_ivp(rhs, (t[k], t[k + 1]), out[:, k], method="DOP853", rtol=1e-12,
                        atol=1e-13)
        out[:, k + 1] = sol.y[:, -1]
    return out[:m], out[m:]


def rollout_by_ode(system: DMPSystem, w: np.ndarray, x0: np.ndarray, goal: np.ndarray,
                   tau: float, dt: float, v0: np.ndarray, gd: np.ndarray | None,
                   extra_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t, x (T, D), ẋ (T, D) of one rollout from eq. 1–3 integrated as an ODE.

    The forcing term is sampled on the rollout's grid (faded after τ) and taken linear
    between samples, as the rollout's exact discretisation assumes."""
    t = np.arange(int(round((tau + extra_time) / dt)) + 1) * dt
    u = system.canonical.phase(t, tau)
    f = system.kernels.forcing(u, w).T * forcing_fade(t, tau)  # (D, T)
    if gd is None:  # the paper's form: x = g + e, r = f − (g − x₀)u
        e, ed = ode_solution(system.K, system.D, tau, t, f - np.outer(goal - x0, u),
                             x0 - goal, v0)
        return t, (e + goal[:, None]).T, ed.T
    p, v, _ = quintic_mt(x0, v0, goal, gd, tau, t)  # the moving target, then e from rest
    zero = np.zeros_like(x0)
    e, ed = ode_solution(system.K, system.D, tau, t, f, zero, zero)
    return t, (p + e).T, (v + ed).T


# -- helpers --------------------------------------------------------------------------------
def _close(path: object, ref: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    """A dmp_path in normalised time against the reference in seconds: the same samples,
    times to 1e-12 s, positions and velocities to 1e-9 of the path's scale (rounding: the two
    discretisations differ in their last bits, the filter runs a few hundred steps)."""
    for a, b in zip((path.t, path.x, path.xd), ref, strict=True):
        assert a.shape == b.shape and a.dtype == b.dtype
    np.testing.assert_allclose(path.t, ref[0], rtol=0.0, atol=1e-12)
    for a, b in zip((path.x, path.xd), ref[1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(b).max())))


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal shapes, dtypes and bytes (not merely close)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


class StubModel:
    """What dmp_path reads of a model: its system."""

    def __init__(self, system: DMPSystem) -> None:
        self.system_ = system


class StubMethod:
    """A strike method that returns fixed weights."""

    def __init__(self, w: np.ndarray) -> None:
        self.w = w

    def weights(self, model: object, p_goal_W: np.ndarray, face: Face) -> np.ndarray:
        return self.w


def random_system(rng: np.random.Generator, i: int, final_velocity: bool) -> DMPSystem:
    """A DMP system with 1-4 DoFs, shared or per-DoF kernel counts, critical or other damping."""
    nd = int(rng.integers(1, 5))
    nk = int(rng.integers(3, 25)) if i % 3 else [int(rng.integers(3, 25)) for _ in range(nd)]
    D = None if i % 4 else float(rng.uniform(10.0, 40.0))
    return DMPSystem.create(nd, nk, float(rng.uniform(50.0, 300.0)), D,
                            float(rng.uniform(2.0, 6.0)), 0.8, final_velocity)


def random_weights(rng: np.random.Generator, system: DMPSystem, batch: int | None
                   ) -> np.ndarray:
    shape = (system.n_dims, system.kernels.n_max)
    w = rng.normal(size=shape if batch is None else (batch, *shape)) * rng.uniform(1.0, 300.0)
    for d, k in enumerate(system.kernels.n_kernels):
        w[..., d, k:] = 0.0  # padded slots
    return w


# -- the properties -------------------------------------------------------------------------
def check_eq13(G: np.ndarray, g: np.ndarray, c: np.ndarray) -> None:
    """Eq. 13 for one goal g (D,): per DoF, weights ≥ 0 summing to 1 on at most two styles
    whose goals bracket g_d and interpolate it linearly; outside every goal, the extreme style
    alone."""
    for d in range(G.shape[1]):
        row, col = c[d], G[:, d]
        assert np.all(row >= 0.0) and row.sum() == pytest.approx(1.0, abs=1e-12)
        used = np.flatnonzero(row)
        assert 1 <= used.size <= 2
        if g[d] <= col.min() or g[d] >= col.max():
            assert used.size == 1 and col[used[0]] == (col.min() if g[d] <= col.min()
                                                       else col.max())
            continue
        lo, hi = col[used].min(), col[used].max()
        assert lo <= g[d] <= hi and not np.any((col > lo) & (col < hi))  # neighbours
        assert row @ col == pytest.approx(g[d], abs=1e-12 * (1.0 + abs(g[d])))


def test_style_coefficients_are_eq13_on_the_scalar_and_the_batch_path() -> None:
    """Single goals (the scalar path) and batches, with ties and goals on principal goals:
    every row is eq. 13, and a batch row has the bytes of the same goal asked alone."""
    rng = np.random.default_rng(0)
    for i in range(400):
        M, D = int(rng.integers(2, 6)), int(rng.integers(1, 5))
        G = rng.normal(size=(M, D))
        if i % 5 == 0:
            G = np.round(G, 1)  # ties between styles
        if i % 7 == 0:
            G[1] = G[0]
        goals = rng.normal(size=(5, D)) * 1.5
        goals[0] = G[int(rng.integers(M))]
        goals[1, 0] = G[:, 0].min()
        batch = sadmp.style_coefficients(G, goals)
        for g, row in zip(goals, batch, strict=True):
            single = sadmp.style_coefficients(G, g)
            check_eq13(G, g, single)
            assert same(single, row)


def test_model_remembers_the_last_goals_coefficients_as_fresh_copies(strike_model) -> None:
    """Asking twice gives equal arrays that are not the same object; new goals recompute."""
    goal = strike_model.principal_goals[0] + np.array([0.03, -0.02, 0.01])
    G = strike_model.principal_goals
    first = strike_model.style_coefficients(goal)
    expected = sadmp.style_coefficients(G, goal)
    assert same(first, expected)
    first[:] = -1.0  # the caller's copy
    assert same(strike_model.style_coefficients(goal), expected)
    other = goal + 0.05
    assert same(strike_model.style_coefficients(other), sadmp.style_coefficients(G, other))


def test_discretisation_is_exact_for_inputs_linear_between_samples() -> None:
    """solve() on t_k = k·h equals an independent ODE integration of τ²ë = −Ke − Dτė + Kr
    for r linear between the samples (any K, damping, τ and step), and its filter is the
    characteristic polynomial of the one-step transition Φ."""
    rng = np.random.default_rng(1)
    for i in range(20):
        K = float(rng.uniform(20.0, 400.0))
        D = float(2.0 * np.sqrt(K) * rng.uniform(0.5, 1.5))
        tau = float(rng.uniform(0.05, 3.0))
        n_t = int(rng.integers(3, 80))
        h = tau / int(rng.integers(2, 200))
        disc = discretize(K, D, tau, h)
        np.testing.assert_allclose(
            disc.a, [1.0, -np.trace(disc.Phi), np.linalg.det(disc.Phi)], rtol=0, atol=1e-12)
        m = int(rng.integers(1, 4))
        r = rng.normal(size=(m, n_t))
        e0, ed0 = (np.zeros(m), np.zeros(m)) if i % 2 else (rng.normal(size=m),) * 2
        e, ed, edd = solve(disc, e0, ed0, r)
        t = np.arange(n_t) * h
        e_ref, ed_ref = ode_solution(K, D, tau, t, r, e0, ed0)
        scale = 1.0 + float(np.abs(r).max() + np.abs(e0).max())
        np.testing.assert_allclose(e, e_ref, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(ed, ed_ref, rtol=0, atol=1e-8 * scale * max(1.0, 1 / tau))
        np.testing.assert_allclose(edd, (K * (r - e) - D * tau * ed) / tau**2, rtol=1e-12,
                                   atol=1e-9 * scale / tau**2)


def test_moving_target_quintic_meets_its_boundary_conditions() -> None:
    """From (p0, v0, 0) at t = 0 to (p1, v1, 0) at T, its derivatives consistent, and after T
    the target moves on at v1 with no acceleration."""
    rng = np.random.default_rng(6)
    for _ in range(50):
        m, T = int(rng.integers(1, 6)), float(rng.uniform(0.05, 3.0))
        p0, v0, p1, v1 = (rng.normal(size=m) for _ in range(4))
        t = np.concatenate([np.linspace(0.0, T, 2001), T + np.linspace(0.0, 0.5, 6)[1:]])
        p, v, a = quintic_mt(p0, v0, p1, v1, T, t)
        inside = t <= T
        for got, want in ((p[:, 0], p0), (v[:, 0], v0), (a[:, 0], 0.0), (p[:, 2000], p1),
                          (v[:, 2000], v1), (a[:, 2000], 0.0)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * (1 + 1 / T**2))
        ti = t[inside]
        np.testing.assert_allclose(np.gradient(p[:, inside], ti, axis=1)[:, 1:-1],
                                   v[:, inside][:, 1:-1], rtol=0, atol=1e-4 * (1 + 1 / T))
        np.testing.assert_allclose(np.gradient(v[:, inside], ti, axis=1)[:, 1:-1],
                                   a[:, inside][:, 1:-1], rtol=0, atol=1e-4 * (1 + 1 / T**2))
        late = ~inside
        np.testing.assert_allclose(p[:, late], p1[:, None] + np.outer(v1, t[late] - T),
                                   rtol=0, atol=1e-12 * (1 + np.abs(p1).max()))
        assert np.all(v[:, late] == v1[:, None]) and np.all(a[:, late] == 0.0)


def random_request(rng: np.random.Generator, i: int, final_velocity: bool) -> tuple:
    """A random system, weights (batch of None/1/3/40) and rollout arguments."""
    system = random_system(rng, i, final_velocity)
    batch = [None, 1, 3, 40][i % 4]
    w = random_weights(rng, system, batch)
    shape = (system.n_dims,) if batch is None else (batch, system.n_dims)
    x0, goal = rng.normal(size=shape), rng.normal(size=shape)
    tau = float(rng.uniform(0.1, 2.0))
    dt = tau / int(rng.integers(2, 120))
    kw: dict = {}
    if i % 3 == 0:
        kw["v0"] = rng.normal(size=shape)
    if final_velocity and i % 4 != 1:
        kw["goal_velocity"] = rng.normal(size=shape)
    if i % 6 == 0:
        kw["extra_time"] = float(rng.uniform(0.0, 0.5)) * tau
    return system, w, x0, goal, tau, dt, kw


@pytest.mark.parametrize("final_velocity", [True, False], ids=["moving_target", "pastor"])
def test_rollouts_solve_the_dmp_equations(final_velocity: bool) -> None:
    """A rollout is eq. 1–3 (or the moving-target form) integrated as an ODE for its forcing
    term on the grid, faded after τ: single rollouts and one member of each batch."""
    rng = np.random.default_rng(2 + final_velocity)
    for i in range(24):
        system, w, x0, goal, tau, dt, kw = random_request(rng, i, final_velocity)
        got = system.rollout(w, x0, goal, tau, dt, **kw)
        j = () if w.ndim == 2 else (int(rng.integers(w.shape[0])),)  # a batch: one member
        nd = system.n_dims
        v0 = np.broadcast_to(kw.get("v0", np.zeros(nd)), x0.shape)[j]
        gd = None
        if final_velocity:
            gd = np.broadcast_to(kw.get("goal_velocity", np.zeros(nd)), x0.shape)[j]
        t, x, xd = rollout_by_ode(system, w[j], x0[j], goal[j], tau, dt, v0, gd,
                                  kw.get("extra_time", 0.0))
        np.testing.assert_allclose(got.t, t, rtol=0, atol=1e-12)
        scale = 1.0 + float(np.abs(x).max())
        np.testing.assert_allclose(got.x[j], x, rtol=0, atol=1e-7 * scale)
        np.testing.assert_allclose(got.xd[j], xd, rtol=0, atol=1e-7 * scale / tau)


@pytest.mark.parametrize("final_velocity", [True, False], ids=["moving_target", "pastor"])
def test_memoised_rollouts_give_the_same_bytes_and_batches_the_same_rows(final_velocity: bool
                                                                    ) -> None:
    """Cold and memoised rollouts are equal bytes with the same layout; a batch member (also
    of a batch over the chunk size) is the same request alone, to rounding."""
    rng = np.random.default_rng(7 + final_velocity)
    for i in range(60):
        system, w, x0, goal, tau, dt, kw = random_request(rng, i, final_velocity)
        first = system.rollout(w, x0, goal, tau, dt, **kw)
        again = system.rollout(w, x0, goal, tau, dt, **kw)
        for a, b in zip(first, again, strict=True):
            assert same(a, b) and a.strides == b.strides
        if w.ndim == 3:
            j = int(rng.integers(w.shape[0]))
            alone = system.rollout(w[j], x0[j], goal[j], tau, dt,
                                   **{k: v if np.ndim(v) == 0 else v[j] for k, v in kw.items()})
            for a, b in zip((first.x, first.xd, first.xdd), (alone.x, alone.xd, alone.xdd),
                            strict=True):
                np.testing.assert_allclose(a[j], b, rtol=1e-12,
                                           atol=1e-12 * float(np.abs(b).max()))


def rollout_path(system: DMPSystem, w: np.ndarray, p_goal_W: np.ndarray, v_goal_W: np.ndarray,
                 x0: np.ndarray, tau: float, dt_max: float, t_start: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What dmp_path must give: the rollout in seconds on n = round(tau/dt_max) steps."""
    n = max(2, int(round(tau / dt_max)))
    r = system.rollout(w, x0, p_goal_W, tau, tau / n, goal_velocity=v_goal_W)
    keep = r.t <= tau + 1e-9
    return r.t[keep] + t_start, r.x[keep], r.xd[keep]


def test_dmp_path_matches_the_rollout_on_random_systems() -> None:
    """The compiled kernel (moving target) and the rollout path (Pastor form), any DoFs."""
    rng = np.random.default_rng(4)
    for i in range(300):
        system = random_system(rng, i, final_velocity=i % 5 != 0)
        w = random_weights(rng, system, None)
        nd = system.n_dims
        x0, goal, v_goal = rng.normal(size=nd), rng.normal(size=nd), 3.0 * rng.normal(size=nd)
        tau = float(rng.uniform(0.05, 1.5))
        dt_max = float(rng.choice([0.002, 0.001, 0.005, rng.uniform(0.0005, 0.02)]))
        t_start = float(rng.uniform(0.0, 2.0))
        ref = rollout_path(system, w, goal, v_goal, x0, tau, dt_max, t_start)
        for _ in range(2):
            path = dmp_path(StubModel(system), StubMethod(w), goal, v_goal, x0, tau,
                            Face.FOREHAND, dt_max, t_start)
            if system.final_velocity:
                _close(path, ref)
            else:  # (the rollout itself, in seconds)
                for a, b in zip((path.t, path.x, path.xd), ref, strict=True):
                    assert same(a, b)


def test_dmp_path_matches_the_rollout_on_the_strike_model(strike_model) -> None:
    """Planner-like requests to the learned model: every method, goals near the principal
    goals, swing times around (and exactly) 0.45 s, read-only states, repeated durations."""
    rng = np.random.default_rng(5)
    system, goals = strike_model.system_, strike_model.principal_goals
    taus = [0.45, 0.45, *rng.uniform(0.2, 0.6, 6).tolist()]
    for i in range(160):
        method = METHODS[sorted(METHODS)[i % len(METHODS)]]
        goal = goals[i % len(goals)] + rng.normal(scale=[0.15, 0.05, 0.1])
        v_goal = strike_model.principal_goal_velocities_[i % len(goals)] + rng.normal(size=3)
        x0 = strike_model.start_ + rng.normal(scale=0.05, size=3)
        x0.flags.writeable = False  # as the planner's stored swing start
        tau, t_start = taus[i % len(taus)], float(rng.uniform(0.0, 1.0))
        face = method.face(strike_model, goal)
        w = method.weights(strike_model, goal, face)
        ref = rollout_path(system, w, goal, v_goal, x0, tau, 0.002, t_start)
        path = dmp_path(strike_model, method, goal, v_goal, x0, tau, face, 0.002, t_start)
        _close(path, ref)
        check_eq13(goals, goal, strike_model.style_coefficients(goal))


@pytest.mark.parametrize("bad", ["goal", "x0", "v_goal", "tau"])
def test_dmp_path_refuses_what_the_rollout_refuses(strike_model, bad: str) -> None:
    """A NaN state or a non-positive duration raises the rollout's own error, naming it."""
    goal, v_goal = strike_model.principal_goals[0].copy(), np.ones(3)
    x0, tau = strike_model.start_.copy(), 0.45
    if bad == "tau":
        tau = -0.45
    else:
        {"goal": goal, "x0": x0, "v_goal": v_goal}[bad][1] = np.nan
    method = METHODS["forehand_only"]  # weights that do not look at the goal
    w = method.weights(strike_model, goal, Face.FOREHAND)
    with pytest.raises(SADMPError) as expected:
        strike_model.system_.rollout(w, x0, goal, tau, abs(tau) / 225, goal_velocity=v_goal)
    with pytest.raises(InvalidParameterError) as got:
        dmp_path(strike_model, method, goal, v_goal, x0, tau, Face.FOREHAND, 0.002)
    assert str(got.value) == str(expected.value)


def test_serial_blas_restores_the_thread_counts() -> None:
    """The one-thread section leaves every BLAS with the thread count it had."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    before = [lib["num_threads"] for lib in threadpoolctl.threadpool_info()]
    with serial_blas():
        inside = [lib for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"]
        assert all(lib["num_threads"] == 1 for lib in inside)
    assert [lib["num_threads"] for lib in threadpoolctl.threadpool_info()] == before


def test_dmp_path_discretises_once_per_step_count(strike_model) -> None:
    """Re-plans of a started swing ask for a new tau each time; in normalised time the same
    number of steps reuses one discretisation (no new `discretize` entry)."""
    method = METHODS["sadmp"]
    goal = strike_model.principal_goals[0]
    face = method.face(strike_model, goal)
    taus = [0.40203, 0.40217, 0.40171, 0.40239]  # all 201 steps of at most 2 ms
    assert len({max(2, round(t / 0.002)) for t in taus}) == 1
    dmp_path(strike_model, method, goal, np.ones(3), strike_model.start_, taus[0], face, 0.002)
    before = discretize.cache_info()
    for tau in taus[1:]:
        path = dmp_path(strike_model, method, goal, np.ones(3), strike_model.start_, tau, face,
                        0.002)
        assert path.t[-1] == pytest.approx(tau, abs=1e-12)
    after = discretize.cache_info()
    assert after.misses == before.misses and after.hits == before.hits + len(taus) - 1
