"""Tests of the strike planner: arrival at the paper's new striking points, skips, re-planning."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pingpong.strike._planner as planner_module
from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, state_from_record
from pingpong.exceptions import ScenarioError
from pingpong.perception import StrikePrediction, predict_strike
from pingpong.robot import PAPER_STRIKING_FACES, face_normal_sign, paper_striking_points_W
from pingpong.strike import (
    KnotIkParams,
    PlannerParams,
    StrikeError,
    StrikePlan,
    StrikePlanner,
    StrikingParams,
    fast_requirement,
    misses_ball,
    solve_strike,
    strike_method,
)

V_IN = np.array([0.0, -3.5, 0.3])  # m/s, a typical incoming ball after the bounce
POSITION_TOL = 0.01  # m, blade contact point at t_S
VELOCITY_TOL = 1e-3  # m/s, paddle velocity at t_S (the spline passes the impact knot at it)
ANGLE_TOL_DEG = 3.0  # deg, face normal at t_S


@pytest.fixture(scope="module")
def planner(strike_model, arm_kinematics) -> StrikePlanner:
    """A planner with the model learned from the shipped demonstrations."""
    return StrikePlanner(strike_model, arm_kinematics)


def _prediction(p_WS: np.ndarray, t_S: float) -> StrikePrediction:
    return StrikePrediction(t_S, np.asarray(p_WS, float), V_IN, np.zeros(3), np.eye(7) * 1e-6)


def _ready(planner: StrikePlanner) -> np.ndarray:
    return np.concatenate([planner.q_ready, np.zeros(14)])


def _paddle(planner: StrikePlanner, plan: StrikePlan, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Blade centre p_WP [m] and velocity v_WP_W [m/s] of a plan's reference at time t."""
    ref = plan.reference(t)
    kin = planner.kin
    return (kin.forward_kinematics(ref[:7]).translation(),
            (kin.paddle_jacobian(ref[:7]) @ ref[7:14])[3:])


def _assert_strikes(planner: StrikePlanner, plan: StrikePlan, p_WS: np.ndarray) -> None:
    """At t_S the ball's contact point is on p_WS with the required velocity and normal."""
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


@pytest.mark.parametrize("name", ["new_1", "new_2", "new_3"])
@pytest.mark.parametrize("method", ["sadmp", "nearest_dmp"])
def test_plan_arrives_at_the_papers_new_points(planner: StrikePlanner, name: str,
                                               method: str) -> None:
    """At t_S the joint spline puts the ball's contact point on the paper's point (1 cm), with
    the required paddle velocity (1 mm/s) and face normal (3 deg); the face follows the paper's
    rule for "sadmp"."""
    planner.method = strike_method(method)
    try:
        p_WS = paper_striking_points_W()[name]
        out = planner.plan_from_prediction(0.0, _prediction(p_WS, 0.5), _ready(planner))
        assert out.plan is not None, out.reason
        _assert_strikes(planner, out.plan, p_WS)
        if method == "sadmp":
            assert out.plan.face is PAPER_STRIKING_FACES[name]
    finally:
        planner.method = strike_method("sadmp")


def test_too_late_ball_is_skipped_with_a_reason(planner: StrikePlanner) -> None:
    """A striking point sooner than min_swing_time gets no plan and a "too_late" reason."""
    p = PlannerParams()
    out = planner.plan_from_prediction(
        0.0, _prediction(paper_striking_points_W()["new_2"], 0.5 * p.min_swing_time),
        _ready(planner))
    assert out.plan is None and out.reason.startswith("too_late")


def test_predict_then_plan_a_recorded_ball(planner: StrikePlanner) -> None:
    """The one predict-then-plan path: `predict_strike` of a real rally ball, then
    `plan_from_prediction`, gives a plan whose impact is the predicted striking point; a ball
    moving away has no prediction (the planning system reports "no_crossing")."""
    x = np.array([0.0, -1.0, 0.3, 0.0, 4.0, 1.0, 0, 0, 0])
    assert predict_strike(x, np.eye(9) * 1e-6, 0.0, planner.ball_params,
                          planner.predictor) is None
    for record in load_ball_states(DEFAULT_SUBSET)[:20]:
        x = state_from_record(record)
        pred = predict_strike(x, np.eye(9) * 1e-6, 0.0, planner.ball_params, planner.predictor)
        if pred is None or x[4] >= 0.0:
            continue
        out = planner.plan_from_prediction(0.0, pred, _ready(planner))
        if out.plan is not None:
            assert out.prediction is pred and out.plan.t_hit == pred.t_S
            np.testing.assert_array_equal(out.plan.p_WS, pred.p_WS)
            return
    pytest.fail("no recorded ball of the first 20 was planned")


