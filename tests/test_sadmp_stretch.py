"""Properties of local_space='trajectory': the blend of stretched demonstrations."""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import reaching_demo, two_style_demos

import sadmp
from sadmp.stretch import (
    fit_spaces,
    loo_stretched_error,
    on_normalised_time,
    stretched_blend,
)

P = 120  # points of normalised time the models keep


def _stretched(t: np.ndarray, x: np.ndarray, x0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The benchmark's baseline: x on s = t/τ (P points), offset linearly to x0 and g."""
    s = np.linspace(0.0, 1.0, P)
    y = np.stack([np.interp(s, (t - t[0]) / (t[-1] - t[0]), x[:, d])
                  for d in range(x.shape[1])], axis=1)
    return y + np.outer(1.0 - s, x0 - y[0]) + np.outer(s, g - y[-1])


def test_small_bandwidth_is_the_stretched_nearest_demonstration_exactly():
    """With h -> 0 the rollout is the demonstration of the nearest goal, stretched to the new
    duration and offset linearly to the new start and goal (to rounding, on the nodes)."""
    demos, _ = two_style_demos()
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, n_points=P, smoothing=None,
                                                local_bandwidths=(1e-4,), local_average=False,
                                                local_space="trajectory").fit(demos)
    k = 3
    t, x = demos[k]
    x0, g, tau = x[0] + [0.02, -0.01], x[-1] + [1e-3, 2e-3], 1.7
    r = model.rollout(g, x0=x0, duration=tau, dt=tau / (P - 1))
    np.testing.assert_allclose(r.x, _stretched(t, x, x0, g), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.x[[0, -1]], [x0, g], rtol=0, atol=1e-12)


def test_a_family_of_stretched_copies_is_reproduced_for_any_new_goal():
    """Demonstrations that are one shape offset linearly (different starts, goals and
    durations) have zero leave-one-out error, and a new start, goal and duration give that
    shape offset linearly, whatever the blend's coefficients."""
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, 300)
    shape = np.stack([np.sin(3 * s), s**2 * np.cos(5 * s)], axis=1)
    demos = []
    for _ in range(8):
        t = s * rng.uniform(0.5, 1.5)
        demos.append((t, shape + np.outer(1 - s, rng.normal(size=2))
                      + np.outer(s, rng.normal(size=2))))
    Y = on_normalised_time(demos, P)
    C = rng.dirichlet(np.ones(8), size=8)
    assert loo_stretched_error(Y)(C) == pytest.approx(0.0, abs=1e-20)
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, n_points=P,
                                                smoothing=None).fit(demos)
    x0, g, tau = np.array([0.3, -0.2]), np.array([1.1, 0.4]), 0.9
    r = model.rollout(g, x0=x0, duration=tau, dt=tau / (P - 1))
    want = _stretched(s, shape, x0, g)
    np.testing.assert_allclose(r.x, want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(stretched_blend(C[0], x0, g, Y), want, rtol=0, atol=1e-9)


def test_trajectory_rollout_derivatives_extra_time_and_refusals():
    """Velocities are the derivative of the positions; after τ the rollout rests at the goal;
    a start or final velocity, or an unknown space, is refused naming it."""
    demos, _ = two_style_demos()
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, smoothing=None,
                                                local_space="trajectory").fit(demos)
    g = np.array([0.6, 0.7])
    r = model.rollout(g, duration=0.8, dt=2e-4, extra_time=0.2)
    inside = r.t <= 0.8
    np.testing.assert_allclose(r.xd[inside][1:-1], np.gradient(r.x, r.t, axis=0)[inside][1:-1],
                               rtol=0, atol=2e-3 * np.abs(r.xd).max())
    np.testing.assert_allclose(r.x[~inside], np.broadcast_to(g, r.x[~inside].shape), atol=1e-12)
    np.testing.assert_array_equal(r.xd[~inside], 0.0)
    for kw in ({"v0": [0.1, 0.0]}, {"goal_velocity": [0.0, 0.0]}):
        with pytest.raises(sadmp.InvalidParameterError, match="need local_space='weights'"):
            model.rollout(g, duration=0.8, **kw)
    with pytest.raises(sadmp.InvalidParameterError, match="local_space must be one of"):
        sadmp.StyleAdaptiveDMP(local_space="joints")
    paper = model.rollout(g, duration=0.8, method="sadmp")  # eq. 13 stays a DMP rollout
    np.testing.assert_array_equal(paper.x, sadmp.StyleAdaptiveDMP.rollout(
        model, g, duration=0.8, method="sadmp").x)


