"""Properties of the generalization options: scaled metric, style count, the local blend."""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import reaching_demo, two_style_demos

import sadmp
from sadmp.generalize import (
    LocalBlend,
    LocalMixture,
    average_weights,
    blended_weights,
    choose_n_styles,
    line_weights,
    scaled_coefficients,
)
from sadmp.style import style_coefficients


@pytest.fixture(scope="module")
def general() -> tuple[sadmp.StyleAdaptiveDMP, list]:
    demos, _ = two_style_demos()
    return sadmp.StyleAdaptiveDMP.generalizing(n_kernels=20).fit(demos), demos


def test_generalizing_is_unfitted_with_the_documented_options():
    """generalizing() is an unfitted model with GENERALIZING's options; overrides win."""
    model = sadmp.StyleAdaptiveDMP.generalizing()
    assert model.default_method == sadmp.GENERALIZING["default_method"] == "local"
    assert model.onset_fraction == sadmp.GENERALIZING["onset_fraction"] == 0.0
    assert model.local_space == sadmp.GENERALIZING["local_space"] == "both"
    assert "smoothing" not in sadmp.GENERALIZING  # finite differences for the weights part
    assert model.local_frame == sadmp.GENERALIZING["local_frame"] == "line"
    with pytest.raises(sadmp.NotFittedError):
        model.rollout(np.zeros(2))
    other = sadmp.StyleAdaptiveDMP.generalizing(default_method="sadmp", n_kernels=12)
    assert other.default_method == "sadmp" and other.n_kernels == 12
    assert sadmp.StyleAdaptiveDMP().default_method == "sadmp"


def test_rollout_uses_the_generalizing_options_by_default(general):
    """rollout(goal, x0=, duration=) without a method is the 'local' blend, not eq. 13."""
    model, _ = general
    g, x0 = np.array([0.7, 0.6]), np.array([0.01, -0.02])
    default = model.rollout(g, x0=x0, duration=0.8)
    local = model.rollout(g, x0=x0, duration=0.8, method="local")
    paper = model.rollout(g, x0=x0, duration=0.8, method="sadmp")
    np.testing.assert_array_equal(default.x, local.x)
    assert np.abs(default.x - paper.x).max() > 1e-3
    np.testing.assert_array_equal(model.weights_for(g), model.weights_for(g, "local"))


def test_sadmp_method_stays_eq13(general):
    """method='sadmp' of a generalizing model is eq. 13 of its principal goals, exactly."""
    model, _ = general
    g = np.array([0.6, 0.7])
    c = style_coefficients(model.principal_goals, g)
    expected = np.einsum("dm,mdn->dn", c, model.principal_weights_)
    np.testing.assert_array_equal(model.weights_for(g, "sadmp"), expected)
    np.testing.assert_array_equal(model.blend_weights(g), expected)


def test_scaled_metric_is_eq13_in_one_dof_and_unit_free():
    """In 1-D the scaled rule is eq. 13; a change of units of one DoF leaves it unchanged."""
    G1 = np.array([[0.0], [1.0], [4.0]])
    for g in (-1.0, 0.25, 0.5, 2.0, 4.0, 6.0):
        np.testing.assert_allclose(scaled_coefficients(G1, np.array([g]), np.ones(1)),
                                   style_coefficients(G1, np.array([g])), atol=1e-15)
    G = np.array([[0.0, 0.0], [1.0, 2.0]])
    g = np.array([0.3, 0.8])
    c = scaled_coefficients(G, g, np.std(G, axis=0))
    units = np.array([1.0, 1000.0])  # the second DoF in mm instead of m
    c_mm = scaled_coefficients(G * units, g * units, np.std(G * units, axis=0))
    np.testing.assert_allclose(c, c_mm, atol=1e-12)
    assert np.allclose(c[0], c[1]) and np.isclose(c[0].sum(), 1.0)


def test_auto_style_count_finds_three_clusters():
    """n_styles='auto' chooses M = 3 for three well separated groups of embeddings."""
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]])
    emb = np.concatenate([c + rng.normal(0, 0.2, (6, 2)) for c in centres])
    assert choose_n_styles(emb, 6, seed=0) == 3


def test_local_blend_limits():
    """Coefficients sum to 1; small h picks the nearest demonstration; h = ∞ is a linear fit."""
    rng = np.random.default_rng(1)
    goals = rng.uniform(-1, 1, (12, 3))
    for h in (0.05, 0.5, np.inf):
        blend = LocalBlend(goals, np.ones(3), h, 0.05)
        c = blend.coefficients(rng.uniform(-1, 1, (5, 3)))
        np.testing.assert_allclose(c.sum(axis=1), 1.0, atol=1e-10)
    near = LocalBlend(goals, np.ones(3), 1e-3, 0.05).coefficients(goals[4] + 1e-4)
    assert near[4] == pytest.approx(1.0, abs=1e-6)
    # With h = ∞ and almost no ridge, values linear in the goal are reproduced anywhere.
    values = goals @ np.array([0.5, -2.0, 1.0]) + 3.0
    g = np.array([1.7, -0.4, 0.2])  # outside the goals' box: extrapolated linearly
    c = LocalBlend(goals, np.ones(3), np.inf, 1e-12).coefficients(g)
    assert c @ values == pytest.approx(g @ np.array([0.5, -2.0, 1.0]) + 3.0, abs=1e-8)