def test_replan_keeps_the_swing_start_and_a_continuous_reference(planner: StrikePlanner) -> None:
    """Re-plans mid-swing keep the swing's start (time and blade centre) and the reference is
    continuous at each re-plan time: joint angles and velocities to 1e-6, blade centre to
    1 um, paddle velocity to 1e-5 m/s; the last plan still strikes its (moved) point."""
    p_WS = paper_striking_points_W()["new_2"]
    plan = planner.plan_from_prediction(0.0, _prediction(p_WS, 0.5), _ready(planner)).plan
    assert plan is not None
    first = plan
    for k, (t_delay, offset) in enumerate([(0.15, [0.03, 0.0, -0.02]),
                                           (0.25, [0.04, 0.01, -0.03])]):
        t = first.t_start + t_delay
        ref = plan.reference(t)
        p_old, v_old = _paddle(planner, plan, t)
        p_new_S = p_WS + np.array(offset)
        out = planner.plan_from_prediction(t, _prediction(p_new_S, 0.5 + 0.01 * (k + 1)), ref,
                                           plan)
        assert out.plan is not None, out.reason
        new = out.plan
        np.testing.assert_allclose(new.reference(t)[:14], ref[:14], atol=1e-6)
        p_new, v_new = _paddle(planner, new, t)
        np.testing.assert_allclose(p_new, p_old, atol=1e-6)
        np.testing.assert_allclose(v_new, v_old, atol=1e-5)
        assert new.swing_start[0] == first.swing_start[0]
        np.testing.assert_array_equal(new.swing_start[1], first.swing_start[1])
        assert new.t_start == pytest.approx(t)
        plan = new
    _assert_strikes(planner, plan, p_WS + np.array([0.04, 0.01, -0.03]))


def test_a_plan_gives_its_swing_at_knot_times_as_second_starts(planner: StrikePlanner
                                                                ) -> None:
    """`StrikePlan.swing_at`: the spline's joint angles inside the swing, NaN outside it and
    for the other face."""
    p_WS = paper_striking_points_W()["new_2"]
    plan = planner.plan_from_prediction(0.0, _prediction(p_WS, 0.5), _ready(planner)).plan
    assert plan is not None
    times = np.array([plan.t_start - 0.01, plan.t_start, 0.5 * (plan.t_start + plan.t_end),
                      plan.t_end, plan.t_end + 0.01])
    q = plan.swing_at(times, plan.face)
    assert np.all(np.isnan(q[[0, 4]]))
    for k in (1, 2, 3):
        np.testing.assert_array_equal(q[k], plan.spline.value(times[k]).ravel())
    other = next(f for f in type(plan.face) if f is not plan.face)
    assert np.all(np.isnan(plan.swing_at(times, other)))


def test_a_cold_impact_posture_is_solved_first_and_the_plan_follows_from_it(
        planner: StrikePlanner, monkeypatch: pytest.MonkeyPatch) -> None:
    """``defer_cold`` without a posture of the face: only the impact posture (`solve_hit` from
    the ready posture), its time in the latency; with it, the plan starts its impact posture
    there (and is the plan made without deferring, to the refinement's tolerance)."""
    p_WS = paper_striking_points_W()["new_2"]
    clock = [0.0]
    solve_hit = planner_module.solve_hit

    def slow_solve_hit(*args, **kwargs):
        clock[0] += 1.0  # one "second" per impact posture
        return solve_hit(*args, **kwargs)

    monkeypatch.setattr(planner_module, "solve_hit", slow_solve_hit)
    monkeypatch.setattr(planner_module.time, "perf_counter", lambda: clock[0])
    pred = _prediction(p_WS, 0.5)
    out = planner.plan_from_prediction(0.0, pred, _ready(planner), defer_cold=True)
    assert out.plan is None and out.posture is not None and out.reason.startswith("posture")
    assert out.latency_s == 1.0
    face, q_hit = out.posture
    plan = planner.plan_from_prediction(0.0, pred, _ready(planner), postures=(out.posture,),
                                        defer_cold=True).plan
    direct = planner.plan_from_prediction(0.0, pred, _ready(planner)).plan
    assert plan is not None and plan.face is face is direct.face
    np.testing.assert_allclose(plan.q_hit, q_hit, atol=1e-3)
    np.testing.assert_allclose(plan.q_hit, direct.q_hit, atol=1e-3)


