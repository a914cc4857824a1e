"""Placement found for you, and errors that say what to change.

`pingpong place` (`pingpong.robot.place_robot`) searches the base pose and paddle mount of a
catalogue arm; an arm placed where it cannot strike is told which field to change, which way.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.common.schema import Transform

from pingpong.ball import load_ball_states
from pingpong.exceptions import ModelError, UnreachablePoseError
from pingpong.robot import (
    SWEEP_NORMAL_W,
    ArmKinematics,
    Face,
    UnreachableStrokeError,
    ball_targets,
    feasible_stroke,
    humanoid,
    place_robot,
    placement_advice,
)
from pingpong.scenario import REPO_ROOT, load_scenario

ARMS = Path(__file__).parent / "data" / "arms"
CATALOGUE = ARMS / "arms.yaml"
RALLIES = REPO_ROOT / "scenarios" / "data" / "rallies_subset.json"
SERVES = REPO_ROOT / "scenarios" / "data" / "serves.json"


@pytest.fixture(scope="module")
def iiwa():
    """The catalogue's KUKA iiwa section, as placed in tests/data/arms/arms.yaml."""
    return load_scenario("kuka_iiwa", CATALOGUE, describe=False).robot


def _moved(spec, p_WB):
    out = dataclasses.replace(spec)
    out.X_WB = Transform()
    out.X_WB.translation = p_WB
    return out


def test_place_is_seeded_and_covers_most_balls(iiwa) -> None:
    """The same seed gives the same placement; on 12 rally balls it covers at least half of
    the legal ones (a reach map of 3000 joint samples)."""
    states = load_ball_states(RALLIES)[:12]
    a = place_robot(_moved(iiwa, [0.0, -4.0, 0.0]), states, seed=3, n_samples=3000)
    b = place_robot(_moved(iiwa, [0.0, -4.0, 0.0]), states, seed=3, n_samples=3000)
    assert a.yaml() == b.yaml() and a.covered == b.covered
    assert a.legal > 6 and a.covered >= a.legal / 2
    assert a.spec.X_WB.GetDeterministicValue().translation()[1] < -1.37  # behind the table


def test_place_checks_its_best_placements_in_turn(iiwa) -> None:
    """A placement the check refuses is passed over for the next best of the fine grid (no
    more balls covered than the first); when the check refuses them all, the error names
    how many were tried and the last reason."""
    states = load_ball_states(RALLIES)[:12]
    spec = _moved(iiwa, [0.0, -4.0, 0.0])
    best = place_robot(spec, states, seed=3, n_samples=3000)
    checked = []

    def refuse_the_first(placed) -> str | None:
        checked.append(placed.X_WB.GetDeterministicValue().GetAsMatrix34())
        return "refused by the test" if len(checked) == 1 else None

    second = place_robot(spec, states, seed=3, n_samples=3000, accept=refuse_the_first)
    assert len(checked) == 2
    np.testing.assert_array_equal(checked[0], best.spec.X_WB.GetDeterministicValue()
                                  .GetAsMatrix34())
    assert second.yaml() != best.yaml() and second.covered <= best.covered
    with pytest.raises(ModelError, match="none of the 3 placements .* refused by the test"):
        place_robot(spec, states, seed=3, n_samples=3000, accept=lambda _: "refused by the test",
                    tries=3)


@pytest.mark.parametrize("name", ["kuka_iiwa", "franka_panda", "xarm7", "kinova_gen3"])
def test_catalogue_placement_reaches_a_serve(name: str) -> None:
    """Placed as in arms.yaml, each catalogue arm's full IK (joint limits, clearance to the
    table) reaches a point of a bundled serve's flight with the returning face normal."""
    spec = load_scenario(name, CATALOGUE, describe=False).robot
    kin = ArmKinematics(robot=spec, posture=np.zeros(7), seeds=(np.full(7, 0.3),))
    targets, _ = ball_targets(load_ball_states(SERVES))
    reached = 0
    for target in targets[:4]:
        for row in target[::2]:
            for face in (Face.FOREHAND, Face.BACKHAND):
                try:
                    kin.solve_pose(row[0:3], row[3:6], face)
                    reached += 1
                    break
                except UnreachablePoseError:
                    continue
            if reached:
                break
        if reached:
            break
    assert reached


