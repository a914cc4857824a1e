"""Bad input raises a clear sadmp error naming what is wrong; nothing is silently changed."""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import demo_3d, two_style_demos

import sadmp


def test_errors_share_one_hierarchy():
    """Every sadmp error is a SADMPError and a ValueError."""
    for cls in (sadmp.InvalidDemonstrationError, sadmp.InvalidParameterError,
                sadmp.NotFittedError, sadmp.EmptyStyleError, sadmp.ModelFileError):
        assert issubclass(cls, sadmp.SADMPError) and issubclass(cls, ValueError)


def test_nan_and_inf_samples():
    """NaN or inf in a demonstration is reported with its index."""
    t, x = demo_3d()
    x = x.copy()
    x[7, 1] = np.nan
    with pytest.raises(sadmp.InvalidDemonstrationError, match=r"x\[7, 1\] is nan"):
        sadmp.DMP().fit(t, x)
    t2 = t.copy()
    t2[3] = np.inf
    with pytest.raises(sadmp.InvalidDemonstrationError, match=r"t\[3\] is inf"):
        sadmp.DMP().fit(t2, demo_3d()[1])


def test_too_few_samples_and_mismatched_dimensions():
    """Fewer than two samples, or t and x of different lengths, are rejected."""
    with pytest.raises(sadmp.InvalidDemonstrationError, match="at least two samples"):
        sadmp.DMP().fit([0.0], [[1.0, 2.0]])
    with pytest.raises(sadmp.InvalidDemonstrationError, match="t has 3 samples but x has 2"):
        sadmp.DMP().fit([0.0, 1.0, 2.0], [[1.0], [2.0]])
    demos, _ = two_style_demos()
    bad = demos[:5] + [(demos[5][0], np.column_stack([demos[5][1], demos[5][1][:, 0]]))]
    with pytest.raises(sadmp.InvalidDemonstrationError, match="demonstration 5 has 3 DoFs"):
        sadmp.StyleAdaptiveDMP().fit(bad)
    m = sadmp.DMP().fit(*demo_3d())
    with pytest.raises(sadmp.InvalidParameterError, match=r"goal must have shape \(3,\)"):
        m.rollout(goal=[1.0, 2.0])


def test_non_increasing_times():
    """Repeated or decreasing time stamps are rejected, naming the samples."""
    t, x = demo_3d()
    t = t.copy()
    t[10] = t[9]
    with pytest.raises(sadmp.InvalidDemonstrationError, match=r"t\[9\].*t\[10\]"):
        sadmp.DMP().fit(t, x)


def test_style_with_no_member():
    """Asking for more styles than demonstrations raises EmptyStyleError."""
    demos, _ = two_style_demos(n_per_style=1)
    with pytest.raises(sadmp.EmptyStyleError, match="n_styles=3"):
        sadmp.StyleAdaptiveDMP(n_styles=3).fit(demos)


def test_bad_duration_and_start_equal_goal():
    """Duration ≤ 0 and a start equal to the goal are rejected with the values."""
    t, x = demo_3d()
    m = sadmp.DMP().fit(t, x)
    with pytest.raises(sadmp.InvalidParameterError, match="duration must be .* got -1.0"):
        m.rollout(duration=-1.0)
    with pytest.raises(sadmp.InvalidParameterError, match="duration must be .* got 0"):
        m.rollout(duration=0)
    with pytest.raises(sadmp.InvalidParameterError, match="equals goal"):
        m.rollout(x0=[1.0, 1.0, 1.0], goal=[1.0, 1.0, 1.0])
    x_loop = x.copy()
    x_loop[-1] = x_loop[0]
    with pytest.raises(sadmp.InvalidDemonstrationError, match="equals goal"):
        sadmp.DMP().fit(t, x_loop)


def test_not_fitted_and_bad_parameters(tmp_path):
    """Using a model before fit, bad constructor values and bad files raise clearly."""
    with pytest.raises(sadmp.NotFittedError):
        sadmp.DMP().rollout()
    with pytest.raises(sadmp.NotFittedError):
        sadmp.StyleAdaptiveDMP().blend_weights([0.0, 0.0])
    with pytest.raises(sadmp.InvalidParameterError, match="K must be .* got -3"):
        sadmp.DMP(K=-3)
    with pytest.raises(sadmp.InvalidParameterError, match="n_kernels must be an integer >= 2"):
        sadmp.DMP(n_kernels=1).fit(*demo_3d())
    with pytest.raises(sadmp.InvalidParameterError, match="method must be one of"):
        m = sadmp.StyleAdaptiveDMP(n_kernels=10).fit(two_style_demos()[0])
        m.rollout([0.5, 0.5], method="closest")
    path = tmp_path / "x.json"
    path.write_text('{"format": "other"}')
    with pytest.raises(sadmp.ModelFileError, match="not a sadmp-model file"):
        sadmp.load_model(path)


