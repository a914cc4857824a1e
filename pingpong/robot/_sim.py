"""Simulation of the arm: a 1 ms discrete plant tracking a joint spline by inverse dynamics.

Diagram: ``TrajectorySource`` (q, q-dot, q-double-dot of the spline) -> the arm controller of
`add_arm_controller` (``InverseDynamicsController`` with the reference acceleration fed forward,
``Saturation`` at the URDF effort limits) -> the plant's arm actuation. Logged every step: the
arm's state (q, v) and the applied (saturated) torques; the paddle pose follows from q by
forward kinematics (exact, as the base is welded).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource, VectorLogSink

from ._control import ControllerParams, add_arm_controller
from ._model import ArmScene, Face, add_arm_and_table, joint_limits, paper_striking_points_W
from ._trajectory import JointTrajectory

__all__ = [
    "ArmSimDiagram",
    "ArmSimResult",
    "add_arm_and_table",
    "build_arm_diagram",
    "forehand_swing_targets",
    "simulate_arm",
]


@dataclasses.dataclass
class ArmSimDiagram:
    """A built arm diagram and the handles needed to run and read it.

    Attributes:
        diagram: The diagram.
        scene: Plant, scene graph, model instances, paddle body.
        trajectory: The joint trajectory it tracks.
        state_log: Logger of the arm state [q; v], 14 rows.
        torque_log: Logger of the applied (saturated) torques, 7 rows.
    """

    diagram: Diagram
    scene: ArmScene
    trajectory: JointTrajectory
    state_log: VectorLogSink
    torque_log: VectorLogSink


@dataclasses.dataclass
class ArmSimResult:
    """Logs of one arm simulation, sampled every plant step.

    Attributes:
        t: Times, shape (N,) [s].
        q: Joint angles, shape (N, 7) [rad].
        v: Joint velocities, shape (N, 7) [rad/s].
        tau: Applied (saturated) joint torques, shape (N, 7) [N m].
        q_ref: Reference joint angles, shape (N, 7) [rad].
        p_WP: Blade-centre positions in W, shape (N, 3) [m].
        R_WP: Paddle orientations in W, shape (N, 3, 3).
        effort_limit: Effort limits, shape (7,) [N m].
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    p_WP: np.ndarray
    R_WP: np.ndarray
    effort_limit: np.ndarray


def build_arm_diagram(
    trajectory: JointTrajectory,
    time_step: float = 1e-3,
    gains: ControllerParams | None = None,
    builder: DiagramBuilder | None = None,
    scene: ArmScene | None = None,
) -> ArmSimDiagram:
    """Build the tracking diagram for a joint trajectory.

    Args:
        trajectory: The joint spline to track (q, q-dot, q-double-dot are fed to the controller).
        time_step: Discrete time step of the plant and logging period [s].
        gains: Controller gains; defaults if None.
        builder: A builder to add to (e.g. with a visualiser already planned); new if None.
        scene: The arm scene already in ``builder`` (from ``add_arm_and_table``); added if None.

    Returns:
        The built diagram and its handles.
    """
    if time_step <= 0.0:
        raise ValueError(f"time_step must be > 0 for the discrete plant, got {time_step}")
    builder = builder or DiagramBuilder()
    scene = scene or add_arm_and_table(builder, time_step=time_step)
    plant = scene.plant
    control = add_arm_controller(builder, scene, gains)
    source = builder.AddNamedSystem(
        "joint_trajectory",
        TrajectorySource(trajectory.spline.to_drake(), output_derivative_order=2),
    )
    builder.Connect(source.get_output_port(), control.reference)
    state_log = LogVectorOutput(plant.get_state_output_port(scene.arm), builder, time_step)
    torque_log = LogVectorOutput(control.applied, builder, time_step)
    diagram = builder.Build()
    return ArmSimDiagram(diagram, scene, trajectory, state_log, torque_log)