def test_saved_trajectory_model_rolls_out_the_same_and_bad_arrays_are_refused():
    """to_dict/from_dict keep the space and the stored demonstrations; a wrong point count of
    demo_trajectories is refused naming the field."""
    demos, _ = two_style_demos()
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, smoothing=None,
                                                local_space="trajectory").fit(demos)
    data = model.to_dict()
    loaded = sadmp.StyleAdaptiveDMP.from_dict(data)
    assert loaded.local_space == "trajectory"
    g = np.array([0.5, 0.9])
    np.testing.assert_array_equal(loaded.rollout(g, duration=0.7).x,
                                  model.rollout(g, duration=0.7).x)
    data["demo_trajectories"][2] = data["demo_trajectories"][2][:-1]
    with pytest.raises(sadmp.ModelFileError, match=r"demo_trajectories\[2\]"):
        sadmp.StyleAdaptiveDMP.from_dict(data)


def test_the_trajectory_space_does_not_use_the_dmps_derivatives():
    """The trajectory space's rollout is the same, to the bit, with the smoothing spline's
    derivatives, which only the DMP methods (and the weights part of "both") use."""
    t = np.linspace(0.0, 0.6, 25)
    rng = np.random.default_rng(1)
    demos = [(t, reaching_demo(t, np.zeros(2), rng.uniform(0.5, 1.0, 2),
                               rng.uniform(-0.2, 0.2, 2))) for _ in range(4)]
    g, x0 = np.array([0.8, 0.7]), np.array([0.01, 0.0])
    x = {s: sadmp.StyleAdaptiveDMP.generalizing(
        n_kernels=8, n_points=20, smoothing=s, local_space="trajectory").fit(
        demos).rollout(g, x0=x0, duration=0.7).x for s in (None, "auto")}
    np.testing.assert_array_equal(x[None], x["auto"])
    assert "smoothing" not in sadmp.GENERALIZING


def test_both_spaces_share_the_candidates_by_their_errors():
    """fit_spaces tries every (h, ρ) in each space: averaged, a space whose candidates all
    err twice as much weighs 2^(-n/2) of the other in total; not averaged, the one candidate
    of least error (of the better space) weighs 1."""
    goals = np.random.default_rng(2).normal(size=(6, 2))
    errors = {"trajectory": lambda C: 2.0, "weights": lambda C: 1.0}
    mix = fit_spaces(goals, errors, (0.05, 0.3), (0.2, 1.0, np.inf), average=True)
    assert len(mix.members) == 12 and mix.spaces.count("weights") == 6
    share_t, part_t = mix.part("trajectory")
    share_w, part_w = mix.part("weights")
    assert share_t / share_w == pytest.approx(2.0 ** -3, rel=1e-12)
    assert share_t + share_w == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(part_t.weights.sum(), 1.0, atol=1e-12)
    best = fit_spaces(goals, errors, (0.05, 0.3), (0.2, 1.0, np.inf), average=False)
    assert best.part("trajectory") == (0.0, None)
    assert best.part("weights")[0] == 1.0 and best.spaces[int(np.argmax(best.weights))] == "weights"


def test_both_spaces_roll_out_the_shares_of_their_parts():
    """generalizing() (local_space="both") rolls out share_T × the trajectory part's rollout
    + share_W × the weights part's DMP rollout, each as its single-space model would (a batch
    of goals too); the saved model rolls out the same, and a bad local_member_spaces is
    refused naming it."""
    demos, _ = two_style_demos()
    model = sadmp.StyleAdaptiveDMP.generalizing(n_kernels=12, smoothing=None,
                                                local_ridges=(0.05,)).fit(demos)
    assert model.local_space == "both"
    g, x0 = np.array([0.6, 0.7]), np.array([0.01, -0.02])
    r = model.rollout(g, x0=x0, duration=0.8, dt=1e-3)
    total = 0.0
    for space in ("trajectory", "weights"):
        share, part = model._local().part(space)
        assert 0.0 < share < 1.0  # on these demonstrations both spaces weigh
        single = sadmp.StyleAdaptiveDMP.from_dict({**model.to_dict(), "local_space": space})
        single.local_ = part
        total = total + share * single.rollout(g, x0=x0, duration=0.8, dt=1e-3).x
    np.testing.assert_allclose(r.x, total, rtol=0, atol=1e-12)
    batch = model.rollout(np.stack([g, g + 0.1]), x0=x0, duration=0.8, dt=1e-3)
    np.testing.assert_allclose(batch.x[0], r.x, rtol=0, atol=1e-12)  # a batch: each goal alone
    data = model.to_dict()
    np.testing.assert_array_equal(sadmp.StyleAdaptiveDMP.from_dict(data).rollout(
        g, x0=x0, duration=0.8, dt=1e-3).x, r.x)
    data["local_member_spaces"][1] = "joints"
    with pytest.raises(sadmp.ModelFileError, match="local_member_spaces"):
        sadmp.StyleAdaptiveDMP.from_dict(data)
