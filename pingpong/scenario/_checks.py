"""File checks of a scenario: the files it names exist, and a rally file has its balls.

The fields' own rules (ranges, units, types) are declared beside each field and checked when
its object is made (:mod:`pingpong._validation`).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

from pingpong.ball import BallDataError, RallyFile, load_ball_states
from pingpong.exceptions import ScenarioError

if TYPE_CHECKING:
    from ._scenario import Scenario

__all__ = ["PATH_FIELDS", "check_files", "field_at"]


def field_at(obj: object, path: str) -> object:
    """The value at a dotted field path (None where a field does not exist)."""
    return functools.reduce(lambda o, name: getattr(o, name, None), path.split("."), obj)


#: Scenario fields that name files (a ``package://`` URL is resolved by the model loader).
PATH_FIELDS = ("demonstrations", "model", "balls.file", "robot.model")


def check_files(scenario: Scenario) -> None:
    """The files a scenario names exist, and a rally file has balls from ``first`` on."""
    for dotted in PATH_FIELDS:
        value = field_at(scenario, dotted)
        if isinstance(value, str) and value.startswith("package://"):
            continue
        if isinstance(value, str) and value and not Path(value).is_file():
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
    usable = sum(r["vel_y"] < 0.0 or not source.incoming_only for r in rest)
    if not usable:
        raise ScenarioError(f"balls.{'first' if source.first else 'file'}: no ball moves toward "
                            f"the robot (vel_y < 0) from record {source.first} on in "
                            f"{source.file!r} ({len(records)} records), got first = {source.first}")
    if source.count > usable:
        which = "moving toward the robot " if source.incoming_only else ""
        raise ScenarioError(f"balls.count: must be <= {usable} (the balls {which}from record "
                            f"{source.first} on in {source.file!r}), got {source.count}")
