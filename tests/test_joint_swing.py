"""Tests of the joint-space swing of an arm too slow for the paddle path (strike/_joint_swing)."""

from __future__ import annotations

import numpy as np

from pingpong.ball import BallParams
from pingpong.perception import StrikePrediction
from pingpong.robot import Face, face_normal_sign, humanoid, joint_torques
from pingpong.strike import KnotIkParams, ReturnShootingParams, StrikingParams, fast_requirement
from pingpong.strike._joint_swing import (
    SLOW_ARM_TARGET_Y,
    TORQUE_MARGIN,
    impact_joint_velocity,
    joint_space_swing,
    planned_torque_ratio,
    ramp_profile,
    slow_posture,
    slowest_return,
)


def _impact(kin):
    """An impact posture of the humanoid: its ready pose's blade centre moved 0.2 m in x."""
    robot = humanoid()
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    p_hit = robot.ready_p_WP + np.array([0.2, 0.05, 0.0])
    n_hit = np.array([0.0, 1.0, 0.2]) / np.linalg.norm([0.0, 1.0, 0.2])
    q_hit = kin.solve_pose(p_hit, n_hit, Face.FOREHAND, q_seed=q_ready, q_previous=q_ready)
    return q_ready, q_hit, p_hit, n_hit


def _speeds_and_accelerations(q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Finite-difference speeds and accelerations (K-1, n), (K-2, n) of samples q (K, n)."""
    v = np.diff(q, axis=0) / np.diff(t)[:, None]
    return v, np.diff(v, axis=0) / np.diff(t)[1:, None]


def test_ramp_profile_meets_its_ends_with_the_least_acceleration() -> None:
    """The profile starts at (q0, v0) and ends at (q1, v1) at T; a rest-to-rest move without a
    speed cap accelerates at 4 d / T^2 (the least peak acceleration of any such move) and
    turns at twice the average speed; with a cap its speed stays within it."""
    T, h = 0.5, 1e-6
    q0, v0 = np.array([0.1, -0.2, 0.0]), np.array([0.3, 0.0, 2.0])
    q1, v1 = np.array([0.9, 0.4, 0.1]), np.array([1.0, -0.5, 0.0])
    free = np.full(3, 100.0)
    q = ramp_profile(np.array([0.0, h, T - h, T]), q0, v0, q1, v1, T, free)
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    np.testing.assert_allclose(q[-1], q1, atol=1e-12)
    np.testing.assert_allclose((q[1] - q[0]) / h, v0, atol=1e-4)
    np.testing.assert_allclose((q[-1] - q[-2]) / h, v1, atol=1e-4)
    t = np.linspace(0.0, T, 5001)
    speed, accel = _speeds_and_accelerations(
        ramp_profile(t, q0, np.zeros(3), q1, np.zeros(3), T, free), t)
    d = np.abs(q1 - q0)
    np.testing.assert_allclose(np.max(np.abs(accel), axis=0), 4.0 * d / T**2, rtol=1e-2)
    np.testing.assert_allclose(np.max(np.abs(speed), axis=0), 2.0 * d / T, rtol=1e-3)
    cap = 1.5 * d / T
    speed, _ = _speeds_and_accelerations(
        ramp_profile(t, q0, np.zeros(3), q1, np.zeros(3), T, cap), t)
    assert np.all(np.max(np.abs(speed), axis=0) <= cap + 1e-9)


def test_a_re_plan_of_the_same_move_needs_no_more_acceleration() -> None:
    """Re-planned from its own state at 0.4 T to the same end, the profile needs no larger
    acceleration than the one it continues (the ramps do not shrink with the time left)."""
    T = 0.5
    q0, v0 = np.array([0.1, -0.2, 0.0]), np.array([0.3, 0.0, 2.0])
    q1, v1 = np.array([0.9, 0.4, 0.1]), np.array([1.0, -0.5, 0.0])
    cap = np.full(3, 2.5)
    t = np.linspace(0.0, T, 5001)
    first = ramp_profile(t, q0, v0, q1, v1, T, cap)
    speed, accel = _speeds_and_accelerations(first, t)
    k = 2000  # t = 0.4 T
    s = t[k:] - t[k]
    second = ramp_profile(s, first[k], speed[k], q1, v1, T - t[k], cap)
    _, accel2 = _speeds_and_accelerations(second, s)
    assert np.all(np.max(np.abs(accel2), axis=0) <= np.max(np.abs(accel), axis=0) * 1.01)


def test_impact_velocity_gives_the_blade_its_velocity_without_turning_the_face(
        arm_kinematics) -> None:
    """J q-dot is the required blade velocity, and the face normal does not turn."""
    _, q_hit, _, _ = _impact(arm_kinematics)
    v = np.array([-0.4, 1.5, 0.6])
    qd = impact_joint_velocity(arm_kinematics, q_hit, v)
    V = arm_kinematics.paddle_jacobian(q_hit) @ qd
    np.testing.assert_allclose(V[3:], v, atol=1e-3)
    n = arm_kinematics.forward_kinematics(q_hit).rotation().col(2)
    np.testing.assert_allclose(np.cross(V[:3], n), np.zeros(3), atol=1e-3)


def test_slow_posture_keeps_the_pose_and_is_no_slower(arm_kinematics) -> None:
    """The moved impact posture keeps the blade centre (1 mm) and face normal (0.5 deg), and
    its largest joint distance from the start over the velocity limit is not larger."""
    q_ready, q_hit, p_hit, n_hit = _impact(arm_kinematics)
    ik = KnotIkParams()
    q = slow_posture(arm_kinematics, q_hit, q_ready, p_hit, n_hit, Face.FOREHAND, ik)
    X = arm_kinematics.forward_kinematics(q)
    assert np.linalg.norm(X.translation() - p_hit) < 1e-3
    n = face_normal_sign(Face.FOREHAND) * X.rotation().col(2)
    assert np.degrees(np.arccos(np.clip(n @ n_hit, -1.0, 1.0))) < 0.5
    limits = arm_kinematics.limits.velocity
    assert (np.max(np.abs(q - q_ready) / limits)
            <= np.max(np.abs(q_hit - q_ready) / limits) + 1e-12)


def test_joint_space_swing_arrives_at_the_impact_with_its_velocity(arm_kinematics) -> None:
    """From the ready posture at rest, the swing's spline is at q_hit at t_hit with the blade
    moving at the required velocity (0.1 %: the spline passes the impact knot at the profile's
    joint velocity), ends at rest, and keeps its joint torques within
    TORQUE_MARGIN of their limits (a 0.6 s swing of a fast arm)."""
    q_ready, q_hit, _, _ = _impact(arm_kinematics)
    v = np.array([-0.3, 1.2, 0.4])
    start = np.concatenate([q_ready, np.zeros(14)])
    swing = joint_space_swing(arm_kinematics, 0.1, start, q_hit, v, 0.7, 0.02, 0.12,
                              KnotIkParams(), torque_limited=True)
    assert not isinstance(swing, str), swing
    np.testing.assert_allclose(swing.spline.value(0.7).ravel(), q_hit, atol=1e-9)
    np.testing.assert_allclose(swing.spline.value(0.1).ravel(), q_ready, atol=1e-9)
    V = arm_kinematics.paddle_jacobian(q_hit) @ swing.spline.EvalDerivative(0.7, 1).ravel()
    assert np.linalg.norm(V[3:] - v) < 1e-3 * np.linalg.norm(v)
    np.testing.assert_allclose(swing.spline.EvalDerivative(swing.times[-1], 1).ravel(),
                               np.zeros(7), atol=1e-9)
    assert planned_torque_ratio(arm_kinematics, swing) <= TORQUE_MARGIN


def test_a_swing_too_fast_for_the_joints_is_refused(arm_kinematics) -> None:
    """The same swing in 10 ms needs joints far beyond their limits: refused as ik_jump."""
    q_ready, q_hit, _, _ = _impact(arm_kinematics)
    start = np.concatenate([q_ready, np.zeros(14)])
    out = joint_space_swing(arm_kinematics, 0.69, start, q_hit, np.array([0.0, 1.0, 0.0]),
                            0.7, 0.02, 0.12, KnotIkParams())
    assert isinstance(out, str) and out.startswith("ik_jump:")


def test_slowest_return_takes_the_slowest_paddle_of_the_depths() -> None:
    """Of the returns to the landing target and to the shorter depths SLOW_ARM_TARGET_Y (same
    x), the one taken needs the least paddle speed."""
    pred = StrikePrediction(0.5, np.array([0.1, -1.5, 0.3]), np.array([0.0, -3.5, 0.3]),
                            np.zeros(3), np.eye(7) * 1e-6)
    target = [0.0, 0.8, 0.0]
    ball, striking, shooting = BallParams(), StrikingParams(), ReturnShootingParams()

    def to(y: float):
        return fast_requirement(pred.p_WS, pred.v_in, pred.w_in, np.array([0.0, y, 0.0]), ball,
                                striking, None, shooting)

    req = to(0.8)
    out = slowest_return(req, pred, target, ball, striking, shooting)
    speeds = [np.linalg.norm(to(y).v_WP_W) for y in (0.8, *SLOW_ARM_TARGET_Y)]
    assert np.linalg.norm(out.v_WP_W) == min(speeds)


def test_joint_torques_are_the_arms_equations_of_motion(arm_kinematics) -> None:
    """At rest the torques hold the arm against gravity; an acceleration adds the arm's block
    of the mass matrix times it; a velocity adds the Coriolis terms, quadratic in it."""
    kin = arm_kinematics
    q, _, _, _ = _impact(kin)
    plant, arm = kin.plant, kin.layout.arm
    context = plant.CreateDefaultContext()
    full = np.zeros(plant.num_positions())
    full[arm] = q
    plant.SetPositions(context, full)
    gravity = plant.CalcGravityGeneralizedForces(context)[arm]
    M = plant.CalcMassMatrix(context)[np.ix_(arm, arm)]
    zero, a = np.zeros(7), np.linspace(-2.0, 3.0, 7)
    rest = joint_torques(kin, q, zero, zero)
    np.testing.assert_allclose(rest, -gravity, atol=1e-9)
    np.testing.assert_allclose(joint_torques(kin, q, zero, a) - rest, M @ a, atol=1e-9)
    v = np.linspace(1.0, -1.0, 7)
    coriolis = joint_torques(kin, q, v, zero) - rest
    np.testing.assert_allclose(joint_torques(kin, q, 2.0 * v, zero) - rest, 4.0 * coriolis,
                               atol=1e-9)
    assert np.linalg.norm(coriolis) > 1e-3
