"""The compiled knots of `pingpong.strike` give the floats of the numpy code they replaced.

``approach_knots``, ``replan_correction``, ``follow_through_knots``, ``normal_knots`` and
``DmpPath.position``/``velocity`` are compared with the implementation before the kernels,
kept here as the reference (``ref_*``), on seeded random and swing-like inputs: the bytes must
be equal, not close.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import sadmp
from pingpong.strike import DmpPath, FollowThroughParams
from pingpong.strike._paths import (
    approach_knots,
    follow_through_knots,
    normal_knots,
    replan_correction,
)


# -- the reference: the implementation before the kernels ----------------------------------
def ref_position(path: DmpPath, t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t, path.t, path.x[:, k]) for k in range(3)])


def ref_velocity(path: DmpPath, t: float) -> np.ndarray:
    return np.array([np.interp(t, path.t, path.xd[:, k]) for k in range(3)])


def ref_approach_knots(path, t_first, t_S, knot_dt):
    n = max(2, int(math.ceil((t_S - t_first) / knot_dt)))
    times = np.linspace(t_first, t_S, n + 1)
    return times, ref_position(path, times)


def ref_replan_correction(times, p_knots, path, p_WP_now, v_WP_now):
    zero = np.zeros(3)
    c = sadmp.quintic(p_WP_now - p_knots[0], v_WP_now - ref_velocity(path, times[0]), zero,
                      zero, zero, zero, times[-1] - times[0])
    return c.evaluate(times - times[0])[0]


def ref_follow_through_knots(p_goal_W, v_WP_W, duration, knot_dt, follow):
    dt1 = min(knot_dt, 0.5 * duration)
    n = max(1, int(math.ceil((duration - dt1) / (2.0 * knot_dt))))
    times = np.concatenate([[dt1], np.linspace(dt1, duration, n + 1)[1:]])
    p_end = p_goal_W + follow.travel * duration * v_WP_W * np.array([1.0, 0.0, 1.0]) - np.array(
        [0.0, follow.pull_back, 0.0])
    zero = np.zeros(3)
    c = sadmp.quintic(p_goal_W, v_WP_W, zero, p_end, zero, zero, duration)
    return times, c.evaluate(times)[0]


def ref_normal_knots(n_first, n_W, n_ready, phase_approach, phase_follow, normal_return):
    m = sadmp.minimum_jerk(phase_approach)
    s = (m - m[0]) / max(1.0 - m[0], 1e-9)
    n_end = sadmp.slerp(n_W, n_ready, normal_return)[0]
    return np.vstack([sadmp.slerp(n_first, n_W, s),
                      sadmp.slerp(n_W, n_end, sadmp.minimum_jerk(phase_follow))])


# -- helpers --------------------------------------------------------------------------------
def _same(a, b) -> bool:
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _path(rng: np.random.Generator, t_start: float | None = None) -> DmpPath:
    """A swing-like rollout: a grid of ~1 ms steps from t_start, a smooth blade path."""
    n = int(rng.integers(3, 400))
    t0 = float(rng.uniform(0.0, 3.0)) if t_start is None else t_start
    tau = float(rng.uniform(0.2, 0.7))
    grid = np.linspace(0.0, tau, n) + t0
    x = np.cumsum(rng.normal(0.0, 0.01, (n, 3)), axis=0) + rng.normal(0.0, 1.0, 3)
    xd = rng.normal(0.0, 2.0, (n, 3))
    return DmpPath(grid, x, xd)


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


SEEDS = range(40)


# -- the tests ------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_approach_knots_and_path_interpolation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(50):
        path = _path(rng)
        t0, t1 = path.t[0], path.t[-1]
        t_first = float(rng.uniform(t0 - 0.05, t1))
        t_S = [t1, float(rng.uniform(t_first, t1 + 0.05)), t_first][int(rng.integers(3))]
        knot_dt = float(rng.choice([0.02, 0.01, rng.uniform(0.001, 0.1)]))
        assert _same(approach_knots(path, t_first, t_S, knot_dt),
                     ref_approach_knots(path, t_first, t_S, knot_dt))
        t = np.concatenate([rng.uniform(t0 - 0.1, t1 + 0.1, 30), path.t[::7], [np.nan, t0, t1]])
        assert _same(path.position(t), ref_position(path, t))
        for tv in (*t[:5], t0, t1, t0 - 1.0, t1 + 1.0, float(path.t[1])):
            assert _same(path.velocity(tv), ref_velocity(path, tv))


@pytest.mark.parametrize("seed", SEEDS)
def test_replan_correction(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(50):
        path = _path(rng)
        t_now = float(rng.uniform(path.t[0], path.t[-1] - 0.05))
        times, p_knots = approach_knots(path, t_now, float(path.t[-1]), 0.02)
        p_now = p_knots[0] + rng.normal(0.0, 0.01, 3)
        v_now = rng.normal(0.0, 2.0, 3)
        assert _same(replan_correction(times, p_knots, path, p_now, v_now),
                     ref_replan_correction(times, p_knots, path, p_now, v_now))


@pytest.mark.parametrize("seed", SEEDS)
def test_follow_through_knots(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(100):
        p_goal = rng.normal(0.0, 1.0, 3)
        v = rng.normal(0.0, 3.0, 3)
        duration = float(rng.choice([0.12, rng.uniform(0.01, 0.5)]))
        knot_dt = float(rng.choice([0.02, rng.uniform(0.001, 0.3)]))
        follow = FollowThroughParams(travel=float(rng.uniform(0.0, 1.0)),
                                     pull_back=float(rng.uniform(0.0, 0.1)),
                                     normal_return=0.4)
        assert _same(follow_through_knots(p_goal, v, duration, knot_dt, follow),
                     ref_follow_through_knots(p_goal, v, duration, knot_dt, follow))


def _phases(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    k = int(rng.integers(1, 40))
    start = float(rng.choice([0.0, rng.uniform(-0.2, 0.99)]))
    pa = np.linspace(start, float(rng.choice([1.0, rng.uniform(start, 1.2)])), k)
    f = int(rng.integers(1, 8))
    pf = np.concatenate([[rng.uniform(0.0, 0.3)], np.linspace(0.2, 1.0, f)[1:]])
    return pa, pf


@pytest.mark.parametrize("seed", SEEDS)
def test_normal_knots(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(100):
        n_first, n_W, n_ready = _unit(rng), _unit(rng), _unit(rng)
        pa, pf = _phases(rng)
        nr = float(rng.choice([0.4, rng.uniform(0.0, 1.0)]))
        args = (n_first, n_W, n_ready, pa, pf, nr)
        assert _same(normal_knots(*args), ref_normal_knots(*args))


@pytest.mark.parametrize("seed", range(10))
def test_normal_knots_edge_cases(seed: int) -> None:
    """Equal and nearly equal normals (nlerp), edge phases (0, 1, NaN, out of range)."""
    rng = np.random.default_rng(seed)
    for _ in range(50):
        n_W = _unit(rng)
        near = n_W + rng.normal(0.0, 1e-8, 3)
        near /= np.linalg.norm(near)
        n_first, n_ready = [(n_W.copy(), near, _unit(rng))[int(rng.integers(3))]
                            for _ in range(2)]
        pa, pf = _phases(rng)
        pa[int(rng.integers(len(pa)))] = rng.choice([0.0, 1.0, -0.0, 2.0, -1.0, np.nan])
        pf[int(rng.integers(len(pf)))] = rng.choice([0.0, 1.0, np.inf, np.nan])
        nr = float(rng.choice([0.0, 1.0, 0.4]))
        args = (n_first, n_W, n_ready, pa, pf, nr)
        with np.errstate(invalid="ignore"):
            assert _same(normal_knots(*args), ref_normal_knots(*args))


def test_normal_knots_opposite_normals_raise() -> None:
    n = np.array([0.0, 0.0, 1.0])
    pa, pf = np.linspace(0.0, 1.0, 5), np.array([0.2, 0.6, 1.0])
    for args in ((n, n, -n, pa, pf, 0.4), (-n, n, n, pa, pf, 0.4)):
        with pytest.raises(ValueError, match="opposite"):
            ref_normal_knots(*args)
        with pytest.raises(ValueError, match="opposite"):
            normal_knots(*args)


def test_vectorised_transcendentals_do_not_depend_on_position() -> None:
    """numpy's sin, arccos and powers per element are those of the calls they were batched from."""
    rng = np.random.default_rng(7)
    x = rng.uniform(0.0, math.pi, 4000)
    c = rng.uniform(-1.0, 1.0, 4000)
    s = rng.uniform(0.0, 1.0, 4000)
    full = np.sin(x), np.arccos(c), s**3, s**4, s**5
    for n in range(1, 34):
        for off in range(0, 4000 - n, 97):
            sl = slice(off, off + n)
            got = (np.sin(x[sl].reshape(-1, 1)).ravel(), np.arccos(c[sl]), s[sl]**3, s[sl]**4,
                   s[sl]**5)
            assert all(_same(g, f[sl]) for g, f in zip(got, full, strict=True))
    assert _same(np.array([np.sin(v) for v in x]), full[0])
    assert _same(np.array([np.arccos(v) for v in c]), full[1])
