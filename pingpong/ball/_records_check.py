"""Physical ranges of recorded ball states (the rally-file format), checked before anything runs.

A record is ``id`` and ``pos_*`` [m], ``vel_*`` [m/s], ``w_vel_*`` [rad/s] in W (the table top
is z = 0, its centre the origin, the net in the plane y = 0). A ball a simulation can play is
finite, slower than :data:`MAX_SPEED`, spins less than :data:`MAX_SPIN`, is above the floor,
outside the table and the net, and within :data:`MAX_DISTANCE` of the table; ids are unique.
The DeepMind rally file's 13,088 records stay below 13.8 m/s and 363 rad/s: the bounds
leave room for harder strokes and refuse what no stroke gives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import _table as table
from ._table import STATE_KEYS, BallModelError, BallParams

__all__ = ["MAX_DISTANCE", "MAX_SPEED", "MAX_SPIN", "MAX_STEPS", "RepeatedKeyError",
           "check_flight_input", "object_without_repeats", "record_problem"]

MAX_SPEED = 40.0  # m/s, largest speed |v| of a recorded ball
MAX_SPIN = 1500.0  # rad/s, largest spin |w| of a recorded ball
MAX_DISTANCE = 3.0  # m, farthest a ball may be beyond the table's edges (and above its top)
#: Most output steps of one simulated flight (its states take 9 floats a step: 720 MB).
MAX_STEPS = 10_000_000
_RADIUS = BallParams().radius  # m, the ball's (a record does not carry it)


class RepeatedKeyError(ValueError):
    """A JSON object gives one key twice (the message names it)."""


def object_without_repeats(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object as a dict, a key given twice refused (``json.load``'s object_pairs_hook)."""
    out: dict = {}
    for key, value in pairs:
        if key in out:
            where = f" (record id {out['id']!r})" if "id" in out else ""
            raise RepeatedKeyError(f"key {key!r} is given twice in one record{where}")
        out[key] = value
    return out


def _norm(record: dict, keys: Sequence[str]) -> float:
    return math.sqrt(sum(record[k] ** 2 for k in keys))


def _position_problem(r: dict) -> str:
    """What is wrong with the record's position (empty if nothing): field and reason."""
    x, y, z = r["pos_x"], r["pos_y"], r["pos_z"]
    if z <= table.FLOOR_Z + _RADIUS:
        return (f"field 'pos_z': must be above the floor (z > {table.FLOOR_Z + _RADIUS:.2f} m, the "
                f"ball's centre; the table top is z = 0), got {z!r} m")
    for key, value, edge in (("pos_x", x, table.TABLE_HALF_WIDTH),
                             ("pos_y", y, table.TABLE_HALF_LENGTH)):
        if abs(value) > edge + MAX_DISTANCE:
            return (f"field {key!r}: must be within {MAX_DISTANCE:g} m of the table "
                    f"(|{key[-1]}| <= {edge + MAX_DISTANCE:g} m), got {value!r} m")
    if z > MAX_DISTANCE:
        return (f"field 'pos_z': must be within {MAX_DISTANCE:g} m above the table "
                f"(z <= {MAX_DISTANCE:g} m), got {z!r} m")
    if abs(x) <= table.TABLE_HALF_WIDTH and abs(y) <= table.TABLE_HALF_LENGTH and z < 0.0:
        return (f"field 'pos_z': the ball is inside or under the table (|x| <= "
                f"{table.TABLE_HALF_WIDTH} m, |y| <= {table.TABLE_HALF_LENGTH} m, z < 0), got "
                f"pos = [{x!r}, {y!r}, {z!r}] m")
    if abs(x) <= table.NET_HALF_LENGTH and abs(y) < _RADIUS and 0.0 <= z <= table.NET_HEIGHT:
        return (f"field 'pos_y': the ball is inside the net (|y| < {_RADIUS} m below its "
                f"top z = {table.NET_HEIGHT} m), got pos = [{x!r}, {y!r}, {z!r}] m")
    return ""


def _motion_problem(r: dict) -> str:
    """Too fast or spinning too much (empty if neither): fields and reason."""
    speed = _norm(r, ("vel_x", "vel_y", "vel_z"))
    if speed > MAX_SPEED:
        return (f"fields 'vel_x', 'vel_y', 'vel_z': the speed must be <= {MAX_SPEED:g} m/s, "
                f"got {speed:.6g} m/s")
    spin = _norm(r, ("w_vel_x", "w_vel_y", "w_vel_z"))
    if spin > MAX_SPIN:
        return (f"fields 'w_vel_x', 'w_vel_y', 'w_vel_z': the spin must be <= {MAX_SPIN:g} "
                f"rad/s, got {spin:.6g} rad/s")
    return ""


def record_problem(records: Sequence[dict]) -> str:
    """The first physical problem of ``records`` (empty if none), naming the id and the field.

    Args:
        records: Records with ``id`` and the finite float fields of ``STATE_KEYS``.

    Returns:
        ``"record id 'x' field 'pos_z': must be ..., got ..."``, or "" if every record is fine.
    """
    first_index: dict[str, int] = {}
    for index, r in enumerate(records):
        rid = r["id"]
        if str(rid) in first_index:
            return (f"record id {rid!r} is given twice (records #{first_index[str(rid)]} and "
                    f"#{index}): ids must be unique")
        first_index[str(rid)] = index
        for key in STATE_KEYS:
            if not math.isfinite(r[key]):
                return f"record id {rid!r} field {key!r}: must be finite, got {r[key]!r}"
        text = _position_problem(r) or _motion_problem(r)
        if text:
            return f"record id {rid!r} {text}"
    return ""


def check_flight_input(x0: object, duration: float, dt: float) -> None:
    """Refuse a simulation's inputs before any memory is allocated.

    Args:
        x0: Initial state [p_WB m, v_WB_W m/s, w_WB rad/s], shape (9,), finite.
        duration: Simulated time, s (finite, >= 0).
        dt: Output step, s (finite, > 0); round(duration / dt) at most :data:`MAX_STEPS`.

    Raises:
        BallModelError: Naming the argument and its value.
    """
    x = np.asarray(x0, dtype=float) if not isinstance(x0, str) else None
    if x is None or x.shape != (9,):
        shape = "a string" if x is None else f"shape {x.shape}"
        raise BallModelError(f"x0: must be a state of shape (9,) (p_WB, v_WB_W, w_WB), got "
                             f"{shape}")
    if not np.isfinite(x).all():
        index = int(np.flatnonzero(~np.isfinite(x))[0])
        raise BallModelError(f"x0[{index}] ({STATE_KEYS[index]}): must be finite, got "
                             f"{float(x[index])!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise BallModelError(f"dt must be finite and > 0, got {dt!r}")
    if not (math.isfinite(duration) and duration >= 0.0):
        raise BallModelError(f"duration must be finite and >= 0, got {duration!r}")
    if duration / dt > MAX_STEPS:
        raise BallModelError(f"duration: {duration!r} s at dt = {dt!r} s is "
                             f"{duration / dt:.3g} steps, more than {MAX_STEPS:,} (refused "
                             "before allocating its states)")
