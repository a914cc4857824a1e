"""Aim: the planner's model of the paddle contact against the ball system's (issue 11, "Aim").

The requirement (`pingpong.strike.fast_requirement`) predicts the outgoing ball of a paddle at
``v_WP_W_contact`` with the normal ``paddle_normal_W``; the ball system (`pingpong.ball.advance`,
swept contact and `pingpong.ball.paddle_rebound`) is the truth. The commanded velocity
``v_WP_W`` is the contact's minus ``StrikingParams.paddle_velocity_bias`` (zero by default: the
swing passes the impact at the commanded velocity); in the closed loop the returns are not long.
"""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import (
    DEFAULT_SUBSET,
    BallParams,
    PaddleMotion,
    advance,
    load_ball_states,
    simulate,
)
from pingpong.evaluation import StrikeSimulation, ball_seed
from pingpong.scenario import Scenario, load_scenario
from pingpong.strike import StrikeError, StrikingParams, fast_requirement

#: Ball states [p_WB m, v_WB_W m/s, w_WB rad/s] 5 ms before the striking point, like the
#: rally's there.
_APPROACHES = [np.array([0.45, -1.475, 0.325, -0.3, -5.0, 0.9, 30.0, -5.0, 2.0]),
               np.array([0.10, -1.580, 0.243, 0.4, -4.2, 1.5, -50.0, 10.0, 0.0])]
_T_APPROACH = 0.005  # s
#: Corners and centre of the 3 x 3 grid of landing targets of tests/benchmarks/bench_aim.py.
_TARGETS = [(-0.5, 0.35), (0.5, 1.2), (0.0, 0.8), (-0.5, 1.2)]


def _frame(n_W: np.ndarray) -> np.ndarray:
    """A rotation R_WP (3, 3) whose z column is the unit normal n_W (3,)."""
    x = np.cross([0.0, 0.0, 1.0], n_W)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(n_W, x), n_W])


def _strike(x_start: np.ndarray, v_WP_W: np.ndarray, n_W: np.ndarray, w_WP_W: np.ndarray,
            params: BallParams) -> tuple[np.ndarray, np.ndarray]:
    """The ball system's strike of the ball that starts at x_start (9,).

    The blade (its centre at p_WS - r n_W when the ball reaches p_WS, _T_APPROACH later) moves
    at v_WP_W [m/s] and turns at w_WP_W [rad/s], sampled every 1 ms step as the `BallSystem`
    does.

    Returns:
        (the ball centre at the contact (3,) [m], the ball state (9,) at the end of its step).
    """
    x_S = simulate(x_start, _T_APPROACH, 1e-3, params)[1][-1]
    X = x_start[None].copy()
    p_WP, R_WP = x_S[:3] - params.radius * n_W - v_WP_W * _T_APPROACH, _frame(n_W)
    events, alive = [], np.ones(1, dtype=bool)
    for k in range(10):
        paddle = PaddleMotion(p_WP + v_WP_W * k * 1e-3, R_WP, v_WP_W, w_WP_W)
        X = advance(X, 1e-3, params, alive, t0=k * 1e-3, events=events, paddle=paddle)
        contact = [e for e in events if e.kind == "paddle"]
        if contact:
            return contact[0].p_WB, X[0]
    raise AssertionError(f"no paddle contact, events {[e.kind for e in events]}")


def _landing(x: np.ndarray, params: BallParams) -> np.ndarray:
    """The first table bounce (x, y) [m] of the flight from the state x (9,)."""
    _, _, events = simulate(x, 2.0, 0.001, params)
    assert events and events[0].kind == "table", [e.kind for e in events]
    return events[0].p_WB[:2]


