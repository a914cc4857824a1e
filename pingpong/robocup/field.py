"""Field, grid and shooting geometry of the SSL shooting task (Zhao et al. 2014, §5.1).

Frame F (metres, radians): origin at the centre of the goal mouth on the goal line, x along the
goal line, y into the field (away from the goal). Headings W are measured from +x, counter-
clockwise. The paper's field is 6.05 × 4.05 m; the experiment uses "a quarter field" — here the
3.0 × 2.1 m region in front of one goal, x ∈ [−1.5, 1.5], y ∈ [0, 2.1] (6.3 m², about a quarter
of the 24.5 m² field), with the paper's 9 × 6 grid on it: columns A–I at x = −1.2 … 1.2 m,
rows 0–5 at y = 0.4 … 1.9 m (0.3 m spacing both ways; row 0 nearest the goal). The shooting
target is the centre of the goal mouth (0, 0); the goal is 1.0 m wide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong.exceptions import PingpongError

__all__ = [
    "BALL_RADIUS",
    "COLUMNS",
    "CONTACT_DISTANCE",
    "FIELD_HALF_LENGTH",
    "FIELD_HALF_WIDTH",
    "GOAL_WIDTH",
    "GRID_SPACING",
    "GridPoint",
    "GridError",
    "POSE_GAP",
    "REDUCED_GRID",
    "REGION",
    "ROBOT_RADIUS",
    "ROWS",
    "SHOOT_DISTANCE",
    "START_NAME",
    "TARGET",
    "grid_point",
    "grid_points",
    "shooting_heading",
    "shooting_pose",
    "start_pose",
]

#: Robot footprint radius (SSL robots are ≤ 0.18 m in diameter), m.
ROBOT_RADIUS: float = 0.09
#: Golf ball radius (42.67 mm diameter), m.
BALL_RADIUS: float = 0.0213
#: Gap between robot disc and ball disc at the shooting pose, m.
POSE_GAP: float = 0.015
#: Centre-to-centre distance at which robot and ball touch, m.
CONTACT_DISTANCE: float = ROBOT_RADIUS + BALL_RADIUS
#: Centre distance robot–ball at the shooting pose, m.
SHOOT_DISTANCE: float = CONTACT_DISTANCE + POSE_GAP
#: Goal mouth width, m (SSL Division A goal, 1.0 m).
GOAL_WIDTH: float = 1.0
#: Shooting target: the centre of the goal mouth, frame F, m.
TARGET: np.ndarray = np.array([0.0, 0.0])
#: The whole SSL field of the paper (6.05 × 4.05 m): |x| ≤ 2.025 m, 0 ≤ y ≤ 3.025 m here.
FIELD_HALF_WIDTH: float = 4.05 / 2
FIELD_HALF_LENGTH: float = 6.05 / 2
#: The experiment's quarter-field region (x_min, x_max, y_min, y_max), m.
REGION: tuple[float, float, float, float] = (-1.5, 1.5, 0.0, 2.1)
#: Grid spacing, m.
GRID_SPACING: float = 0.3
COLUMNS: str = "ABCDEFGHI"
ROWS: int = 6
#: The robot's start point (the paper: E5, facing the shooting target).
START_NAME: str = "E5"
#: A reduced grid for quick runs and tests: the demonstrated balls, points between them and
#: two points where the nearest-goal baseline fails on the full grid (B4, A3).
REDUCED_GRID: tuple[str, ...] = ("B1", "H4", "C2", "E2", "E3", "F0", "G3", "D5", "B4", "A3")


class GridError(PingpongError):
    """A grid point name or a ball position is invalid."""


@dataclass(frozen=True)
class GridPoint:
    """One grid point.

    Attributes:
        name: Column letter A–I and row digit 0–5, e.g. ``"B1"``.
        column: Column index 0–8 (A–I).
        row: Row index 0–5.
        position: (x, y), shape (2,), frame F, m.
    """

    name: str
    column: int
    row: int
    position: np.ndarray


def grid_point(name: str) -> GridPoint:
    """The grid point called ``name`` (``"A0"`` … ``"I5"``).

    Raises:
        GridError: ``name`` is not a column letter A–I followed by a row digit 0–5.
    """
    if (not isinstance(name, str) or len(name) != 2 or name[0] not in COLUMNS
            or not name[1].isdigit() or int(name[1]) >= ROWS):
        raise GridError(f"grid point name must be A0..I5, got {name!r}")
    c, r = COLUMNS.index(name[0]), int(name[1])
    x = (c - (len(COLUMNS) - 1) / 2) * GRID_SPACING
    y = 0.4 + r * GRID_SPACING
    return GridPoint(name, c, r, np.array([x, y]))


def grid_points(include_start: bool = False) -> list[GridPoint]:
    """The 9 × 6 grid, row by row (A0, B0, …, I5); without the start E5 unless asked: 53."""
    out = [grid_point(f"{c}{r}") for r in range(ROWS) for c in COLUMNS]
    return out if include_start else [p for p in out if p.name != START_NAME]


def shooting_heading(ball: np.ndarray) -> float:
    """Heading from the ball to the target, rad in (−π, π].

    Args:
        ball: Ball centre (x, y), shape (2,), m.

    Raises:
        GridError: The ball is not finite or lies on the target.
    """
    b = np.asarray(ball, dtype=float)
    if b.shape != (2,) or not np.all(np.isfinite(b)):
        raise GridError(f"ball must be a finite (x, y), got {b!r}")
    d = TARGET - b
    if np.hypot(*d) < 1e-9:
        raise GridError(f"ball {b.tolist()} lies on the shooting target")
    return math.atan2(d[1], d[0])


def shooting_pose(ball: np.ndarray) -> np.ndarray:
    """Shooting pose behind ``ball``: on the line target → ball, facing the target.

    Args:
        ball: Ball centre (x, y), shape (2,), m.

    Returns:
        (x, y, W), shape (3,): m, m, rad; at :data:`SHOOT_DISTANCE` from the ball.
    """
    w = shooting_heading(ball)
    u = np.array([math.cos(w), math.sin(w)])
    p = np.asarray(ball, dtype=float) - SHOOT_DISTANCE * u
    return np.array([p[0], p[1], w])


def start_pose() -> np.ndarray:
    """Start pose at E5 facing the target, (x, y, W), shape (3,), m and rad."""
    p = grid_point(START_NAME).position
    return np.array([p[0], p[1], shooting_heading(p)])
