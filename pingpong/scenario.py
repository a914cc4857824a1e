"""Typed strike scenarios, loaded from YAML with pydrake's ``yaml_load_typed``.

One YAML file holds named scenarios (top-level keys); each is a :class:`Scenario`, and any
field left out keeps the default below. Paths in a scenario are relative to the repository
root unless absolute. Every random draw of a run goes through ``random_seed``.
"""



import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from .ball import BallParams
from .camera import CameraParams
from .estimator import EstimatorParams
from .exceptions import PingpongError
from .predictor import PredictorParams
from .striking import StrikingParams

__all__ = [
    "REPO_ROOT",
    "SCENARIO_FILE",
    "METHODS",
    "BALL_SOURCES",
    "LauncherParams",
    "BallSource",
    "PlannerParams",
    "SimulationParams",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "scenario_names",
    "resolve_path",
]

REPO_ROOT = Path(__file__).resolve().parents[1]
#: The shipped scenarios.
SCENARIO_FILE = REPO_ROOT / "scenarios" / "strike.yaml"
#: Strike methods, evaluated by the same code: the paper's eq. 13 blend (default); the paper's
#: baseline (weights of the demonstration whose goal is nearest); one style only.
METHODS = ("sadmp", "nearest_dmp", "forehand_only", "backhand_only")
#: Where the balls of a scenario come from.
BALL_SOURCES = ("file", "launcher", "paper_points")


class ScenarioError(PingpongError, ValueError):
    """A scenario file or field is invalid (the message names the field and the value)."""


@dataclass
class LauncherParams:
    """A seeded ball launcher on the opponent's side (uniform draws in the stated ranges)."""

    # Launch point p_WB, lower and upper corners, in metres (frame W).
    p_min: list[float] = field(default_factory=lambda: [-0.4, 1.3, 0.15])
    p_max: list[float] = field(default_factory=lambda: [0.4, 1.6, 0.35])
    # Landing point of the first bounce on the robot's half, corners of a rectangle (x, y) in m.
    bounce_min: list[float] = field(default_factory=lambda: [-0.45, -1.1])
    bounce_max: list[float] = field(default_factory=lambda: [0.35, -0.5])
    # Flight time to that bounce, in seconds.
    flight_time_min: float = 0.35
    flight_time_max: float = 0.5
    # Spin: each component uniform in ±spin_max, in rad/s.
    spin_max: float = 30.0


@dataclass
class BallSource:
    """The balls of a scenario (contract 2: a ball-state file, a count, a seed)."""

    kind: str = "file"  # one of BALL_SOURCES
    # kind "file": ball states in the format of deepmind_rallies.json, frame W.
    file: str = "scenarios/data/rallies_subset.json"
    count: int = 0  # number of balls (0 = all of the file; launcher/paper_points: required)
    first: int = 0  # index of the first record used from the file
    incoming_only: bool = True  # skip records that do not move toward the robot (vel_y >= 0)
    launcher: LauncherParams = field(default_factory=LauncherParams)


@dataclass
class PlannerParams:
    """Strike planning (each a scenario parameter)."""

    landing_target: list[float] = field(default_factory=lambda: [0.0, 0.8, 0.0])  # m, W
    lock_time: float = 0.06  # s before the hit after which the plan is no longer changed
    replan_period: float = 0.02  # s, shortest time between two re-plans
    min_swing_time: float = 0.12  # s, a ball arriving sooner than this after the first plan
    follow_through: float = 0.12  # s of deceleration after the hit
    return_time: float = 0.6  # s to go back to the ready posture after the follow-through
    knot_dt: float = 0.02  # s between IK knots of the paddle path
    dmp_dt: float = 0.002  # s, grid of the DMP rollout
    swing_time: float = 0.45  # s, swing from the ready posture to the impact when time allows
    replan_tolerance: float = 0.005  # m, re-plan only if p_WS moved more (or t_S by this / 1 m/s)