def test_a_plan_in_force_misses_a_ball_it_meets_beyond_the_blade(planner: StrikePlanner
                                                                  ) -> None:
    """The planner's last resort replaces only a plan that misses the predicted ball.

    A plan misses when the predicted ball, at the plan's impact time, passes farther than the
    blade's radius from its striking point; no plan in force misses.
    """
    p_WS, t_S = paper_striking_points_W()["new_2"], 0.5
    plan = planner.plan_from_prediction(0.0, _prediction(p_WS, t_S), _ready(planner)).plan
    assert plan is not None
    r = planner.ball_params.paddle_radius
    assert misses_ball(None, _prediction(p_WS, t_S), r)
    assert not misses_ball(plan, _prediction(p_WS, t_S), r)
    assert not misses_ball(plan, _prediction(p_WS + [0.8 * r, 0.0, 0.0], t_S), r)
    assert misses_ball(plan, _prediction(p_WS + [0.0, 0.0, 1.2 * r], t_S), r)
    dt = 1.5 * r / np.linalg.norm(V_IN)  # the same flight, later: the ball meets the plan
    assert not misses_ball(plan, _prediction(p_WS + V_IN * dt, t_S + dt), r)
    assert misses_ball(plan, _prediction(p_WS, t_S + dt), r)  # later on the same point


def test_a_warm_start_off_the_table_falls_back_to_the_cold_shooting(
        planner: StrikePlanner, monkeypatch: pytest.MonkeyPatch) -> None:
    """A previous plan whose outgoing velocity sends the shooting off the table: the
    requirement is the cold-started fast one, the slow solver is not called."""
    pred = _prediction(np.array([0.3, -1.75, 0.3]), 0.5)
    previous = dataclasses.make_dataclass("Previous", ["v_out_guess"])(np.array([0.0, -5.0, 0.0]))
    with pytest.raises(StrikeError):
        fast_requirement(pred.p_WS, pred.v_in, pred.w_in, planner.params.landing_target,
                         planner.ball_params, planner.striking, previous.v_out_guess,
                         planner.params.shooting)

    def no_slow(*args: object) -> None:
        raise AssertionError("the slow solver was called")

    monkeypatch.setattr(planner_module, "solve_strike", no_slow)
    req = planner._requirement(pred, previous, None, planner.striking)
    cold = fast_requirement(pred.p_WS, pred.v_in, pred.w_in, planner.params.landing_target,
                            planner.ball_params, planner.striking, None, planner.params.shooting)
    np.testing.assert_array_equal(req.v_out, cold.v_out)
    np.testing.assert_array_equal(req.paddle_normal_W, cold.paddle_normal_W)


def test_a_return_the_arm_cannot_make_is_planned_again_at_the_low_net_clearance(
        strike_model, arm_kinematics) -> None:
    """A 2 m lob that lands after the 1 s shooting horizon has no return (``no_return``); with
    ``low_net_clearance`` 0.25 m the planner tries again and the plan's return is the one
    aimed 0.25 m over the net."""
    p_WS = paper_striking_points_W()["new_1"]
    pred = _prediction(p_WS, 0.5)
    outcomes = {}
    for low in (2.0, 0.25):
        striking = StrikingParams(net_clearance=2.0, low_net_clearance=low, horizon=1.0)
        planner = StrikePlanner(strike_model, arm_kinematics, striking=striking)
        outcomes[low] = planner.plan_from_prediction(0.0, pred, _ready(planner))
    assert outcomes[2.0].plan is None and outcomes[2.0].reason.startswith("no_return")
    plan = outcomes[0.25].plan
    assert plan is not None, outcomes[0.25].reason
    low_return = fast_requirement(pred.p_WS, pred.v_in, pred.w_in, planner.params.landing_target,
                                  planner.ball_params,
                                  StrikingParams(net_clearance=0.25, horizon=1.0))
    np.testing.assert_allclose(plan.v_out_guess, low_return.v_out, atol=1e-9)
    assert abs(low_return.net_margin - 0.25) < 0.01
    _assert_strikes(planner, plan, p_WS)


