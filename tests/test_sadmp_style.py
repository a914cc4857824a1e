"""Properties of PDM clustering, the goal-to-style blend (eq. 9–13) and StyleAdaptiveDMP."""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import two_style_demos
from sklearn.metrics import adjusted_rand_score

import sadmp
from sadmp.style import style_coefficients


@pytest.fixture(scope="module")
def model() -> tuple[sadmp.StyleAdaptiveDMP, list, np.ndarray]:
    demos, labels = two_style_demos()
    return sadmp.StyleAdaptiveDMP(n_styles=2, n_kernels=20, seed=0).fit(demos), demos, labels


def test_eq13_hand_computation():
    """Eq. 13 per DoF with each DoF's own sort order, checked against a hand computation."""
    G = np.array([[0.0, 5.0], [1.0, 1.0], [4.0, 3.0]])  # M = 3 styles, D = 2
    c = style_coefficients(G, np.array([0.25, 2.0]))
    # DoF 0: sorted 0 (k=0), 1 (k=1), 4 (k=2); g_new = 0.25 between g=0 and g=1:
    # d(g_0) = 0.25, d(g_1) = 0.75 → w = (0.25·w_1 + 0.75·w_0)/1.
    np.testing.assert_allclose(c[0], [0.75, 0.25, 0.0])
    # DoF 1: sorted 1 (k=1), 3 (k=2), 5 (k=0); g_new = 2 between 1 and 3: d = 1, 1 → ½, ½.
    np.testing.assert_allclose(c[1], [0.0, 0.5, 0.5])
    # Outside the range: the nearest end style (eq. 13, other cases).
    np.testing.assert_allclose(style_coefficients(G, np.array([-3.0, 9.0])),
                               [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(style_coefficients(G, np.array([7.0, 0.5])),
                               [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    # At a principal goal the blend is that style exactly.
    np.testing.assert_allclose(style_coefficients(G, G[2])[:, 2], [1.0, 1.0])


def test_blend_weights_are_continuous_in_the_goal(model):
    """The blended weights change by at most L·Δg between neighbouring goals (no jump),
    with L the slope between the two principal styles."""
    m, _, _ = model
    g0, g1 = m.principal_goals
    lo, hi = g0 - 0.3 * (g1 - g0), g1 + 0.3 * (g1 - g0)
    s = np.linspace(0, 1, 2001)
    goals = lo + np.outer(s, hi - lo)
    W = m.blend_weights(goals)  # (B, D, N)
    step = np.abs(np.diff(W, axis=0)).max(axis=(0, 2))
    dw = np.abs(m.principal_weights_[1] - m.principal_weights_[0]).max(axis=1)
    dg = np.abs(hi - lo) / (len(s) - 1)
    bound = dw * dg / np.abs(g1 - g0)
    assert np.all(step <= bound * (1 + 1e-9) + 1e-12)
    # The nearest-goal baseline does jump.
    Wn = m.nearest_weights(goals)
    assert np.abs(np.diff(Wn, axis=0)).max() > 100 * step.max()


def test_pdm_recovers_two_styles(model):
    """PDM clusters unlabelled demonstrations into the two generating styles."""
    m, _, labels = model
    assert adjusted_rand_score(labels, m.pdm_.labels_) == 1.0
    assert m.pdm_.explained_variance_ratio_[:2].sum() > 0.8
    assert m.principal_goals.shape == (2, 2)


def test_sadmp_reaches_blended_goal_and_mixes_styles(model):
    """A goal between the principal goals is reached, and the path lies between the styles."""
    m, _, _ = model
    g0, g1 = m.principal_goals
    goal = 0.5 * (g0 + g1)
    r = m.rollout(goal, extra_time=1.5)
    assert np.linalg.norm(r.x[-1] - goal) < 1e-3
    a = m.rollout(g0, extra_time=1.5)
    b = m.rollout(g1, extra_time=1.5)
    mid = len(r.t) // 4
    lo = np.minimum(a.x[mid], b.x[mid]) - 1e-9
    hi = np.maximum(a.x[mid], b.x[mid]) + 1e-9
    assert np.all((r.x[mid] >= lo) & (r.x[mid] <= hi))


def test_batched_rollout_equals_single(model):
    """A batch of goals gives the same trajectories as one rollout per goal."""
    m, _, _ = model
    goals = np.array([[0.5, 0.5], [0.9, 0.3], [0.2, 1.1]])
    batch = m.rollout(goals)
    for i, g in enumerate(goals):
        np.testing.assert_allclose(batch.x[i], m.rollout(g).x, atol=1e-12)


def test_three_styles():
    """M = 3 styles: PDM finds them and eq. 13 returns each style at its own goal."""
    rng = np.random.default_rng(5)
    demos = []
    from sadmp_fixtures import reaching_demo

    for goal, bump in [([1.0, 0.0], [0.0, 0.4]), ([0.0, 1.0], [0.4, 0.0]),
                       ([1.0, 1.0], [-0.3, 0.3])]:
        for _ in range(6):
            t = np.linspace(0, 1, 100)
            demos.append((t, reaching_demo(t, np.zeros(2), np.array(goal) + rng.normal(0, .01, 2),
                                           np.array(bump) * rng.uniform(.9, 1.1))))
    m = sadmp.StyleAdaptiveDMP(n_styles=3, n_kernels=15).fit(demos)
    assert sorted(np.bincount(m.pdm_.labels_).tolist()) == [6, 6, 6]
    for k, g in enumerate(m.principal_goals):
        np.testing.assert_allclose(m.blend_weights(g), m.principal_weights_[k], atol=1e-12)


def test_save_load_round_trip(model, tmp_path):
    """A saved model loads back bit for bit and rolls out identically."""
    m, demos, _ = model
    path = tmp_path / "model.json"
    sadmp.save_model(m, path)
    m2 = sadmp.load_model(path)
    np.testing.assert_array_equal(m2.principal_weights_, m.principal_weights_)
    np.testing.assert_array_equal(m2.principal_goals, m.principal_goals)
    goal = np.array([0.6, 0.7])
    np.testing.assert_array_equal(m2.rollout(goal).x, m.rollout(goal).x)
    np.testing.assert_array_equal(m2.pdm_.transform(demos[:3]), m.pdm_.transform(demos[:3]))

    from sadmp_fixtures import demo_3d

    d = sadmp.DMP(final_velocity=True).fit(*demo_3d())
    sadmp.save_model(d, tmp_path / "dmp.json")
    d2 = sadmp.load_model(tmp_path / "dmp.json")
    np.testing.assert_array_equal(d2.rollout(goal=[1, 0, 0]).x, d.rollout(goal=[1, 0, 0]).x)


def test_final_velocity_sadmp(model):
    """The moving-target SADMP passes a blended goal with the requested velocity at τ."""
    _, demos, _ = model
    m = sadmp.StyleAdaptiveDMP(n_kernels=20, final_velocity=True).fit(demos)
    goal = m.principal_goals.mean(axis=0)
    r = m.rollout(goal, duration=0.5, dt=0.001, goal_velocity=[1.0, -0.5])
    assert np.linalg.norm(r.x[-1] - goal) < 1e-3
    assert np.linalg.norm(r.xd[-1] - [1.0, -0.5]) < 1e-2


def test_nearest_scale_weighs_dofs():
    """The nearest-goal baseline can weigh DoFs in different units by per-DoF scales."""
    demos, _ = two_style_demos()
    plain = sadmp.StyleAdaptiveDMP(n_kernels=10).fit(demos)
    g0, g1 = plain.principal_goals
    probe = np.array([g0[0] + 0.45 * (g1[0] - g0[0]), g0[1] + 0.6 * (g1[1] - g0[1])])
    k_plain = plain.nearest_style(probe)
    # Scaling DoF 0 down by 100 makes only DoF 1 count: the probe is nearer g1 along it.
    scaled = sadmp.StyleAdaptiveDMP(n_kernels=10, nearest_scale=[100.0, 1.0]).fit(demos)
    assert scaled.nearest_style(probe) == 1
    assert k_plain in (0, 1)
    with pytest.raises(sadmp.InvalidParameterError, match="nearest_scale"):
        sadmp.StyleAdaptiveDMP(nearest_scale=[1.0, -1.0])
