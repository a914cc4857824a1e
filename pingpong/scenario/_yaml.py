"""Reading scenarios from YAML: one parse, each section built by its class (which checks it).

The file is parsed once (`pingpong._scenario_file`: a repeated key refused, ``1e9`` read as a
number as YAML 1.2 does); each mapping then becomes its dataclass by a call of the class, whose
``__post_init__`` checks the fields' rules (:mod:`pingpong._validation`); this module adds only
the structure: unknown fields, ``!Tag`` choices of a union, null for an optional section, and
pydrake's schema ``Transform`` (deterministic poses: ``translation``, ``rotation: !Rpy {deg}``,
``!AngleAxis {angle_deg, axis}`` or ``!Identity {}``). Every message names the field's path.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import types
import typing
from pathlib import Path

from pydrake.common.schema import Rotation, Transform

from pingpong._scenario_file import Tagged, read_scenario_file
from pingpong._validation import renamed
from pingpong.exceptions import ScenarioError
from pingpong.robot import describe_robot

from ._checks import PATH_FIELDS, check_files
from ._scenario import REPO_ROOT, SCENARIO_FILE, Scenario

__all__ = ["load_scenario", "replace", "resolve_path", "scenario_names"]


@functools.cache
def _hints(cls: type) -> dict[str, object]:
    """The field types of dataclass ``cls`` (string annotations resolved)."""
    return typing.get_type_hints(cls)


def _options(kind: object) -> tuple[object, ...]:
    """The alternatives of a union type (``(kind,)`` for any other type)."""
    if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
        return typing.get_args(kind)
    return (kind,)


def _build(kind: object, value: object, where: str) -> object:
    """The field value of type ``kind`` from YAML ``value`` (scalars as read: classes check)."""
    options = _options(kind)
    if type(None) in options:
        if value is None:
            return None
        options = tuple(o for o in options if o is not type(None))
    if all(dataclasses.is_dataclass(o) for o in options):
        return _build_section(_choice(value, options, where), value, where)
    if options == (Transform,):
        return _transform(value, where)
    return value


def _choice(value: object, options: tuple, where: str) -> type:
    """The dataclass of a union that a (tagged) YAML value selects (untagged: the first)."""
    if not isinstance(value, Tagged):
        return options[0]
    for option in options:
        if option.__name__ == value.tag:
            return option
    raise ScenarioError(f"{where}: unknown type tag !{value.tag} (choose one of "
                        f"{', '.join('!' + o.__name__ for o in options)})")


def _build_section(cls: type, data: object, where: str) -> object:
    """Dataclass ``cls`` from a YAML mapping: unknown fields refused, the class's checks run."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where or 'scenario'}: expected a mapping, got {data!r}")
    hints = _hints(cls)
    known = [f.name for f in dataclasses.fields(cls) if f.init]
    kwargs = {}
    for key, value in data.items():
        name = f"{where}.{key}" if where else str(key)
        if key not in known:
            raise ScenarioError(f"{name}: unknown field (known: {sorted(known)})")
        kwargs[key] = _build(hints[key], value, name)
    try:
        return cls(**kwargs)
    except (ValueError, TypeError) as err:
        text = renamed(err, cls, where)
        if isinstance(data, Tagged):  # "must be ... for !Launcher, got ..."
            head, got, tail = text.rpartition(", got ")
            text = f"{head} for !{cls.__name__}{got}{tail}" if got else f"{text} (!{cls.__name__})"
        raise ScenarioError(text) from err


def _numbers(value: object, n: int) -> bool:
    return (isinstance(value, list) and len(value) == n
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))


_ROTATIONS = {"Rpy": ("deg",), "AngleAxis": ("angle_deg", "axis"), "Identity": ()}


