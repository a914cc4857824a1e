"""Field, grid and shooting geometry of the SSL shooting task (Zhao et al. 2014, §5.1).

Frame F (metres, radians): origin at the centre of the goal mouth on the goal line, x along the
goal line, y into the field (away from the goal). Headings W are measured from +x, counter-
clockwise. The paper's field is 6.05 × 4.05 m; the experiment uses "a quarter field" — with the
default :class:`~.config.FieldParams` the 3.0 × 2.1 m region in front of one goal,
x ∈ [−1.5, 1.5], y ∈ [0, 2.1] (6.3 m², about a quarter of the 24.5 m² field), with the paper's
9 × 6 grid on it: columns A–I at x = −1.2 … 1.2 m, rows 0–5 at y = 0.4 … 1.9 m (0.3 m spacing
both ways; row 0 nearest the goal). The shooting target is the centre of the goal mouth (0, 0);
the goal is 1.0 m wide. Every function takes the geometry as ``field`` (``None``: defaults).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong.exceptions import PingpongError

from .config import FieldParams

__all__ = [
    "GridError",
    "GridPoint",
    "grid_point",
    "grid_points",
    "shooting_heading",
    "shooting_pose",
    "start_pose",
]


class GridError(PingpongError):
    """A grid point name or a ball position is invalid."""


@dataclass(frozen=True)
class GridPoint:
    """One grid point.

    Attributes:
        name: Column letter and row digit, e.g. ``"B1"``.
        column: Column index (0 = A).
        row: Row index (0 = nearest the goal).
        position: (x, y), shape (2,), frame F, m.
    """

    name: str
    column: int
    row: int
    position: np.ndarray


def grid_point(name: str, field: FieldParams | None = None) -> GridPoint:
    """The grid point called ``name`` (``"A0"`` … ``"I5"`` with the default field).

    Args:
        name: Column letter followed by a row digit.
        field: Geometry (default :class:`~.config.FieldParams`()).

    Raises:
        GridError: ``name`` is not a column letter followed by a valid row digit.
    """
    f = field or FieldParams()
    last = f"{f.columns[-1]}{f.rows - 1}"
    if (not isinstance(name, str) or len(name) != 2 or name[0] not in f.columns
            or not name[1].isdigit() or int(name[1]) >= f.rows):
        raise GridError(f"grid point name must be {f.columns[0]}0..{last}, got {name!r}")
    c, r = f.columns.index(name[0]), int(name[1])
    x = (c - (len(f.columns) - 1) / 2) * f.grid_spacing
    y = f.grid_first_row_y + r * f.grid_spacing
    return GridPoint(name, c, r, np.array([x, y]))


def grid_points(include_start: bool = False, field: FieldParams | None = None) -> list[GridPoint]:
    """The grid, row by row (A0, B0, …, I5); without the start E5 unless asked: 53 points."""
    f = field or FieldParams()
    out = [grid_point(f"{c}{r}", f) for r in range(f.rows) for c in f.columns]
    return out if include_start else [p for p in out if p.name != f.start_name]


def shooting_heading(ball: np.ndarray, field: FieldParams | None = None) -> float:
    """Heading from the ball to the target, rad in (−π, π].

    Args:
        ball: Ball centre (x, y), shape (2,), m.
        field: Geometry (default :class:`~.config.FieldParams`()).

    Raises:
        GridError: The ball is not finite or lies on the target.
    """
    f = field or FieldParams()
    b = np.asarray(ball, dtype=float)
    if b.shape != (2,) or not np.all(np.isfinite(b)):
        raise GridError(f"ball must be a finite (x, y), got {b!r}")
    d = f.target_xy - b
    if np.hypot(*d) < 1e-9:
        raise GridError(f"ball {b.tolist()} lies on the shooting target")
    return math.atan2(d[1], d[0])


def shooting_pose(ball: np.ndarray, field: FieldParams | None = None) -> np.ndarray:
    """Shooting pose behind ``ball``: on the line target → ball, facing the target.

    Args:
        ball: Ball centre (x, y), shape (2,), m.
        field: Geometry (default :class:`~.config.FieldParams`()).

    Returns:
        (x, y, W), shape (3,): m, m, rad; at ``field.shoot_distance`` from the ball.
    """
    f = field or FieldParams()
    w = shooting_heading(ball, f)
    u = np.array([math.cos(w), math.sin(w)])
    p = np.asarray(ball, dtype=float) - f.shoot_distance * u
    return np.array([p[0], p[1], w])


def start_pose(field: FieldParams | None = None) -> np.ndarray:
    """Start pose at the start grid point (E5) facing the target, (x, y, W), m and rad."""
    f = field or FieldParams()
    p = grid_point(f.start_name, f).position
    return np.array([p[0], p[1], shooting_heading(p, f)])
