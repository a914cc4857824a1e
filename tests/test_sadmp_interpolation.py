import numpy as np
import pytest

import sadmp


def test_minimum_jerk_is_the_rest_to_rest_quintic():
    """minimum_jerk(s) is sadmp.quintic from (0, 0, 0) to (1, 0, 0) on [0, 1], clipped outside."""
    s = np.linspace(0.0, 1.0, 41)
    z = np.zeros(1)
    p, v, a = sadmp.quintic(z, z, z, np.ones(1), z, z, 1.0).evaluate(s)
    np.testing.assert_allclose(sadmp.minimum_jerk(s), p[:, 0], atol=1e-12)
    np.testing.assert_array_equal(sadmp.minimum_jerk(np.array([-1.0, 2.0])), [0.0, 1.0])


def test_slerp_keeps_unit_length_and_constant_angular_rate():
    """Slerp between unit vectors stays on the sphere and turns by equal angles per step."""
    a = np.array([1.0, 0.0, 0.0])
    b = np.array([0.0, 0.6, 0.8])
    s = np.linspace(0.0, 1.0, 11)
    v = sadmp.slerp(a, b, s)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(v[0], a, atol=1e-12)
    np.testing.assert_allclose(v[-1], b, atol=1e-12)
    steps = np.arccos(np.clip(np.sum(v[1:] * v[:-1], axis=1), -1, 1))
    np.testing.assert_allclose(steps, steps[0], atol=1e-9)


def test_slerp_degenerate_case_is_continuous():
    """For (nearly) equal ends the result moves from a to b, not jumping to either end."""
    a = np.array([0.0, 0.0, 1.0])
    b = np.array([1e-8, 0.0, 1.0])
    b /= np.linalg.norm(b)
    v = sadmp.slerp(a, b, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(v[0], a, atol=1e-15)
    np.testing.assert_allclose(v[2], b, atol=1e-15)
    assert 0.0 < v[1, 0] < b[0]


def test_slerp_refuses_opposite_vectors():
    a = np.array([0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="opposite"):
        sadmp.slerp(a, -a, 0.5)
