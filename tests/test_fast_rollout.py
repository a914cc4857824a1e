"""The fast rollout path gives the floats of the code it replaced, bit for bit.

`sadmp`'s rollout (scalar eq. 13 coefficients, memoised grids and quintic bases, stacked
solves, expm on a one-thread BLAS) is compared with the implementation before it, kept here as
the reference (``ref_*``), on seeded random and realistic requests: the bytes must be equal,
not close. `pingpong.strike.dmp_path` (its compiled moving-target kernel) runs the same system
in normalised time s = t/tau, whose discretisation depends on the number of steps alone: its
positions and velocities must match the reference in seconds to rounding (`_close`).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import lfilter

import sadmp
from pingpong.robot import Face
from pingpong.strike import METHODS, dmp_path
from sadmp import DMPSystem, InvalidParameterError, SADMPError
from sadmp.canonical import time_grid
from sadmp.system import forcing_fade
from sadmp.transformation import discretize, quintic_mt, serial_blas, solve


# -- the reference: the implementation before the fast path --------------------------------
def ref_style_coefficients(principal_goals: np.ndarray, goals: np.ndarray) -> np.ndarray:
    G = np.asarray(principal_goals, dtype=float)
    g = np.asarray(goals, dtype=float)
    single = g.ndim == 1
    g = np.atleast_2d(g)
    n_b, n_d = g.shape
    M = G.shape[0]
    coeff = np.zeros((n_b, n_d, M))
    rows = np.arange(n_b)
    for d in range(n_d):
        order = np.argsort(G[:, d], kind="stable")
        gs = G[order, d]
        gn = g[:, d]
        below, above = gn <= gs[0], gn >= gs[-1]
        k = np.clip(np.searchsorted(gs, gn, side="right") - 1, 0, M - 2)
        d_lo = np.abs(gn - gs[k])
        d_hi = np.abs(gn - gs[k + 1])
        total = d_lo + d_hi
        same = total == 0.0
        safe = np.where(same, 1.0, total)
        c_hi = np.where(same, 0.5, d_lo / safe)
        c_lo = np.where(same, 0.5, d_hi / safe)
        c = np.zeros((n_b, M))
        c[rows, order[k]] += c_lo
        c[rows, order[k + 1]] += c_hi
        c[below] = 0.0
        c[below, order[0]] = 1.0
        c[above & ~below] = 0.0
        c[above & ~below, order[-1]] = 1.0
        coeff[:, d, :] = c
    return coeff[0] if single else coeff


def ref_discretize(K: float, D: float, tau: float, h: float) -> dict[str, np.ndarray | float]:
    Ac = np.array([[0.0, 1.0], [-K / tau**2, -D / tau]])
    Bc = np.array([0.0, K / tau**2])
    M = np.zeros((4, 4))
    M[:2, :2] = Ac
    M[:2, 2] = Bc
    M[2, 3] = 1.0
    E = expm(M * h)
    Phi = E[:2, :2]
    gamma_a, gamma_b = E[:2, 2], E[:2, 3]
    B1 = gamma_b / h
    B0 = gamma_a - B1
    B = Phi @ B1 + B0
    tr = Phi[0, 0] + Phi[1, 1]
    det = Phi[0, 0] * Phi[1, 1] - Phi[0, 1] * Phi[1, 0]
    Q = np.array([[-Phi[1, 1], Phi[0, 1]], [Phi[1, 0], -Phi[0, 0]]])
    a = np.array([1.0, -tr, det])

    def numerator(c: np.ndarray) -> np.ndarray:
        dd = float(c @ B1)
        return np.array([dd, float(c @ B) - dd * tr, float(c @ Q @ B) + dd * det])

    b_e, b_v = numerator(np.array([1.0, 0.0])), numerator(np.array([0.0, 1.0]))
    rows = np.array([[b[1] - b[0] * a[1], b[2] - b[0] * a[2]] for b in (b_e, b_v)])
    return {"K": K, "D": D, "tau": tau, "h": h, "Phi": Phi, "B0": B0, "B1": B1, "a": a,
            "b_e": b_e, "b_v": b_v, "init": np.linalg.inv(rows)}


def ref_solve(disc: dict, e0: np.ndarray, ed0: np.ndarray, r: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    be, bv, a = disc["b_e"], disc["b_v"], disc["a"]
    r0 = r[:, 0]
    s1, s2 = disc["init"] @ np.stack([e0 - be[0] * r0, ed0 - bv[0] * r0])
    zi = np.stack([-a[1] * s1 - a[2] * s2, -a[2] * s1], axis=1)
    W = np.empty((r.shape[0], r.shape[1] + 2))
    W[:, 0], W[:, 1] = s2, s1
    W[:, 2:], _ = lfilter(np.array([1.0]), a, r, axis=-1, zi=zi)
    w0, w1, w2 = W[:, 2:], W[:, 1:-1], W[:, :-2]
    tmp = np.empty_like(r)
    e = np.multiply(w0, be[0])
    e += np.multiply(w1, be[1], out=tmp)
    e += np.multiply(w2, be[2], out=tmp)
    ed = np.multiply(w0, bv[0])
    ed += np.multiply(w1, bv[1], out=tmp)
    ed += np.multiply(w2, bv[2], out=tmp)
    edd = np.subtract(r, e)
    edd *= disc["K"] / disc["tau"] ** 2
    edd -= np.multiply(ed, disc["D"] / disc["tau"], out=tmp)
    return e, ed, edd


def ref_quintic_mt(p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray, T: float,
                   t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = np.minimum(t, T) / T
    s2, s3 = s * s, s * s * s
    h_p1 = s3 * (10 - 15 * s + 6 * s2)
    h_v0 = s * (1 - s2 * (6 - 8 * s + 3 * s2))
    h_v1 = s3 * (-4 + 7 * s - 3 * s2)
    dh_p1 = 30 * s2 * (1 - s) ** 2
    dh_v0 = 1 - s2 * (18 - 32 * s + 15 * s2)
    dh_v1 = s2 * (-12 + 28 * s - 15 * s2)
    ddh_p1 = 60 * s * (1 - 3 * s + 2 * s2)
    ddh_v0 = -s * (36 - 96 * s + 60 * s2)
    ddh_v1 = s * (-24 + 84 * s - 60 * s2)
    dp, v0T, v1T = (p1 - p0)[:, None], (v0 * T)[:, None], (v1 * T)[:, None]
    p = p0[:, None] + dp * h_p1 + v0T * h_v0 + v1T * h_v1
    v = (dp * dh_p1 + v0T * dh_v0 + v1T * dh_v1) / T
    acc = (dp * ddh_p1 + v0T * ddh_v0 + v1T * ddh_v1) / T**2
    late = t > T
    if np.any(late):
        p[:, late] = p1[:, None] + v1[:, None] * (t[late] - T)
        v[:, late] = v1[:, None]
        acc[:, late] = 0.0
    return p, v, acc


def ref_solve_rows(system: DMPSystem, disc: dict, w: np.ndarray, x0: np.ndarray,
                   goal: np.ndarray, v0: np.ndarray, gd: np.ndarray | None, t: np.ndarray,
                   u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    f = system.kernels.forcing_mt(u, w).reshape(x0.shape[0], -1)
    late = t > disc["tau"]
    if late[-1]:
        f[:, late] *= forcing_fade(t[late], disc["tau"])
    if gd is not None:
        p, v, a = ref_quintic_mt(x0, v0, goal, gd, disc["tau"], t)
        zero = np.zeros_like(goal)
        e, ed, edd = ref_solve(disc, zero, zero, f)
        return p + e, v + ed, a + edd
    f -= (goal - x0)[:, None] * u
    e, ed, edd = ref_solve(disc, x0 - goal, v0, f)
    e += goal[:, None]
    return e, ed, edd


def ref_rollout(system: DMPSystem, weights: np.ndarray, x0: np.ndarray, goal: np.ndarray,
                tau: float, dt: float, v0: np.ndarray | None = None,
                goal_velocity: np.ndarray | None = None, extra_time: float = 0.0
                ) -> tuple[np.ndarray, ...]:
    w = np.asarray(weights, dtype=float)
    batched = w.ndim == 3
    w = w[None] if not batched else w
    nb, nd = w.shape[0], system.n_dims

    def flat(value: np.ndarray) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        return arr if arr.shape == (nb * nd,) else np.broadcast_to(arr, (nb, nd)).ravel()

    x0, goal = flat(x0), flat(goal)
    v0 = np.zeros_like(x0) if v0 is None else flat(v0)
    t = time_grid(tau + extra_time, dt)
    u = system.canonical.phase(t, tau)
    disc = ref_discretize(system.K, system.D, tau, dt)
    gd = None
    if system.final_velocity:
        gd = np.zeros_like(goal) if goal_velocity is None else flat(goal_velocity)
    if nb <= 32:
        out = ref_solve_rows(system, disc, w, x0, goal, v0, gd, t, u)
        shape = (nb, nd, t.shape[0]) if batched else (nd, t.shape[0])
        return (t, *(np.swapaxes(arr.reshape(shape), -1, -2) for arr in out))
    outs = [np.empty((nb, nd, t.shape[0])) for _ in range(3)]
    for b0 in range(0, nb, 32):
        b1 = min(b0 + 32, nb)
        rows = slice(b0 * nd, b1 * nd)
        res = ref_solve_rows(system, disc, w[b0:b1], x0[rows], goal[rows], v0[rows],
                             None if gd is None else gd[rows], t, u)
        for out, arr in zip(outs, res, strict=True):
            out[b0:b1] = arr.reshape(b1 - b0, nd, -1)
    return (t, *(np.swapaxes(out, 1, 2) for out in outs))


def ref_dmp_path(system: DMPSystem, w: np.ndarray, p_goal_W: np.ndarray, v_goal_W: np.ndarray,
                 x0: np.ndarray, tau: float, dt_max: float, t_start: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = max(2, int(round(tau / dt_max)))
    t, x, xd, _ = ref_rollout(system, w, x0, p_goal_W, tau, tau / n, goal_velocity=v_goal_W)
    keep = t <= tau + 1e-9
    return t[keep] + t_start, x[keep], xd[keep]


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
def test_style_coefficients_match_the_reference() -> None:
    """Single goals (the scalar path) and batches, with ties and goals on principal goals."""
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
        for g in goals:
            assert same(sadmp.style_coefficients(G, g), ref_style_coefficients(G, g))
        assert same(sadmp.style_coefficients(G, goals), ref_style_coefficients(G, goals))


def test_model_remembers_the_last_goals_coefficients_as_fresh_copies(strike_model) -> None:
    """Asking twice gives equal arrays that are not the same object; new goals recompute."""
    goal = strike_model.principal_goals[0] + np.array([0.03, -0.02, 0.01])
    first = strike_model.style_coefficients(goal)
    first[:] = -1.0  # the caller's copy
    again = strike_model.style_coefficients(goal)
    assert same(again, ref_style_coefficients(strike_model.principal_goals, goal))
    other = goal + 0.05
    assert same(strike_model.style_coefficients(other),
                ref_style_coefficients(strike_model.principal_goals, other))


def test_discretize_quintic_and_solve_match_the_reference() -> None:
    """Every field of the discretisation (expm on one BLAS thread), the target, the filter."""
    rng = np.random.default_rng(1)
    for i in range(300):
        K = float(rng.uniform(20.0, 400.0))
        D = float(2.0 * np.sqrt(K) * rng.uniform(0.5, 1.5))
        tau = float(rng.uniform(0.05, 3.0))
        h = tau / int(rng.integers(2, 2000))
        disc, ref = discretize(K, D, tau, h), ref_discretize(K, D, tau, h)
        for name in ("Phi", "B0", "B1", "a", "b_e", "b_v", "init"):
            assert same(getattr(disc, name), ref[name]), name
        m, n_t = int(rng.integers(1, 8)), int(rng.integers(2, 400))
        t = np.arange(n_t) * h
        p0, v0, p1, v1 = (rng.normal(size=m) for _ in range(4))
        for a, b in zip(quintic_mt(p0, v0, p1, v1, tau, t),
                        ref_quintic_mt(p0, v0, p1, v1, tau, t), strict=True):
            assert same(a, b)
        r = rng.normal(size=(m, n_t))
        e0, ed0 = (np.zeros(m), np.zeros(m)) if i % 2 else (rng.normal(size=m),) * 2
        for a, b in zip(solve(disc, e0, ed0, r), ref_solve(ref, e0, ed0, r), strict=True):
            assert same(a, b)


@pytest.mark.parametrize("final_velocity", [True, False], ids=["moving_target", "pastor"])
def test_rollouts_match_the_reference(final_velocity: bool) -> None:
    """Single and batched (also chunked) rollouts, cold and memoised: values and layout."""
    rng = np.random.default_rng(2 + final_velocity)
    for i in range(120):
        system = random_system(rng, i, final_velocity)
        batch = [None, 1, 3, 40][i % 4]
        w = random_weights(rng, system, batch)
        shape = (system.n_dims,) if batch is None else (batch, system.n_dims)
        x0, goal = rng.normal(size=shape), rng.normal(size=shape)
        tau = float(rng.uniform(0.1, 2.0))
        dt = 0.002 if i % 5 == 0 else tau / int(rng.integers(2, 600))
        kw: dict = {}
        if i % 3 == 0:
            kw["v0"] = rng.normal(size=shape)
        if final_velocity and i % 4 != 1:
            kw["goal_velocity"] = rng.normal(size=shape)
        if i % 6 == 0:
            kw["extra_time"] = float(rng.uniform(0.0, 0.5))
        ref = ref_rollout(system, w, x0, goal, tau, dt, **kw)
        for _ in range(2):  # cold, then from the memoised grid and discretisation
            got = system.rollout(w, x0, goal, tau, dt, **kw)
            for a, b in zip(got, ref, strict=True):
                assert same(a, b) and a.strides == b.strides


def test_dmp_path_matches_the_reference_on_random_systems() -> None:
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
        ref = ref_dmp_path(system, w, goal, v_goal, x0, tau, dt_max, t_start)
        for _ in range(2):
            path = dmp_path(StubModel(system), StubMethod(w), goal, v_goal, x0, tau,
                            Face.FOREHAND, dt_max, t_start)
            if system.final_velocity:
                _close(path, ref)
            else:  # (the rollout itself, in seconds)
                for a, b in zip((path.t, path.x, path.xd), ref, strict=True):
                    assert same(a, b)


def test_dmp_path_matches_the_reference_on_the_strike_model(strike_model) -> None:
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
        ref = ref_dmp_path(system, w, goal, v_goal, x0, tau, 0.002, t_start)
        path = dmp_path(strike_model, method, goal, v_goal, x0, tau, face, 0.002, t_start)
        _close(path, ref)
        assert same(strike_model.style_coefficients(goal), ref_style_coefficients(goals, goal))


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
