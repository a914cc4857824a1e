"""Properties of the single-trajectory DMP (paper eq. 1–6) and its time semantics."""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import demo_3d, reaching_demo

import sadmp
from sadmp.canonical import time_grid


@pytest.fixture(scope="module")
def fitted() -> tuple[sadmp.DMP, np.ndarray, np.ndarray]:
    t, x = demo_3d()
    return sadmp.DMP(n_kernels=30).fit(t, x), t, x


def test_reproduces_demonstration(fitted):
    """Rolled out on the demonstration's own grid, the DMP reproduces it within 1 mm."""
    dmp, t, x = fitted
    r = dmp.rollout(dt=t[1] - t[0])
    assert r.x.shape == x.shape
    assert np.abs(r.x - x).max() < 1e-3


@pytest.mark.parametrize("offset", [[-5.0, 3.0, 0.0], [2.0, -2.0, 4.0], [0.01, 0.0, -0.02],
                                    [-0.4, -0.1, 0.25]])
def test_converges_to_any_goal(fitted, offset):
    """For goals across a wide range the settled position is within 1 mm of the goal."""
    dmp, _, x = fitted
    goal = x[-1] + np.array(offset)
    r = dmp.rollout(goal=goal, extra_time=2.0)
    assert np.linalg.norm(r.x[-1] - goal) < 1e-3
    assert np.linalg.norm(r.xd[-1]) < 1e-3


def test_translation_invariance(fitted):
    """Shifting start and goal by c shifts the whole trajectory by c."""
    dmp, _, x = fitted
    c = np.array([1.5, -0.7, 0.3])
    a = dmp.rollout(x0=x[0], goal=x[-1] + [0.1, 0.2, 0.0])
    b = dmp.rollout(x0=x[0] + c, goal=x[-1] + [0.1, 0.2, 0.0] + c)
    np.testing.assert_allclose(b.x - c, a.x, atol=1e-12)
    np.testing.assert_allclose(b.xd, a.xd, atol=1e-10)


def test_time_scaling_invariance(fitted):
    """Doubling τ traces the same path at half speed: x₂(2t) = x₁(t), ẋ₂(2t) = ẋ₁(t)/2."""
    dmp, _, _ = fitted
    a = dmp.rollout(duration=1.0, dt=0.002)
    b = dmp.rollout(duration=2.0, dt=0.004)
    np.testing.assert_allclose(b.x, a.x, atol=1e-12)
    np.testing.assert_allclose(b.xd, a.xd / 2.0, atol=1e-10)
    np.testing.assert_allclose(b.t, 2.0 * a.t)


def test_integer_step_grid():
    """The grid has round(duration/dt) + 1 samples at exact multiples of dt."""
    t = time_grid(0.3, 0.1)
    assert t.shape == (4,)
    np.testing.assert_array_equal(t, np.arange(4) * 0.1)
    assert time_grid(1.0, 0.001).shape == (1001,)


def test_rollout_matches_direct_integration(fitted):
    """The exact discretisation agrees with a fine-step numerical ODE solution of eq. 1–3."""
    from scipy.integrate import solve_ivp

    dmp, _, x = fitted
    s = dmp.system_
    goal = x[-1] + np.array([0.3, -0.2, 0.1])
    tau = 0.8
    r = dmp.rollout(goal=goal, duration=tau, dt=0.002)

    def rhs(t, z):
        xx, vv = z[:3], z[3:]
        u = np.exp(-s.canonical.alpha * t / tau)
        f = s.kernels.forcing(np.array([u]), dmp.weights_)[0]
        acc = (s.K * (goal - xx) - s.D * tau * vv - s.K * (goal - x[0]) * u + s.K * f) / tau**2
        return np.concatenate([vv, acc])

    sol = solve_ivp(rhs, (0, tau), np.concatenate([x[0], np.zeros(3)]), t_eval=r.t,
                    rtol=1e-10, atol=1e-12, max_step=1e-3)
    assert np.abs(sol.y[:3].T - r.x).max() < 1e-4


def test_non_uniform_sampling():
    """A demonstration sampled at irregular times is learned as well as a uniform one."""
    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 398)]))
    x = reaching_demo(t, np.zeros(2), np.array([0.5, -0.3]), np.array([0.2, 0.1]))
    dmp = sadmp.DMP(n_kernels=30).fit(t, x)
    r = dmp.rollout(dt=0.001)
    ref = reaching_demo(r.t, np.zeros(2), np.array([0.5, -0.3]), np.array([0.2, 0.1]))
    assert np.abs(r.x - ref).max() < 2e-3


