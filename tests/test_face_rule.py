"""The paddle face and velocity chosen for a required outgoing velocity (striking.face_rule)."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import BallParams, paddle_rebound
from pingpong.strike import StrikeError, StrikingParams, fast_requirement
from pingpong.strike._contact import paddle_motion

# A fast topspin ball (190 rad/s, the kind a rally's drive returns) and the return it needs.
_V_IN = np.array([0.89, -3.89, 0.84])
_W_TOPSPIN = np.array([186.0, 43.0, -3.0])
_V_OUT = np.array([-0.54, 3.78, 1.04])


@pytest.mark.parametrize("rule", ["mirror", "along_normal"])
@pytest.mark.parametrize("w_in", [_W_TOPSPIN, np.zeros(3), -0.5 * _W_TOPSPIN])
def test_the_rebound_gives_the_required_velocity(rule: str, w_in: np.ndarray) -> None:
    """Either rule's face and paddle velocity return v_out through the paddle rebound."""
    n, v_P = paddle_motion(_V_IN, w_in, _V_OUT, BallParams(), rule)
    assert np.linalg.norm(n) == pytest.approx(1.0)
    v_out, _ = paddle_rebound(_V_IN, w_in, n, v_P, BallParams())
    np.testing.assert_allclose(v_out, _V_OUT, atol=1e-3)


def test_along_normal_closes_the_face_against_topspin_instead_of_brushing() -> None:
    """Against topspin the mirror face needs a fast downward brush; along_normal does not."""
    n_m, v_m = paddle_motion(_V_IN, _W_TOPSPIN, _V_OUT, BallParams(), "mirror")
    n_a, v_a = paddle_motion(_V_IN, _W_TOPSPIN, _V_OUT, BallParams(), "along_normal")
    assert v_m[2] < -2.0  # the mirror face's paddle moves down at more than 2 m/s
    np.testing.assert_allclose(np.cross(n_a, v_a), 0.0, atol=1e-6)  # along the normal
    assert n_a[2] < n_m[2] - 0.1  # the face is closed (tilted toward the table)


def test_without_friction_both_rules_are_the_mirror_law() -> None:
    """A frictionless paddle: along_normal gives the racket law's face and velocity."""
    params = BallParams(paddle_friction=0.0)
    n_m, v_m = paddle_motion(_V_IN, _W_TOPSPIN, _V_OUT, params, "mirror")
    n_a, v_a = paddle_motion(_V_IN, _W_TOPSPIN, _V_OUT, params, "along_normal")
    np.testing.assert_allclose(n_a, n_m)
    np.testing.assert_allclose(v_a, v_m)


def test_the_requirement_with_along_normal_reaches_the_target() -> None:
    """fast_requirement with along_normal lands the planned return at the target."""
    target = np.array([0.0, 0.8])
    req = fast_requirement(np.array([0.314, -1.5, 0.434]), _V_IN, _W_TOPSPIN, target,
                           BallParams(), StrikingParams(face_rule="along_normal"))
    np.testing.assert_allclose(req.landing_W[:2], target, atol=0.005)
    v_out, _ = paddle_rebound(_V_IN, _W_TOPSPIN, req.paddle_normal_W, req.v_WP_W_contact,
                              BallParams())
    np.testing.assert_allclose(v_out, req.v_out, atol=1e-3)


def test_an_unknown_rule_is_named() -> None:
    """A bad face_rule names the field and the value."""
    with pytest.raises(StrikeError, match=r"StrikingParams.face_rule.*'brush'"):
        StrikingParams(face_rule="brush")
    with pytest.raises(ValueError, match=r"striking.face_rule.*'brush'"):
        paddle_motion(_V_IN, _W_TOPSPIN, _V_OUT, BallParams(), "brush")
