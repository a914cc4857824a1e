"""Loader for recorded ball states in the DeepMind rally-file format."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pingpong import data_path

from ._records_check import RepeatedKeyError, object_without_repeats, record_problem
from ._spin_source import spin_source
from ._table import STATE_KEYS, BallModelError

__all__ = ["BallDataError", "DEFAULT_SUBSET", "load_ball_states"]

#: The rally subset bundled with the project (see scenarios/data/README.md for attribution).
DEFAULT_SUBSET: Path = data_path("scenarios", "data", "rallies_subset.json")


class BallDataError(BallModelError):
    """A ball-state file is malformed (the message names the record id and the field)."""


def load_ball_states(path: str | Path) -> list[dict]:
    """Load and validate a JSON list of ball states.

    Each record needs ``id`` and the keys ``pos_x, pos_y, pos_z`` (m), ``vel_x, vel_y, vel_z``
    (m/s), ``w_vel_x, w_vel_y, w_vel_z`` (rad/s), frame W, all finite numbers; optionally
    ``spin_source``: ``"measured"`` or ``"deepmind_mujoco"`` (the default).

    Args:
        path: JSON file.

    Returns:
        The records as dicts (values converted to float, ``id`` kept as is).

    Raises:
        BallDataError: The file is not a JSON list, a record lacks a field or has a
            non-finite value, is not a ball a simulation can play (`record_problem`), or two
            records have one id (message names the record id/index and the field).
        FileNotFoundError: The file does not exist.

    """
    path = Path(path)
    with path.open(encoding="utf-8") as f:
        try:
            data = json.load(f, object_pairs_hook=object_without_repeats)
        except json.JSONDecodeError as err:
            raise BallDataError(f"{path}: not valid JSON ({err})") from err
        except RepeatedKeyError as err:
            raise BallDataError(f"{path}: {err}") from err
    if not isinstance(data, list):
        raise BallDataError(f"{path}: expected a JSON list of records, got {type(data).__name__}")
    out: list[dict] = []
    for index, record in enumerate(data):
        if not isinstance(record, dict):
            raise BallDataError(f"{path}: record #{index} is not an object: {record!r}")
        if "id" not in record:
            raise BallDataError(f"{path}: record #{index} is missing field 'id'")
        rid = record["id"]
        clean: dict = {"id": rid}
        for key in STATE_KEYS:
            if key not in record:
                raise BallDataError(f"{path}: record id {rid!r} is missing field {key!r}")
            value = record[key]
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise BallDataError(
                    f"{path}: record id {rid!r} field {key!r} is not a number: {value!r}"
                )
            if not math.isfinite(value):
                raise BallDataError(
                    f"{path}: record id {rid!r} field {key!r} is not finite: {value!r}"
                )
            clean[key] = float(value)
        if "spin_source" in record:
            try:
                clean["spin_source"] = spin_source(record)
            except BallModelError as err:
                raise BallDataError(f"{path}: {err}") from err
        out.append(clean)
    problem = record_problem(out)  # physical ranges, unique ids
    if problem:
        raise BallDataError(f"{path}: {problem}")
    return out