def test_local_blend_leaves_the_held_out_demonstration_out():
    """A leave-one-out row gives the held-out demonstration no weight."""
    goals = np.random.default_rng(2).uniform(size=(8, 2))
    C = LocalBlend(goals, np.ones(2), 0.3, 0.05).leave_one_out()
    np.testing.assert_array_equal(np.diag(C), 0.0)


def test_local_generalizes_a_goal_dependent_style():
    """Held-out goals of a style whose bump grows with the goal: 'local' beats eq. 13."""
    t = np.linspace(0.0, 1.0, 150)
    goals = np.linspace(0.5, 1.5, 11)
    demos = [(t, reaching_demo(t, np.zeros(1), np.array([g]), np.array([0.4 * g**2])))
             for g in goals]
    train = [d for i, d in enumerate(demos) if i % 2 == 0]
    errs = {}
    for method in ("sadmp", "local"):
        model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=15).fit(train)
        e = [np.abs(model.rollout(x[-1], x0=x[0], duration=1.0, dt=1 / 149,
                                  method=method).x - x).max()
             for i, (_, x) in enumerate(demos) if i % 2]
        errs[method] = max(e)
    assert errs["local"] < 0.5 * errs["sadmp"]


def test_save_load_keeps_the_options(general, tmp_path):
    """A saved generalizing model loads with its default method and the same rollouts."""
    model, _ = general
    path = tmp_path / "m.json"
    sadmp.save_model(model, path)
    loaded = sadmp.load_model(path)
    assert loaded.default_method == "local"
    g = np.array([0.5, 0.9])
    np.testing.assert_allclose(loaded.rollout(g).x, model.rollout(g).x, rtol=0, atol=1e-12)


@pytest.mark.parametrize("final_velocity", [False, True], ids=["paper", "moving_target"])
def test_line_frame_moves_a_demonstration_along_straight_lines(final_velocity):
    """A DMP's own weights plus Δ·f_line, rolled out to a new start and goal, reproduce the
    demonstration offset by the straight lines (1 − s)Δx₀ + sΔg (the stretched
    demonstration), to the kernels' fitting accuracy; without f_line they do not."""
    t = np.linspace(0.0, 0.8, 400)
    x = reaching_demo(t, np.zeros(2), np.array([0.6, 0.2]), np.array([0.1, -0.15]))
    dmp = sadmp.DMP(30, final_velocity=final_velocity).fit(t, x)
    dx0, dg = np.array([0.05, -0.1]), np.array([-0.2, 0.25])
    s = t / t[-1]
    want = x + np.outer(1.0 - s, dx0) + np.outer(s, dg)
    line = line_weights(dmp.system_)
    gd = dmp.goal_velocity_ if final_velocity else None
    errs = {}
    for name, w in (("line", dmp.weights_ + (dg - dx0)[:, None] * line), ("dmp", dmp.weights_)):
        r = dmp.system_.rollout(w, x[0] + dx0, x[-1] + dg, t[-1], t[1], goal_velocity=gd)
        errs[name] = np.abs(r.x[: t.shape[0]] - want).max()
    span = np.abs(dg - dx0).max()
    assert errs["line"] < 0.03 * span < errs["dmp"]


def test_line_frame_blend_of_one_demonstration_adds_its_extent_change():
    """With c one-hot on demonstration j, blended_weights is w_j plus its extent change."""
    rng = np.random.default_rng(3)
    W, goals, starts = rng.normal(size=(4, 2, 5)), rng.normal(size=(4, 2)), rng.normal(size=(4, 2))
    line = rng.normal(size=(2, 5))
    x0, g = rng.normal(size=2), rng.normal(size=2)
    c = np.eye(4)[2]
    want = W[2] + ((g - x0) - (goals[2] - starts[2]))[:, None] * line
    np.testing.assert_allclose(blended_weights(c, x0, g, W, goals, starts, line), want,
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(blended_weights(c, x0, g, W, goals, starts, None), W[2])


def test_local_options_are_checked_and_used():
    """A bad frame, bandwidth or empty candidate list is refused naming the option; a single
    bandwidth is the one the leave-one-out keeps."""
    with pytest.raises(sadmp.InvalidParameterError, match="local_frame must be one of"):
        sadmp.StyleAdaptiveDMP(local_frame="straight")
    with pytest.raises(sadmp.InvalidParameterError, match="local_bandwidths"):
        sadmp.StyleAdaptiveDMP(local_bandwidths=(0.2, -1.0))
    for name in ("local_bandwidths", "local_ridges"):  # an empty candidate list
        with pytest.raises(sadmp.InvalidParameterError, match=f"{name} must hold at least one"):
            sadmp.StyleAdaptiveDMP(**{name: ()})
    demos, _ = two_style_demos()
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, local_bandwidths=(0.3,),
                                                smoothing=None, local_ridges=(0.05,),
                                                local_average=False,
                                                local_space="trajectory").fit(demos)
    assert model.local_.bandwidth == 0.3 and model.local_frame == "line"
    mix = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, local_bandwidths=(0.3,),
                                              smoothing=None, local_ridges=(0.05,),
                                              local_space="trajectory").fit(demos)
    assert [(m.bandwidth, m.ridge) for m in mix.local_.members] == [(0.3, 0.05)]
    np.testing.assert_array_equal(mix.local_.weights, [1.0])


