"""Striking requirement (shooting plus the racket law) and the shared shooter of pingpong.ball."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import (
    NET_HEIGHT,
    BallParams,
    ShootingError,
    ShootingOptions,
    ballistic_velocity,
    fly_to_events,
    paddle_rebound,
    shoot,
    shoot_events,
    shoot_position,
    shoot_velocity,
    simulate,
)
from pingpong.strike import (
    ReturnShootingParams,
    StrikeError,
    StrikingParams,
    fast_requirement,
    solve_strike,
)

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
    """Frictionless paddle of constant restitution along n with the racket-law speed lands the
    ball within 1 cm (the racket law's premises)."""
    params = BallParams(paddle_friction=0.0, paddle_restitution_slope=0.0)
    req = solve_strike(_P_WS, _V_IN, target, _W_IN, params)
    assert np.linalg.norm(req.paddle_normal_W) == pytest.approx(1.0)
    assert req.net_margin >= 0.05
    landing = _landing(req.paddle_speed * req.paddle_normal_W, req.paddle_normal_W, params)
    assert np.hypot(*(landing[0:2] - np.asarray(target))) < 0.01


@pytest.mark.parametrize("face_rule", ["mirror", "along_normal"])
def test_friction_aware_paddle_velocity_returns_ball_to_target(face_rule: str) -> None:
    """With paddle friction, v_WP_W lands the ball within 1 cm (either face rule); with the
    mirror face the bare racket law ignores the friction and misses by more than 2 cm."""
    params = BallParams()
    target = np.array([-0.3, 0.8])
    req = solve_strike(_P_WS, _V_IN, target, _W_IN, params, StrikingParams(face_rule=face_rule))
    landing = _landing(req.v_WP_W, req.paddle_normal_W, params)
    assert np.hypot(*(landing[0:2] - target)) < 0.01
    if face_rule == "mirror":  # the bare racket law ignores friction and misses by more
        miss = _landing(req.v_WP_W_mirror, req.paddle_normal_W, params)
        assert np.hypot(*(miss[0:2] - target)) > 0.02
    assert req.net_margin + NET_HEIGHT > NET_HEIGHT


def test_target_on_own_half_is_rejected() -> None:
    """A target with y <= 0 raises StrikeError naming target_W."""
    with pytest.raises(StrikeError, match="target_W"):
        solve_strike(_P_WS, _V_IN, (0.0, -0.5), _W_IN)


# -- the shared flight-to-events integrator and Newton shooter (pingpong.ball) ------------------

_STATES = [np.array([0.2, -1.5, 0.3, -0.4, 5.5, 1.8, 40.0, 0.0, 5.0]),
           np.array([-0.1, -1.4, 0.25, 0.3, 4.5, 2.5, -60.0, 10.0, 0.0])]


@pytest.mark.parametrize("x0", _STATES)
def test_fly_to_events_lands_where_the_simulation_bounces(x0: np.ndarray) -> None:
    """fly_to_events' landing equals the first table event of `simulate` (1 ms steps): to
    0.1 mm with 10 ms steps and two Newton steps, to 1 mm with the planner's 60 ms steps."""
    params = BallParams()
    _, _, events = simulate(x0, 2.0, 0.001, params)
    assert events[0].kind == "table"
    fine = fly_to_events(x0[None], params, 0.01, 3.0, newton_iterations=2)
    coarse = fly_to_events(x0[None], params, 0.06, 3.0)
    assert np.linalg.norm(fine.p_land[0] - events[0].p_WB) < 1e-4
    assert abs(fine.t_land[0] - events[0].t) < 1e-4
    assert np.linalg.norm(coarse.p_land[0] - events[0].p_WB) < 1e-3
    assert abs(coarse.z_net[0] - fine.z_net[0]) < 1e-3 and fine.z_net[0] > NET_HEIGHT


def test_shoot_lands_at_the_target() -> None:
    """`shoot_events` on the landing residual converges, and the simulated ball lands at the
    target within the tolerance (plus the integrators' 1 mm)."""
    params = BallParams()
    p_WS, w = _STATES[0][:3], _STATES[0][6:]
    aim = np.array([-0.3, 0.9, 0.35])
    guess = ballistic_velocity(p_WS, [aim[0], aim[1], params.radius], 0.5, params.gravity)
    result = shoot_events(p_WS, w, guess, aim, params, 0.002, 3.0,
                          ShootingOptions(fd_step=1e-6, max_iterations=12, tolerance=1e-6))
    assert result.converged and result.iterations <= 12
    _, _, events = simulate(np.concatenate([p_WS, result.v, w]), 2.0, 0.001, params)
    assert np.linalg.norm(events[0].p_WB[:2] - aim[:2]) < 1e-6 + 2e-3


def test_every_shooter_caller_agrees() -> None:
    """solve_strike, fast_requirement (at solve_strike's step) and shoot_velocity (to
    solve_strike's landing point and time) find the same outgoing velocity (to 1 cm/s)."""
    params, sp = BallParams(), StrikingParams()
    target = np.array([-0.3, 0.8])
    req = solve_strike(_P_WS, _V_IN, target, _W_IN, params, sp)
    fine = ReturnShootingParams(step=sp.step)
    fast = fast_requirement(_P_WS, _V_IN, _W_IN, target, params, sp, None, fine)
    np.testing.assert_allclose(fast.v_out, req.v_out, atol=0.01)
    v = shoot_velocity(_P_WS, req.w_out, req.landing_W, req.flight_time, req.v_out * 0.95,
                       params, with_table=False)
    assert v is not None
    np.testing.assert_allclose(v, req.v_out, atol=0.01)


def test_shootings_report_failures() -> None:
    """A flight that never lands raises ShootingError; too few iterations return
    converged=False with the last residual; a solver or norm it does not have is refused."""
    params = BallParams()
    opts = ShootingOptions(max_iterations=2, tolerance=1e-12)
    up = np.array([0.0, 0.0, 30.0])  # straight up from above the table: no landing in 0.5 s
    with pytest.raises(ShootingError, match="non-finite"):
        shoot_events(np.array([0.0, -1.0, 0.3]), np.zeros(3), up, np.array([0.0, 1.0, 0.3]),
                     params, 0.01, 0.5, opts)
    result = shoot_position(np.array([0.0, -1.0, 0.3]), np.zeros(3), np.array([0.0, 3.0, 2.0]),
                            np.array([0.0, 0.5, 0.3]), 0.5, params, False, opts)
    assert not result.converged and result.iterations == 2
    assert np.max(np.abs(result.residual)) > 1e-12
    with pytest.raises(ValueError, match="solver"):
        shoot(lambda V: V, np.ones(3), ShootingOptions(solver="secant"))
    with pytest.raises(ValueError, match="norm_ord"):
        shoot_position(np.zeros(3), np.zeros(3), np.ones(3), np.ones(3), 0.5, params, False,
                       ShootingOptions(norm_ord=1))


def test_levenberg_marquardt_option() -> None:
    """solver="lm" converges on the same residual; a guess without the event (NaN residual)
    counts as invalid_residual and is reported unconverged instead of raising."""
    def residuals(V: np.ndarray) -> np.ndarray:
        return np.where(V[:, :1] > 3.0, np.nan, V**3 - 8.0)

    lm = ShootingOptions(solver="lm", max_iterations=200, tolerance=1e-9)
    result = shoot(residuals, np.ones(3), lm)
    assert result.converged
    np.testing.assert_allclose(result.v, 2.0, atol=1e-9)
    stuck = shoot(residuals, np.full(3, 3.5), lm)
    assert not stuck.converged
    np.testing.assert_array_equal(stuck.residual, np.full(3, lm.invalid_residual))
    with pytest.raises(ValueError, match="solver"):
        shoot(residuals, np.full(3, 3.5), ShootingOptions(max_iterations=20))
