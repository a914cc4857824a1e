"""One robot's closed loop in a diagram: its plant, strike system, controller, actuation delay.

`add_player` builds what `StrikeSimulation` (one robot) and a rally (two) share: the robot's
description and kinematics, a plant with the robot and the table, its `StrikeSystem` (camera,
estimator, planner), the inverse-dynamics controller, and the actuation delay between them.
The loop takes the captures: the strike system keeps a context of its own beside the diagram
(a Python system in the diagram would cost every simulator step, even one without events or
connected ports) and a `ReferencePlayback` feeds the controller.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import DiscreteTimeDelay

from pingpong.robot import (
    ArmController,
    ArmKinematics,
    ArmScene,
    IkOptions,
    RobotDescription,
    add_arm_and_table,
    add_arm_controller,
    describe_robot,
)
from pingpong.scenario import Scenario
from pingpong.strike import StrikePlanner, StrikeSystem
from sadmp import StyleAdaptiveDMP

from ._playback import ReferencePlayback

__all__ = ["Player", "add_player"]

_KIN_CACHE: dict[tuple, ArmKinematics] = {}


def _kinematics(options: IkOptions, robot: RobotDescription) -> ArmKinematics:
    """One shared ArmKinematics per process, IK options and robot (construction ~0.1 s)."""
    spec = robot.spec
    key = (dataclasses.astuple(options), spec.model, spec.base_frame, tuple(spec.arm_joints),
           spec.paddle_frame, spec.X_WB.GetDeterministicValue().GetAsMatrix34().tobytes(),
           spec.X_FH.GetDeterministicValue().GetAsMatrix34().tobytes())
    if key not in _KIN_CACHE:
        _KIN_CACHE[key] = ArmKinematics(dataclasses.replace(options), spec, robot.posture,
                                        robot.seeds)
    return _KIN_CACHE[key]


@dataclasses.dataclass
class Player:
    """One robot's loop in a diagram (see `add_player`).

    Attributes:
        robot: The robot's description.
        kin: Its kinematics (shared per process).
        scene: Its plant (robot and table) and scene graph.
        strike: Its strike system (beside the diagram, in ``own_context``).
        control: Its controller.
        delay: The actuation delay line, or None.
        playback: The reference's playback (`fill` it at each stop).
        own_context: The strike system's context.
    """

    robot: RobotDescription
    kin: ArmKinematics
    scene: ArmScene
    strike: StrikeSystem
    control: ArmController
    delay: DiscreteTimeDelay | None
    playback: ReferencePlayback
    own_context: Context

    def strike_context(self, root: Context) -> Context:
        """The strike system's context, its time set to the root's."""
        self.own_context.SetTime(root.get_time())
        return self.own_context

    def capture(self, root: Context, p_WB: np.ndarray) -> Context:
        """The loop's capture at the root's time.

        The strike system's step on the true ball position p_WB (3,) [m] in its own world
        frame, then its playback filled. Returns the strike system's context.
        """
        strike_context = self.strike_context(root)
        self.strike.capture(strike_context, p_WB)
        self.playback.fill(root, strike_context)
        return strike_context

    @property
    def reference(self) -> OutputPort:
        """The reference the controller follows (before the actuation delay)."""
        return self.playback.output

    def reset(self, root: Context, seed: int, target: np.ndarray | None) -> None:
        """The robot at rest in its ready posture, its strike system started for a ball.

        Args:
            root: The diagram's root context (already at its defaults and time 0).
            seed: The strike system's seed (`StrikeSystem.start_ball`).
            target: The ball's landing target (3,) [m] (None: the planner's).
        """
        plant, layout = self.scene.plant, self.scene.layout
        q0 = np.zeros(layout.n)
        q0[layout.arm] = self.strike.planner.q_ready
        plant_context = plant.GetMyMutableContextFromRoot(root)
        plant.SetPositions(plant_context, q0)
        plant.SetVelocities(plant_context, np.zeros(layout.n))
        self.strike.SetDefaultContext(self.own_context)
        strike_context = self.strike_context(root)
        self.strike.start_ball(strike_context, seed, target)
        self.playback.fill(root, strike_context)
        if self.delay is not None:
            _reset_delay(self.delay, root, self.strike, strike_context)


def add_player(builder: DiagramBuilder, scenario: Scenario, model: StyleAdaptiveDMP,
               prefix: str = "") -> Player:
    """Add one robot's loop to a builder (its ball input left unconnected).

    Args:
        builder: The builder.
        scenario: The robot's scenario (robot, method, camera, estimator, planner, latency).
        model: Its strike model.
        prefix: Prefix of the systems' names ("": the names of a one-robot diagram).

    Returns:
        The player's handles.
    """
    sim = scenario.simulation
    robot = describe_robot(scenario.robot)
    kin = _kinematics(scenario.ik, robot)
    planner = StrikePlanner(model, kin, scenario.method, scenario.planner, scenario.ball,
                            scenario.predictor, scenario.striking, robot)
    scene = add_arm_and_table(builder, time_step=sim.time_step, robot=scenario.robot)
    if prefix:
        scene.plant.set_name(f"{prefix}plant")
        scene.scene_graph.set_name(f"{prefix}scene_graph")
    strike = StrikeSystem(planner, scenario.camera, scenario.estimator, layout=scene.layout,
                          latency=scenario.latency)
    strike.set_name(f"{prefix}strike")
    own_context = strike.CreateDefaultContext()
    control = add_arm_controller(builder, scene, sim.controller, prefix)
    playback = ReferencePlayback(builder, strike, sim.time_step, strike.period,
                                 f"{prefix}reference_playback")
    delay = _connect_reference(builder, playback.output, control.reference,
                              scenario.latency.actuation, sim.time_step,
                              f"{prefix}strike_actuation_delay")
    return Player(robot, kin, scene, strike, control, delay, playback, own_context)


def _connect_reference(builder: DiagramBuilder, source: OutputPort, reference: InputPort,
                      delay: float, time_step: float, name: str) -> DiscreteTimeDelay | None:
    """Connect the strike system's reference to the controller, through the actuation delay.

    Args:
        builder: The builder holding both.
        source: The reference (the playback of the strike system's, which leads its plans by
            ``delay``).
        reference: The controller's reference input.
        delay: The actuation delay [s], rounded to whole plant steps (0: a direct connection).
        time_step: The plant's step [s].
        name: The delay line's name.

    Returns:
        The delay line (None without a delay).
    """
    steps = int(round(delay / time_step))
    if steps == 0:
        builder.Connect(source, reference)
        return None
    line = builder.AddNamedSystem(name, DiscreteTimeDelay(time_step, steps, source.size()))
    builder.Connect(source, line.get_input_port())
    builder.Connect(line.get_output_port(), reference)
    return line


def _reset_delay(line: DiscreteTimeDelay, root: Context, strike: StrikeSystem,
                 strike_context: Context) -> None:
    """Fill the delay line with the strike system's current reference (the arm at rest)."""
    value = np.asarray(strike.GetOutputPort("reference").Eval(strike_context))
    state = line.GetMyMutableContextFromRoot(root).get_mutable_discrete_state(0)
    state.SetFromVector(np.tile(value, state.size() // value.size))
