"""One ball through the closed loop: camera, estimator, planner, arm, ball.

Diagram (`StrikeSimulation`, built once per scenario and model): the joint reference
[q, q-dot, q-double-dot] of the `StrikeSystem` (camera + `BallEstimator` + `StrikePlanner`,
beside the diagram in a context of its own, its reference played back by a delay line:
`pingpong.evaluation.add_player`) -> the arm controller of `pingpong.robot.add_arm_controller`
(``InverseDynamicsController`` with the reference acceleration fed forward, ``Saturation`` at
the URDF effort limits) -> the 1 ms discrete ``MultibodyPlant`` (arm and table). The ball does
not act on the arm, so it runs outside the diagram: the simulator advances the robot from one
camera capture to the next, and an `IntervalBall` then advances the ball over that interval on
the paddle's logged poses and velocities; the loop gives the strike system its capture of the
ball there. With Meshcat the arm is recorded by a ``MeshcatVisualizer`` and the ball is drawn
into the same recording from its logged states (`pingpong.viz.add_ball_frames`).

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
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

import pingpong.ball as ballmod
from pingpong.perception import PredictorParams
from pingpong.scenario import Scenario
from pingpong.strike import (
    PlannerRecord,
    aim_against,
    candidate_planes,
)
from pingpong.viz import add_ball_frames
from sadmp import StyleAdaptiveDMP

from ._interval import IntervalBall
from ._loop import add_player
from ._outcome import fill_contact, fill_planned_path, result_from_record
from ._overlays import draw_ball
from ._results import BallResult

__all__ = ["StrikeSimulation", "simulate_ball"]

_LOG = logging.getLogger(__name__)
_AIM_STREAM = 7  # the aim's draws: numpy.random.default_rng([ball seed, _AIM_STREAM])


@dataclasses.dataclass
class _Logs:
    """The loggers of the diagram (each sampled every plant step)."""

    state: VectorLogSink  # the plant's [q, v] (2 n): base axes m, m/s; arm joints rad, rad/s
    command: VectorLogSink  # commanded actuation (n_u,) [N m, N]
    applied: VectorLogSink  # applied (saturated) actuation (n_u,) [N m, N]
    reference: VectorLogSink  # plant reference [q, q-dot, q-double-dot] (3 n)

    def clear(self, context: Context) -> None:
        """Empty every log in the root context."""
        for field in dataclasses.fields(self):
            getattr(self, field.name).FindMutableLog(context).Clear()


@dataclasses.dataclass(frozen=True)
class RunEnd:
    """When a ball's run ends (`IntervalBall`'s `StopTest`).

    ``after_contact`` [s] after the paddle touched the ball, when the ball stopped (the floor,
    the net), or once it passed the robot (y < ``y_pass`` [m]).
    """

    after_contact: float
    y_pass: float

    def __call__(self, t: float, events: list[ballmod.BallEvent], x_ball: np.ndarray
                 ) -> str | None:
        """Why the run ends at time t [s] with these ball events and ball state, or None."""
        for e in events:
            if e.kind == "paddle":
                return "after contact" if t >= e.t + self.after_contact else None
            if e.kind in ("floor", "net"):
                return f"ball stopped ({e.kind})"
        if x_ball[1] < self.y_pass:
            return "ball passed the robot"
        return None

    def passed_below(self, events: list[ballmod.BallEvent]) -> float | None:
        """``y_pass`` while no event but table bounces happened (only y can end it then)."""
        return None if any(e.kind != "table" for e in events) else self.y_pass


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
        self.strike = self.player.strike
        control = self.player.control
        self._effort = control.effort_limit
        dt = sim.time_step
        state_log = LogVectorOutput(plant.get_state_output_port(), builder, dt)
        self.interval = IntervalBall(plant, self.scene.paddle, scenario.ball, dt, state_log)
        self._logs = _Logs(
            state_log,
            LogVectorOutput(control.command, builder, dt),
            LogVectorOutput(control.applied, builder, dt),
            LogVectorOutput(self.player.reference, builder, dt))
        self._visualizer = None
        if meshcat is not None:
            self._visualizer = MeshcatVisualizer.AddToBuilder(
                builder, self.scene.scene_graph, meshcat,
                MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / 60.0))
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        ResetIntegratorFromFlags(self.simulator, "explicit_euler", dt)
        self._run_end = RunEnd(sim.after_contact, scenario.predictor.y_strike - 0.3)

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
        x0 = ballmod.state_from_record(state, self.scenario.ball)
        predictor = predictor or self.scenario.predictor
        self.reset(x0, seed, predictor)
        if self._visualizer is not None:
            self._visualizer.DeleteRecording()
            self._visualizer.StartRecording()
        self.simulator.Initialize()
        self._advance(self.scenario.simulation.max_time)
        if self._visualizer is not None:
            self._visualizer.StopRecording()
            states = np.array(self.interval.states)
            add_ball_frames(self.meshcat, self._visualizer.get_mutable_recording(),
                            np.arange(len(states)) * self.scenario.simulation.time_step,
                            states[:, 0:3], self.scenario.ball.radius)
            self._visualizer.PublishRecording()
        context = self.simulator.get_context()
        record = self.strike.record(self.player.strike_context(context))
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
        self.interval.reset(x0)
        self.player.reset(context, seed, self._aim(seed))
        self.strike.set_predictor(self.player.strike_context(context), predictor)
        y_last = (candidate_planes(self.robot, predictor.flight_dy).min()
                  if predictor.strike_point == "flight" else predictor.y_strike)
        self._run_end = RunEnd(self.scenario.simulation.after_contact, y_last - 0.3)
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
        """Advance to t_final [s] (or the run's end), stopping at every camera capture time."""
        context = self.simulator.get_mutable_context()
        interval = self.interval
        if interval.start(self._run_end):
            return
        while context.get_time() < t_final:
            strike_context = self.player.capture(context, interval.state[0:3])
            t_stop = min(self.strike.next_capture_time(strike_context), t_final)
            self.simulator.AdvanceTo(t_stop)
            if interval.advance(context, t_stop, self._run_end):
                return

    def _ball_now(self) -> tuple[list[ballmod.BallEvent], np.ndarray, np.ndarray, float]:
        """The ball's events, its state (9,) and its log (N, 9) at the run's end, and that time."""
        interval = self.interval
        t_end = (self.simulator.get_context().get_time() if interval.t_end is None
                 else interval.t_end)
        return list(interval.events), interval.state, np.array(interval.states), t_end

    def _collect(self, record: PlannerRecord, x0: np.ndarray, ball_id: str) -> BallResult:
        """Fill the BallResult from the logs, the ball's events and the planner's record."""
        scenario = self.scenario
        context = self.simulator.get_context()
        res = result_from_record(record, scenario.method, ball_id)
        events, x_end, blog, t_end = self._ball_now()
        contact = next((e for e in events if e.kind == "paddle"), None)
        strike_context = self.player.strike_context(context)
        res.landing_target = self.strike.target(strike_context).tolist()
        if contact is not None:
            fill_contact(res, scenario, contact, events, x_end, t_end)
        # (Up to the contact: the filter, which knows no paddle, gates the struck ball.)
        estimator = self.strike.estimator(strike_context)
        t_cut = np.inf if contact is None else float(contact.t)
        res.camera_dropouts = sum(t < t_cut for t in estimator.t_nan)
        res.samples_gated = sum(t < t_cut for t in estimator.t_rejected)
        # (The samples up to the end: the robot alone may have run on to the next capture.)
        slog = self._logs.state.FindLog(context)
        t_log = slog.sample_times()
        m = int(np.searchsorted(t_log, t_end, side="right"))
        t_log = t_log[:m]
        cmd = self._logs.command.FindLog(context).data().T[:m]
        tau = self._logs.applied.FindLog(context).data().T[:m]
        if tau.size:
            res.peak_torque_ratio = float(np.max(np.abs(tau) / self._effort))
            res.torque_over_limit = bool(np.any(np.abs(cmd) > self._effort * (1.0 + 1e-9)))
        x_log = slog.data().T[:m]
        arm_x, base_x = self.layout.split(x_log)
        q_log = arm_x[:, :7]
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
            q_ref = rlog.data().T[:m, self.layout.arm]
            fill_planned_path(res, self.kin, self.model, plan, rlog.sample_times()[:m], q_ref,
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
