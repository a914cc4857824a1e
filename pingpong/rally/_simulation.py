"""Two robots playing each other in one closed-loop Drake diagram.

Diagram (`RallySimulation`, built once per scenario and models): the near robot's loop
(`pingpong.evaluation.add_player`: its plant with the robot and the table, its `StrikeSystem`,
controller and actuation delay) and the far robot's, built the same way in its own frame F —
W rotated by 180 degrees about z — so that it sees, plans and aims exactly as the near robot
does. The ball runs outside the diagram (an `pingpong.evaluation.IntervalBall` with two
paddles: the near paddle's pose and velocity directly, the far paddle's expressed in W through
X_WF); the far robot's strike system reads the ball's state mirrored into F. Meshcat draws the
far robot under a path posed at X_WF, and the ball from its logged states.

Per rally (`RallySimulation.run`): the context is reset to the defaults, both robots at rest
in their ready postures, the serve's state set, each strike system seeded, and the simulator
advanced from one camera capture to the next (either robot's). After each stop the `Referee`
reads the new ball events; at a contact, the other robot starts tracking the next ball
(`StrikeSystem.next_ball`, with its next landing target by its aim): the return is its
incoming ball in the same simulation, with the spin the contact gave it.

As in `pingpong.evaluation.StrikeSimulation`, the ball acts on neither robot, and their
references change only at the stops: the robots run alone from one stop to the next. The strike
systems sit beside the diagram; at each stop the loop gives each its capture of the ball's state
there (the far one's mirrored into F) and fills its reference's playback; the `IntervalBall`
then applies the ball's periods on the two plants' logged states.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

import pingpong.ball as ballmod
from pingpong.evaluation import IntervalBall, Player, add_player, ball_seed
from pingpong.scenario import Scenario
from pingpong.strike import aim_against
from pingpong.viz import add_ball_frames
from sadmp import StyleAdaptiveDMP

from ._recording import FAR_PATH, add_far_frames
from ._referee import FAR, NEAR, SIDES, Hit, Referee
from ._results import RallyResult

__all__ = ["FAR_PREFIX", "X_WF", "RallySimulation", "opponent_scenario"]

_LOG = logging.getLogger(__name__)
#: The far robot's frame F in W: W turned by 180 degrees about z (x -> -x, y -> -y).
X_WF = RigidTransform(RotationMatrix.MakeZRotation(math.pi))
FAR_PREFIX = "far_"
_MIRROR = np.diag([-1.0, -1.0, 1.0] * 3)  # a ball state [p, v, w] of W in F (and back)
_AIM_STREAM = 11  # the aim's draws: numpy.random.default_rng([rally seed, _AIM_STREAM, side])
_BALL_LOG_STEPS = 10  # the ball's track: one sample every this many plant steps


class _NoEnd:
    """A rally's `pingpong.evaluation.StopTest`: the ball never ends it (the referee does)."""

    def __call__(self, t: float, events: list[ballmod.BallEvent], x_ball: np.ndarray) -> None:
        return None

    def passed_below(self, events: list[ballmod.BallEvent]) -> float:
        return -math.inf


_NO_END = _NoEnd()


def opponent_scenario(scenario: Scenario) -> Scenario:
    """The far robot's scenario: its own robot section (or the near one's) and its aim."""
    rally = scenario.rally
    robot = rally.opponent_robot if rally.opponent_robot is not None else scenario.robot
    return dataclasses.replace(scenario, robot=robot, aim=rally.opponent_aim)