def test_fit_does_not_modify_input():
    """fit leaves the caller's arrays untouched."""
    t, x = demo_3d()
    t0, x0 = t.copy(), x.copy()
    sadmp.DMP().fit(t, x)
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_array_equal(x, x0)


@pytest.fixture(scope="module")
def fitted() -> dict[str, object]:
    """Fitted models of every kind, both transformation forms where they differ."""
    t, x = demo_3d()
    demos, _ = two_style_demos()
    angle = np.linspace(0.0, 1.0, t.shape[0])
    q = np.column_stack([np.cos(angle / 2), np.sin(angle / 2), np.zeros_like(t), np.zeros_like(t)])
    return {
        "dmp": sadmp.DMP(n_kernels=15).fit(t, x),
        "dmp_fv": sadmp.DMP(n_kernels=15, final_velocity=True).fit(t, x),
        "sadmp": sadmp.StyleAdaptiveDMP(n_kernels=10).fit(demos),
        "sadmp_fv": sadmp.StyleAdaptiveDMP(n_kernels=10, final_velocity=True).fit(demos),
        "quat": sadmp.QuaternionDMP(n_kernels=15).fit(t, q),
    }


NAN, INF = float("nan"), float("inf")
G2 = [0.6, 0.7]
Q = [1.0, 0.0, 0.0, 0.0]

