"""Footwork: time-optimal moves of the stepping base, stances, the striking point on the flight."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, state_from_record
from pingpong.perception import PredictorParams
from pingpong.robot import Face, LeanGeometry, RobotSpec, SteppingParams, humanoid, lean_geometry
from pingpong.strike import (
    AxisMotion,
    BaseMotion,
    ChoiceGeometry,
    axis_motion,
    candidate_planes,
    choose_strike_point,
    gentlest_motion,
    reach_interval,
    reachable_box,
    stance_motion,
)
from pingpong.strike._footwork import lean_angle

CASES = [(0.0, 0.0, 1.6), (0.0, 0.0, 0.1), (0.0, 1.5, -0.3), (0.2, -1.9, 0.5), (-0.4, 2.0, 0.4)]


@pytest.mark.parametrize(("x0", "v0", "x1"), CASES)
def test_axis_motion_arrives_at_rest_within_its_limits(x0: float, v0: float, x1: float) -> None:
    """The move ends at rest on the target; speed and acceleration never exceed the limits."""
    v_max, a_max = 2.0, 10.0
    move = axis_motion(0.0, x0, v0, x1, v_max, a_max)
    x_end, v_end, a_end = move.state(move.duration + 1e-9)
    assert x_end == pytest.approx(x1, abs=1e-9) and v_end == 0.0 and a_end == 0.0
    t = np.linspace(0.0, move.duration, 400)
    states = np.array([move.state(ti) for ti in t])
    assert np.all(np.abs(states[:, 1]) <= v_max + 1e-9)
    assert np.all(np.abs(states[:, 2]) <= a_max + 1e-9)
    # Continuous position and velocity (integrated acceleration matches the samples).
    assert np.all(np.abs(np.diff(states[:, 0])) <= v_max * (t[1] - t[0]) + 1e-9)


@pytest.mark.parametrize(("x0", "v0", "x1"), CASES)
def test_the_gentlest_move_arrives_in_time_with_the_least_acceleration(
        x0: float, v0: float, x1: float) -> None:
    """With time to spare the base accelerates just enough to be at rest by the deadline;
    without, the move is the time-optimal one."""
    v_max, a_max = 2.0, 10.0
    fast = axis_motion(0.0, x0, v0, x1, v_max, a_max)
    for T in (0.5 * fast.duration, fast.duration + 0.3, fast.duration + 1.0):
        move = gentlest_motion(0.0, x0, v0, x1, v_max, a_max, T)
        x_end, v_end, _ = move.state(move.duration + 1e-9)
        assert x_end == pytest.approx(x1, abs=1e-9) and v_end == 0.0
        a_used = max(abs(a) for a in move.accelerations)
        if T <= fast.duration:
            assert move == fast
            continue
        assert move.duration <= T + 1e-12
        assert move.duration == pytest.approx(T, abs=1e-4)  # it uses the time it has
        assert a_used < a_max
        slower = axis_motion(0.0, x0, v0, x1, v_max, 0.99 * a_used)
        assert slower.duration > T  # less acceleration would arrive late


def test_a_side_step_of_1_6_m_takes_1_s_at_the_human_limits() -> None:
    """2 m/s and 10 m/s^2 give Letts's 1.60 m in 1.0 s from a standing start."""
    assert axis_motion(0.0, 0.0, 0.0, 1.6, 2.0, 10.0).duration == pytest.approx(1.0)


def test_reach_interval_is_what_the_axis_reaches_in_time() -> None:
    """Its ends are reached just in time; beyond them the move is longer; ranges clip it."""
    lo, hi = reach_interval(0.0, 0.0, 0.4, 2.0, 10.0, -2.0, 2.0)
    assert hi == pytest.approx(0.4, abs=1e-6) and lo == pytest.approx(-0.4, abs=1e-6)
    assert axis_motion(0.0, 0.0, 0.0, hi + 0.01, 2.0, 10.0).duration > 0.4
    assert reach_interval(0.0, 0.0, 5.0, 2.0, 10.0, -0.6, 0.6) == (-0.6, 0.6)
    moving = reach_interval(0.0, 1.0, 0.3, 2.0, 10.0, -2.0, 2.0)
    assert moving[0] > -0.1 and moving[1] > 0.3  # moving right: more room that way


