"""The robot's body: a stepping humanoid side-steps to a wide ball; another arm runs unchanged."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from pingpong.ball import DEFAULT_SUBSET, load_ball_states
from pingpong.evaluation import load_strike_model, reachability, run_ball
from pingpong.learning import load_demonstrations, robot_demonstrations
from pingpong.robot import Face, RobotLayout, RobotSpec, describe_robot, humanoid
from pingpong.scenario import load_scenario

WIDE_BALL = "3560"  # bounces at x = -0.62 m and leaves the table's left side


def _ball(ball_id: str) -> dict:
    return next(r for r in load_ball_states(DEFAULT_SUBSET) if str(r["id"]) == ball_id)


@pytest.fixture(scope="module")
def stepping_run(strike_model):
    """The wide ball against the stepping humanoid of the ``rally`` scenario."""
    scenario = load_scenario("rally")
    return scenario, run_ball(scenario, strike_model, 0, WIDE_BALL, _ball(WIDE_BALL))


def test_the_stepping_humanoid_side_steps_to_a_wide_ball_and_returns_it(stepping_run) -> None:
    """It steps left past the fixed arm's reach, within the axes' limits, and returns the ball."""
    scenario, out = stepping_run
    res, rec = out.result, out.record
    step = scenario.robot.stepping
    assert rec["reachable"] and rec["legal"]
    assert res.hit and res.returned, res.skipped_reason
    assert res.stance[0] < -0.5  # to the left, across the table
    assert step.x_range[0] - 1e-9 <= res.stance[0] and step.y_range[0] - 1e-9 <= res.stance[1]
    # The base arrived: its logged offset ends at the stance (the controller tracks it).
    np.testing.assert_allclose(res.base_log[-1], res.stance, atol=0.01)
    assert res.peak_base_speed <= np.hypot(step.v_max_x, step.v_max_y) * 1.05
    assert res.base_travel_m >= abs(res.stance[0])
    assert res.peak_torque_ratio <= 1.0 + 1e-9  # applied forces and torques within the limits


def test_the_fixed_humanoid_cannot_reach_the_wide_ball(stepping_run) -> None:
    """On the fixed plane the same ball is out of reach (the reason says where) and missed."""
    scenario = load_scenario("rally_fixed")
    reach = reachability(_ball(WIDE_BALL), scenario)
    assert not reach.reachable and "outside the box at x" in reach.reason
    flight = load_scenario("rally")
    fixed_on_flight = reachability(_ball(WIDE_BALL), flight, humanoid())
    assert not fixed_on_flight.reachable and fixed_on_flight.reason == "wide"


def test_an_explicit_humanoid_section_is_the_humanoid() -> None:
    """Naming the humanoid's own joints and frames changes nothing (no derivation)."""
    spec = RobotSpec(arm_joints=["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
                                 "wrist_yaw", "wrist_pitch", "wrist_roll"])
    assert spec.is_humanoid() and describe_robot(spec).key == "humanoid"


@pytest.fixture(scope="module")
def industrial(tmp_path_factory):
    """The industrial arm's scenario, its description derived into a fresh cache folder."""
    cache = tmp_path_factory.mktemp("robot_cache")
    old = os.environ.get("PINGPONG_CACHE_DIR")
    os.environ["PINGPONG_CACHE_DIR"] = str(cache)
    try:
        scenario = load_scenario("rally_industrial")  # derives (IK sweep) on load
        yield scenario, describe_robot(scenario.robot), cache
    finally:
        if old is None:
            os.environ.pop("PINGPONG_CACHE_DIR")
        else:
            os.environ["PINGPONG_CACHE_DIR"] = old


def test_another_arm_gets_a_derived_description_cached_per_model(industrial) -> None:
    """Its workspace, comfortable points and ready pose are derived and cached as JSON."""
    scenario, robot, cache = industrial
    assert robot.key != "humanoid" and robot.name == "industrial_arm"
    files = list((cache / "robots").glob("*.json"))
    assert [f.stem for f in files] == [robot.key]
    data = json.loads(files[0].read_text())
    assert data["workspace"]["x_W"][1] - data["workspace"]["x_W"][0] > 0.8
    # The forehand point lies right of the backhand point, both inside the box.
    assert robot.comfort[Face.FOREHAND][0] > robot.comfort[Face.BACKHAND][0]
    for p in robot.comfort.values():
        assert robot.workspace.margin(p) >= 0.0
    assert describe_robot(scenario.robot).key == robot.key  # read back from the cache
    assert robot.posture.shape == (7,) and np.all(np.isfinite(robot.posture))


def test_the_cached_description_is_keyed_on_the_stroke_design(industrial, monkeypatch) -> None:
    """A change of the designed strokes (here their most slowing) gives the robot another key,
    so its description and demonstrations are derived again, not read from the cache."""
    from pingpong.robot import _derive, _strokes

    scenario, robot, _ = industrial
    model_file = _derive.resolve_model(_derive._package_parser(), scenario.robot)
    assert _derive._key(scenario.robot, model_file) == robot.key
    monkeypatch.setattr(_strokes, "MAX_TIME_SCALE", _strokes.MAX_TIME_SCALE / 2)
    assert _derive._key(scenario.robot, model_file) != robot.key


def test_another_arm_strikes_with_its_own_demonstrations(industrial) -> None:
    """Its strokes are generated from its kinematics; a ball of the rally set is returned."""
    scenario, robot, _ = industrial
    path = robot_demonstrations(robot)
    demos = load_demonstrations(path)
    assert len(demos) == 20 and Path(path).parent.name == "demonstrations"
    start = np.array([d.p_WP[0] for d in demos])
    np.testing.assert_allclose(start, np.tile(robot.ready_p_WP, (20, 1)), atol=0.01)
    model = load_strike_model(scenario)
    out = run_ball(scenario, model, 0, "2739", _ball("2739"))
    assert out.record["reachable"] and out.result.hit and out.result.returned


@pytest.mark.parametrize("layout", [
    RobotLayout(7, np.arange(7), np.zeros(0, dtype=int)),
    RobotLayout(9, np.arange(2, 9), np.array([0, 1])),
    RobotLayout(11, np.array([2, 5, 6, 7, 8, 9, 10]), np.array([0, 1]), np.array([3, 4])),
])
def test_the_plant_reference_puts_each_part_at_its_coordinates(layout: RobotLayout) -> None:
    """compose: block k (q, v, v-dot) holds the arm's k-th seven at the arm's indices, the
    base's k-th pair at the base's, the lean's k-th value at the waist and its negative at
    the girdle; without a base reference the base and lean rest at zero."""
    rng = np.random.default_rng(3)
    arm, base = rng.normal(size=21), rng.normal(size=9)
    for base_ref in (base[:6 + 3 * bool(layout.lean.size)], None):
        out = layout.compose(arm, base_ref).reshape(3, layout.n)
        for k in range(3):
            np.testing.assert_array_equal(out[k, layout.arm], arm[7 * k:7 * k + 7])
            want_base = np.zeros(2) if base_ref is None else base[2 * k:2 * k + 2]
            if layout.base.size:
                np.testing.assert_array_equal(out[k, layout.base], want_base)
            if layout.lean.size:
                waist = 0.0 if base_ref is None else base[6 + k]
                np.testing.assert_array_equal(out[k, layout.lean], [waist, -waist])
        assert np.count_nonzero(out) <= 3 * (7 + layout.base.size + layout.lean.size)