class RallySimulation:
    """The two-robot diagram of one scenario, built once and run for many rallies.

    Args:
        scenario: The scenario (the near robot's; the far one's by `opponent_scenario`).
        models: The strike models of the near and the far robot.
        meshcat: If given, every rally is recorded there (export with ``StaticHtml()``).
    """

    def __init__(self, scenario: Scenario, models: tuple[StyleAdaptiveDMP, StyleAdaptiveDMP],
                 meshcat: Meshcat | None = None) -> None:
        self.scenario = scenario
        self.scenarios = (scenario, opponent_scenario(scenario))
        self.meshcat = meshcat
        dt = scenario.simulation.time_step
        builder = DiagramBuilder()
        self.players: tuple[Player, Player] = (
            add_player(builder, self.scenarios[0], models[0]),
            add_player(builder, self.scenarios[1], models[1], FAR_PREFIX))
        near, far = self.players
        logs = [LogVectorOutput(p.scene.plant.get_state_output_port(), builder, dt)
                for p in self.players]
        self._logs = logs  # (the plants' states: the interval ball's paddles)
        self.interval = IntervalBall(near.scene.plant, near.scene.paddle, scenario.ball, dt,
                                     logs[0],
                                     second=(far.scene.plant, far.scene.paddle, logs[1], X_WF))
        self._visualizers = [] if meshcat is None else self._add_visualizers(builder, meshcat)
        self._far_log = None if meshcat is None else LogVectorOutput(
            far.scene.plant.get_state_output_port(), builder, 1 / 60)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        ResetIntegratorFromFlags(self.simulator, "explicit_euler", dt)

    def _add_visualizers(self, builder: DiagramBuilder, meshcat: Meshcat
                         ) -> list[MeshcatVisualizer]:
        """One visualiser per robot; the far one's path is posed at X_WF."""
        out = []
        for player, prefix in zip(self.players, ("visualizer", FAR_PATH[len("/drake/"):]),
                                  strict=True):
            params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1 / 60,
                                             prefix=prefix,
                                             delete_on_initialization_event=False)
            out.append(MeshcatVisualizer.AddToBuilder(builder, player.scene.scene_graph,
                                                      meshcat, params))
        meshcat.SetTransform(FAR_PATH, X_WF)
        meshcat.SetCameraPose(np.array([3.2, -0.6, 1.7]), np.array([0.0, 0.0, 0.0]))
        return out

    def run(self, rally_id: str, serve: dict, seed: int) -> RallyResult:
        """Play one rally from a serve (a rally-file record coming to the near robot).

        Args:
            rally_id: Id written to the result.
            serve: The serve's initial state (rally-file record, frame W).
            seed: Seed of the rally's random draws (cameras, aims).

        Returns:
            The rally's result.
        """
        wall0 = time.perf_counter()
        referee = Referee(self.scenario.rally.max_hits)
        rngs = [np.random.default_rng([seed, _AIM_STREAM, side]) for side in (NEAR, FAR)]
        context = self._reset(ballmod.state_from_record(serve, self.scenario.ball), seed, rngs)
        if self._visualizers:
            self._visualizers[0].DeleteRecording()
            self._visualizers[0].StartRecording()
            self._far_log.FindMutableLog(context).Clear()
        self.simulator.Initialize()
        t_max = self.scenario.rally.seconds_per_hit * (referee.max_hits + 1) + 1.0
        interval = self.interval
        interval.start(_NO_END)
        while referee.ended is None:
            self._capture(interval.state)
            t_stop = min(min(p.strike.next_capture_time(self._strike_context(p))
                             for p in self.players), t_max)
            self.simulator.AdvanceTo(t_stop)
            interval.advance(context, t_stop, _NO_END)
            for hit in referee.update(self._events()):
                self._on_hit(hit, rngs)
            if context.get_time() >= t_max - 1e-9:
                referee.stop("timeout")
        if self._visualizers:
            near_vis = self._visualizers[0]
            near_vis.StopRecording()
            far = self.players[FAR].scene
            add_far_frames(near_vis.get_mutable_recording(), far.plant, far.scene_graph,
                           self._far_log, context)
            states = np.array(interval.states)
            add_ball_frames(self.meshcat, near_vis.get_mutable_recording(),
                            np.arange(len(states)) * self.scenario.simulation.time_step,
                            states[:, 0:3], self.scenario.ball.radius)
            near_vis.PublishRecording()
        t_log, p_log = self._ball_track()
        receiver = self.players[referee.receiver]
        record = receiver.strike.record(self._strike_context(receiver))
        referee.detail = (f"{SIDES[referee.receiver]} robot: {record.n_plans} plans"
                          + (f", last attempt: {record.reason}" if record.reason else ""))
        result = RallyResult.from_referee(rally_id, referee, time.perf_counter() - wall0,
                                          context.get_time(), t_log, p_log)
        _LOG.info("rally %s: %d returns, ended by %s (%s; %s), %.1f s simulated, %.1f s wall",
                  rally_id, result.hits, result.ended_by, result.end_reason, result.end_detail,
                  result.simulated_time_s, result.wall_time_s)
        return result

    def _strike_context(self, player: Player) -> Context:
        return player.strike_context(self.simulator.get_mutable_context())

    def _events(self) -> list[ballmod.BallEvent]:
        """The ball's events so far."""
        return self.interval.events

    def _ball_track(self) -> tuple[np.ndarray, np.ndarray]:
        """The ball's times (T,) [s] and positions (T, 3) [m] in W, every 10 plant steps."""
        states = np.array(self.interval.states)[::_BALL_LOG_STEPS]
        period = _BALL_LOG_STEPS * self.scenario.simulation.time_step
        return np.arange(states.shape[0]) * period, states[:, 0:3]

    def _capture(self, x_W: np.ndarray) -> None:
        """Each strike system's step at this stop on the ball's state x_W (9,); its playback."""
        root = self.simulator.get_mutable_context()
        for side, player in enumerate(self.players):
            x = x_W if side == NEAR else _MIRROR @ x_W  # (the ball's state in F)
            player.capture(root, x[0:3])

    def _reset(self, x0: np.ndarray, seed: int, rngs: list[np.random.Generator]) -> Context:
        """The root context at time 0: defaults, both robots ready and at rest, the serve."""
        context = self.simulator.get_mutable_context()
        self.diagram.SetDefaultContext(context)
        context.SetTime(0.0)
        for log in self._logs:
            log.FindMutableLog(context).Clear()
        for side, player in enumerate(self.players):
            player.reset(context, ball_seed(seed, side),
                         self._target(side, rngs[side]) if side == NEAR else None)
        self.interval.reset(x0)
        return context

    def _on_hit(self, hit: Hit, rngs: list[np.random.Generator]) -> None:
        """A contact: record the striker's target and plans; the receiver tracks the ball."""
        striker, receiver = self.players[hit.by], self.players[1 - hit.by]
        strike_context = self._strike_context(striker)
        target_own = striker.strike.target(strike_context)
        hit.target_W = target_own if hit.by == NEAR else _MIRROR[:3, :3] @ target_own
        hit.planning_latency_s = tuple(striker.strike.record(strike_context).latencies_s)
        receiver.strike.next_ball(self._strike_context(receiver),
                                  self._target(1 - hit.by, rngs[1 - hit.by]))
        _LOG.debug("t=%.3f s: %s struck the ball", hit.t, SIDES[hit.by])

    def _target(self, side: int, rng: np.random.Generator) -> np.ndarray:
        """Robot ``side``'s next landing target in its own frame, by its aim."""
        scenario = self.scenarios[side]
        opponent = self.players[1 - side]
        return aim_against(scenario.aim, scenario.planner.landing_target, rng, opponent.robot,
                           self._paddle_x(opponent))

    def _paddle_x(self, player: Player) -> float:
        """The x [m] of a robot's paddle in its own frame."""
        plant = player.scene.plant
        context = plant.GetMyContextFromRoot(self.simulator.get_context())
        return float(plant.EvalBodyPoseInWorld(context, player.scene.paddle).translation()[0])
