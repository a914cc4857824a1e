"""Typed strike scenarios, loaded from YAML with pydrake's ``yaml_load_typed``.

One YAML file holds named scenarios (top-level keys); each is a :class:`Scenario`, and any
field left out keeps the default below. A relative path in a YAML file is relative to its
folder; a default path names the shipped data (``scenarios/`` of the repository or package).
Every random draw of a run goes through ``random_seed``. :meth:`Scenario.validate` checks every
field before anything runs.
"""

import dataclasses
import functools
import math
import re
import types
import typing
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from pingpong import data_root
from pingpong.ball import (
    TABLE_HALF_LENGTH,
    TABLE_HALF_WIDTH,
    BallDataError,
    BallParams,
    BallSource,
    RallyFile,
    load_ball_states,
)
from pingpong.perception import CameraParams, EstimatorParams, PredictorParams
from pingpong.strike import PlannerParams, StrikingParams

from .exceptions import ScenarioError

__all__ = ["REPO_ROOT", "SCENARIO_FILE", "METHODS", "SimulationParams", "Scenario",
           "ScenarioError", "load_scenario", "scenario_names", "resolve_path"]

#: The folder holding the shipped ``scenarios/`` and ``models/`` (the repository root in a
#: checkout, the package's data folder in an installed wheel; see :mod:`pingpong._resources`).
REPO_ROOT = data_root()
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
        """Check every field's range (types were checked on reading the YAML); return self.

        Raises:
            ScenarioError: ``<field>: <what is wrong>, got <value> [unit]``, the first bad field.
        """
        if self.method not in METHODS:
            raise ScenarioError(f"method: must be one of {', '.join(METHODS)}, "
                                f"got {self.method!r}")
        for path, key, value in _numbers(self):
            _check_number(path, key, value)
        _check_order(self)
        for name in _SECTIONS:  # a section's own checks, e.g. BallParams.validate()
            check = getattr(getattr(self, name, None), "validate", None)
            try:
                check and check()
            except (ValueError, TypeError) as err:
                text = str(err) if str(err).startswith(f"{name}.") else f"{name}: {err}"
                raise ScenarioError(text) from err
        return self


#: Range and unit of every numeric field: per section, "field interval [unit]; ...". Ball
#: sources are keyed by their class; list components by index (``landing_target[1]``), else the
#: range applies to every component. A number without an entry must still be finite.
_RANGE_TEXT = {
    "": "random_seed [0, 4294967295]",
    "ball": "radius (0, 0.1] m; mass (0, 1] kg; gravity (0, 100] m/s^2; k_drag [0, 10] 1/m; "
            "k_magnus [0, 1]; table_restitution [0, 1]; table_friction [0, 2]; "
            "paddle_restitution [0, 1]; paddle_friction [0, 2]; paddle_radius (0, 0.5] m; "
            "max_substep (0, 0.01] s",
    "camera": "rate_hz (0, 10000] Hz; sigma [0, 0.1] m; latency [0, 0.5] s; "
              "dropout_prob [0, 1); outlier_prob [0, 1]; outlier_sigma (0, 10] m",
    "estimator": "meas_sigma (0, 0.1] m; accel_noise [0, inf) m/s^2/sqrt(Hz); "
                 "spin_noise [0, inf) rad/s/sqrt(s); init_spin_sigma (0, inf) rad/s; "
                 "bounce_vel_sigma [0, inf) m/s; bounce_spin_sigma [0, inf) rad/s; "
                 "gate_chi2 (0, inf); max_rejections [1, inf); max_step (0, 0.1] s; "
                 "max_init_speed (0, inf) m/s",
    "predictor": "y_strike [-3, 0) m; horizon (0, 10] s; step (0, 0.5] s; sigma_alpha (0, 1]",
    "striking": "net_clearance [0, 2] m; min_net_margin [0, 1] m; horizon (0, 10] s; "
                "step (0, 0.1] s; landing_tolerance (0, 0.1] m",
    "planner": f"landing_target[0] [-{TABLE_HALF_WIDTH}, {TABLE_HALF_WIDTH}] m; "
               f"landing_target[1] (0, {TABLE_HALF_LENGTH}] m; landing_target[2] [-1, 1] m; "
               "lock_time (0, 1] s; replan_period (0, 1] s; min_swing_time (0, 2] s; "
               "follow_through (0, 2] s; return_time (0, 5] s; knot_dt (0, 0.1] s; "
               "dmp_dt (0, 0.01] s; swing_time (0, 2] s; replan_tolerance [0, 1] m",
    "simulation": "time_step (0, 0.01] s; max_time (0, 10] s; kp (0, inf) 1/s^2; "
                  "kd (0, inf) 1/s; after_contact [0, 2] s; landing_horizon (0, 10] s",
    "RallyFile": "count [0, inf); first [0, inf)",
    "Launcher": "count [1, inf); p_min (-inf, inf) m; p_max (-inf, inf) m; "
                "bounce_min (-inf, inf) m; bounce_max (-inf, inf) m; flight_time_min (0, 5] s; "
                "flight_time_max (0, 5] s; spin_max [0, 1000] rad/s",
    "PaperPoints": "count [1, inf); p_min (-inf, inf) m; p_max (-inf, inf) m; "
                   "spin_max [0, 1000] rad/s",
}
_RANGES = {f"{section}.{m[1]}".lstrip("."): (float(m[3]), float(m[4]), m[2] + m[5], m[6])
           for section, text in _RANGE_TEXT.items() for m in re.finditer(
               r"\s*([\w\[\]]+) ([\[(])([^,]+), ([^\])]+)([\])]) ?([^;]*)", text)}
