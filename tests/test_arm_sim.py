import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.systems.framework import DiagramBuilder

from pingpong.robot import (
    Q_READY,
    ArmKinematics,
    ControllerParams,
    JointTrajectory,
    RobotSpec,
    add_arm_and_table,
    build_arm_diagram,
    forehand_swing_targets,
    joint_spline,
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
    """Softer gains reach the controller: the same swing is tracked differently (the joint
    logs differ by more than 0.5 mrad), still within 0.02 rad; a negative gain is refused,
    naming it. (With the plant's joint damping in the controller's model, the feed-forward
    leaves the gains little to correct: the softer ones are not the worse.)"""
    soft = simulate_arm(swing[2], built=build_arm_diagram(
        swing[2], gains=ControllerParams(kp=100.0, kd=20.0)))
    assert np.abs(soft.q - result.q).max() > 5e-4
    assert np.abs(soft.q - soft.q_ref).max() < 0.02
    with pytest.raises(ValueError, match="kd"):
        build_arm_diagram(swing[2], gains=ControllerParams(kd=-1.0))


def _damped_chain_urdf() -> str:
    """Seven light links (0.002 kg m^2 about each axis) on joints of damping 20 N m s."""
    links = "".join(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.002" '
                    f'iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>'
                    for i in range(8))
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child '
                     f'link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="{i % 2} {1 - i % 2} 0"/>'
                     f'<limit lower="-3" upper="3" effort="500" velocity="10"/>'
                     f'<dynamics damping="20"/></joint>' for i in range(1, 8))
    return f'<robot name="damped">{links}{joints}</robot>'


def test_a_heavily_damped_joint_tracks_its_reference(tmp_path) -> None:
    """Joints whose damping over the 1 ms step outweighs their inertia (b dt = 0.02 kg m^2,
    ten times the last link's) track a 0.3 s move of 0.25 rad (1.6 rad/s at its peak) within
    5 mrad (12 mrad without it): the controller's model carries the discrete plant's implicit
    damping as reflected inertia."""
    model = tmp_path / "damped.urdf"
    model.write_text(_damped_chain_urdf())
    spec = RobotSpec(model=str(model), base_frame="l0", paddle_frame="l7",
                     X_WB=Transform(translation=[0.0, -2.5, 0.0]))
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=1e-3, robot=spec)
    times = np.linspace(0.0, 0.3, 16)
    s = times / 0.3
    q = np.outer(0.25 * (10 * s**3 - 15 * s**4 + 6 * s**5), np.ones(7))  # 0.25 rad, rest to rest
    traj = JointTrajectory(times, q, joint_spline(times, q, np.zeros(7)))
    out = simulate_arm(traj, built=build_arm_diagram(traj, builder=builder, scene=scene))
    assert np.abs(out.q - out.q_ref).max() < 5e-3
