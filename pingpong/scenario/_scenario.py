"""The scenario's dataclasses: every section's parameters in one typed object.

Each section's parameter class lives with the code it configures (``BallParams`` in
``pingpong.ball``, ``PlannerParams`` in ``pingpong.strike``, ...) and checks its own fields as
it is made (the rules beside the fields, :mod:`pingpong._validation`); the scenario gathers
them and checks the rules between sections.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pingpong import data_root
from pingpong._names import SCENARIO_FILE as _SHIPPED
from pingpong._validation import Checked, param, renamed
from pingpong.ball import BallParams, BallSource, RallyFile
from pingpong.exceptions import ScenarioError
from pingpong.perception import CameraParams, EstimatorParams, PredictorParams
from pingpong.robot import ControllerParams, IkOptions, RobotSpec
from pingpong.strike import METHOD_NAMES, AimParams, LatencyParams, PlannerParams, StrikingParams

__all__ = ["METHODS", "REPO_ROOT", "RallyParams", "SCENARIO_FILE", "Scenario", "SimulationParams"]

#: The folder holding the shipped ``scenarios/`` and ``models/`` (the repository root in a
#: checkout, the package's data folder in an installed wheel; see :mod:`pingpong._resources`).
REPO_ROOT = data_root()
#: The shipped scenarios.
SCENARIO_FILE = _SHIPPED
#: Strike methods (the registry of ``pingpong.strike``): the paper's eq. 13 blend (default);
#: the paper's baseline (weights of the demonstration whose goal is nearest); one style only.
METHODS: tuple[str, ...] = METHOD_NAMES


@dataclass
class SimulationParams(Checked):
    """The closed-loop simulation."""

    _error = ScenarioError

    time_step: float = param(0.001, gt=0.0, le=0.01, unit="s")  # discrete MultibodyPlant step
    # s of simulated time per ball (from the ball's initial state)
    max_time: float = param(1.6, gt=0.0, le=10.0, unit="s")
    # Gains of the inverse-dynamics controller (kp 1/s^2, kd 1/s, ki 1/s^3).
    controller: ControllerParams = field(default_factory=ControllerParams)
    # s simulated after the paddle contact (then a ball rollout)
    after_contact: float = param(0.05, ge=0.0, le=2.0, unit="s")
    # s, ball rollout after the simulation to find the landing
    landing_horizon: float = param(2.0, gt=0.0, le=10.0, unit="s")


@dataclass
class RallyParams(Checked):
    """Two robots playing each other (``pingpong rally``, contract 7).

    The second robot stands at the far end: the first one mirrored (W rotated by 180 degrees
    about z), or ``opponent_robot`` when given; it sees the ball, plans and aims in its own
    mirrored frame, with the scenario's other sections.
    """

    _error = ScenarioError

    # returns (both robots together) after which a rally stops
    max_hits: int = param(100, ge=1, le=100000)
    # The second robot's robot section (None: the first one's, mirrored).
    opponent_robot: RobotSpec | None = None
    opponent_aim: AimParams = field(default_factory=AimParams)  # the second robot's aim
    # s of simulated time allowed per return (then it stops)
    seconds_per_hit: float = param(1.5, gt=0.0, le=100.0, unit="s")


@dataclass
class Scenario(Checked):
    """One strike scenario (each section checked as it is made; here the rules between them)."""

    _error = ScenarioError

    description: str = param("")  # one line for ``pingpong list``
    # every random draw of the run (camera noise, launcher) derives from it
    random_seed: int = param(0, ge=0, le=4294967295)
    method: str = param("sadmp", choices=METHODS)  # one of METHODS
    demonstrations: str = param("scenarios/demonstrations/strokes.json")
    # a saved SADMP model; empty: learned from the demonstrations at start
    model: str = param("")
    # Where the balls come from: !RallyFile {...} (default), !Launcher {...}, !PaperPoints {...}.
    balls: BallSource = field(default_factory=RallyFile)
    ball: BallParams = field(default_factory=BallParams)
    camera: CameraParams = field(default_factory=CameraParams)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    predictor: PredictorParams = field(default_factory=PredictorParams)
    striking: StrikingParams = field(default_factory=StrikingParams)
    planner: PlannerParams = field(default_factory=PlannerParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)
    ik: IkOptions = field(default_factory=IkOptions)  # the arm's IK tolerances and weights
    # The robot (contract 6): any seven-DoF arm model, its base pose X_WB, its paddle mount and
    # its base (fixed | stepping); the defaults are the project's humanoid on a fixed base.
    robot: RobotSpec = field(default_factory=RobotSpec)
    # The loop's planning latency and actuation delay (the camera's latency is camera.latency).
    latency: LatencyParams = field(default_factory=LatencyParams)
    aim: AimParams = field(default_factory=AimParams)  # where the returns are aimed
    rally: RallyParams = field(default_factory=RallyParams)  # two robots playing each other

    def __post_init__(self) -> None:
        """Check the fields; a message names the field's path in the file (no class name)."""
        try:
            super().__post_init__()
        except ScenarioError as err:
            raise ScenarioError(renamed(err, Scenario, "")) from err

    def validate(self) -> Scenario:
        """Check every section again (after a change); return self."""
        try:
            return super().validate()
        except ScenarioError as err:
            raise ScenarioError(renamed(err, Scenario, "")) from err

    def _check_more(self) -> None:
        """The lean needs the stepping base."""
        if self.robot.base != "stepping" and self.robot.stepping.leans:
            raise ScenarioError(f"robot.stepping.lean_range_deg: the lean needs "
                                f"robot.base: stepping (the base is {self.robot.base!r}), got "
                                f"{self.robot.stepping.lean_range_deg} deg")