#: Lengths of list fields (ball sources keyed by class).
_LENGTHS = {"planner.landing_target": 3, **{f"{c}.{n}": 3 for c in ("Launcher", "PaperPoints")
                                            for n in ("p_min", "p_max")},
            "Launcher.bounce_min": 2, "Launcher.bounce_max": 2}
_NOTES = {"planner.landing_target": " (on the opponent's half of the table: "
                                    f"|x| <= {TABLE_HALF_WIDTH} m, 0 < y <= {TABLE_HALF_LENGTH} m)"}
#: Pairs of fields (low, high) that must be ordered, component by component for lists.
_ORDERED = (("balls.p_min", "balls.p_max"), ("balls.bounce_min", "balls.bounce_max"),
            ("balls.flight_time_min", "balls.flight_time_max"),
            ("predictor.step", "predictor.horizon"), ("striking.step", "striking.horizon"),
            ("striking.min_net_margin", "striking.net_clearance"))
#: Sections whose parameter class may have its own ``validate()`` (run after the table).
_SECTIONS = ("balls", "ball", "camera", "estimator", "predictor", "striking", "planner")


def _fmt(value: object) -> str:
    """A value as messages write it (a float as Python writes it, a list of them)."""
    return "[" + ", ".join(map(_fmt, value)) + "]" if isinstance(value, list) else repr(value)


def _numbers(obj: object, prefix: str = "") -> Iterator[tuple[str, str, object]]:
    """``(path, range key, value)`` of every number and list of numbers below ``obj``."""
    for f in dataclasses.fields(obj):
        value, path = getattr(obj, f.name), f"{prefix}{f.name}"
        key = f"{type(obj).__name__}.{f.name}" if prefix == "balls." else path
        if dataclasses.is_dataclass(value):
            yield from _numbers(value, path + ".")
        elif isinstance(value, int | float) and not isinstance(value, bool) or (
                isinstance(value, list) and all(isinstance(v, int | float) for v in value)):
            yield path, key, value


def _unit_and_note(key: str) -> tuple[str, str]:
    """The unit (after a space) and the note of a range key (a ball source names its tag)."""
    unit = _RANGES.get(key, _RANGES.get(key.split("[")[0], (0, 0, "", "")))[3]
    note = _NOTES.get(key.split("[")[0], "") + (f" for !{key.split('.')[0]}"
                                                 if key[0].isupper() else "")
    return (f" {unit}" if unit else ""), note


def _check_number(path: str, key: str, value: float | list) -> None:
    """Raise ScenarioError unless ``value`` is finite, in its range and of its length."""
    unit, note = _unit_and_note(key)
    if isinstance(value, list):
        if len(value) != _LENGTHS.get(key, len(value)):
            raise ScenarioError(f"{path}: needs {_LENGTHS[key]} numbers{note}, "
                                f"got {_fmt(value)}{unit}")
        for i, v in enumerate(value):
            _check_number(f"{path}[{i}]", f"{key}[{i}]" if f"{key}[{i}]" in _RANGES else key, v)
        return
    if not math.isfinite(value):
        raise ScenarioError(f"{path}: must be finite{note}, got {_fmt(value)}{unit}")
    low, high, brackets, _ = _RANGES.get(key, (-math.inf, math.inf, "()", ""))
    if ((low < value if brackets[0] == "(" else low <= value)
            and (value < high if brackets[1] == ")" else value <= high)):
        return
    ops = (">" if brackets[0] == "(" else ">=", "<" if brackets[1] == ")" else "<=")
    lo, hi = (_fmt(int(b) if b.is_integer() else b) for b in (low, high))
    want = (f"{ops[0]} {lo}" if math.isinf(high) else f"{ops[1]} {hi}" if math.isinf(low)
            else f"in {brackets[0]}{lo}, {hi}{brackets[1]}")
    raise ScenarioError(f"{path}: must be {want}{unit}{note}, got {_fmt(value)}{unit}")


