"""RoboCup SSL shooting experiment (paper §5.1): grid, success rule, determinism, PDM styles."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pingpong.exceptions import PingpongError
from pingpong.robocup import (
    DemoParams,
    ExperimentParams,
    FieldParams,
    GridError,
    Tolerances,
    check_path,
    fit_model,
    generate_demos,
    grid_point,
    grid_points,
    kick,
    load_demos,
    run_experiment,
    shooting_pose,
    start_pose,
)
from sadmp import minimum_jerk

SHOOT_DISTANCE = FieldParams().shoot_distance
CONTACT_DISTANCE = FieldParams().contact_distance


def _line_path(a: np.ndarray, b: np.ndarray, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Poses from a to b (3,) along a min-jerk straight line, ending at rest; dt = 0.005 s."""
    h = minimum_jerk(np.linspace(0.0, 1.0, n))
    pose = a + (b - a) * h[:, None]
    vel = np.gradient(pose, 0.005, axis=0)
    vel[-1] = 0.0
    return pose, vel


def test_grid_has_53_named_points_without_the_start() -> None:
    """The grid is 9 columns A–I × 6 rows 0–5; without the start E5 it has 53 points."""
    full = grid_points(include_start=True)
    names = [p.name for p in full]
    assert len(full) == 54
    assert names == [f"{c}{r}" for r in range(6) for c in "ABCDEFGHI"]
    pts = grid_points()
    assert len(pts) == 53 and "E5" not in {p.name for p in pts}
    assert len({tuple(p.position) for p in pts}) == 53
    assert np.allclose(grid_point("E5").position, start_pose()[:2])
    with pytest.raises(GridError, match="J9"):
        grid_point("J9")
    assert issubclass(GridError, PingpongError)


def test_shooting_pose_is_behind_the_ball_facing_the_target() -> None:
    """The pose lies on the line target → ball, SHOOT_DISTANCE behind the ball, facing it."""
    ball = grid_point("B1").position
    pose = shooting_pose(ball)
    assert np.linalg.norm(pose[:2] - ball) == pytest.approx(SHOOT_DISTANCE)
    facing = np.array([math.cos(pose[2]), math.sin(pose[2])])
    assert np.allclose((ball - pose[:2]) / SHOOT_DISTANCE, facing)
    assert SHOOT_DISTANCE > CONTACT_DISTANCE


def test_clean_path_to_the_pose_succeeds_and_kicks_score() -> None:
    """A path that comes in along the shooting line and stops at the pose is a success."""
    ball = grid_point("E2").position
    goal = shooting_pose(ball)
    pose, vel = _line_path(start_pose(), goal)
    out = check_path(pose, vel, ball)
    assert out.success and out.reason == "ok" and out.min_clearance > 0
    assert kick(pose[-1], ball, np.random.default_rng(0), 10) == 10


def test_path_through_the_ball_fails() -> None:
    """A path that passes over the ball on its way to the pose fails as touched_ball."""
    ball = grid_point("D5").position  # next to the start: the straight line clips the ball
    goal = shooting_pose(ball)
    via = np.array([ball[0] + 0.02, ball[1] - 0.02, goal[2]])
    p1, v1 = _line_path(start_pose(), via, 200)
    p2, v2 = _line_path(via, goal, 200)
    out = check_path(np.vstack([p1, p2]), np.vstack([v1, v2]), ball)
    assert not out.success and out.reason == "touched_ball" and out.min_clearance < 0


def test_wrong_heading_fails() -> None:
    """Reaching the pose position with a heading 10° off (tolerance 5°) fails."""
    ball = grid_point("E2").position
    goal = shooting_pose(ball) + np.array([0.0, 0.0, math.radians(10.0)])
    pose, vel = _line_path(start_pose(), goal)
    out = check_path(pose, vel, ball, Tolerances(heading_deg=5.0))
    assert out.reason == "missed_heading" and out.heading_error_deg == pytest.approx(10.0)


def test_kick_away_from_the_goal_never_scores() -> None:
    """A robot facing away from the goal scores 0; kicks are seeded (same seed, same count)."""
    ball = grid_point("E2").position
    pose = shooting_pose(ball)
    away = pose + np.array([0.0, 0.0, math.pi])
    assert kick(away, ball, np.random.default_rng(1), 10) == 0
    tilted = pose + np.array([0.0, 0.0, math.radians(12.0)])
    a = kick(tilted, ball, np.random.default_rng(5), 50)
    assert a == kick(tilted, ball, np.random.default_rng(5), 50)


def test_bundled_data_is_the_seeded_generator_output() -> None:
    """scenarios/robocup/demos.json equals generate_demos(DemoParams(seed=2014)) to 1e-6."""
    stored, fresh = load_demos(), generate_demos(DemoParams(seed=2014))
    assert len(stored) == 20
    for a, b in zip(stored, fresh, strict=True):
        assert a.ball == b.ball and a.t.shape == b.t.shape
        assert np.allclose(a.x, b.x, atol=1e-6) and np.allclose(a.t, b.t, atol=1e-6)
        assert np.all(np.abs(np.diff(a.x[:, 2])) < 0.2)  # heading continuous (unwrapped)


def test_pdm_finds_the_two_demonstrated_styles_without_labels() -> None:
    """k-means in PCA space groups the 20 demos exactly by their ball (B1 vs H4)."""
    demos = load_demos()
    model = fit_model(demos)
    labels = model.pdm_.labels_
    balls = np.array([d.ball for d in demos])
    for ball in ("B1", "H4"):
        assert len(set(labels[balls == ball])) == 1
    assert labels[balls == "B1"][0] != labels[balls == "H4"][0]


def test_reduced_experiment_is_deterministic() -> None:
    """Same seed → byte-identical JSON summary on the reduced grid."""
    demos = load_demos()
    params = ExperimentParams(seed=3, shots=10, grid="reduced")
    a = run_experiment(demos, params).summary
    b = run_experiment(demos, params).summary
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert set(a["methods"]) == {"sadmp", "nearest"}
    assert len(a["methods"]["sadmp"]["points"]) == 11
    for info in a["methods"].values():
        assert all(0 <= p["score"] <= 10 for p in info["points"].values())
