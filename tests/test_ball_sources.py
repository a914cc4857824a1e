"""Ball sources: recorded states, the seeded launcher, and flights through the paper's points."""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import numpy as np
import pytest

from pingpong.ball import (
    DEFAULT_SUBSET,
    PAPER_NEW_POINTS,
    STATE_KEYS,
    launcher_balls,
    load_ball_states,
    paper_point_balls,
    rollout,
)
from pingpong.evaluation import balls_for
from pingpong.robot import PAPER_STRIKING_POINTS_R, p_W_from_R, paper_striking_points_W
from pingpong.scenario import ScenarioError, load_scenario


def _segment_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Smallest distance from point q to the polyline p (T, 3)."""
    a, b = p[:-1], p[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                                1e-18), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - q, axis=1)))


def test_file_source_counts_first_and_skips_outgoing(caplog: pytest.LogCaptureFixture) -> None:
    """kind file: count and first select records; outgoing ones (vel_y >= 0) are skipped, logged."""
    scenario = load_scenario("rally")
    records = load_ball_states(DEFAULT_SUBSET)
    with caplog.at_level(logging.INFO, logger="pingpong"):
        balls = balls_for(scenario, count=20)
    incoming = [r for r in records if r["vel_y"] < 0.0][:20]
    assert [b[0] for b in balls] == [str(r["id"]) for r in incoming]
    n_skipped = sum(r["vel_y"] >= 0 for r in records[: records.index(incoming[-1]) + 1])
    assert n_skipped > 0
    assert f"skipped {n_skipped} records" in caplog.text
    assert all(set(STATE_KEYS) <= set(state) for _, state in balls)


def test_override_file_replaces_the_source(tmp_path: Path) -> None:
    """--balls: a rally-format file replaces even a generated source; count 0 takes all."""
    records = load_ball_states(DEFAULT_SUBSET)[:5]
    path = tmp_path / "states.json"
    path.write_text(json.dumps(records))
    balls = balls_for(load_scenario("launcher"), override_file=path, count=0)
    assert [b[0] for b in balls] == [str(r["id"]) for r in records if r["vel_y"] < 0]


def test_launcher_balls_really_bounce_in_the_stated_region() -> None:
    """Each launcher ball's first true bounce is the drawn one, inside the stated ranges."""
    scenario = load_scenario("launcher")
    lp = scenario.balls
    six = dataclasses.replace(lp, count=6)
    for ball in launcher_balls(six, scenario.ball, scenario.random_seed):
        x0 = np.array([ball.state[k] for k in STATE_KEYS])
        assert np.all(x0[0:3] >= np.array(lp.p_min) - 1e-12)
        assert np.all(x0[0:3] <= np.array(lp.p_max) + 1e-12)
        assert np.all(np.abs(x0[6:9]) <= lp.spin_max)
        _, _, bounces = rollout(ball.state, ball.t_target + 0.05, 0.001, scenario.ball)
        t_b, p_b = bounces[0]
        assert lp.flight_time_min <= t_b <= lp.flight_time_max + 2e-3
        assert abs(t_b - ball.t_target) < 2e-3
        assert np.linalg.norm(p_b - ball.p_W_target) < 5e-3
        assert lp.bounce_min[0] - 5e-3 <= p_b[0] <= lp.bounce_max[0] + 5e-3
        assert lp.bounce_min[1] - 5e-3 <= p_b[1] <= lp.bounce_max[1] + 5e-3


def test_paper_point_balls_pass_the_three_points() -> None:
    """paper_points: one bounce on the robot's half, then the true flight passes each new point
    within 2 mm, near the apex or on the way down; count cycles through the three points."""
    scenario = load_scenario("paper_table_tennis")
    balls = paper_point_balls(dataclasses.replace(scenario.balls, count=3),
                              paper_striking_points_W(),
                              scenario.ball, scenario.random_seed)
    for ball, name in zip(balls, PAPER_NEW_POINTS, strict=True):
        p_WS = p_W_from_R(PAPER_STRIKING_POINTS_R[name])
        np.testing.assert_allclose(ball.p_W_target, p_WS)
        t, p, bounces = rollout(ball.state, ball.t_target + 0.02, 0.0005, scenario.ball)
        assert _segment_distance(p, p_WS) < 2e-3
        before = [b for b in bounces if b[0] < ball.t_target]
        assert len(before) == 1 and -1.37 < before[0][1][1] < 0.0
        k = int(np.searchsorted(t, ball.t_target))
        v_z = (p[k + 1, 2] - p[k - 1, 2]) / (t[k + 1] - t[k - 1])
        assert v_z < 0.3  # at the apex or descending (m/s)
        assert ball.state["vel_y"] < 0.0 and ball.state["pos_y"] > 0.0


def test_generated_balls_follow_the_seed() -> None:
    """Same seed, same balls; another seed, other balls."""
    scenario = load_scenario("launcher")
    a = balls_for(scenario, count=3)
    assert a == balls_for(scenario, count=3)
    scenario.random_seed += 1
    assert a != balls_for(scenario, count=3)


def test_generated_source_needs_a_count() -> None:
    """A launcher with count 0 is refused, naming the field."""
    with pytest.raises(ScenarioError, match="balls.count"):
        balls_for(load_scenario("launcher"), count=0)
