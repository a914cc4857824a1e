"""Tests of the strike planner: arrival at the paper's new striking points, faces, skips."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import BallParams
from pingpong.learning import learn_strike_model, load_demonstrations
from pingpong.perception import StrikePrediction
from pingpong.robot import PAPER_STRIKING_FACES, Face, face_normal_sign, paper_striking_points_W
from pingpong.scenario import PlannerParams
from pingpong.strike import (
    StrikePlanner,
    StrikingParams,
    choose_face,
    fast_requirement,
    solve_strike,
)

V_IN = np.array([0.0, -3.5, 0.3])  # m/s, a typical incoming ball after the bounce
POSITION_TOL = 0.01  # m, blade contact point at t_S
VELOCITY_TOL = 0.25  # m/s, paddle velocity at t_S (~12 % of ~2 m/s; C2 spline, 20 ms knots)
ANGLE_TOL_DEG = 3.0  # deg, face normal at t_S


@pytest.fixture(scope="module")
def planner() -> StrikePlanner:
    """A planner with the model learned from the shipped demonstrations."""
    return StrikePlanner(learn_strike_model(load_demonstrations(), seed=0))


def _prediction(p_WS: np.ndarray, t_S: float) -> StrikePrediction:
    return StrikePrediction(t_S, np.asarray(p_WS, float), V_IN, np.zeros(3), np.eye(7) * 1e-6)


def _ready(planner: StrikePlanner) -> np.ndarray:
    return np.concatenate([planner.q_ready, np.zeros(14)])


@pytest.mark.parametrize("name", ["new_1", "new_2", "new_3"])
@pytest.mark.parametrize("method", ["sadmp", "nearest_dmp"])
def test_plan_arrives_at_the_papers_new_points(planner: StrikePlanner, name: str,
                                               method: str) -> None:
    """At t_S the joint spline puts the ball's contact point on the paper's point (1 cm), with
    the required paddle velocity (0.25 m/s) and face normal (3 deg); the face follows the paper's
    rule for "sadmp"."""
    planner.method = method
    p_WS = paper_striking_points_W()[name]
    out = planner.plan_from_prediction(0.0, _prediction(p_WS, 0.5), _ready(planner))
    assert out.plan is not None, out.reason
    plan = out.plan
    kin = planner.kin
    q = plan.spline.value(plan.t_hit).ravel()
    qd = plan.spline.EvalDerivative(plan.t_hit, 1).ravel()
    X_WP = kin.forward_kinematics(q)
    n_face = face_normal_sign(plan.face) * X_WP.rotation().col(2)
    contact = X_WP.translation() + BallParams().radius * n_face
    assert np.linalg.norm(contact - p_WS) < POSITION_TOL
    v_WP = (kin.paddle_jacobian(q) @ qd)[3:]
    assert np.linalg.norm(v_WP - plan.v_WP_W) < VELOCITY_TOL
    assert np.degrees(np.arccos(np.clip(n_face @ plan.n_W, -1, 1))) < ANGLE_TOL_DEG
    if method == "sadmp":
        assert plan.face is PAPER_STRIKING_FACES[name]
    planner.method = "sadmp"


def test_fixed_face_methods(planner: StrikePlanner) -> None:
    """forehand_only/backhand_only always use their face; nearest_dmp uses the nearest style."""
    goal = paper_striking_points_W()["new_1"]
    assert choose_face("forehand_only", planner.model, goal) is Face.FOREHAND
    assert choose_face("backhand_only", planner.model, goal) is Face.BACKHAND
    k = int(planner.model.nearest_style(goal))
    assert choose_face("nearest_dmp", planner.model, goal) is planner.model.style_faces_[k]


def test_too_late_ball_is_skipped_with_a_reason(planner: StrikePlanner) -> None:
    """A striking point sooner than min_swing_time gets no plan and a "too_late" reason."""
    p = PlannerParams()
    out = planner.plan_from_prediction(
        0.0, _prediction(paper_striking_points_W()["new_2"], 0.5 * p.min_swing_time),
        _ready(planner))
    assert out.plan is None and out.reason.startswith("too_late")


def test_ball_moving_away_is_skipped_with_a_reason(planner: StrikePlanner) -> None:
    """An estimate that never crosses the hitting plane gets a "no_crossing" reason."""
    x = np.array([0.0, -1.0, 0.3, 0.0, 4.0, 1.0, 0, 0, 0])
    out = planner.plan(0.0, x, np.eye(9) * 1e-6, False, _ready(planner))
    assert out.plan is None and out.reason.startswith("no_crossing")


def test_replan_keeps_the_reference_continuous(planner: StrikePlanner) -> None:
    """A re-plan mid-swing starts at the current reference's q and q-dot."""
    p_WS = paper_striking_points_W()["new_2"]
    first = planner.plan_from_prediction(0.0, _prediction(p_WS, 0.5), _ready(planner)).plan
    t = first.t_start + 0.2
    ref = first.reference(t)
    out = planner.plan_from_prediction(t, _prediction(p_WS + [0.03, 0.0, -0.02], 0.51), ref,
                                       first)
    assert out.plan is not None, out.reason
    new_ref = out.plan.reference(t)
    np.testing.assert_allclose(new_ref[:14], ref[:14], atol=1e-6)
    assert out.plan.swing_start[0] == first.swing_start[0]


def test_fast_requirement_matches_solve_strike() -> None:
    """The planner's shooting gives solve_strike's landing and paddle velocity."""
    bp, sp = BallParams(), StrikingParams()
    p_WS = np.array([0.1, -1.5, 0.3])
    w_in = np.array([20.0, -5.0, 3.0])
    ref = solve_strike(p_WS, V_IN, [0.0, 0.8, 0.0], w_in, bp, sp)
    fast = fast_requirement(p_WS, V_IN, w_in, np.array([0.0, 0.8]), bp, sp)
    assert np.linalg.norm(fast.landing_W[:2] - ref.landing_W[:2]) < 0.01
    np.testing.assert_allclose(fast.v_WP_W, ref.v_WP_W, atol=0.05)
    np.testing.assert_allclose(fast.paddle_normal_W, ref.paddle_normal_W, atol=0.01)
