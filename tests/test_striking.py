"""Striking requirement: shooting through the drag model plus the racket law."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import NET_HEIGHT, BallParams, paddle_rebound, simulate
from pingpong.strike import StrikeError, solve_strike

_P_WS = np.array([0.2, -1.5, 0.3])
_V_IN = np.array([-0.5, -4.5, 1.0])
_W_IN = np.array([40.0, 0.0, 5.0])


def _landing(v_P: np.ndarray, n: np.ndarray, params: BallParams) -> np.ndarray:
    v, w = paddle_rebound(_V_IN, _W_IN, n, v_P, params)
    _, X, events = simulate(np.concatenate([_P_WS, v, w]), 2.0, 0.001, params)
    assert events[0].kind == "table", [e.kind for e in events]
    return events[0].p_WB


@pytest.mark.parametrize("target", [(-0.3, 0.8), (0.5, 1.1), (0.0, 0.4)])
def test_mirror_law_paddle_returns_ball_to_target(target) -> None:
    """Frictionless paddle along n with the racket-law speed lands the ball within 1 cm."""
    params = BallParams(paddle_friction=0.0)
    req = solve_strike(_P_WS, _V_IN, target, _W_IN, params)
    assert np.linalg.norm(req.paddle_normal_W) == pytest.approx(1.0)
    assert req.net_margin >= 0.05
    landing = _landing(req.paddle_speed * req.paddle_normal_W, req.paddle_normal_W, params)
    assert np.hypot(*(landing[0:2] - np.asarray(target))) < 0.01


def test_friction_aware_paddle_velocity_returns_ball_to_target() -> None:
    """With paddle friction, v_WP_W (not the bare racket law) lands the ball within 1 cm."""
    params = BallParams()
    target = np.array([-0.3, 0.8])
    req = solve_strike(_P_WS, _V_IN, target, _W_IN, params)
    landing = _landing(req.v_WP_W, req.paddle_normal_W, params)
    assert np.hypot(*(landing[0:2] - target)) < 0.01
    # The bare racket law ignores friction and misses by more.
    miss = _landing(req.v_WP_W_mirror, req.paddle_normal_W, params)
    assert np.hypot(*(miss[0:2] - target)) > 0.02
    assert req.net_margin + NET_HEIGHT > NET_HEIGHT


def test_target_on_own_half_is_rejected() -> None:
    """A target with y <= 0 raises StrikeError naming target_W."""
    with pytest.raises(StrikeError, match="target_W"):
        solve_strike(_P_WS, _V_IN, (0.0, -0.5), _W_IN)
