"""StrikeSystem on its own: re-planning, lock time, and all its state in the Context.

A stub planner (it plans instantly and aims exactly at the prediction) stands in for
`StrikePlanner`, so these tests run the real camera, estimator and predictor on a flying ball
(`pingpong.ball.simulate`, no paddle) in a fraction of a second and isolate the system's own
decisions. The loop stops at each capture time and calls `StrikeSystem.capture`, as the
simulations do.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.framework import Context

from pingpong.ball import (
    DEFAULT_SUBSET,
    BallParams,
    load_ball_states,
    simulate,
    state_from_record,
)
from pingpong.exceptions import ScenarioError
from pingpong.perception import CameraParams, EstimatorParams, PredictorParams, StrikePrediction
from pingpong.robot import Face, HermiteSpline, humanoid
from pingpong.strike import LatencyParams, PlannerParams, PlanOutcome, StrikePlan, StrikeSystem
from pingpong.strike._system_state import PlanningState
from sadmp.transformation import QuinticCoefficients

_T_FINAL = 1.8  # s, long enough for every incoming rally ball to pass the hitting plane
_DT = 1e-3  # s, the ball's grid


def _plan(t_hit: float, p_WS: np.ndarray, rate: float = 0.0) -> StrikePlan:
    """A plan whose joints all move at ``rate`` [rad/s] from 0 at t = 0 until t = 10 s."""
    zeros = np.zeros(7)
    spline = HermiteSpline(np.array([0.0, 10.0]), np.array([zeros, zeros + 10.0 * rate]),
                           np.array([zeros + rate, zeros + rate]))
    quintic = QuinticCoefficients(np.zeros((6, 7)), 1.0, zeros, zeros)
    return StrikePlan(0.0, t_hit, 10.0, spline, zeros, quintic, 1.0, zeros, p_WS, p_WS, zeros,
                      zeros, Face.FOREHAND, np.zeros((2, 3)), np.zeros(2), (0.0, zeros[:3]),
                      np.zeros((1, 1)), zeros[:3])


class _StubPlanner:
    """Plans at once, aiming at the predicted point; logs (t_now, prediction, previous)."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self.ball_params = BallParams()
        self.predictor = PredictorParams()
        self.q_ready = np.zeros(7)
        self.robot = humanoid()
        self.calls: list[tuple[float, StrikePrediction, StrikePlan | None]] = []
        self.defer = False  # solve a cold posture first (as `StrikePlanner` with defer_cold)
        self.postures: list[tuple[float, tuple, bool]] = []  # (t_now, postures, defer_cold)
        self.fail_with_posture = 0  # attempts with a posture that fail (no plan) first

    def plan_from_prediction(self, t_now: float, pred: StrikePrediction, reference: np.ndarray,
                             previous: StrikePlan | None = None, base: np.ndarray | None = None,
                             face: object = None, *, target: np.ndarray | None = None,
                             postures: tuple = (), defer_cold: bool = False) -> PlanOutcome:
        self.postures.append((t_now, postures, defer_cold))
        if self.defer and defer_cold and previous is None and not postures:
            return PlanOutcome(None, "posture", 1e-3, pred, posture=(Face.FOREHAND, np.ones(7)))
        if postures and self.fail_with_posture > 0:
            self.fail_with_posture -= 1
            return PlanOutcome(None, "ik_jump: stub", 1e-3, pred)
        self.calls.append((t_now, pred, previous))
        return PlanOutcome(_plan(pred.t_S, pred.p_WS.copy()), None, 0.0, pred)


def _incoming(n: int) -> list[np.ndarray]:
    """Initial states of the first n rally balls flying toward the robot."""
    states = [s for s in load_ball_states(DEFAULT_SUBSET) if s["vel_y"] < -2.0]
    return [state_from_record(s) for s in states[:n]]


class _Flight:
    """One ball's free flight (no paddle) on the 1 ms grid, read at the capture times."""

    def __init__(self, x0: np.ndarray) -> None:
        self.states = simulate(x0, _T_FINAL, _DT)[1]

    def p_WB(self, t: float) -> np.ndarray:
        """The ball's position (3,) [m] at the last grid point at or before t [s]."""
        return self.states[min(int(math.floor(t / _DT + 1e-9)), len(self.states) - 1), 0:3]


def _build(params: PlannerParams | None = None, latency: LatencyParams | None = None
           ) -> StrikeSystem:
    """A StrikeSystem with a stub planner."""
    return StrikeSystem(_StubPlanner(params or PlannerParams()), CameraParams(),
                        EstimatorParams(), latency=latency)


def _start(strike: StrikeSystem, context: Context, x0: np.ndarray, seed: int) -> _Flight:
    """Reset a context to the defaults at time 0, seed it; the ball's flight from x0."""
    strike.SetDefaultContext(context)
    context.SetTime(0.0)
    strike.start_ball(context, seed)
    return _Flight(x0)


def _advance(strike: StrikeSystem, context: Context, flight: _Flight,
             t_final: float = _T_FINAL) -> None:
    """Capture at the context's time, then at every capture time up to t_final [s]."""
    while True:
        strike.capture(context, flight.p_WB(context.get_time()))
        t_next = strike.next_capture_time(context)
        if t_next > t_final:
            return
        context.SetTime(t_next)