def test_stance_is_clipped_to_what_the_base_reaches_by_the_deadline() -> None:
    """A far stance is cut to the reachable one; the base is there at rest by the deadline."""
    step = SteppingParams()
    move = stance_motion(step, 0.0, np.zeros(4), np.array([1.5, -0.5]), 0.4)
    assert move.stance[0] == pytest.approx(0.4, abs=1e-6)
    # Along the table (1 m/s, 5 m/s^2) 0.4 s give 0.2 m of the wanted 0.5 m (range 0.3 m).
    assert move.stance[1] == pytest.approx(-0.2, abs=1e-6)
    assert move.t_arrive <= 0.4 + 1e-9
    np.testing.assert_allclose(move.reference(0.4 + 1e-6)[:2], move.stance, atol=1e-9)


def _incoming() -> list[np.ndarray]:
    return [state_from_record(r) for r in load_ball_states(DEFAULT_SUBSET)[:200]
            if r["vel_y"] < -2.0]


def test_stepping_reaches_balls_the_fixed_base_cannot() -> None:
    """Over rally balls, every point the fixed arm reaches the stepping robot reaches too, and
    wide balls only the stepping one; its stance puts the point at the face's comfortable one."""
    fixed, stepping = humanoid(), humanoid(RobotSpec(base="stepping"))
    faces = (Face.FOREHAND, Face.BACKHAND)
    args = (np.zeros(4), BallParams(), PredictorParams(strike_point="flight"), 0.12)
    n_fixed = n_step = 0
    geometry = ChoiceGeometry.of(stepping, faces, args[2].flight_dy)
    for x in _incoming()[:60]:
        a = choose_strike_point(x, 0.0, False, fixed, faces, *args, t_base_free=0.1)
        b = choose_strike_point(x, 0.0, False, stepping, faces, *args, t_base_free=0.1)
        # The geometry built once (as a planner keeps it) chooses the same point.
        again = choose_strike_point(x, 0.0, False, stepping, faces, *args, t_base_free=0.1,
                                    geometry=geometry)
        assert again == b if isinstance(b, str) else (again.y, again.t) == (b.y, b.t)
        n_fixed += not isinstance(a, str)
        n_step += not isinstance(b, str)
        if not isinstance(a, str):
            assert not isinstance(b, str)
            np.testing.assert_array_equal(a.stance, np.zeros(2))
        if not isinstance(b, str):
            r = b.p_WS[:2] - b.stance
            box = reachable_box(stepping.stepping, np.zeros(4),
                                b.t - stepping.stepping.settle_time - 0.1)
            if box[0, 0] + 1e-6 < b.stance[0] < box[0, 1] - 1e-6:
                # a stance inside what the base reaches puts the point on the comfortable one
                assert r[0] == pytest.approx(stepping.comfort[b.face][0], abs=1e-9)
            assert stepping.workspace.margin(np.array([*r, b.p_WS[2]])) >= 0.0
    assert n_step > n_fixed


def test_candidate_planes_span_the_depth_the_robot_reaches() -> None:
    """Fixed: the workspace's y range; stepping: widened by the base's y range."""
    ys = candidate_planes(humanoid(), 0.05)
    assert ys[0] == pytest.approx(-1.35) and ys[-1] == pytest.approx(-1.75)
    ys_step = candidate_planes(humanoid(RobotSpec(base="stepping")), 0.05)
    assert ys_step[0] == pytest.approx(-1.05) and ys_step[-1] == pytest.approx(-2.05)


def test_a_wide_ball_is_wide_for_the_fixed_base_and_a_side_step_for_the_stepping_one() -> None:
    """A ball far to the left of the fixed arm reports ``wide``; the stepping base steps left."""
    x = np.array([-0.5, 1.2, 0.3, -0.3, -6.0, 0.5, 0.0, 0.0, 0.0])  # bounces at x = -0.58 m
    out = choose_strike_point(x, 0.0, False, humanoid(), (Face.FOREHAND, Face.BACKHAND),
                              np.zeros(4), BallParams(), PredictorParams(strike_point="flight"),
                              0.12)
    assert out == "wide"
    step = choose_strike_point(x, 0.0, False, humanoid(RobotSpec(base="stepping")),
                               (Face.FOREHAND, Face.BACKHAND), np.zeros(4), BallParams(),
                               PredictorParams(strike_point="flight"), 0.12, t_base_free=0.1)
    assert not isinstance(step, str) and step.stance[0] < -0.3