@pytest.mark.parametrize("target", _TARGETS)
@pytest.mark.parametrize("approach", range(len(_APPROACHES)))
def test_planned_contact_is_the_ball_systems(approach: int, target: tuple[float, float]) -> None:
    """A paddle at the requirement's contact velocity and normal, struck through the ball
    system's swept contact, meets the ball at p_WS (to 0.1 mm), sends it within 2 cm/s of
    v_out and 0.1 rad/s of w_out, and lands it within 5 mm of the target; turning at the
    rally's rate (4 rad/s, about the blade's normal and long axis) it lands within 1 cm."""
    params = BallParams()
    x_start = _APPROACHES[approach]
    x_S = simulate(x_start, _T_APPROACH, 1e-3, params)[1][-1]
    req = fast_requirement(x_S[:3], x_S[3:6], x_S[6:], np.array(target), params,
                           StrikingParams())
    p_contact, x = _strike(x_start, req.v_WP_W_contact, req.paddle_normal_W, np.zeros(3),
                           params)
    assert np.linalg.norm(p_contact - x_S[:3]) < 1e-4
    # (The state is up to 1 ms of flight after the contact: drag and gravity, < 2 cm/s.)
    np.testing.assert_allclose(x[3:6], req.v_out, atol=0.02)
    np.testing.assert_allclose(x[6:9], req.w_out, atol=0.1)
    assert np.hypot(*(_landing(x, params) - target)) < 0.005
    w_WP_W = 4.0 * np.array([0.0, -0.95, -0.3])
    _, turning = _strike(x_start, req.v_WP_W_contact, req.paddle_normal_W, w_WP_W, params)
    assert np.hypot(*(_landing(turning, params) - target)) < 0.01


def test_command_is_the_contact_velocity_minus_the_bias() -> None:
    """v_WP_W = v_WP_W_contact - paddle_velocity_bias; the bias changes nothing else."""
    params = BallParams()
    p_WS, v_in, w_in = _APPROACHES[0][:3], _APPROACHES[0][3:6], _APPROACHES[0][6:]
    target = np.array([0.0, 0.8])
    bias = np.array([-0.07, 0.03, 0.09])
    biased = fast_requirement(p_WS, v_in, w_in, target, params,
                              StrikingParams(paddle_velocity_bias=bias.tolist()))
    plain = fast_requirement(p_WS, v_in, w_in, target, params, StrikingParams())
    assert StrikingParams().paddle_velocity_bias == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(biased.v_WP_W, biased.v_WP_W_contact - bias, atol=1e-12)
    np.testing.assert_allclose(plain.v_WP_W, plain.v_WP_W_contact, atol=1e-12)
    for name in ("v_out", "paddle_normal_W", "v_WP_W_contact", "landing_W", "w_out"):
        np.testing.assert_allclose(getattr(biased, name), getattr(plain, name), atol=1e-12)


def test_bias_must_be_three_numbers() -> None:
    """A paddle_velocity_bias of another length is refused, naming the field."""
    with pytest.raises(StrikeError, match="StrikingParams.paddle_velocity_bias"):
        StrikingParams(paddle_velocity_bias=[0.0, 0.1])
    assert StrikingParams().validate() == StrikingParams()


@pytest.fixture(scope="module")
def rally() -> Scenario:
    """The rally scenario."""
    return load_scenario("rally")


def _signed_errors(scenario: Scenario, model, n: int) -> np.ndarray:
    """Landing minus target (x, y) [m] of the first n rally balls, shape (n, 2)."""
    states = [s for s in load_ball_states(DEFAULT_SUBSET) if s["vel_y"] < 0.0][:n]
    simulation = StrikeSimulation(scenario, model)
    target = np.array(scenario.planner.landing_target[:2])
    errors = []
    for i, state in enumerate(states):
        r = simulation.run(str(state["id"]), state, ball_seed(scenario.random_seed, i))
        assert r.returned, (state["id"], r.skipped_reason)
        errors.append(np.array(r.p_W_landing[:2]) - target)
    return np.array(errors)


@pytest.mark.slow
def test_closed_loop_returns_are_not_long(rally: Scenario, strike_model) -> None:
    """Ten rally balls through the closed loop are all returned and not systematically long:
    the median of their landing errors along y is under 3 cm, and they land on both sides of
    the target (measured: +2.0 cm, from -7.8 to +7.4 cm; a median 5.7 cm long while the
    swing's spline passed the impact at its chords' velocity and the lean gave way)."""
    errors = _signed_errors(rally, strike_model, 10)
    assert abs(np.median(errors[:, 1])) < 0.03, errors
    assert errors[:, 1].min() < 0.0 < errors[:, 1].max(), errors