@dataclass
class SimulationParams:
    """The closed-loop simulation."""

    time_step: float = 0.001  # s, discrete MultibodyPlant step
    max_time: float = 1.6  # s of simulated time per ball (from the ball's initial state)
    kp: float = 900.0  # 1/s², inverse-dynamics controller position gain
    kd: float = 60.0  # 1/s, velocity gain
    after_contact: float = 0.05  # s simulated after the paddle contact (then a ball rollout)
    landing_horizon: float = 2.0  # s, ball rollout after the simulation to find the landing


@dataclass
class Scenario:
    """One strike scenario."""

    random_seed: int = 0  # every random draw of the run (camera noise, launcher) derives from it
    method: str = "sadmp"  # one of METHODS
    demonstrations: str = "scenarios/demonstrations/strokes.json"
    model: str = ""  # a saved SADMP model; empty: learned from the demonstrations at start
    balls: BallSource = field(default_factory=BallSource)
    ball: BallParams = field(default_factory=BallParams)
    camera: CameraParams = field(default_factory=CameraParams)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    predictor: PredictorParams = field(default_factory=PredictorParams)
    striking: StrikingParams = field(default_factory=StrikingParams)
    planner: PlannerParams = field(default_factory=PlannerParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)

    def validate(self) -> "Scenario":
        """Raise :class:`ScenarioError` naming the first invalid field and its value."""
        if self.method not in METHODS:
            raise ScenarioError(f"method: {self.method!r} is not one of {METHODS}")
        if self.balls.kind not in BALL_SOURCES:
            raise ScenarioError(f"balls.kind: {self.balls.kind!r} is not one of {BALL_SOURCES}")
        if self.balls.count < 0:
            raise ScenarioError(f"balls.count: must be >= 0, got {self.balls.count}")
        if self.balls.kind != "file" and self.balls.count == 0:
            raise ScenarioError(f"balls.count: kind {self.balls.kind!r} needs a count > 0")
        if len(self.planner.landing_target) != 3:
            raise ScenarioError(
                f"planner.landing_target: needs 3 numbers, got {self.planner.landing_target}")
        if not self.planner.landing_target[1] > 0.0:
            raise ScenarioError("planner.landing_target: must lie on the opponent's half "
                                f"(y > 0), got {self.planner.landing_target}")
        for name in ("lock_time", "replan_period", "follow_through", "return_time", "knot_dt",
                     "dmp_dt", "min_swing_time"):
            value = getattr(self.planner, name)
            if not value > 0.0:
                raise ScenarioError(f"planner.{name}: must be > 0, got {value!r}")
        for name in ("time_step", "max_time", "kp", "kd"):
            value = getattr(self.simulation, name)
            if not value > 0.0:
                raise ScenarioError(f"simulation.{name}: must be > 0, got {value!r}")
        launcher = self.balls.launcher
        for name, n in (("p_min", 3), ("p_max", 3), ("bounce_min", 2), ("bounce_max", 2)):
            value = getattr(launcher, name)
            if len(value) != n:
                raise ScenarioError(f"balls.launcher.{name}: needs {n} numbers, got {value}")
        for lo, hi in (("p_min", "p_max"), ("bounce_min", "bounce_max")):
            if any(a > b for a, b in zip(getattr(launcher, lo), getattr(launcher, hi),
                                         strict=True)):
                raise ScenarioError(f"balls.launcher.{lo}: {getattr(launcher, lo)} exceeds "
                                    f"{hi} {getattr(launcher, hi)}")
        if not 0.0 < launcher.flight_time_min <= launcher.flight_time_max:
            raise ScenarioError("balls.launcher.flight_time_min: needs 0 < flight_time_min <= "
                                f"flight_time_max, got {launcher.flight_time_min} and "
                                f"{launcher.flight_time_max}")
        if not launcher.spin_max >= 0.0:
            raise ScenarioError(f"balls.launcher.spin_max: must be >= 0, got {launcher.spin_max}")
        if self.balls.first < 0:
            raise ScenarioError(f"balls.first: must be >= 0, got {self.balls.first}")
        for sub in ("ball", "camera"):
            obj = getattr(self, sub)
            if hasattr(obj, "validate"):
                try:
                    obj.validate()
                except ValueError as err:
                    raise ScenarioError(f"{sub}: {err}") from err
        return self


