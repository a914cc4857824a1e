"""One ball through the closed-loop Drake diagram: camera, estimator, planner, arm, ball.

Diagram: `StrikeSystem` (camera + `BallEstimator` + `StrikePlanner`, periodic at the camera
rate) -> joint reference [q, q-dot, q-double-dot] -> ``InverseDynamicsController`` (reference
acceleration fed forward) -> ``Saturation`` at the URDF effort limits -> the 1 ms discrete
``MultibodyPlant`` (arm and table); the paddle's pose and spatial velocity drive the analytic
`BallSystem`, whose true state feeds the camera. The simulation stops ``after_contact`` seconds
after the paddle touched the ball (or when the ball passed the robot, stopped, or at
``max_time``); the ball is then rolled out with `pingpong.ball.simulate` to its landing.

Everything random derives from ``ball_seed`` (the camera's phase and noise); same scenario,
state and seed give the same `BallResult`.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Saturation

import pingpong.ball as ballmod
from pingpong.ball import BallSystem, connect_paddle
from pingpong.robot import ArmKinematics, add_arm, add_arm_and_table, joint_limits, make_parser
from pingpong.scenario import Scenario
from pingpong.strike import StrikePlanner, StrikeSystem
from sadmp import SADMPError, StyleAdaptiveDMP

from ._results import BallResult

__all__ = ["simulate_ball"]

_LOG = logging.getLogger(__name__)
_KIN_CACHE: dict[str, ArmKinematics] = {}


def _kinematics() -> ArmKinematics:
    """One shared ArmKinematics per process (its construction costs ~0.1 s)."""
    if "kin" not in _KIN_CACHE:
        _KIN_CACHE["kin"] = ArmKinematics()
    return _KIN_CACHE["kin"]


def _controller_plant() -> MultibodyPlant:
    plant = MultibodyPlant(time_step=0.0)
    add_arm(plant, make_parser(plant))
    plant.Finalize()
    return plant


def simulate_ball(
    scenario: Scenario,
    state: dict,
    model: StyleAdaptiveDMP,
    *,
    ball_id: str,
    ball_seed: int,
    meshcat: Meshcat | None = None,
) -> BallResult:
    """Simulate one ball against the robot and report what happened.

    Args:
        scenario: The scenario (method, physics, camera, estimator, planner, simulation).
        state: The ball's initial state, one record of the rally-file format (frame W).
        model: Strike model from `pingpong.learning.learn_strike_model`.
        ball_id: Id written to the result.
        ball_seed: Seed of this ball's random draws (e.g. ``scenario.random_seed`` + index).
        meshcat: If given, the run is recorded there (ball, its trail, the predicted striking
            points, the planned paddle path); export with ``meshcat.StaticHtml()``.

    Returns:
        The filled `BallResult` (never raises for a ball that cannot be struck: see
        ``skipped_reason``).

    """
    wall0 = time.perf_counter()
    sim = scenario.simulation
    x0 = ballmod.state_from_record(state)
    kin = _kinematics()
    planner = StrikePlanner(model, kin, scenario.method, scenario.planner, scenario.ball,
                            scenario.predictor, scenario.striking)

    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=sim.time_step)
    plant = scene.plant
    limits = joint_limits(plant, scene.arm)
    ball = builder.AddNamedSystem("ball", BallSystem(x0, scenario.ball, sim.time_step,
                                                     scene.scene_graph))
    connect_paddle(builder, plant, ball, scene.paddle.index(), scene.scene_graph)
    strike = builder.AddNamedSystem(
        "strike", StrikeSystem(planner, scenario.camera, scenario.estimator, ball_seed))
    builder.Connect(ball.GetOutputPort("ball_state"), strike.GetInputPort("ball_state"))
    ctrl_plant = _controller_plant()
    controller = builder.AddNamedSystem("inverse_dynamics_controller", InverseDynamicsController(
        ctrl_plant, kp=np.full(7, sim.kp), ki=np.zeros(7), kd=np.full(7, sim.kd),
        has_reference_acceleration=True))
    demux = builder.AddSystem(Demultiplexer([14, 7]))
    saturation = builder.AddNamedSystem("effort_saturation",
                                        Saturation(-limits.effort, limits.effort))
    builder.Connect(strike.GetOutputPort("reference"), demux.get_input_port())
    builder.Connect(demux.get_output_port(0), controller.get_input_port_desired_state())
    builder.Connect(demux.get_output_port(1), controller.get_input_port_desired_acceleration())
    builder.Connect(plant.get_state_output_port(scene.arm),
                    controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_control(), saturation.get_input_port())
    builder.Connect(saturation.get_output_port(), plant.get_actuation_input_port(scene.arm))
    dt = sim.time_step
    state_log = LogVectorOutput(plant.get_state_output_port(scene.arm), builder, dt)
    cmd_log = LogVectorOutput(controller.get_output_port_control(), builder, dt)
    tau_log = LogVectorOutput(saturation.get_output_port(), builder, dt)
    ball_log = LogVectorOutput(ball.GetOutputPort("ball_state"), builder, dt)
    ref_log = LogVectorOutput(strike.GetOutputPort("reference"), builder, dt)
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene.scene_graph, meshcat,
            MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / 60.0))
    diagram = builder.Build()

    simulator = Simulator(diagram)
    ResetIntegratorFromFlags(simulator, "explicit_euler", dt)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, scene.arm, planner.q_ready)
    plant.SetVelocities(plant_context, scene.arm, np.zeros(7))
    ball_context = ball.GetMyContextFromRoot(context)
    y_pass = scenario.predictor.y_strike - 0.3

    def monitor(root_context: object) -> EventStatus:
        events = ball.get_events(ball_context)
        t = root_context.get_time()
        for e in events:
            if e.kind == "paddle":
                if t >= e.t + sim.after_contact:
                    return EventStatus.ReachedTermination(diagram, "after contact")
                return EventStatus.Succeeded()
            if e.kind in ("floor", "net"):
                return EventStatus.ReachedTermination(diagram, f"ball stopped ({e.kind})")
        if ball.get_ball_state(ball_context)[1] < y_pass:
            return EventStatus.ReachedTermination(diagram, "ball passed the robot")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    if visualizer is not None:
        visualizer.StartRecording()
    simulator.Initialize()
    try:
        simulator.AdvanceTo(sim.max_time)
    except RuntimeError as err:
        if "termination" not in str(err).lower():
            raise
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
    result = _collect(scenario, x0, model, kin, ball, ball_context, strike, context,
                      state_log, cmd_log, tau_log, ball_log, ref_log, limits.effort, ball_id)
    if meshcat is not None:
        _draw(meshcat, result, strike)
    _LOG.info("ball %s: hit=%s returned=%s skipped=%s plans=%d (%.2f s wall)", ball_id,
              result.hit, result.returned, result.skipped_reason, result.n_plans,
              time.perf_counter() - wall0)
    return result


def _landing(events: list[ballmod.BallEvent], x_end: np.ndarray, t_end: float,
             scenario: Scenario, t_contact: float) -> tuple[np.ndarray | None, bool]:
    """First table bounce after the contact and whether the ball crossed y = 0 above the net."""
    after = [e for e in events if e.t > t_contact]
    if not any(e.kind in ("table", "net", "floor") for e in after):
        _, states, more = ballmod.simulate(x_end, scenario.simulation.landing_horizon, 0.002,
                                           scenario.ball)
        after += [ballmod.BallEvent(e.kind, e.t + t_end, e.p_WB) for e in more]
        crossed = bool(np.any(states[:, 1] > 0.0)) or x_end[1] > 0.0
    else:
        crossed = x_end[1] > 0.0
    for e in after:
        if e.kind == "net" or e.kind == "floor":
            return None, False
        if e.kind == "table":
            return np.asarray(e.p_WB), bool(e.p_WB[1] > 0.0 and crossed)
    return None, crossed


def _collect(scenario: Scenario, x0: np.ndarray, model: StyleAdaptiveDMP, kin: ArmKinematics,
             ball: BallSystem, ball_context: object, strike: StrikeSystem, context: object,
             state_log: object, cmd_log: object, tau_log: object, ball_log: object,
             ref_log: object, effort: np.ndarray, ball_id: str) -> BallResult:
    """Fill the BallResult from the logs, the ball's events and the planner's record."""
    rec = strike.record
    res = BallResult(id=str(ball_id), method=scenario.method)
    res.planning_latency_s = list(rec.latencies_s)
    res.n_plans = rec.n_plans
    plan = rec.plans[-1] if rec.plans else None
    if plan is None:
        # The last attempt's reason: it used the best estimate.
        res.skipped_reason = rec.reason or rec.first_plan_reason or (
            "no_estimate: the ball was never tracked moving toward the robot")
    else:
        res.face = plan.face.value
        res.t_hit_planned = plan.t_hit
        res.p_WS_planned = plan.p_WS.tolist()
        res.style_coefficients = np.asarray(plan.style_coefficients).tolist()
    events = ball.get_events(ball_context)
    contact = next((e for e in events if e.kind == "paddle"), None)
    if contact is not None:
        res.hit = True
        res.t_contact = float(contact.t)
        res.p_W_contact = np.asarray(contact.p_WB).tolist()
        res.contact_offset_m = float(np.linalg.norm(contact.offset_P))
        landing, cleared = _landing(events, ball.get_ball_state(ball_context),
                                    context.get_time(), scenario, contact.t)
        res.net_cleared = cleared
        if landing is not None:
            res.p_W_landing = landing.tolist()
            res.landing_error_m = float(np.hypot(
                landing[0] - scenario.planner.landing_target[0],
                landing[1] - scenario.planner.landing_target[1]))
            res.returned = bool(cleared and 0.0 < landing[1] <= ballmod.TABLE_HALF_LENGTH
                                and abs(landing[0]) <= ballmod.TABLE_HALF_WIDTH)
    cmd = cmd_log.FindLog(context).data().T
    tau = tau_log.FindLog(context).data().T
    if tau.size:
        res.peak_torque_ratio = float(np.max(np.abs(tau) / effort))
        res.torque_over_limit = bool(np.any(np.abs(cmd) > effort * (1.0 + 1e-9)))
    slog = state_log.FindLog(context)
    t_log = slog.sample_times()
    q_log = slog.data().T[:, :7]
    blog = ball_log.FindLog(context).data().T
    n = min(len(t_log), len(blog))
    res.t_log = t_log[:n].copy()
    res.p_WB_log = blog[:n, 0:3].copy()
    res.p_WP_log = np.array([kin.forward_kinematics(q).translation() for q in q_log[:n]])
    if plan is not None:
        rlog = ref_log.FindLog(context)
        t_ref = rlog.sample_times()
        q_ref = rlog.data().T[:, :7]
        t0 = plan.swing_start[0]
        keep = (t_ref >= t0 - 1e-9) & (t_ref <= plan.t_end + 1e-9)
        t_keep = t_ref[keep]
        p_ref = np.array([kin.forward_kinematics(q).translation() for q in q_ref[keep][::5]])
        t_sub = t_keep[::5]
        # The planned path from the swing start: the executed reference, then the final plan.
        tail = plan.t_knots > (t_sub[-1] if t_sub.size else -math.inf)
        res.p_WP_planned = np.vstack([p_ref.reshape(-1, 3), plan.p_WP_path[tail]])
        t_all = np.concatenate([t_sub, plan.t_knots[tail]])
        upto = t_all <= plan.t_hit + 1e-9
        if np.count_nonzero(upto) >= 4:
            path = (t_all[upto] - t_all[upto][0], res.p_WP_planned[upto])
            try:
                res.pca_embedding = model.pdm_.transform([path])[0].tolist()
            except (SADMPError, ValueError) as err:  # a degenerate path
                _LOG.warning("ball %s: no PCA embedding (%s)", ball_id, err)
    return res


def _draw(meshcat: Meshcat, result: BallResult, strike: StrikeSystem) -> None:
    """Overlay the ball's trail, its last predicted path and striking point, the paddle path."""
    if result.p_WB_log is not None and len(result.p_WB_log) > 1:
        meshcat.SetLine("/overlays/ball_trail", result.p_WB_log[::5].T, 2.0,
                        Rgba(1.0, 0.55, 0.1, 1.0))
    from pingpong.viz import draw_paddle_path, draw_targets, set_default_camera

    set_default_camera(meshcat)
    preds = strike.record.predictions
    if preds:
        pred = preds[-1][1]
        draw_targets(meshcat, pred.p_WS[None], path="/overlays/striking_point")
    if preds and strike.record.last_estimate is not None:
        t_est, x_est = strike.record.last_estimate
        _, states, _ = ballmod.simulate(x_est, max(preds[-1][1].t_S - t_est, 0.01), 0.005)
        meshcat.SetLine("/overlays/predicted_ball_path", states[:, 0:3].T, 2.0,
                        Rgba(0.2, 0.4, 1.0, 1.0))
    if result.p_WP_planned is not None and len(result.p_WP_planned) > 1:
        draw_paddle_path(meshcat, result.p_WP_planned)