def _fly_one(params: PlannerParams, x0: np.ndarray, seed: int,
            latency: LatencyParams | None = None) -> tuple[StrikeSystem, object]:
    """One ball through a fresh system: the StrikeSystem and its record at the end."""
    strike = _build(params, latency)
    context = strike.CreateDefaultContext()
    _advance(strike, context, _start(strike, context, x0, seed))
    return strike, strike.record(context)


def _fingerprint(strike: StrikeSystem, context: Context) -> tuple:
    """What a ball did in the system: its predictions, plans, and the filter's last estimate."""
    record = strike.record(context)
    est = strike.estimator(context)
    return (tuple((t, p.p_WS.tobytes(), p.t_S) for t, p in record.predictions),
            tuple((p.t_hit, p.p_WS.tobytes()) for p in record.plans), record.reason,
            est.t, est.x.tobytes())


def _run_fresh(x0: np.ndarray, seed: int) -> tuple:
    strike = _build()
    context = strike.CreateDefaultContext()
    _advance(strike, context, _start(strike, context, x0, seed))
    return _fingerprint(strike, context)


def test_a_cold_impact_posture_is_solved_one_attempt_ahead_of_the_plan() -> None:
    """An attempt that solves only the impact posture makes no plan and does not hold the
    next prediction back by replan_period; the next attempt plans with that posture; the
    record keeps the posture attempt's time apart from the plans'."""
    params = PlannerParams(replan_tolerance=0.01, replan_period=0.03, lock_time=0.0)
    strike = _build(params)
    strike.planner.defer = True
    context = strike.CreateDefaultContext()
    flight = _start(strike, context, _incoming(1)[0], 0)
    _advance(strike, context, flight, 0.026)  # past the first attempt (at 0.024 s)
    (t0, postures0, defer0), = strike.planner.postures
    planning = strike._planning(context)
    assert defer0 and postures0 == () and planning.plan is None
    assert planning.t_last == -np.inf and planning.postures[0][0] is Face.FOREHAND
    context.SetTime(strike.next_capture_time(context))
    _advance(strike, context, flight)
    record = strike.record(context)
    t1, postures1, _ = strike.planner.postures[1]
    assert np.array_equal(postures1[0][1], np.ones(7)) and strike.planner.calls[0][0] == t1
    assert len(record.postures_s) == 1 and record.predictions[0][0] == t0
    assert record.n_plans == len(strike.planner.calls) >= 2 and record.reason is None


def test_a_posture_serves_the_next_attempt_only() -> None:
    """A plan attempt that fails with the posture of the attempt before drops it: the attempt
    after solves a cold posture again (and its next attempt plans)."""
    params = PlannerParams(replan_tolerance=0.01, replan_period=0.03, lock_time=0.0)
    strike = _build(params)
    strike.planner.defer, strike.planner.fail_with_posture = True, 1
    context = strike.CreateDefaultContext()
    _advance(strike, context, _start(strike, context, _incoming(1)[0], 0))
    record = strike.record(context)
    given = [len(postures) for _, postures, _ in strike.planner.postures[:4]]
    assert given == [0, 1, 0, 1]  # posture, failed plan, posture again, plan
    assert len(record.postures_s) == 2 and record.n_plans == len(strike.planner.calls) >= 1


def test_replans_only_when_the_striking_point_moves_and_not_too_often() -> None:
    """The system plans when it has no plan, re-plans only when the predicted point (or time)
    moved by replan_tolerance or more, and predicts at most once per replan_period."""
    params = PlannerParams(replan_tolerance=0.01, replan_period=0.03, lock_time=0.0)
    n_skipped = 0
    for seed, x0 in enumerate(_incoming(3)):
        strike, record = _fly_one(params, x0, seed)
        calls = strike.planner.calls
        assert record.n_plans == len(calls) >= 2
        t_pred = np.array([t for t, _ in record.predictions])
        assert np.all(np.diff(t_pred) >= params.replan_period - 1e-9)
        planned_at = {t for t, _, _ in calls}
        plan = None
        for t, pred in record.predictions:
            moved = plan is None or (
                np.linalg.norm(pred.p_WS - plan.p_WS) >= params.replan_tolerance
                or abs(pred.t_S - plan.t_hit) >= params.replan_tolerance)
            assert (t in planned_at) == moved, t
            n_skipped += not moved
            if moved:
                plan = _plan(pred.t_S, pred.p_WS)
        # Each re-plan continues the plan executed when it was asked.
        assert calls[0][2] is None
        for (_, pred, _), (_, _, previous) in zip(calls[:-1], calls[1:], strict=True):
            assert previous.t_hit == pred.t_S
    assert n_skipped > 0  # the tolerance did hold plans back