def simulate_arm(trajectory: JointTrajectory, duration: float | None = None,
                 built: ArmSimDiagram | None = None,
                 simulator: Simulator | None = None) -> ArmSimResult:
    """Simulate the arm tracking ``trajectory`` from rest at its first knot.

    Args:
        trajectory: The joint spline.
        duration: Simulated time [s]; the trajectory's duration if None.
        built: A diagram from :func:`build_arm_diagram` (other gains or step, Meshcat
            attached, ...); the default one (1 ms, default gains) if None.
        simulator: A simulator of ``built.diagram`` to reuse; new (explicit Euler at the plant
            step for the controller's integral state) if None.

    Returns:
        The logs.
    """
    built = built or build_arm_diagram(trajectory)
    duration = trajectory.duration if duration is None else duration
    if duration <= 0.0:
        raise ValueError(f"duration must be > 0, got {duration}")
    if simulator is None:
        simulator = Simulator(built.diagram)
        # The controller's PID holds the only continuous state (its error integral, idle at
        # ki = 0): one explicit Euler step per plant step instead of the default error-controlled
        # RK3 makes the run ~1.3x faster and changes nothing for ki = 0.
        ResetIntegratorFromFlags(simulator, "explicit_euler", built.scene.plant.time_step())
    context = simulator.get_mutable_context()
    t0 = float(trajectory.times[0])
    context.SetTime(t0)
    plant = built.scene.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, built.scene.arm, trajectory.q(t0))
    plant.SetVelocities(plant_context, built.scene.arm, trajectory.qd(t0))
    simulator.Initialize()
    simulator.AdvanceTo(t0 + duration)

    state = built.state_log.FindLog(context)
    torque = built.torque_log.FindLog(context)
    t = state.sample_times()
    x = state.data().T
    q, v = x[:, :7], x[:, 7:]
    tau = torque.data().T
    n = min(len(t), len(tau))
    t, q, v, tau = t[:n], q[:n], v[:n], tau[:n]
    fk_context = plant.CreateDefaultContext()
    paddle_frame = built.scene.paddle.body_frame()
    p_WP = np.zeros((n, 3))
    R_WP = np.zeros((n, 3, 3))
    for i in range(n):
        plant.SetPositions(fk_context, built.scene.arm, q[i])
        X_WP = plant.CalcRelativeTransform(fk_context, plant.world_frame(), paddle_frame)
        p_WP[i] = X_WP.translation()
        R_WP[i] = X_WP.rotation().matrix()
    q_ref = np.array([trajectory.q(ti) for ti in t])
    limits = joint_limits(plant, built.scene.robot)
    return ArmSimResult(t, q, v, tau, q_ref, p_WP, R_WP, limits.effort)


def forehand_swing_targets(
    duration: float = 0.3, num_knots: int = 100
) -> tuple[np.ndarray, np.ndarray, np.ndarray, Face]:
    """A forehand-like paddle path through the paper's forehand point, for tests and demos.

    The blade centre moves on a straight line from back-right-low to front-left-high
    (displacement [-0.50, 0.10, 0.15] m in W) with a minimum-jerk timing, passing the forehand
    point at half time at the peak speed 1.875 * 0.532 / duration (3.3 m/s for 0.3 s); the
    forehand face's normal turns about z of W from 25 deg right of +y to 25 deg left of it.

    Args:
        duration: Swing duration [s].
        num_knots: Number of knots K.

    Returns:
        (times (K,) [s], p_WP (K, 3) [m], n_W (K, 3) unit normals, Face.FOREHAND).
    """
    if duration <= 0.0 or num_knots < 2:
        raise ValueError(f"need duration > 0 and num_knots >= 2, got {duration}, {num_knots}")
    p_center = paper_striking_points_W()["forehand"]
    d = np.array([-0.50, 0.10, 0.15])
    times = np.linspace(0.0, duration, num_knots)
    s = times / duration
    s_mj = 10.0 * s**3 - 15.0 * s**4 + 6.0 * s**5
    p_WP = p_center - 0.5 * d + np.outer(s_mj, d)
    theta = np.deg2rad(-25.0 + 50.0 * s_mj)
    n_W = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=1)
    return times, p_WP, n_W, Face.FOREHAND
