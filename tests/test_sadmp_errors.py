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
