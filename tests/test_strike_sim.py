"""Closed-loop tests: rally balls through StrikeSimulation (camera, estimator, planner, arm)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pingpong.ball import DEFAULT_SUBSET, load_ball_states
from pingpong.evaluation import BallResult, StrikeSimulation, reachability, simulate_ball
from pingpong.learning import learn_strike_model, load_demonstrations
from pingpong.scenario import Scenario, load_scenario


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    """The default rally scenario."""
    return load_scenario("rally")


@pytest.fixture(scope="module")
def model():
    """The strike model learned from the shipped demonstrations."""
    return learn_strike_model(load_demonstrations(), seed=0)


@pytest.fixture(scope="module")
def balls(scenario: Scenario) -> list[dict]:
    """The first three incoming rally balls whose true flight is reachable."""
    states = [s for s in load_ball_states(DEFAULT_SUBSET) if s["vel_y"] < 0.0]
    return [s for s in states[:8] if reachability(s, scenario).reachable][:3]


@pytest.fixture(scope="module")
def results(scenario: Scenario, model, balls: list[dict]) -> list[BallResult]:
    """Those balls through the closed loop (seed = scenario seed + index)."""
    return [simulate_ball(scenario, s, model, ball_id=str(s["id"]),
                          ball_seed=scenario.random_seed + i) for i, s in enumerate(balls)]


def test_real_balls_are_hit_and_returned(results: list[BallResult]) -> None:
    """Three reachable rally balls are hit near the blade centre and land on the far half."""
    assert len(results) == 3
    for r in results:
        assert r.skipped_reason is None and r.hit, r
        assert r.contact_offset_m < 0.05
        assert r.returned and r.net_cleared and r.p_W_landing[1] > 0.0
        assert r.n_plans >= 2 and len(r.planning_latency_s) == r.n_plans
        assert r.face in ("forehand", "backhand")
        assert abs(r.t_contact - r.t_hit_planned) < 0.02
        assert 0.0 < r.peak_torque_ratio <= 1.0 + 1e-9
        assert r.pca_embedding is not None and len(r.pca_embedding) == 2
        assert r.t_log.shape[0] == r.p_WB_log.shape[0] == r.p_WP_log.shape[0]


def test_same_seed_same_result(scenario: Scenario, model, balls: list[dict],
                               results: list[BallResult]) -> None:
    """Simulating a ball again with the same seed gives an identical result."""
    again = simulate_ball(scenario, balls[0], model, ball_id=str(balls[0]["id"]),
                          ball_seed=scenario.random_seed)
    first = results[0]
    for name in ("hit", "t_contact", "contact_offset_m", "p_W_landing", "face", "n_plans",
                 "t_hit_planned", "p_WS_planned", "style_coefficients", "peak_torque_ratio"):
        assert getattr(again, name) == getattr(first, name), name
    np.testing.assert_array_equal(again.p_WP_log, first.p_WP_log)


def test_camera_dropouts_are_counted_in_the_result(scenario: Scenario, model,
                                                   balls: list[dict],
                                                   results: list[BallResult]) -> None:
    """The samples the filter did not use up to the contact reach the result: none from a
    camera without dropouts and outliers (after the contact the struck ball is gated, and not
    counted), more dropouts at a higher dropout probability."""
    clean = dataclasses.replace(scenario, camera=dataclasses.replace(
        scenario.camera, dropout_prob=0.0, outlier_prob=0.0))
    lossy = dataclasses.replace(scenario, camera=dataclasses.replace(
        scenario.camera, dropout_prob=0.3))
    ball, seed = balls[0], scenario.random_seed
    none = simulate_ball(clean, ball, model, ball_id=str(ball["id"]), ball_seed=seed)
    many = simulate_ball(lossy, ball, model, ball_id=str(ball["id"]), ball_seed=seed)
    assert none.hit and none.camera_dropouts == 0 and none.samples_gated == 0
    assert many.camera_dropouts > max(5, results[0].camera_dropouts)


def test_ball_going_away_is_skipped_with_a_reason(scenario: Scenario, model) -> None:
    """A ball flying toward the opponent is not swung at: it is never tracked coming in."""
    state = next(s for s in load_ball_states(DEFAULT_SUBSET) if s["vel_y"] > 2.0)
    r = simulate_ball(scenario, state, model, ball_id="away", ball_seed=0)
    assert not r.hit and r.n_plans == 0
    assert r.skipped_reason == "no_estimate: the ball was never tracked moving toward the robot"


def test_one_diagram_for_many_balls_matches_fresh_diagrams(
        scenario: Scenario, model, balls: list[dict], results: list[BallResult]) -> None:
    """One StrikeSimulation running the balls in another order (its context reset per ball)
    gives each ball exactly the result of a diagram of its own."""
    simulation = StrikeSimulation(scenario, model)
    for i in (1, 0):
        again = simulation.run(str(balls[i]["id"]), balls[i], scenario.random_seed + i)
        first = results[i]
        for name in ("hit", "t_contact", "contact_offset_m", "p_W_landing", "face", "n_plans",
                     "t_hit_planned", "p_WS_planned", "style_coefficients", "peak_torque_ratio",
                     "pca_embedding"):
            assert getattr(again, name) == getattr(first, name), (i, name)
        np.testing.assert_array_equal(again.p_WP_log, first.p_WP_log)
        np.testing.assert_array_equal(again.p_WB_log, first.p_WB_log)


def test_meshcat_recording_exports_html(scenario: Scenario, model, balls: list[dict],
                                        results: list[BallResult]) -> None:
    """With Meshcat attached the ball is hit the same way (the same simulation path) and the
    recording, the ball drawn from its logged states into it, exports to HTML."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from pingpong.viz import BALL_PATH

    meshcat = Meshcat(MeshcatParams(port=0))
    r = simulate_ball(scenario, balls[0], model, ball_id=str(balls[0]["id"]),
                      ball_seed=scenario.random_seed, meshcat=meshcat)
    assert r.hit == results[0].hit and r.t_contact == results[0].t_contact
    np.testing.assert_array_equal(r.p_WB_log, results[0].p_WB_log)
    assert meshcat.HasPath(BALL_PATH)
    assert len(meshcat.StaticHtml()) > 100_000
