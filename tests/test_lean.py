"""The lean: the humanoid's trunk leans over the table for short balls, its arm's mount level."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pingpong import data_path
from pingpong.ball import BallParams, simulate, state_from_record
from pingpong.exceptions import ModelError
from pingpong.perception import PredictorParams
from pingpong.robot import (
    ArmKinematics,
    Face,
    RobotSpec,
    SteppingParams,
    humanoid,
    lean_geometry,
)
from pingpong.strike import choose_strike_point, stance_motion

LEAN = SteppingParams(lean_range_deg=[0.0, 30.0])
SHORT_SERVE = 5509  # bounces on the robot's half at y = -0.45 m, again at y = -1.18 m
INDUSTRIAL = "package://pingpong_models/industrial/industrial_arm.urdf"


def _serve(serve_id: int) -> np.ndarray:
    serves = json.loads((data_path("scenarios") / "data" / "serves.json").read_text())
    return state_from_record(next(r for r in serves if r["id"] == serve_id))


@pytest.fixture(scope="module")
def leaning() -> RobotSpec:
    return RobotSpec(base="stepping", stepping=LEAN)


def test_the_humanoid_leans_its_mount_forward_and_down(leaning: RobotSpec) -> None:
    """h = 0.58 m above the waist, forward = +y of W: 30 deg move it 0.29 m forward, 0.078 down."""
    lean = lean_geometry(leaning)
    assert lean is not None and lean.height == pytest.approx(0.58)
    np.testing.assert_allclose(lean.forward_W, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(lean.offset_W(np.deg2rad(30.0)),
                               [0.0, 0.29, -0.58 * (1.0 - np.cos(np.deg2rad(30.0)))], atol=1e-9)
    assert lean_geometry(RobotSpec(base="stepping")) is None  # off by default
    assert lean_geometry(RobotSpec(stepping=LEAN)) is None  # a fixed base never leans


def test_leaning_moves_the_paddle_by_the_mount_offset_only(leaning: RobotSpec) -> None:
    """At a lean the girdle holds the arm level: the paddle's pose in W is the nominal pose
    moved by the stance and the mount's offset, whatever the arm's angles."""
    kin = ArmKinematics(robot=leaning)
    assert kin.layout.lean.size == 2
    rng = np.random.default_rng(3)
    lo, hi = kin.limits.lower, kin.limits.upper
    for theta in (0.2, 0.5):
        kin.set_stance(np.array([0.1, 0.3]), theta)
        for _ in range(5):
            q = lo + rng.random(7) * (hi - lo)
            X_nominal = kin.forward_kinematics(q)
            kin.plant.SetPositions(kin._plant_context, kin._full(q))
            X_W = kin.plant.CalcRelativeTransform(kin._plant_context, kin.world_frame,
                                                  kin.paddle_frame)
            np.testing.assert_allclose(X_W.translation(),
                                       X_nominal.translation() + kin.mount_offset_W, atol=1e-12)
            np.testing.assert_allclose(X_W.rotation().matrix(), X_nominal.rotation().matrix(),
                                       atol=1e-12)


def test_the_lean_takes_what_the_step_leaves_forward() -> None:
    """A stance beyond the step's range leans within its range by the deadline; one within
    it stands upright."""
    lean = lean_geometry(RobotSpec(base="stepping", stepping=LEAN))
    step = LEAN
    far = stance_motion(step, 0.0, np.zeros(6), np.array([0.0, 0.5]), 0.6, lean)
    assert far.stance[1] == pytest.approx(0.3)
    assert far.lean_angle == pytest.approx(np.arcsin(0.2 / 0.58), abs=1e-6)
    assert far.t_arrive <= 0.6 + 1e-9
    assert far.offset_W[1] == pytest.approx(0.5, abs=1e-6)
    assert far.reference(0.6)[6:].tolist() == pytest.approx([far.lean_angle, 0.0, 0.0])
    near = stance_motion(step, 0.0, np.zeros(6), np.array([0.0, 0.2]), 0.6, lean)
    assert near.lean_angle == 0.0 and near.offset_W[2] == 0.0
    beyond = stance_motion(step, 0.0, np.zeros(6), np.array([0.0, 1.5]), 0.6, lean)
    assert beyond.lean_angle == pytest.approx(lean.hi)  # clipped to its range
    rushed = stance_motion(step, 0.0, np.zeros(6), np.array([0.0, 1.5]), 0.15, lean)
    assert 0.0 < rushed.lean_angle < lean.hi  # what it reaches at rest in the time left
    assert rushed.lean.duration <= 0.15 + 1e-9


def test_a_short_serve_is_out_of_reach_upright_and_in_reach_leaning(leaning: RobotSpec) -> None:
    """Between its two bounces on the robot's half the short serve reaches the box the upright
    robot reaches along y only at its end: the last plane before the second bounce (y = -1.1
    m, the ball under 0.1 m above the table, at the box's edge); leaning, the chosen point
    lies over the table, after the first bounce and before the second."""
    args = ((Face.FOREHAND, Face.BACKHAND), np.zeros(6), BallParams(),
            PredictorParams(strike_point="flight"), 0.12)
    x = _serve(SHORT_SERVE)
    upright = choose_strike_point(x, 0.0, False, humanoid(RobotSpec(base="stepping")), *args,
                                  t_base_free=0.1)
    assert not isinstance(upright, str)
    assert upright.y == pytest.approx(-1.1) and upright.p_WS[2] < 0.1 and upright.margin < 0.02
    choice = choose_strike_point(x, 0.0, False, humanoid(leaning), *args, t_base_free=0.1)
    assert not isinstance(choice, str)
    assert choice.lean > np.deg2rad(10.0) and choice.stance[1] == pytest.approx(0.3)
    assert -1.04 < choice.p_WS[1] < -0.45 and choice.p_WS[2] > 0.05


@pytest.mark.parametrize(("spec", "field"), [
    (RobotSpec(model=INDUSTRIAL, base_frame="pedestal", paddle_frame="tool_flange",
               base="stepping", stepping=LEAN), "robot.stepping.lean_joints"),
])
def test_a_bad_lean_names_its_field(spec: RobotSpec, field: str) -> None:
    with pytest.raises(ModelError, match=field):
        lean_geometry(spec)


def test_a_lean_range_without_the_upright_stance_names_its_field() -> None:
    """A lean range that leaves out 0 or goes past 45 deg is refused as it is made."""
    with pytest.raises(ValueError, match="SteppingParams.lean_range_deg: must hold 0"):
        SteppingParams(lean_range_deg=[5.0, 30.0])
    with pytest.raises(ValueError, match=r"SteppingParams.lean_range_deg\[1\]: must be in "
                                         r"\[-45, 45\] deg, got 60.0 deg"):
        SteppingParams(lean_range_deg=[0.0, 60.0])


def test_the_rally_robot_leans_over_the_table_and_returns_a_short_serve(strike_model) -> None:
    """End to end (`rally_serves`, serve 5509): the base steps toward the table, the trunk
    leans, the ball is struck over the table before its second bounce (its own flight's,
    without the robot) and returned."""
    from pingpong.evaluation import run_ball
    from pingpong.scenario import load_scenario

    scenario = load_scenario("rally_serves")
    serves = json.loads((data_path("scenarios") / "data" / "serves.json").read_text())
    record = next(r for r in serves if r["id"] == SHORT_SERVE)
    out = run_ball(scenario, strike_model, 0, str(SHORT_SERVE), record)
    res, rec = out.result, out.record
    assert rec["reachable"] and res.hit and res.returned, res.skipped_reason
    assert rec["lean_deg"] > 10.0 and res.stance[1] > 0.2  # toward the table (y_range 0.3)
    _, _, events = simulate(state_from_record(record, scenario.ball), 1.5, 0.002, scenario.ball)
    second = [e for e in events if e.kind == "table" and e.p_WB[1] < 0.0][1]  # y = -1.18 m
    assert second.p_WB[1] < res.p_W_contact[1] < -0.45  # over the table, before that bounce
    assert res.t_contact < second.t
    assert res.peak_torque_ratio <= 1.0 + 1e-9  # applied efforts within the limits
