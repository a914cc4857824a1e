"""RoboCup SSL experiment: per-trial execution noise makes the scores graded, seeded, honest."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pingpong.robocup import (
    METHODS,
    ExecutionParams,
    ExperimentParams,
    FieldParams,
    grid_point,
    kick_margins,
    load_demos,
    run_experiment,
    run_trials,
    shooting_pose,
    start_pose,
)
from sadmp import minimum_jerk

SHOTS = 10


@pytest.fixture(scope="module")
def demos() -> list:
    return load_demos()


@pytest.fixture(scope="module")
def full(demos: list) -> dict[int, dict]:
    """Full-grid summaries for seeds 0 and 1 (the default parameters)."""
    return {seed: run_experiment(demos, ExperimentParams(seed=seed)).summary for seed in (0, 1)}


def _scores(summary: dict, method: str) -> dict[str, int]:
    return {k: v["score"] for k, v in summary["methods"][method]["points"].items()}


def _approach(ball: np.ndarray, stop_short: float, n: int = 600) -> tuple[np.ndarray, ...]:
    """A min-jerk straight run from the start to ``stop_short`` metres past the pose, dt 5 ms."""
    goal = shooting_pose(ball)
    u = np.array([math.cos(goal[2]), math.sin(goal[2]), 0.0])
    end = goal + stop_short * u
    t = 0.005 * np.arange(n)
    pose = start_pose() + (end - start_pose()) * minimum_jerk(t / t[-1])[:, None]
    vel = np.gradient(pose, 0.005, axis=0)
    return t, pose, vel


def test_same_seed_gives_the_same_full_grid_result(demos: list, full: dict) -> None:
    """The whole summary, per-trial values included, is reproduced byte for byte (strict JSON)."""
    again = run_experiment(demos, ExperimentParams(seed=0)).summary
    a = json.dumps(full[0], sort_keys=True, allow_nan=False)
    assert a == json.dumps(again, sort_keys=True, allow_nan=False)


def test_a_different_seed_changes_at_least_one_score(full: dict) -> None:
    """The seed drives the trials: seeds 0 and 1 differ at some grid point (either method)."""
    changed = [(m, k) for m in METHODS for k, v in _scores(full[0], m).items()
               if _scores(full[1], m)[k] != v]
    assert changed


def test_sadmp_scores_are_graded(full: dict) -> None:
    """At least one grid point scores strictly between 0 and 10 for SADMP, on both seeds."""
    for summary in full.values():
        scores = _scores(summary, "sadmp")
        assert any(0 < s < SHOTS for s in scores.values())
        assert summary["methods"]["sadmp"]["n_graded_points"] == sum(
            0 < s < SHOTS for s in scores.values())


def test_sadmp_scores_at_least_the_nearest_goal_baseline(full: dict) -> None:
    """Measured: SADMP ≈ 95 %, nearest ≈ 79 % (seeds 0–19); asserted per seed here."""
    for summary in full.values():
        m = summary["methods"]
        assert m["sadmp"]["mean_score_percent"] >= m["nearest"]["mean_score_percent"]


def test_per_point_spread_is_reported(full: dict) -> None:
    """Every point has its binomial std, outcome counts and one value per trial."""
    info = full[0]["methods"]["sadmp"]
    assert sum(info["score_histogram"]) == info["n_points"] == 53
    assert 0 < info["standard_error_percent"] < 5
    for rec in info["points"].values():
        k = rec["score"]
        assert rec["score_std"] == pytest.approx(math.sqrt(SHOTS * k / SHOTS * (1 - k / SHOTS)),
                                                 abs=1e-6)
        assert sum(rec["trials"].values()) == SHOTS == len(rec["trial_outcomes"])
        assert rec["trials"].get("goal", 0) == k
        assert len(rec["trial_kick_margins_m"]) == len(rec["trial_min_clearances_m"]) == SHOTS
        kicked = [o in ("goal", "wide") for o in rec["trial_outcomes"]]
        assert [v is not None for v in rec["trial_kick_margins_m"]] == kicked


def test_without_noise_every_point_is_all_or_nothing(demos: list) -> None:
    """Zero execution noise gives back the deterministic rule: every score is 0 or 10."""
    quiet = ExecutionParams(final_position_sigma=0.0, final_heading_sigma_deg=0.0,
                            tracking_gain=0.0, tracking_heading_gain=0.0, kick_sigma_deg=0.0)
    s = run_experiment(demos, ExperimentParams(grid="reduced", execution=quiet)).summary
    for info in s["methods"].values():
        for rec in info["points"].values():
            assert rec["score"] == (SHOTS if rec["reason"] == "ok" else 0)


def test_a_close_path_touches_the_ball_in_some_trials_only() -> None:
    """A path ending 13 mm past the pose (2 mm clearance) touches in some trials, not all."""
    ball = grid_point("E2").position
    t, pose, vel = _approach(ball, 0.013)
    trials = run_trials(t, pose, vel, float(t[-1]), ball, np.random.default_rng(4), 40)
    touched = trials.outcome == "touched_ball"
    assert 0 < touched.sum() < 40
    assert np.all(trials.min_clearance[touched] < 0) and np.all(trials.min_clearance[~touched]
                                                                >= 0)
    again = run_trials(t, pose, vel, float(t[-1]), ball, np.random.default_rng(4), 40)
    assert np.array_equal(trials.outcome, again.outcome)


def test_kick_noise_decides_near_the_post() -> None:
    """From A0 (5° inside the far post) a 2.5° kick noise sends some balls wide, not all."""
    ball = grid_point("A0").position
    pose = np.repeat(shooting_pose(ball)[None], 2000, axis=0)
    eps = np.random.default_rng(0).normal(0.0, math.radians(2.5), 2000)
    margins = kick_margins(pose, ball, eps)
    assert 10 < np.count_nonzero(margins < 0) < 100  # P(ε > 5°) = P(z > 2) ≈ 2.3 %
    assert np.all(kick_margins(pose, ball, np.zeros(2000)) > 0)
    half = FieldParams().goal_width / 2 - FieldParams().ball_radius
    assert np.all(margins <= half)