def test_the_ik_scene_of_a_stepping_robot_sees_the_table_from_the_stance() -> None:
    """Forward kinematics does not depend on the stance; the distance to the table does."""
    from pingpong.robot import ArmKinematics

    kin = ArmKinematics(robot=RobotSpec(base="stepping"))
    q = kin.solve_pose(np.array([0.1, -1.45, 0.12]), np.array([0.0, 0.95, 0.31]), Face.FOREHAND)
    p0 = kin.forward_kinematics(q).translation()
    d0 = kin.min_distance(q)
    kin.set_stance(np.array([0.0, 0.3]))  # 0.3 m toward the table: the arm is 0.3 m nearer it
    np.testing.assert_allclose(kin.forward_kinematics(q).translation(), p0, atol=1e-12)
    assert kin.min_distance(q) < d0
    kin.set_stance(np.zeros(2))


def _python_stance_motion(step: SteppingParams, t_now: float, base: np.ndarray,
                          desired: np.ndarray, t_deadline: float, lean: LeanGeometry | None,
                          slack: float) -> BaseMotion:
    """The Python composition `stance_motion` compiles (the reference it replaced)."""
    box = reachable_box(step, base, t_deadline - t_now)
    stance = np.clip(desired, box[:, 0], box[:, 1])
    limits = ((step.v_max_x, step.a_max_x), (step.v_max_y, step.a_max_y))
    axes = tuple(gentlest_motion(t_now, base[k], base[2 + k], stance[k], *limits[k],
                                 t_deadline - t_now) for k in range(2))
    if lean is None:
        return BaseMotion(stance, axes)
    arrays = lean.arrays()
    theta0, rate0 = (float(base[4]), float(base[5])) if len(base) >= 6 else (0.0, 0.0)
    rest = np.asarray(desired, dtype=float) - stance
    theta = lean_angle(arrays, theta0, rate0, float(t_deadline - t_now), float(rest[0]),
                       float(rest[1]) - slack)
    move = gentlest_motion(t_now, theta0, rate0, theta, lean.v_max, lean.a_max,
                           t_deadline - t_now)
    return BaseMotion(stance, axes, move, arrays)


def _same_move(a: AxisMotion, b: AxisMotion) -> None:
    assert (a.t0, a.x0, a.v0) == (b.t0, b.x0, b.v0)
    assert a.durations == b.durations and a.accelerations == b.accelerations


@pytest.mark.parametrize("leans", [False, True])
def test_the_compiled_stance_motion_is_the_python_compositions_bit_for_bit(leans: bool) -> None:
    """Over random bases, desired stances and deadlines (some past, some out of reach)."""
    step = SteppingParams(lean_range_deg=[0.0, 30.0]) if leans else SteppingParams()
    lean = lean_geometry(RobotSpec(base="stepping", stepping=step)) if leans else None
    rng = np.random.default_rng(11)
    for i in range(400):
        base = np.concatenate([rng.uniform(-0.8, 0.8, 2), rng.uniform(-2.0, 2.0, 2),
                               rng.uniform(0.0, 0.5, 1), rng.uniform(-1.5, 1.5, 1)])
        if not leans and i % 2:
            base = base[:4]
        desired = rng.uniform(-1.5, 1.5, 2)
        if i % 17 == 0:
            desired[0] = base[0]  # (already there: a zero-length move)
        t_now, T = float(rng.uniform(0.0, 2.0)), float(rng.choice([-0.1, 0.05, 0.4, 1.5]))
        slack = float(rng.uniform(0.0, 0.2))
        got = stance_motion(step, t_now, base, desired, t_now + T, lean, slack)
        want = _python_stance_motion(step, t_now, base, desired, t_now + T, lean, slack)
        np.testing.assert_array_equal(got.stance, want.stance)
        for a, b in zip(got.axes, want.axes, strict=True):
            _same_move(a, b)
        assert (got.lean is None) == (want.lean is None)
        if want.lean is not None:
            _same_move(got.lean, want.lean)
            assert got.lean_angle == want.lean_angle
        np.testing.assert_array_equal(got.offset_W, want.offset_W)