def _transform(data: object, where: str) -> Transform:
    """A deterministic pydrake schema Transform from ``{translation, rotation, base_frame}``."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: expected a mapping (translation, rotation), got {data!r}")
    X = Transform()
    for key, value in data.items():
        if key not in ("base_frame", "translation", "rotation"):
            raise ScenarioError(f"{where}.{key}: unknown field (known: base_frame, rotation, "
                                "translation)")
        if key == "translation":
            if not _numbers(value, 3):
                raise ScenarioError(f"{where}.translation: needs 3 numbers [m], got {value!r}")
            X.translation = [float(v) for v in value]
        elif key == "base_frame":
            X.base_frame = str(value)
        else:
            X.rotation = _rotation(value, f"{where}.rotation")
    return X


def _rotation(value: object, where: str) -> Rotation:
    """A schema Rotation from ``!Rpy {deg: [r, p, y]}``, ``!AngleAxis {...}`` or ``!Identity``."""
    fields = _ROTATIONS.get(value.tag if isinstance(value, Tagged) else "Rpy")
    if not isinstance(value, dict) or fields is None or set(value) - set(fields):
        raise ScenarioError(f"{where}: expected a mapping such as !Rpy {{deg: [r, p, y]}} (or "
                            f"!AngleAxis {{angle_deg, axis}}, !Identity {{}}), got {value!r}")
    R = Rotation()
    if "deg" in value or not isinstance(value, Tagged):
        deg = value.get("deg", [0.0, 0.0, 0.0])
        if not _numbers(deg, 3):
            raise ScenarioError(f"{where}.deg: needs 3 numbers [deg], got {deg!r}")
        R.set_rpy_deg([float(v) for v in deg])
    elif value.tag == "AngleAxis":
        angle, axis = value.get("angle_deg", 0.0), value.get("axis", [0.0, 0.0, 1.0])
        if not _numbers([angle], 1) or not _numbers(axis, 3):
            raise ScenarioError(f"{where}: needs angle_deg (a number) and axis (3 numbers), "
                                f"got {dict(value)!r}")
        R.value = Rotation.AngleAxis(angle_deg=float(angle), axis=[float(v) for v in axis])
    return R


def resolve_path(path: str | Path, base: str | Path | None = None) -> Path:
    """``path`` if absolute, else ``base / path``.

    ``base``: the folder of the YAML file that wrote it; None for a default (``REPO_ROOT``).
    """
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path(base if base is not None else REPO_ROOT) / p


def _resolve_paths(scenario: Scenario, raw: object, folder: Path) -> None:
    """Make the path fields absolute: given in the YAML, relative to ``folder``; else shipped."""
    for dotted in PATH_FIELDS:
        *parents, leaf = dotted.split(".")
        obj, given = scenario, raw
        for name in parents:
            obj = getattr(obj, name, None)
            given = given.get(name) if isinstance(given, dict) else None
        value = getattr(obj, leaf, None)
        if isinstance(value, str) and value and not value.startswith("package://"):
            base = folder if isinstance(given, dict) and leaf in given else None
            setattr(obj, leaf, str(resolve_path(value, base)))
    robot = scenario.robot  # robot.packages' folders, like robot.model, from the YAML's folder
    robot.packages = {k: str(resolve_path(v, folder)) for k, v in robot.packages.items()}


def scenario_names(file: str | Path = SCENARIO_FILE) -> list[str]:
    """Names of the scenarios in a YAML file (its top-level keys)."""
    return list(read_scenario_file(file))


def load_scenario(name: str = "rally", file: str | Path = SCENARIO_FILE, *,
                  describe: bool = True) -> Scenario:
    """Load the scenario ``name`` from ``file``; every field is checked as it is built.

    ``describe=False`` skips deriving the robot's description (``pingpong place`` searches
    the placement of a robot that may not yet reach anything).

    Raises:
        ScenarioError: unknown name, an unknown or mistyped field (naming it and the value),
            or an invalid value.
    """
    names = scenario_names(file)
    if name not in names:
        raise ScenarioError(f"scenario {name!r} is not in {file}; choose one of {names}")
    raw = copy.deepcopy(read_scenario_file(file)[name] or {})  # the parse is cached: not shared
    scenario = _build_section(Scenario, raw, "")
    _resolve_paths(scenario, raw, Path(file).resolve().parent)
    check_files(scenario)
    if describe:
        describe_robot(scenario.robot)  # checks the model and its placement (cached derivation)
    return scenario


def replace(scenario: Scenario, **changes: object) -> Scenario:
    """A copy of ``scenario`` with top-level fields replaced (checked as it is made)."""
    try:
        return dataclasses.replace(scenario, **changes)
    except (ValueError, TypeError) as err:
        raise ScenarioError(renamed(err, Scenario, "")) from err