def test_step_api_matches_rollout_and_accepts_goal_change(fitted):
    """Stepping with a fixed goal equals the rollout; a goal change mid-way is reached
    smoothly (no position jump)."""
    dmp, _, x = fitted
    r = dmp.rollout(dt=0.002)
    run = dmp.start()
    xs = np.array([run.step(0.002)[0] for _ in range(len(r.t) - 1)])
    np.testing.assert_allclose(xs, r.x[1:], atol=1e-10)

    new_goal = x[-1] + np.array([0.2, 0.1, -0.1])
    run = dmp.start()
    path = [run.step(0.002)[0] for _ in range(200)]
    path += [run.step(0.002, goal=new_goal)[0]]
    path += [run.step(0.002)[0] for _ in range(1300)]
    path = np.array(path)
    assert np.linalg.norm(path[-1] - new_goal) < 1e-3
    jumps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert jumps[199:202].max() < 3 * jumps[195:198].max() + 1e-6


def test_per_dof_kernel_counts():
    """DoFs may use different kernel counts (paper Figure 4); padded slots stay zero."""
    t, x = demo_3d()
    dmp = sadmp.DMP(n_kernels=[15, 10, 20]).fit(t, x)
    assert dmp.weights_.shape == (3, 20)
    assert np.all(dmp.weights_[0, 15:] == 0) and np.all(dmp.weights_[1, 10:] == 0)
    assert np.abs(dmp.rollout(dt=t[1] - t[0]).x - x).max() < 5e-3


def test_lms_agrees_with_least_squares():
    """The paper's batch LMS (eq. 8) converges to the least-squares weights."""
    t, x = demo_3d(200)
    ls = sadmp.DMP(n_kernels=10, overlap=0.3, regularization=0.0).fit(t, x)
    lms = sadmp.DMP(n_kernels=10, overlap=0.3, learning="lms").fit(t, x)
    assert lms.lms_report_.converged
    np.testing.assert_allclose(lms.weights_, ls.weights_, rtol=1e-2, atol=1e-4)
    assert np.abs(ls.rollout().x - lms.rollout().x).max() < 1e-5


def test_final_velocity_arrival():
    """The moving-target form arrives at a new goal with the requested velocity at t = τ."""
    t, x = demo_3d()
    dmp = sadmp.DMP(final_velocity=True).fit(t, x)
    for goal, gd, tau in [([0.6, 0.3, 0.1], [2.0, 0.0, -1.0], 0.3),
                          ([-0.2, 0.5, 0.4], [0.0, 3.0, 1.0], 0.5),
                          ([0.4, 0.1, -0.2], [0.0, 0.0, 0.0], 1.0)]:
        r = dmp.rollout(goal=goal, goal_velocity=gd, duration=tau, dt=0.001)
        assert abs(r.t[-1] - tau) < 1e-12
        assert np.linalg.norm(r.x[-1] - goal) < 1e-3
        assert np.linalg.norm(r.xd[-1] - gd) < 1e-2


def test_final_velocity_reproduces_demonstration():
    """The moving-target form also reproduces its demonstration within 1 mm."""
    t, x = demo_3d()
    dmp = sadmp.DMP(final_velocity=True).fit(t, x)
    assert np.abs(dmp.rollout(dt=t[1] - t[0]).x - x).max() < 1e-3


def test_smoothing_handles_noisy_demonstrations():
    """With 1 mm measurement noise, the smoothing-spline derivatives learn the movement
    within 2 mm and it settles at the goal; plain finite differences do worse."""
    rng = np.random.default_rng(7)
    t, x = demo_3d(300)
    noisy = x + rng.normal(0.0, 0.001, x.shape)
    smooth = sadmp.DMP(smoothing="auto").fit(t, noisy)
    plain = sadmp.DMP().fit(t, noisy)
    err_smooth = np.abs(smooth.rollout(dt=t[1] - t[0]).x - x).max()
    err_plain = np.abs(plain.rollout(dt=t[1] - t[0]).x - x).max()
    assert err_smooth < 2e-3
    assert err_smooth < err_plain
    r = smooth.rollout(goal=x[-1] + 0.1, extra_time=1.0)
    assert np.linalg.norm(r.x[-1] - (x[-1] + 0.1)) < 1e-3


def test_forcing_fades_after_the_movement():
    """After τ the forcing term fades out, so extra time converges to the goal even when the
    learned weights are large."""
    t, x = demo_3d()
    dmp = sadmp.DMP().fit(t, x)
    dmp.weights_ = dmp.weights_ + 500.0 * np.sign(np.sin(np.arange(30)))  # wild weights
    r = dmp.rollout(extra_time=3.0)
    assert np.linalg.norm(r.x[-1] - x[-1]) < 1e-3
