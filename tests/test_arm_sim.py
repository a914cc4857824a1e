import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from pingpong.robot import (
    Q_READY,
    ArmKinematics,
    ControllerParams,
    add_arm_and_table,
    build_arm_diagram,
    forehand_swing_targets,
    simulate_arm,
    trajectory_ik,
)


@pytest.fixture(scope="module")
def swing():
    times, p_WP, n_W, face = forehand_swing_targets(duration=0.3, num_knots=16)
    traj = trajectory_ik(ArmKinematics(), times, p_WP, n_W, face)
    return times, p_WP, traj


@pytest.fixture(scope="module")
def result(swing):
    return simulate_arm(swing[2])


def test_swing_is_fast(result):
    """The tracked forehand swing reaches a peak paddle speed of at least 3 m/s."""
    speed = np.linalg.norm(np.diff(result.p_WP, axis=0), axis=1) / np.diff(result.t)
    assert speed.max() >= 3.0


def test_final_paddle_error_below_5mm(swing, result):
    """At the end of the 0.3 s swing the blade centre is within 5 mm of the planned end point."""
    _, p_WP, _ = swing
    assert result.t[-1] == pytest.approx(0.3)
    assert np.linalg.norm(result.p_WP[-1] - p_WP[-1]) < 5e-3


def test_torques_within_limits_without_saturating(result):
    """Applied torques never reach the effort limits (the swing is feasible, not clipped)."""
    assert np.all(np.abs(result.tau) < result.effort_limit)
    assert np.abs(result.tau).max() > 1.0  # the log really holds the applied torques


def test_joint_tracking_error_small(result):
    """Joint angles stay within 0.02 rad of the reference throughout the swing."""
    assert np.abs(result.q - result.q_ref).max() < 0.02


def test_simulation_is_deterministic(swing, result):
    """Two simulations of the same trajectory give identical logs."""
    again = simulate_arm(swing[2])
    np.testing.assert_array_equal(again.q, result.q)
    np.testing.assert_array_equal(again.tau, result.tau)


def test_scene_hooks_for_a_ball_system(arm_kinematics):
    """The scene's plant ports give the paddle pose and spatial velocity a ball system reads:
    the pose of the paddle body is the arm's FK, its velocity the Jacobian times q-dot."""
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=1e-3)
    assert scene.plant.time_step() == pytest.approx(1e-3)
    assert scene.paddle.name() == "paddle"
    diagram = builder.Build()
    context = scene.plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
    q, qd = Q_READY + 0.05, np.linspace(-0.8, 0.8, 7)
    scene.plant.SetPositions(context, scene.arm, q)
    scene.plant.SetVelocities(context, scene.arm, qd)
    i = scene.paddle.index()
    X_WP = scene.plant.get_body_poses_output_port().Eval(context)[i]
    V_WP = scene.plant.get_body_spatial_velocities_output_port().Eval(context)[i]
    X_ref = arm_kinematics.forward_kinematics(q)
    np.testing.assert_allclose(X_WP.translation(), X_ref.translation(), atol=1e-12)
    np.testing.assert_allclose(X_WP.rotation().matrix(), X_ref.rotation().matrix(), atol=1e-12)
    J = arm_kinematics.paddle_jacobian(q)
    np.testing.assert_allclose(V_WP.rotational(), J[:3] @ qd, atol=1e-12)
    np.testing.assert_allclose(V_WP.translational(), J[3:] @ qd, atol=1e-12)


def test_controller_gains_are_used_and_checked(swing, result):
    """Softer gains track the same swing worse; a negative gain is refused, naming it."""
    soft = simulate_arm(swing[2], built=build_arm_diagram(
        swing[2], gains=ControllerParams(kp=100.0, kd=20.0)))
    assert np.abs(soft.q - soft.q_ref).max() > np.abs(result.q - result.q_ref).max()
    with pytest.raises(ValueError, match="kd"):
        build_arm_diagram(swing[2], gains=ControllerParams(kd=-1.0))