@pytest.mark.parametrize("lock_time", [0.05, 0.15])
def test_no_prediction_or_plan_after_the_lock_time(lock_time: float) -> None:
    """Once the current plan's impact is less than lock_time away, nothing is predicted or
    re-planned (without the lock the same ball is re-planned after that time)."""
    params = PlannerParams(replan_tolerance=0.0, replan_period=0.02, lock_time=lock_time)
    for seed, x0 in enumerate(_incoming(3)):
        strike, record = _fly_one(params, x0, seed)
        assert record.n_plans >= 2
        for t, _, previous in strike.planner.calls:
            assert previous is None or t <= previous.t_hit - lock_time + 1e-9
        t_lock = record.plans[-1].t_hit - lock_time
        assert record.predictions[-1][0] <= t_lock + 1e-9
        # Without the lock the same ball is predicted again after t_lock.
        strike = _build(dataclasses.replace(params, lock_time=0.0))
        context = strike.CreateDefaultContext()
        _advance(strike, context, _start(strike, context, x0, seed))
        unlocked = strike.record(context)
        assert unlocked.predictions[-1][0] > t_lock + params.replan_period


def test_two_balls_on_one_system_match_fresh_systems() -> None:
    """Two balls run one after the other in one context (reset in between) give what each
    gives on a system of its own."""
    balls = _incoming(2)
    fresh = [_run_fresh(x0, seed) for seed, x0 in enumerate(balls)]
    strike = _build()
    context = strike.CreateDefaultContext()
    for seed, x0 in enumerate(balls):
        _advance(strike, context, _start(strike, context, x0, seed))
        assert _fingerprint(strike, context) == fresh[seed]
    assert fresh[0] != fresh[1]


def test_same_seed_same_samples_other_seed_other_samples() -> None:
    """The seed alone decides the camera's phase and noise: same seed, same ball, same result;
    another seed, other capture times."""
    x0 = _incoming(1)[0]
    a, b, c = _run_fresh(x0, 7), _run_fresh(x0, 7), _run_fresh(x0, 8)
    assert a == b
    assert a[0][0][0] != c[0][0][0]  # the first prediction's time follows the camera phase


def test_reference_is_the_ready_posture_before_the_first_plan() -> None:
    """Before any plan the reference output is the planner's ready posture at rest (21,)."""
    strike = _build()
    context = strike.CreateDefaultContext()
    reference = strike.GetOutputPort("reference").Eval(context)
    np.testing.assert_array_equal(reference, np.zeros(21))
    assert strike.current_plan(context) is None


def test_the_reference_follows_the_time_and_the_planning_state() -> None:
    """Evaluated again at the same time and state it is the same; a new time or a new planning
    state (even at the same time) gives the new reference, never the last one kept."""
    strike = _build()
    context = strike.CreateDefaultContext()
    port = strike.GetOutputPort("reference")

    def ramp(rate: float, t: float) -> np.ndarray:  # [q, q-dot, q-double-dot] of _plan(rate)
        return np.concatenate([np.full(7, rate * t), np.full(7, rate), np.zeros(7)])

    context.SetAbstractState(strike._planning_index, PlanningState(_plan(1.0, np.zeros(3), 1.0),
                                                                   0.0))
    context.SetTime(0.25)
    np.testing.assert_allclose(port.Eval(context), ramp(1.0, 0.25), atol=1e-12)
    np.testing.assert_allclose(port.Eval(context), ramp(1.0, 0.25), atol=1e-12)
    context.SetTime(0.5)
    np.testing.assert_allclose(port.Eval(context), ramp(1.0, 0.5), atol=1e-12)
    context.SetAbstractState(strike._planning_index, PlanningState(_plan(1.0, np.zeros(3), 2.0),
                                                                   0.0))
    np.testing.assert_allclose(port.Eval(context), ramp(2.0, 0.5), atol=1e-12)
    other = strike.CreateDefaultContext()  # another context at the same time: its own state
    other.SetTime(0.5)
    np.testing.assert_array_equal(port.Eval(other), np.zeros(21))


def test_a_plan_is_made_for_the_instant_it_takes_effect_and_one_at_a_time() -> None:
    """With a planning latency and an actuation delay, each plan of a capture at t is made for
    t + planning + actuation, and the planner (busy until then) starts no other before."""
    params = PlannerParams(replan_tolerance=0.0, replan_period=0.005, lock_time=0.0)
    latency = LatencyParams(planning=0.02, actuation=0.01)
    strike, record = _fly_one(params, _incoming(1)[0], 3, latency)
    calls = strike.planner.calls
    assert len(calls) >= 3
    predicted_at = [t for t, _ in record.predictions]
    planned_for = [t for t, _, _ in calls]
    np.testing.assert_allclose(planned_for, np.array(predicted_at[:len(planned_for)]) + 0.03,
                               atol=1e-12)
    # The next plan starts only once the last one took effect (20 ms, not the 5 ms period).
    assert np.all(np.diff(predicted_at) >= latency.planning - 1e-9)


def test_latency_fields_are_checked_by_name() -> None:
    with pytest.raises(ScenarioError,
                       match=r"LatencyParams\.planning: must be in \[0, 0.2\] s, got -0.01 s"):
        LatencyParams(planning=-0.01)
    with pytest.raises(ScenarioError, match=r"LatencyParams\.planning_mode: .*got 'wall'"):
        LatencyParams(planning_mode="wall")
