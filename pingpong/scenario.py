"""Typed strike scenarios, loaded from YAML with pydrake's ``yaml_load_typed``.

One YAML file holds named scenarios (top-level keys); each is a :class:`Scenario`, and any
field left out keeps the default below. Paths in a scenario are relative to the repository
root unless absolute. Every random draw of a run goes through ``random_seed``.
"""



import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from pingpong.ball import BallParams, BallSource, Launcher, RallyFile
from pingpong.perception import CameraParams, EstimatorParams, PredictorParams
from pingpong.strike import PlannerParams, StrikingParams

from .exceptions import ScenarioError

__all__ = [
    "REPO_ROOT",
    "SCENARIO_FILE",
    "METHODS",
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
    # Where the balls come from: !RallyFile {...} (default), !Launcher {...}, !PaperPoints {...}.
    balls: BallSource = field(default_factory=RallyFile)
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
        self._validate_balls()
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
        for sub in ("ball", "camera"):
            obj = getattr(self, sub)
            if hasattr(obj, "validate"):
                try:
                    obj.validate()
                except ValueError as err:
                    raise ScenarioError(f"{sub}: {err}") from err
        return self


    def _validate_balls(self) -> None:
        balls = self.balls
        tag = "balls"
        if balls.count < 0:
            raise ScenarioError(f"{tag}.count: must be >= 0, got {balls.count}")
        if isinstance(balls, RallyFile):
            if balls.first < 0:
                raise ScenarioError(f"{tag}.first: must be >= 0, got {balls.first}")
            return
        if balls.count == 0:
            raise ScenarioError(f"{tag}.count: !{type(balls).__name__} needs a count > 0, got 0")
        boxes = [("p_min", "p_max", 3)]
        if isinstance(balls, Launcher):
            boxes.append(("bounce_min", "bounce_max", 2))
        for lo, hi, n in boxes:
            for name in (lo, hi):
                value = getattr(balls, name)
                if len(value) != n:
                    raise ScenarioError(f"{tag}.{name}: needs {n} numbers, got {value}")
            if any(a > b for a, b in zip(getattr(balls, lo), getattr(balls, hi), strict=True)):
                raise ScenarioError(f"{tag}.{lo}: {getattr(balls, lo)} exceeds "
                                    f"{hi} {getattr(balls, hi)}")
        if isinstance(balls, Launcher) and not (
                0.0 < balls.flight_time_min <= balls.flight_time_max):
            raise ScenarioError(f"{tag}.flight_time_min: needs 0 < flight_time_min <= "
                                f"flight_time_max, got {balls.flight_time_min} and "
                                f"{balls.flight_time_max}")
        if not balls.spin_max >= 0.0:
            raise ScenarioError(f"{tag}.spin_max: must be >= 0, got {balls.spin_max}")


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
        for option in typing.get_args(f.type) or (f.type,):
            if dataclasses.is_dataclass(option):
                _resolve_annotations(option, seen)


class _Tagged(dict):
    """A YAML mapping with a type tag (``!Launcher {...}``); ``tag`` without the ``!``."""

    tag: str = ""


def _tagged_loader() -> type:
    """A PyYAML safe loader that keeps ``!Tag`` mappings as :class:`_Tagged` dicts."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def construct(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> _Tagged:
        out = _Tagged(loader.construct_mapping(node, deep=True)
                      if isinstance(node, yaml.MappingNode) else {})
        out.tag = suffix
        return out

    Loader.add_multi_constructor("!", construct)
    return Loader


def _read_yaml(file: str | Path) -> object:
    import yaml

    try:
        return yaml.load(Path(file).read_text(), Loader=_tagged_loader())  # noqa: S506
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ScenarioError(f"cannot read scenario file {file}: {err}") from err


def _union_choice(value: object, kind: object, name: str) -> type:
    """The alternative of a union field that a (tagged) YAML value selects."""
    options = typing.get_args(kind)
    if not isinstance(value, _Tagged):
        return options[0]
    for option in options:
        if option.__name__ == value.tag:
            return option
    raise ScenarioError(f"{name}: unknown type tag !{value.tag} (choose one of "
                        f"{', '.join('!' + o.__name__ for o in options)})")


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
        if isinstance(kind, types.UnionType) and all(
                dataclasses.is_dataclass(o) for o in typing.get_args(kind)):
            _check_types(value, _union_choice(value, kind, name), name)
        elif dataclasses.is_dataclass(kind):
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
    data = _read_yaml(file)
    if not isinstance(data, dict):
        raise ScenarioError(f"{file}: expected named scenarios (a mapping), got {type(data)}")
    return list(data)


def load_scenario(name: str = "rally", file: str | Path = SCENARIO_FILE) -> Scenario:
    """Load the scenario ``name`` from ``file`` and validate it.

    Raises:
        ScenarioError: unknown name, an unknown or mistyped field (naming it and the value),
            or an invalid value.
    """
    names = scenario_names(file)
    if name not in names:
        raise ScenarioError(f"scenario {name!r} is not in {file}; choose one of {names}")
    _resolve_annotations(Scenario)
    _check_types(_read_yaml(file)[name] or {}, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(file), child_name=name,
                                   defaults=Scenario())
    except (RuntimeError, ValueError, TypeError) as err:  # what the checks above did not see
        raise ScenarioError(f"{file}: scenario {name!r}: {err}") from err
    return scenario.validate()


def replace(scenario: Scenario, **changes: object) -> Scenario:
    """A copy of ``scenario`` with top-level fields replaced (then validated)."""
    return dataclasses.replace(scenario, **changes).validate()