def _get(obj: object, path: str) -> object:
    """The value at a dotted field path (None where a field does not exist)."""
    return functools.reduce(lambda o, name: getattr(o, name, None), path.split("."), obj)


def _check_order(scenario: Scenario) -> None:
    """Raise ScenarioError if a low bound of :data:`_ORDERED` exceeds its high bound."""
    for low_path, high_path in _ORDERED:
        low, high = _get(scenario, low_path), _get(scenario, high_path)
        pairs = zip(low, high, strict=False) if isinstance(low, list) else [(low, high)]
        if low is not None and high is not None and any(a > b for a, b in pairs):
            section, name = low_path.split(".")
            unit, _ = _unit_and_note(f"{type(scenario.balls).__name__}.{name}"
                                     if section == "balls" else low_path)
            every = " in every component" if isinstance(low, list) else ""
            raise ScenarioError(f"{low_path}: must be <= {high_path} ({_fmt(high)}{unit})"
                                f"{every}, got {_fmt(low)}{unit}")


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


def resolve_path(path: str | Path, base: str | Path | None = None) -> Path:
    """``path`` if absolute, else ``base / path``.

    ``base``: the folder of the YAML file that wrote it; None for a default (``REPO_ROOT``).
    """
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path(base if base is not None else REPO_ROOT) / p


#: Scenario fields that name files (``robot.model`` may also be a package:// URL).
_PATH_FIELDS = ("demonstrations", "model", "balls.file", "robot.model")


def _resolve_paths(scenario: Scenario, raw: object, folder: Path) -> None:
    """Make the path fields absolute: given in the YAML, relative to ``folder``; else shipped."""
    for dotted in _PATH_FIELDS:
        *parents, leaf = dotted.split(".")
        obj, given = scenario, raw
        for name in parents:
            obj = getattr(obj, name, None)
            given = given.get(name) if isinstance(given, dict) else None
        value = getattr(obj, leaf, None)
        if isinstance(value, str) and value and "://" not in value:
            base = folder if isinstance(given, dict) and leaf in given else None
            setattr(obj, leaf, str(resolve_path(value, base)))


def _check_files(scenario: Scenario) -> None:
    """The files a scenario names exist, and a rally file has balls from ``first`` on."""
    for dotted in _PATH_FIELDS:
        value = _get(scenario, dotted)
        if isinstance(value, str) and value and "://" not in value and not Path(value).is_file():
            what = "is a directory, not a file" if Path(value).is_dir() else "file not found"
            raise ScenarioError(f"{dotted}: {what}, got {value!r}")
    source = scenario.balls
    if not isinstance(source, RallyFile):
        return
    try:
        records = load_ball_states(source.file)
    except BallDataError as err:
        raise ScenarioError(f"balls.file: {err}") from err
    rest = records[source.first:]
    if source.first and not rest:
        raise ScenarioError(f"balls.first: must be < {len(records)} (the number of records in "
                            f"{source.file!r}), got {source.first}")
    if not any(r["vel_y"] < 0.0 or not source.incoming_only for r in rest):
        raise ScenarioError(f"balls.{'first' if source.first else 'file'}: no ball moves toward "
                            f"the robot (vel_y < 0) from record {source.first} on in "
                            f"{source.file!r} ({len(records)} records), got first = {source.first}")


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
    raw = _read_yaml(file)[name] or {}
    _check_types(raw, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(file), child_name=name,
                                   defaults=Scenario())
    except (RuntimeError, ValueError, TypeError) as err:  # what the checks above did not see
        raise ScenarioError(f"{file}: scenario {name!r}: {err}") from err
    _resolve_paths(scenario, raw, Path(file).resolve().parent)
    scenario.validate()
    _check_files(scenario)
    return scenario


def replace(scenario: Scenario, **changes: object) -> Scenario:
    """A copy of ``scenario`` with top-level fields replaced (then validated)."""
    return dataclasses.replace(scenario, **changes).validate()