# (model, call, the argument the message must name)
NON_FINITE = [
    pytest.param("dmp", lambda m: m.rollout(goal=[0.3, NAN, -0.1]), r"goal\[1\] is nan",
                 id="dmp-goal-nan"),
    pytest.param("dmp", lambda m: m.rollout(goal=[INF, 0.1, -0.1]), r"goal\[0\] is inf",
                 id="dmp-goal-inf"),
    pytest.param("dmp", lambda m: m.rollout(x0=[0.0, 0.0, -INF]), r"x0\[2\] is -inf",
                 id="dmp-start-inf"),
    pytest.param("dmp", lambda m: m.rollout(v0=[NAN, 0.0, 0.0]), r"v0\[0\] is nan",
                 id="dmp-v0-nan"),
    pytest.param("dmp_fv", lambda m: m.rollout(goal_velocity=[NAN, 0.0, 0.0]),
                 r"goal_velocity\[0\] is nan", id="dmp-goal-velocity-nan"),
    pytest.param("dmp", lambda m: m.rollout(duration=NAN), "duration must be", id="dmp-tau-nan"),
    pytest.param("dmp", lambda m: m.rollout(dt=INF), "dt must be", id="dmp-dt-inf"),
    pytest.param("dmp", lambda m: m.rollout(extra_time=INF), "extra_time", id="dmp-extra-inf"),
    pytest.param("dmp", lambda m: m.start(goal=[NAN, 0.0, 0.0]), r"goal\[0\] is nan",
                 id="runner-goal-nan"),
    pytest.param("dmp", lambda m: m.start(x0=[0.0, INF, 0.0]), r"x0\[1\] is inf",
                 id="runner-start-inf"),
    pytest.param("dmp", lambda m: m.start().step(0.002, goal=[0.3, 0.1, NAN]),
                 r"goal\[2\] is nan", id="runner-step-goal-nan"),
    pytest.param("dmp", lambda m: m.start().step(NAN), "dt must be", id="runner-step-dt-nan"),
    pytest.param("dmp", lambda m: sadmp.DMPRunner(m.system_, m.weights_, m.start_, m.goal_,
                                                  INF), "duration must be",
                 id="runner-tau-inf"),
    pytest.param("dmp", lambda m: m.system_.rollout(m.weights_ * NAN, m.start_, m.goal_, 1.0,
                                                    0.002), r"weights\[0, 0\] is nan",
                 id="system-weights-nan"),
    pytest.param("dmp", lambda m: m.system_.rollout(m.weights_, m.start_, [[0.3, 0.1, 0.0],
                                                                          [0.3, NAN, 0.0]],
                                                    1.0, 0.002), r"goal\[1, 1\] is nan",
                 id="system-goal-nan"),
    pytest.param("sadmp", lambda m: m.rollout([NAN, 0.7]), r"goal\[0\] is nan",
                 id="sadmp-goal-nan"),
    pytest.param("sadmp", lambda m: m.rollout([[0.6, 0.7], [0.5, INF]]), r"goal\[1, 1\] is inf",
                 id="sadmp-batch-goal-inf"),
    pytest.param("sadmp", lambda m: m.rollout(G2, x0=[NAN, 0.0]), r"x0\[0\] is nan",
                 id="sadmp-start-nan"),
    pytest.param("sadmp", lambda m: m.rollout(G2, v0=[0.0, INF]), r"v0\[1\] is inf",
                 id="sadmp-v0-inf"),
    pytest.param("sadmp_fv", lambda m: m.rollout(G2, goal_velocity=[NAN, 0.0]),
                 r"goal_velocity\[0\] is nan", id="sadmp-goal-velocity-nan"),
    pytest.param("sadmp_fv", lambda m: m.rollout([G2, G2], goal_velocity=[[0.0, 0.0],
                                                                          [0.0, -INF]]),
                 r"goal_velocity\[1, 1\] is -inf", id="sadmp-batch-goal-velocity-inf"),
    pytest.param("sadmp_fv", lambda m: m.rollout(G2, goal_velocity=[0.0, 0.0, 0.0]),
                 r"goal_velocity must have shape \(2,\)", id="sadmp-goal-velocity-shape"),
    pytest.param("sadmp", lambda m: m.rollout(G2, duration=INF), "duration must be",
                 id="sadmp-tau-inf"),
    pytest.param("sadmp", lambda m: m.rollout(G2, dt=NAN), "dt must be", id="sadmp-dt-nan"),
    pytest.param("sadmp", lambda m: m.weights_for([NAN, 0.7], "nearest"), r"goal\[0\] is nan",
                 id="sadmp-nearest-goal-nan"),
    pytest.param("quat", lambda m: m.rollout(q0=[NAN, 0.0, 0.0, 0.0]), "q0 must be finite",
                 id="quat-start-nan"),
    pytest.param("quat", lambda m: m.rollout(goal=[1.0, INF, 0.0, 0.0]), "goal must be finite",
                 id="quat-goal-inf"),
    pytest.param("quat", lambda m: m.rollout(goal=NAN), "goal must be finite",
                 id="quat-goal-scalar"),
    pytest.param("quat", lambda m: m.rollout(Q, duration=NAN), "duration must be",
                 id="quat-tau-nan"),
    pytest.param("quat", lambda m: m.rollout(dt=INF), "dt must be", id="quat-dt-inf"),
]


@pytest.mark.parametrize(("kind", "call", "match"), NON_FINITE)
def test_rollouts_refuse_non_finite_inputs(fitted, kind, call, match):
    """A NaN or inf goal, start, velocity, duration or step raises, naming the argument."""
    with pytest.raises(sadmp.InvalidParameterError, match=match):
        call(fitted[kind])


@pytest.mark.parametrize("n_kernels", ["30", True, 1, 2.5, [], [30, "x"]])
@pytest.mark.parametrize("model", [sadmp.DMP, sadmp.StyleAdaptiveDMP])
def test_kernel_counts_are_checked_at_construction(model, n_kernels):
    """A kernel count that is not an integer >= 2 (or a list of them) is refused at once."""
    with pytest.raises(sadmp.InvalidParameterError, match="n_kernels must be an integer >= 2"):
        model(n_kernels=n_kernels)


def test_an_absurd_rollout_grid_is_refused_before_allocating():
    """A rollout of more than MAX_STEPS grid steps raises, naming duration and dt."""
    model = sadmp.DMP(n_kernels=10).fit(*demo_3d())
    with pytest.raises(sadmp.InvalidParameterError, match="duration / dt must be at most"):
        model.rollout(duration=1e9, dt=1e-3)


def test_save_model_refuses_a_folder(tmp_path):
    """``save_model`` to a folder (or a path ending in a slash) raises and writes nothing."""
    model = sadmp.DMP(n_kernels=10).fit(*demo_3d())
    for path in (tmp_path, f"{tmp_path}/sub/"):
        with pytest.raises(sadmp.ModelFileError, match="names a folder"):
            sadmp.save_model(model, path)
    assert list(tmp_path.iterdir()) == []
