"""One ball through the closed-loop Drake diagram: camera, estimator, planner, arm, ball.

Diagram (`StrikeSimulation`, built once per scenario and model): `StrikeSystem` (camera +
`BallEstimator` + `StrikePlanner`) -> joint reference [q, q-dot, q-double-dot] -> the arm
controller of `pingpong.robot.add_arm_controller` (``InverseDynamicsController`` with the
reference acceleration fed forward, ``Saturation`` at the URDF effort limits) -> the 1 ms
discrete ``MultibodyPlant`` (arm and table); the paddle's pose and spatial velocity drive the
analytic `BallSystem`, whose true state feeds the camera.

Per ball, `StrikeSimulation.run` resets the Simulator's context to the diagram's defaults, sets
the ball's initial state, the arm at rest in the ready posture, the `StrikeSystem`'s seed and
hitting plane, and advances — stopping at each camera capture time, so the camera samples
exactly there. The run stops ``after_contact`` seconds after the paddle touched the ball (or when
the ball passed the robot, stopped, or at ``max_time``); the ball is then rolled out with
`pingpong.ball.simulate` to its landing.

Everything random derives from the ball's seed (the camera's phase and noise); same scenario,
state and seed give the same `BallResult`, whichever balls the diagram ran before.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator, SimulatorStatus
from pydrake.systems.framework import Context, DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

import pingpong.ball as ballmod
from pingpong.ball import BallSystem, connect_paddle
from pingpong.perception import PredictorParams
from pingpong.robot import (
    ArmKinematics,
)
from pingpong.scenario import Scenario
from pingpong.strike import (
    PlannerRecord,
    StrikePlan,
    aim_against,
    candidate_planes,
)
from sadmp import SADMPError, StyleAdaptiveDMP

from ._loop import add_player
from ._overlays import draw_ball
from ._results import BallResult

__all__ = ["StrikeSimulation", "simulate_ball"]

_LOG = logging.getLogger(__name__)
_TERMINATED = SimulatorStatus.ReturnReason.kReachedTerminationCondition
_AIM_STREAM = 7  # the aim's draws: numpy.random.default_rng([ball seed, _AIM_STREAM])


@dataclasses.dataclass
class _Logs:
    """The loggers of the diagram (each sampled every plant step)."""

    state: VectorLogSink  # the plant's [q, v] (2 n): base axes m, m/s; arm joints rad, rad/s
    command: VectorLogSink  # commanded actuation (n_u,) [N m, N]
    applied: VectorLogSink  # applied (saturated) actuation (n_u,) [N m, N]
    ball: VectorLogSink  # ball state [p_WB m, v_WB_W m/s, w_WB rad/s] (9,)
    reference: VectorLogSink  # plant reference [q, q-dot, q-double-dot] (3 n)

    def clear(self, context: Context) -> None:
        """Empty every log in the root context."""
        for field in dataclasses.fields(self):
            getattr(self, field.name).FindMutableLog(context).Clear()


class StrikeSimulation:
    """The closed-loop diagram of one scenario and model, built once and run for many balls.

    Args:
        scenario: The scenario (method, physics, camera, estimator, planner, simulation).
        model: Strike model from `pingpong.learning.learn_strike_model`.
        meshcat: If given, every run is recorded there (ball, its trail, the predicted striking
            points, the planned paddle path); export with ``meshcat.StaticHtml()``.

    """

    def __init__(self, scenario: Scenario, model: StyleAdaptiveDMP,
                 meshcat: Meshcat | None = None) -> None:
        self.scenario = scenario
        self.model = model
        self.meshcat = meshcat
        sim = scenario.simulation
        builder = DiagramBuilder()
        self.player = add_player(builder, scenario, model)
        self.robot, self.kin, self.scene = self.player.robot, self.player.kin, self.player.scene
        plant = self.scene.plant
        self.layout = self.scene.layout
        # The ball's default state is a placeholder: run() sets each ball's. Its geometry is
        # registered only to be drawn (SceneGraph evaluates its pose at every plant step).
        drawn = self.scene.scene_graph if meshcat is not None else None
        self.ball = builder.AddNamedSystem(
            "ball", BallSystem(np.zeros(9), scenario.ball, sim.time_step, drawn))
        connect_paddle(builder, plant, self.ball, self.scene.paddle.index(), drawn)
        self.strike = self.player.strike
        builder.Connect(self.ball.GetOutputPort("ball_state"),
                        self.strike.GetInputPort("ball_state"))
        control = self.player.control
        self._effort = control.effort_limit
        dt = sim.time_step
        self._logs = _Logs(
            LogVectorOutput(plant.get_state_output_port(), builder, dt),
            LogVectorOutput(control.command, builder, dt),
            LogVectorOutput(control.applied, builder, dt),
            LogVectorOutput(self.ball.GetOutputPort("ball_state"), builder, dt),
            LogVectorOutput(self.strike.GetOutputPort("reference"), builder, dt))
        self._visualizer = None
        if meshcat is not None:
            self._visualizer = MeshcatVisualizer.AddToBuilder(
                builder, self.scene.scene_graph, meshcat,
                MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / 60.0))
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        ResetIntegratorFromFlags(self.simulator, "explicit_euler", dt)
        self.simulator.set_monitor(self._monitor)
        self._y_pass = scenario.predictor.y_strike - 0.3  # m; set per ball by run()

    def run(self, ball_id: str, state: dict, seed: int, *,
            predictor: PredictorParams | None = None) -> BallResult:
        """Simulate one ball against the robot and report what happened.

        Args:
            ball_id: Id written to the result.
            state: The ball's initial state, one record of the rally-file format (frame W).
            seed: Seed of this ball's random draws (`pingpong.evaluation.ball_seed`).
            predictor: This ball's predictor parameters (e.g. its own hitting plane); the
                scenario's if None.

        Returns:
            The filled `BallResult` (never raises for a ball that cannot be struck: see
            ``skipped_reason``).

        """
        wall0 = time.perf_counter()
        x0 = ballmod.state_from_record(state)
        predictor = predictor or self.scenario.predictor
        self.reset(x0, seed, predictor)
        if self._visualizer is not None:
            self._visualizer.DeleteRecording()
            self._visualizer.StartRecording()
        self.simulator.Initialize()
        self._advance(self.scenario.simulation.max_time)
        if self._visualizer is not None:
            self._visualizer.StopRecording()
            self._visualizer.PublishRecording()
        context = self.simulator.get_context()
        record = self.strike.record(self.strike.GetMyContextFromRoot(context))
        result = self._collect(record, x0, ball_id)
        if self.meshcat is not None:
            draw_ball(self.meshcat, result, record, self.robot)
        _LOG.info("ball %s: hit=%s returned=%s skipped=%s plans=%d (%.2f s wall)", ball_id,
                  result.hit, result.returned, result.skipped_reason, result.n_plans,
                  time.perf_counter() - wall0)
        return result

    def reset(self, x0: np.ndarray, seed: int, predictor: PredictorParams) -> Context:
        """Reset the Simulator's context for a new ball (the diagram's defaults, then the ball).

        Args:
            x0: The ball's initial state [p_WB m, v_WB_W m/s, w_WB rad/s], shape (9,).
            seed: The ball's seed.
            predictor: The ball's predictor parameters.

        Returns:
            The root context, at time 0 with the arm at rest in the ready posture.
        """
        context = self.simulator.get_mutable_context()
        self.diagram.SetDefaultContext(context)
        context.SetTime(0.0)
        self._logs.clear(context)
        self.ball.set_ball_state(self.ball.GetMyMutableContextFromRoot(context), x0)
        self.player.reset(context, seed, self._aim(seed))
        self.strike.set_predictor(self.strike.GetMyMutableContextFromRoot(context), predictor)
        y_last = (candidate_planes(self.robot, predictor.flight_dy).min()
                  if predictor.strike_point == "flight" else predictor.y_strike)
        self._y_pass = y_last - 0.3
        return context

    def _aim(self, seed: int) -> np.ndarray | None:
        """The ball's landing target by the scenario's aim (None: the planner's fixed one).

        The opponent is this robot mirrored at the far end, at its ready pose.
        """
        aim = self.scenario.aim
        if aim.kind == "fixed":
            return None
        return aim_against(aim, self.scenario.planner.landing_target,
                           np.random.default_rng([seed, _AIM_STREAM]), self.robot,
                           self.robot.ready_p_WP[0])

    def _advance(self, t_final: float) -> None:
        """Advance to t_final [s] (or a termination), stopping at every camera capture time."""
        context = self.simulator.get_context()
        strike_context = self.strike.GetMyContextFromRoot(context)
        while context.get_time() < t_final:
            t_stop = min(self.strike.next_capture_time(strike_context), t_final)
            if self.simulator.AdvanceTo(t_stop).reason() == _TERMINATED:
                return

    def _monitor(self, root_context: Context) -> EventStatus:
        """Stop after the contact (plus ``after_contact``), a stopped ball, or a passed one."""
        ball_context = self.ball.GetMyContextFromRoot(root_context)
        t = root_context.get_time()
        for e in self.ball.get_events(ball_context):
            if e.kind == "paddle":
                if t >= e.t + self.scenario.simulation.after_contact:
                    return EventStatus.ReachedTermination(self.diagram, "after contact")
                return EventStatus.Succeeded()
            if e.kind in ("floor", "net"):
                return EventStatus.ReachedTermination(self.diagram, f"ball stopped ({e.kind})")
        if self.ball.get_ball_state(ball_context)[1] < self._y_pass:
            return EventStatus.ReachedTermination(self.diagram, "ball passed the robot")
        return EventStatus.Succeeded()

    def _collect(self, record: PlannerRecord, x0: np.ndarray, ball_id: str) -> BallResult:
        """Fill the BallResult from the logs, the ball's events and the planner's record."""
        scenario = self.scenario
        context = self.simulator.get_context()
        res = _result_from_record(record, scenario.method, ball_id)
        ball_context = self.ball.GetMyContextFromRoot(context)
        events = self.ball.get_events(ball_context)
        contact = next((e for e in events if e.kind == "paddle"), None)
        res.landing_target = self.strike.target(
            self.strike.GetMyContextFromRoot(context)).tolist()
        if contact is not None:
            _fill_contact(res, scenario, contact, events, self.ball.get_ball_state(ball_context),
                          context.get_time())
        cmd = self._logs.command.FindLog(context).data().T
        tau = self._logs.applied.FindLog(context).data().T
        if tau.size:
            res.peak_torque_ratio = float(np.max(np.abs(tau) / self._effort))
            res.torque_over_limit = bool(np.any(np.abs(cmd) > self._effort * (1.0 + 1e-9)))
        slog = self._logs.state.FindLog(context)
        t_log = slog.sample_times()
        x_log = slog.data().T
        arm_x, base_x = self.layout.split(x_log)
        q_log = arm_x[:, :7]
        blog = self._logs.ball.FindLog(context).data().T
        n = min(len(t_log), len(blog))
        res.t_log = t_log[:n].copy()
        res.p_WB_log = blog[:n, 0:3].copy()
        offset = np.zeros((n, 3))
        if self.layout.base.size:
            offset[:, :2] = base_x[:n, :2]
            lean = self.robot.lean
            if lean is not None:  # the mount's move with the trunk
                theta = self.layout.lean_state(x_log)[:n, 0]
                offset += lean.offsets_W(theta)
            res.base_log = base_x[:n, :2].copy()
            res.base_travel_m = float(np.sum(np.linalg.norm(np.diff(base_x[:n, :2], axis=0),
                                                            axis=1)))
            res.peak_base_speed = float(np.max(np.linalg.norm(base_x[:n, 2:4], axis=1)))
        res.p_WP_log = offset + self.kin.chain.paddle_positions(q_log[:n])
        plan = record.plans[-1] if record.plans else None
        if plan is not None:
            if plan.base is not None:
                res.stance = plan.base.stance.tolist()
                if plan.base.lean is not None:
                    res.lean_deg = float(np.rad2deg(plan.base.lean_angle))
            rlog = self._logs.reference.FindLog(context)
            q_ref = rlog.data().T[:, self.layout.arm]
            _fill_planned_path(res, self.kin, self.model, plan, rlog.sample_times(), q_ref,
                               ball_id)
        return res


def simulate_ball(
    scenario: Scenario,
    state: dict,
    model: StyleAdaptiveDMP,
    *,
    ball_id: str,
    ball_seed: int,
    meshcat: Meshcat | None = None,
) -> BallResult:
    """Simulate one ball on a diagram of its own (`StrikeSimulation` built and run once).

    Args:
        scenario: The scenario (method, physics, camera, estimator, planner, simulation).
        state: The ball's initial state, one record of the rally-file format (frame W).
        model: Strike model from `pingpong.learning.learn_strike_model`.
        ball_id: Id written to the result.
        ball_seed: Seed of this ball's random draws (e.g. `pingpong.evaluation.ball_seed`).
        meshcat: If given, the run is recorded there (see `StrikeSimulation`).

    Returns:
        The filled `BallResult` (see `StrikeSimulation.run`).

    """
    return StrikeSimulation(scenario, model, meshcat).run(ball_id, state, ball_seed)


def _result_from_record(record: PlannerRecord, method: str, ball_id: str) -> BallResult:
    """A BallResult with the planner's part filled (plans, the last plan, or why none)."""
    res = BallResult(id=str(ball_id), method=method)
    res.planning_latency_s = list(record.latencies_s)
    res.n_plans = record.n_plans
    plan = record.plans[-1] if record.plans else None
    if plan is None:
        # The last attempt's reason: it used the best estimate.
        res.skipped_reason = record.reason or record.first_plan_reason or (
            "no_estimate: the ball was never tracked moving toward the robot")
    else:
        res.face = plan.face.value
        res.t_hit_planned = plan.t_hit
        res.p_WS_planned = plan.p_WS.tolist()
        res.style_coefficients = np.asarray(plan.style_coefficients).tolist()
    return res


def _fill_contact(res: BallResult, scenario: Scenario, contact: ballmod.BallEvent,
                  events: list[ballmod.BallEvent], x_end: np.ndarray, t_end: float) -> None:
    """The contact, the landing after it and whether the ball was returned.

    A contact counts as a hit only after exactly one bounce on the robot's half (y < 0): the
    rules make a touch before it (``volley``) or after a second (``double_bounce``) a fault,
    kept in ``contact_fault`` with its time and point, but neither a hit nor a return.
    """
    res.t_contact = float(contact.t)
    res.p_W_contact = np.asarray(contact.p_WB).tolist()
    res.contact_offset_m = float(np.linalg.norm(contact.offset_P))
    near = sum(1 for e in events if e.kind == "table" and e.t < contact.t and e.p_WB[1] < 0.0)
    if near != 1:
        res.contact_fault = "volley" if near == 0 else "double_bounce"
        return
    res.hit = True
    landing, cleared = _landing(events, x_end, t_end, scenario, contact.t)
    res.net_cleared = cleared
    if landing is not None:
        res.p_W_landing = landing.tolist()
        res.landing_error_m = float(np.hypot(landing[0] - res.landing_target[0],
                                             landing[1] - res.landing_target[1]))
        res.returned = bool(cleared and 0.0 < landing[1] <= ballmod.TABLE_HALF_LENGTH
                            and abs(landing[0]) <= ballmod.TABLE_HALF_WIDTH)


def _landing(events: list[ballmod.BallEvent], x_end: np.ndarray, t_end: float,
             scenario: Scenario, t_contact: float) -> tuple[np.ndarray | None, bool]:
    """First table bounce after the contact and whether the ball crossed y = 0 above the net."""
    after = [e for e in events if e.t > t_contact]
    if not any(e.kind in ("table", "net", "floor") for e in after):
        # (Only the first event counts, and the states up to it: the rollout stops there.)
        _, states, more = ballmod.simulate(x_end, scenario.simulation.landing_horizon, 0.002,
                                           scenario.ball, until_event=True)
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


def _fill_planned_path(res: BallResult, kin: ArmKinematics, model: StyleAdaptiveDMP,
                       plan: StrikePlan, t_ref: np.ndarray, q_ref: np.ndarray,
                       ball_id: str) -> None:
    """The planned paddle path from the swing start and its PCA embedding.

    Args:
        res: The result to fill.
        kin: Kinematics for the paddle positions of the reference.
        model: The strike model (its PDM embeds the path).
        plan: The final plan.
        t_ref: Times of the logged reference, shape (N,) [s].
        q_ref: Logged reference joint angles, shape (N, 7) [rad].
        ball_id: The ball's id (for the log).
    """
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