@pytest.mark.parametrize("p_WB,way", [([0.2, -3.5, -0.48], "too far"),
                                      ([0.2, -1.8, -2.5], "too low")])
def test_unreachable_stroke_names_the_field_and_the_way(iiwa, p_WB, way) -> None:
    """A stroke no draw can make fails naming robot.X_WB, which way the arm is short, by how
    much, and suggesting pingpong place (not only a knot index)."""
    spec = _moved(iiwa, p_WB)
    kin = ArmKinematics(robot=spec, posture=np.zeros(7), seeds=(np.zeros(7),))
    robot = dataclasses.replace(humanoid(), spec=spec, posture=np.zeros(7))
    with pytest.raises(UnreachableStrokeError) as err:
        feasible_stroke(kin, "forehand", Face.FOREHAND, np.zeros(7),
                        np.random.default_rng(0), robot, max_draws=2)
    text = str(err.value)
    assert "robot.X_WB" in text and way in text and "pingpong place" in text
    assert "short (move the base by about" in text
    assert way in placement_advice(kin, np.array([0.2, -1.5, 0.3]), SWEEP_NORMAL_W,
                                   Face.FOREHAND)


@pytest.mark.slow
def test_place_command_prints_a_robot_section(tmp_path: Path) -> None:
    """``pingpong place`` exits 0 and prints a robot: section that loads as the scenario's
    robot (its X_WB and X_FH replaced), with the coverage on a comment line."""
    out = subprocess.run([sys.executable, "-m", "pingpong.cli", "place", str(CATALOGUE),
                          "--scenario-name", "kuka_iiwa", "--count", "6",
                          "--samples", "2000"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    first, rest = out.stdout.split("\n", 1)
    assert first.startswith("# covers ") and "legal balls" in first
    section = yaml.safe_load(rest.replace("!Rpy", ""))["robot"]
    assert set(section) >= {"model", "base_frame", "X_WB", "paddle_frame", "X_FH"}
    assert len(section["X_WB"]["translation"]) == 3


def test_placement_covers_a_ball_only_where_the_arm_is_fast_enough() -> None:
    """A reach sample at a ball's striking point with its returning normal covers the ball
    when the blade's fastest speed along that normal there is at least the paddle speed the
    return needs (the racket law's, column 6 of `ball_targets`: rally balls need a block,
    well under the designed strokes' 3 m/s), and not when it is slower; either face."""
    from pingpong.robot._place import _Scorer

    targets, legal = ball_targets(load_ball_states(RALLIES)[:6])
    assert legal == len(targets) and legal >= 4
    need = np.concatenate([t[:, 6] for t in targets])
    assert np.all(need >= 0.0) and np.median(need) < 1.5
    row = targets[0][len(targets[0]) // 2]
    for sign in (1.0, -1.0):
        p, n = row[None, 0:3], sign * row[None, 3:6]
        fast = _Scorer({"m": (p, n, np.array([row[6] * 2.0 + 0.3]))}, targets)
        slow = _Scorer({"m": (p, n, np.array([row[6] * 0.5]))}, targets)
        assert fast("m", np.zeros((1, 3)), 0.0)[0, 0] >= 1
        assert slow("m", np.zeros((1, 3)), 0.0)[0, 0] == 0


def test_placement_yaml_keeps_the_sections_own_fields() -> None:
    """The printed robot: section carries the fields the user wrote beside the placement
    (the Kinova's velocity_limits, the Panda's fix_inertia), so that it loads as it was."""
    from pingpong.robot import Placement

    for name, text in (("kinova_gen3", "  velocity_limits: {Actuator1: 1.3963, "),
                       ("franka_panda", "  fix_inertia: true")):
        spec = load_scenario(name, CATALOGUE, describe=False).robot
        out = Placement(spec, 1, 2, 3, [0.0, 0.0, 0.0]).yaml()
        assert text in out
        section = yaml.safe_load(out.replace("!Rpy", ""))["robot"]
        assert section.get("velocity_limits", {}) == spec.velocity_limits