def test_invalid_planner_parameters_are_refused(strike_model, arm_kinematics) -> None:
    """PlannerParams refuses a bad field as it is made, and the planner one changed since,
    naming the field and the value."""
    with pytest.raises(ScenarioError, match=r"PlannerParams.knot_dt: must be in \(0, 0.1\] s, "
                                            r"got -0.01 s"):
        PlannerParams(knot_dt=-0.01)
    with pytest.raises(ScenarioError, match=r"KnotIkParams.impact_window: must be > 0 s, got 0.0"):
        KnotIkParams(impact_window=0.0)
    bad = PlannerParams()
    bad.ik.impact_window = 0.0
    with pytest.raises(ScenarioError, match=r"PlannerParams.ik.impact_window: must be > 0 s"):
        StrikePlanner(strike_model, arm_kinematics, planner=bad)
    with pytest.raises(ScenarioError, match=r"PlannerParams.landing_target\[1\]"):
        PlannerParams(landing_target=[0.0, -0.5, 0.0])
    assert PlannerParams().validate() == PlannerParams()


def test_fast_requirement_matches_solve_strike() -> None:
    """The planner's shooting gives solve_strike's landing and paddle velocity."""
    bp, sp = BallParams(), StrikingParams()
    p_WS = np.array([0.1, -1.5, 0.3])
    w_in = np.array([20.0, -5.0, 3.0])
    ref = solve_strike(p_WS, V_IN, [0.0, 0.8, 0.0], w_in, bp, sp)
    fast = fast_requirement(p_WS, V_IN, w_in, np.array([0.0, 0.8]), bp, sp)
    assert np.linalg.norm(fast.landing_W[:2] - ref.landing_W[:2]) < 0.01
    np.testing.assert_allclose(fast.v_WP_W_contact, ref.v_WP_W, atol=0.05)
    np.testing.assert_allclose(fast.v_WP_W, fast.v_WP_W_contact - sp.paddle_velocity_bias)
    np.testing.assert_allclose(fast.paddle_normal_W, ref.paddle_normal_W, atol=0.01)
    slow_steps = dataclasses.replace(PlannerParams().shooting, step=0.01)
    fine = fast_requirement(p_WS, V_IN, w_in, np.array([0.0, 0.8]), bp, sp, None, slow_steps)
    assert np.linalg.norm(fine.landing_W[:2] - ref.landing_W[:2]) < 0.005


def test_the_humanoid_keeps_the_paddle_path_swing(planner: StrikePlanner) -> None:
    """The humanoid follows its designed strokes at their own timing (stroke_time_scale 1):
    it is not a slow arm, so it keeps its return and its strokes."""
    assert planner.slow_arm is False


def test_a_fast_arm_swings_in_joint_space_where_its_knots_jump(planner: StrikePlanner) -> None:
    """Where the path's knots jump (``ik_jump``), the humanoid swings in joint space (the
    planner tries it where no path plan in force meets the ball): the swing reaches the impact
    at the blade's goal, with the return's paddle velocity."""
    p_WS, t_S = paper_striking_points_W()["new_1"], 0.5
    pred = _prediction(p_WS, t_S)
    req = planner._requirement(pred, None, None, planner.striking)
    face = PAPER_STRIKING_FACES["new_1"]
    _, goal = planner._stance_goal(0.0, pred, None, face, req)
    jump = "ik_jump: joint 0 moves 30 rad/s between knots 2 and 3"
    out = planner._slow_retry(jump, (0.0, t_S), _ready(planner), goal, req, face, None, False)
    assert not isinstance(out, str), out
    q_hit, swing = out
    kin = planner.kin
    q, qd = swing.spline.value(t_S).ravel(), swing.spline.EvalDerivative(t_S, 1).ravel()
    np.testing.assert_allclose(q, q_hit, atol=1e-9)
    assert np.linalg.norm(kin.forward_kinematics(q).translation() - goal) < POSITION_TOL
    v_WP = (kin.paddle_jacobian(q) @ qd)[3:]
    assert np.linalg.norm(v_WP - req.v_WP_W) < 0.01