def test_average_weights_follow_the_documented_rule():
    """π_c ∝ (E_c/E_min)^(−n/2), summing to 1: equal errors weigh alike, and with n = 6 a
    candidate twice as bad as the best weighs 1/8 of it; a failed (inf) candidate weighs 0."""
    np.testing.assert_allclose(average_weights(np.full(4, 3.0), 6), 0.25, rtol=1e-12)
    w = average_weights(np.array([1.0, 2.0, np.inf]), 6)
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    assert w[1] / w[0] == pytest.approx(1.0 / 8.0, rel=1e-12) and w[2] == 0.0
    rng = np.random.default_rng(4)
    e, n = rng.uniform(0.5, 3.0, 10), 7
    want = (e / e.min()) ** (-n / 2)
    np.testing.assert_allclose(average_weights(e, n), want / want.sum(), rtol=1e-12)


def test_local_average_is_the_weighted_average_of_the_candidates():
    """local_average=True: the mixture's weights are average_weights of the candidates' own
    leave-one-out errors, and its rollout is the π-weighted average of the candidates'
    rollouts (the rollout is linear in the coefficients)."""
    demos, _ = two_style_demos()
    kw = {"n_kernels": 12, "smoothing": None, "local_bandwidths": (0.1, 0.5, np.inf),
          "local_ridges": (0.05, 0.3), "local_space": "trajectory"}
    model = sadmp.StyleAdaptiveDMP.generalizing(**kw).fit(demos)
    mix = model.local_
    assert isinstance(mix, LocalMixture) and len(mix.members) == 6
    singles = [sadmp.StyleAdaptiveDMP.generalizing(
        **{**kw, "local_bandwidths": (h,), "local_ridges": (r,)}, local_average=False).fit(demos)
        for h in kw["local_bandwidths"] for r in kw["local_ridges"]]
    best = sadmp.StyleAdaptiveDMP.generalizing(**kw, local_average=False).fit(demos).local_
    assert (best.bandwidth, best.ridge) == max(
        zip(mix.weights, [(m.bandwidth, m.ridge) for m in mix.members], strict=True))[1]
    g, x0 = np.array([0.7, 0.6]), np.array([0.01, -0.02])
    want = sum(p * m.rollout(g, x0=x0, duration=0.8).x
               for p, m in zip(mix.weights, singles, strict=True))
    np.testing.assert_allclose(model.rollout(g, x0=x0, duration=0.8).x, want,
                               rtol=0, atol=1e-9)
    # The weights are the rule's, of the error each candidate's leave-one-out gets.
    goals = np.random.default_rng(5).uniform(size=(6, 2))
    def loo_error(C: np.ndarray) -> float:
        return float(np.sum((C @ goals - goals) ** 2))
    fitted = LocalBlend.fit(goals, loo_error, (0.05, 2.0), (0.2, np.inf), average=True)
    e = [loo_error(m.leave_one_out()) for m in fitted.members]
    np.testing.assert_allclose(fitted.weights, average_weights(np.array(e), 6), rtol=1e-12)
    np.testing.assert_allclose(fitted.leave_one_out(), sum(
        p * m.leave_one_out() for p, m in zip(fitted.weights, fitted.members, strict=True)))


def test_a_bad_mixture_member_in_a_model_file_is_refused_naming_it(general):
    """A saved mixture with a member weight < 0 or a missing ridge is refused, naming it."""
    model, _ = general
    data = model.to_dict()
    assert len(data["local_members"]) == 2 * len(sadmp.generalize.BANDWIDTHS) * len(
        sadmp.generalize.RIDGES)  # every candidate in both spaces
    for bad in ([0.1, 0.05, -0.2], [0.1, 0.05]):
        data["local_members"][1] = bad
        with pytest.raises(sadmp.ModelFileError, match=r"local_members\[1\]"):
            sadmp.StyleAdaptiveDMP.from_dict(data)
