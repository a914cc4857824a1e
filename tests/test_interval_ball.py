"""The ball outside the diagram (`IntervalBall`) gives the results of the ball in it, bit for bit.

`StrikeSimulation` without Meshcat runs the robot alone from one camera capture to the next (its
reference played back by a delay line) and advances the ball after each interval; with
``ball_in_diagram=True`` the `BallSystem` is in the diagram, the strike system's per-step event
takes the captures and the simulator's monitor ends the run. Every `BallResult` field (the
wall-clock latencies aside) must be the same, for balls that are hit, that miss the table, and
with planning and actuation latency (pending plans and the delay line).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pingpong.evaluation import BallResult, StrikeSimulation, balls_for
from pingpong.exceptions import PingpongError
from pingpong.scenario import load_scenario
from pingpong.strike import StrikeSystem


def _same(a: BallResult, b: BallResult) -> list[str]:
    """The fields (wall-clock latencies aside) in which two results differ."""
    differ = []
    for field in dataclasses.fields(a):
        if field.name == "planning_latency_s":
            continue
        va, vb = getattr(a, field.name), getattr(b, field.name)
        if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
            if np.shape(va) != np.shape(vb) or np.asarray(va).tobytes() != np.asarray(
                    vb).tobytes():
                differ.append(field.name)
        elif va != vb:
            differ.append(field.name)
    return differ


@pytest.mark.parametrize(("name", "indices"), [("rally", (0, 1, 5)), ("rally_latency20", (0,))])
def test_interval_ball_gives_the_diagram_ball_results(strike_model, name: str,
                                                      indices: tuple[int, ...]) -> None:
    scenario = load_scenario(name)
    balls = balls_for(scenario, count=max(indices) + 1)
    inside = StrikeSimulation(scenario, strike_model, ball_in_diagram=True)
    outside = StrikeSimulation(scenario, strike_model)
    assert outside.ball is None and outside.interval is not None
    assert inside.interval is None and inside.ball is not None
    for i in indices:
        ball_id, state = balls[i]
        a = inside.run(ball_id, state, scenario.random_seed + i)
        b = outside.run(ball_id, state, scenario.random_seed + i)
        assert a.t_log.size > 100
        # The plant steps at n dt exactly (`ReferencePlayback` holds the reference there).
        dt = scenario.simulation.time_step
        assert a.t_log.tobytes() == (np.arange(a.t_log.size, dtype=float) * dt).tobytes()
        assert _same(a, b) == [], (ball_id, _same(a, b))
        assert a.hit, ball_id  # these balls are hit (the contact path is compared)


def test_a_ball_off_the_table_ends_at_the_same_step(strike_model) -> None:
    """A ball wide of the table: the run ends when it reaches the floor, in both modes."""
    scenario = load_scenario("rally")
    ball_id, state = balls_for(scenario, count=1)[0]
    state = dict(state, pos_x=state["pos_x"] + 2.5)  # far to the side: it misses the table
    inside = StrikeSimulation(scenario, strike_model, ball_in_diagram=True)
    outside = StrikeSimulation(scenario, strike_model)
    a = inside.run(ball_id, state, 3)
    b = outside.run(ball_id, state, 3)
    assert not a.hit and a.t_contact is None
    assert a.t_log[-1] < scenario.simulation.max_time - 0.01  # ended early, by the monitor
    assert _same(a, b) == []
    assert outside.interval.reason == "ball stopped (floor)"


def test_strike_system_refuses_an_unknown_capture_mode(strike_model) -> None:
    scenario = load_scenario("rally")
    sim = StrikeSimulation(scenario, strike_model)
    with pytest.raises(PingpongError, match="captures must be 'per_step' or 'external'.*'each'"):
        StrikeSystem(sim.strike.planner, scenario.camera, scenario.estimator, captures="each")