def _resolve_annotations(cls: type, seen: set[type] | None = None) -> None:
    """Replace string annotations (PEP 563) of dataclass fields by the real types.

    pydrake's ``yaml_load_typed`` reads ``dataclasses.fields(cls)[i].type``, which is a string
    in modules that use ``from __future__ import annotations``.
    """
    seen = set() if seen is None else seen
    if cls in seen or not dataclasses.is_dataclass(cls):
        return
    seen.add(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        f.type = hints[f.name]
        if dataclasses.is_dataclass(f.type):
            _resolve_annotations(f.type, seen)


def _check_types(data: object, cls: type, where: str) -> None:
    """Check a YAML mapping against dataclass ``cls``, naming the first bad field and value."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where or 'scenario'}: expected a mapping, got {data!r}")
    fields = {f.name: f.type for f in dataclasses.fields(cls)}
    for key, value in data.items():
        name = f"{where}.{key}" if where else str(key)
        if key not in fields:
            raise ScenarioError(f"{name}: unknown field (known: {sorted(fields)})")
        kind = fields[key]
        if dataclasses.is_dataclass(kind):
            _check_types(value, kind, name)
        elif kind is float and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ScenarioError(f"{name}: expected a number, got {value!r}")
        elif kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise ScenarioError(f"{name}: expected an integer, got {value!r}")
        elif kind is bool and not isinstance(value, bool):
            raise ScenarioError(f"{name}: expected true or false, got {value!r}")
        elif kind is str and not isinstance(value, str):
            raise ScenarioError(f"{name}: expected a string, got {value!r}")
        elif typing.get_origin(kind) is list and (
            not isinstance(value, list)
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
        ):
            raise ScenarioError(f"{name}: expected a list of numbers, got {value!r}")


def resolve_path(path: str) -> Path:
    """A scenario path: absolute as given, else relative to the repository root."""
    p = Path(path)
    return p if p.is_absolute() else REPO_ROOT / p


def scenario_names(file: str | Path = SCENARIO_FILE) -> list[str]:
    """Names of the scenarios in a YAML file (its top-level keys)."""
    import yaml

    try:
        data = yaml.safe_load(Path(file).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ScenarioError(f"cannot read scenario file {file}: {err}") from err
    if not isinstance(data, dict):
        raise ScenarioError(f"{file}: expected named scenarios (a mapping), got {type(data)}")
    return list(data)


def load_scenario(name: str = "rally", file: str | Path = SCENARIO_FILE) -> Scenario:
    """Load the scenario ``name`` from ``file`` and validate it.

    Raises:
        ScenarioError: unknown name, an unknown or mistyped field (naming it and the value),
            or an invalid value.
    """
    import yaml

    names = scenario_names(file)
    if name not in names:
        raise ScenarioError(f"scenario {name!r} is not in {file}; choose one of {names}")
    _resolve_annotations(Scenario)
    _check_types(yaml.safe_load(Path(file).read_text())[name] or {}, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(file), child_name=name,
                                   defaults=Scenario())
    except (RuntimeError, ValueError, TypeError) as err:  # what the checks above did not see
        raise ScenarioError(f"{file}: scenario {name!r}: {err}") from err
    return scenario.validate()


def replace(scenario: Scenario, **changes: object) -> Scenario:
    """A copy of ``scenario`` with top-level fields replaced (then validated)."""
    return dataclasses.replace(scenario, **changes).validate()
