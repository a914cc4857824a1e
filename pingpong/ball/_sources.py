"""The balls of a scenario: recorded states, a seeded launcher, flights through the paper points.

Every source returns ``(id, state)`` pairs, ``state`` one record in the format of the DeepMind
rally file (keys ``pos_*`` m, ``vel_*`` m/s, ``w_vel_*`` rad/s, frame W), so the simulation
reads all of them the same way. Random draws go through numpy Generators seeded from
``scenario.random_seed``; generated initial velocities are solved by shooting through the flight
model of :mod:`pingpong.ball` (drag, Magnus, table rebound), so a generated ball really flies
where it is said to.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

from ._advance import rollout
from ._data import load_ball_states
from ._shooting import ShootingError, ShootingOptions, ballistic_velocity, shoot_position
from ._table import STATE_KEYS, TABLE_HALF_LENGTH, TABLE_HALF_WIDTH, BallParams

__all__ = [
    "STRIKE_PLANE_KEY",
    "PAPER_NEW_POINTS",
    "BallSource",
    "GeneratedBall",
    "Launcher",
    "PaperPoints",
    "RallyFile",
    "file_balls",
    "launcher_balls",
    "paper_point_balls",
    "record_from_state",
    "shoot_velocity",
]

_LOGGER = logging.getLogger(__name__)

#: The paper's three new striking points (NOTES.md), names of PAPER_STRIKING_POINTS_R (frame R).
PAPER_NEW_POINTS: tuple[str, ...] = ("new_1", "new_2", "new_3")

_SHOOT_DT = 0.001  # s, longest integration step of the shooting
# Newton on the reached position: stops at a residual norm of 10 um (m), 1 um/s Jacobian step.
_SHOOT_OPTIONS = ShootingOptions(fd_step=1e-6, max_iterations=12, tolerance=1e-5, norm_ord=2)
_MAX_DRAWS = 50  # redraws before a generator gives up (a scenario whose ranges cannot work)


#: Optional key of a ball state: y of that ball's hitting plane in W [m], replacing the
#: scenario's ``predictor.y_strike`` for it (set for the paper's striking points).
STRIKE_PLANE_KEY = "strike_plane_y"


@dataclass
class RallyFile(Checked):
    """Ball states from a file in the rally format (contract 2), YAML tag ``!RallyFile``."""

    _error = ScenarioError

    # Ball states in the format of deepmind_rallies.json, frame W (relative paths: to the
    # scenario file's folder once loaded from YAML).
    file: str = param("scenarios/data/rallies_subset.json")
    count: int = param(0, ge=0)  # number of balls (0 = all of the file from ``first``)
    first: int = param(0, ge=0)  # index of the first record used from the file
    # skip records that do not move toward the robot (vel_y >= 0)
    incoming_only: bool = param(True)


@dataclass
class Launcher(Checked):
    """A seeded ball launcher on the opponent's side, YAML tag ``!Launcher``.

    Uniform draws in the stated ranges; the initial velocity is solved by shooting.
    """

    _error = ScenarioError

    count: int = param(50, ge=1, le=100_000)  # number of balls
    # Launch point p_WB, lower and upper corners, in metres (frame W).
    p_min: list[float] = param([-0.4, 1.3, 0.15], length=3, at_most="p_max", unit="m")
    p_max: list[float] = param([0.4, 1.6, 0.35], length=3, unit="m")
    # Landing point of the first bounce on the robot's half, corners of a rectangle (x, y) in m.
    bounce_min: list[float] = param([-0.45, -1.1], length=2, at_most="bounce_max", unit="m")
    bounce_max: list[float] = param([0.35, -0.5], length=2, unit="m")
    # Flight time to that bounce, in seconds.
    flight_time_min: float = param(0.35, gt=0.0, le=5.0, at_most="flight_time_max", unit="s")
    flight_time_max: float = param(0.5, gt=0.0, le=5.0, unit="s")
    # Spin: each component uniform in ±spin_max, in rad/s.
    spin_max: float = param(30.0, ge=0.0, le=1000.0, unit="rad/s")


@dataclass
class PaperPoints(Checked):
    """Balls that pass the paper's three new striking points, YAML tag ``!PaperPoints``.

    The launch box and spin are drawn as for the launcher.
    """

    _error = ScenarioError

    # number of balls; cycles through the three points
    count: int = param(3, ge=1, le=100_000)
    # Launch point p_WB, lower and upper corners, in metres (frame W).
    p_min: list[float] = param([-0.4, 1.3, 0.15], length=3, at_most="p_max", unit="m")
    p_max: list[float] = param([0.4, 1.6, 0.35], length=3, unit="m")
    # Spin: each component uniform in ±spin_max, in rad/s.
    spin_max: float = param(30.0, ge=0.0, le=1000.0, unit="rad/s")


#: A scenario's ball source (a tagged union in YAML: ``balls: !Launcher {count: 20}``).
BallSource = RallyFile | Launcher | PaperPoints  # (and Strokes: `pingpong.ball.BallSource`)


@dataclass
class GeneratedBall:
    """A generated ball and what it was generated to do.

    Attributes:
        id: The ball's id.
        state: Initial state in the rally-file format (frame W).
        t_target: Time at which the ball reaches ``p_W_target``, s from the initial state.
        p_W_target: The target point (launcher: the first bounce, ball centre at z = radius;
            paper_points: the striking point), shape (3,) m in W.
    """

    id: str
    state: dict
    t_target: float
    p_W_target: np.ndarray


def record_from_state(ball_id: str, x: np.ndarray) -> dict:
    """A rally-file record from a state vector.

    Args:
        ball_id: The record's id.
        x: State [p_WB, v_WB_W, w_WB], shape (9,) (m, m/s, rad/s).

    Returns:
        Dict with ``id`` and the keys of ``STATE_KEYS`` (floats).
    """
    record: dict = {"id": ball_id}
    record.update({key: float(value) for key, value in zip(STATE_KEYS, x, strict=True)})
    record["spin_source"] = "measured"  # (a spin of the project's own flight model)
    return record


def shoot_velocity(
    p_W0: np.ndarray,
    w0: np.ndarray,
    p_W_goal: np.ndarray,
    duration: float,
    v_guess: np.ndarray,
    params: BallParams,
    with_table: bool,
) -> np.ndarray | None:
    """Initial velocity that brings the ball from ``p_W0`` to ``p_W_goal`` in ``duration``.

    `pingpong.ball.shoot_position` (Newton's method, forward-difference Jacobian) on the
    position reached after ``duration`` (steps of at most 1 ms).

    Args:
        p_W0: Initial position, (3,) m in W.
        w0: Spin, (3,) rad/s (constant in flight).
        p_W_goal: Position to reach, (3,) m in W.
        duration: Time to reach it, s.
        v_guess: First guess of the velocity, (3,) m/s.
        params: Ball coefficients.
        with_table: Fly through table bounces (else pure flight, e.g. to a bounce point).

    Returns:
        The velocity v_WB_W (3,) m/s, or None if the shooting did not converge.
    """
    try:
        result = shoot_position(p_W0, w0, v_guess, p_W_goal, duration, params, with_table,
                                _SHOOT_OPTIONS, _SHOOT_DT)
    except ShootingError:
        return None
    return result.v if result.converged else None


def _uniform(rng: np.random.Generator, lo: list[float], hi: list[float]) -> np.ndarray:
    """One uniform draw in the box [lo, hi] (lo == hi gives the fixed value)."""
    return rng.uniform(np.asarray(lo, float), np.asarray(hi, float))


def launcher_balls(lp: Launcher, params: BallParams, random_seed: int) -> list[GeneratedBall]:
    """Seeded launcher balls whose first bounce is at a drawn point of the robot's half.

    Per ball: a launch point uniform in ``[p_min, p_max]``, a first-bounce point uniform in
    ``[bounce_min, bounce_max]`` (x, y; ball centre at z = radius), a flight time uniform in
    ``[flight_time_min, flight_time_max]``, a spin uniform in ±``spin_max`` per axis; the initial
    velocity is solved by shooting through the drag/Magnus flight. A draw whose flight touches
    the net or bounces elsewhere first is redrawn (from the same generator: deterministic).

    Args:
        lp: The launcher (its ranges and ``count``).
        params: Ball coefficients.
        random_seed: The scenario's seed.

    Returns:
        The balls, with ``t_target`` the bounce time and ``p_W_target`` the bounce point.

    Raises:
        ScenarioError: The ranges never give a valid flight in repeated draws.
    """
    rng = np.random.default_rng([random_seed, 1])
    return [_redraw(lambda i=i: _launcher_draw(i, lp, params, rng),
                    f"!Launcher gives no valid flight with {lp}") for i in range(lp.count)]


def _launcher_draw(i: int, lp: Launcher, params: BallParams,
                   rng: np.random.Generator) -> GeneratedBall | None:
    """One draw of launcher ball ``i``: the ball, or None if its flight is not as drawn."""
    p_W0 = _uniform(rng, lp.p_min, lp.p_max)
    b_xy = _uniform(rng, lp.bounce_min, lp.bounce_max)
    duration = float(rng.uniform(lp.flight_time_min, lp.flight_time_max))
    w0 = rng.uniform(-lp.spin_max, lp.spin_max, size=3)
    p_W_bounce = np.array([b_xy[0], b_xy[1], params.radius])
    guess = ballistic_velocity(p_W0, p_W_bounce, duration, params.gravity)
    v0 = shoot_velocity(p_W0, w0, p_W_bounce, duration, guess, params, with_table=False)
    if v0 is None:
        return None
    state = record_from_state(f"launcher_{i:04d}", np.concatenate([p_W0, v0, w0]))
    _, _, bounces = rollout(state, duration + 0.01, 0.001, params)
    if bounces and abs(bounces[0][0] - duration) < 2e-3 and float(
        np.linalg.norm(bounces[0][1][0:2] - b_xy)
    ) < 5e-3:
        return GeneratedBall(state["id"], state, duration, p_W_bounce)
    return None


def _redraw(draw: Callable[[], GeneratedBall | None], what: str) -> GeneratedBall:
    """Call ``draw`` until it gives a ball (at most ``_MAX_DRAWS`` times, deterministic)."""
    for _ in range(_MAX_DRAWS):
        ball = draw()
        if ball is not None:
            return ball
    raise ScenarioError(f"balls: {what} in {_MAX_DRAWS} draws")


def paper_point_balls(pp: PaperPoints, points_W: dict[str, np.ndarray], params: BallParams,
                      random_seed: int) -> list[GeneratedBall]:
    """Balls that bounce once on the robot's half and then pass the paper's new striking points.

    Ball ``i`` targets point ``PAPER_NEW_POINTS[i % 3]`` of ``points_W``. The launch point
    and the spin are drawn as for the launcher. The time from
    the bounce to the point is ``k * sqrt(2 (z_S - r) / g)`` with ``k`` uniform in [1.2, 1.35]:
    the drag-free apex time of a bounce that peaks at the point's height, so the ball passes the
    point near its apex or on its way down, as a struck ball should. A nominal bounce line
    y_b uniform in [-0.9, -0.45] m sets the speeds (and so the time to the bounce). The
    initial velocity is then solved by shooting through flight *and* bounce so that the true
    flight passes the point at that time; a solution whose bounce is not on the robot's half of
    the table, or with any other bounce before the point, is redrawn.

    Args:
        pp: The source (launch box, spin, ``count``: cycles through the three points).
        points_W: The paper's striking points by name (``PAPER_NEW_POINTS`` at least), each
            shape (3,) m in W (the robot maps them from its frame R).
        params: Ball coefficients.
        random_seed: The scenario's seed.

    Returns:
        The balls, with ``t_target`` the time at the point and ``p_W_target`` the point.

    Raises:
        ScenarioError: No valid flight in repeated draws.
    """
    rng = np.random.default_rng([random_seed, 2])
    out: list[GeneratedBall] = []
    for i in range(pp.count):
        name = PAPER_NEW_POINTS[i % len(PAPER_NEW_POINTS)]
        p_WS = np.asarray(points_W[name], dtype=float)
        out.append(_redraw(lambda i=i, name=name, p_WS=p_WS: _paper_draw(i, name, p_WS, pp,
                                                                         params, rng),
                           f"!PaperPoints found no flight through {name} with {pp}"))
    return out


def _paper_draw(i: int, name: str, p_WS: np.ndarray, pp: PaperPoints, params: BallParams,
                rng: np.random.Generator) -> GeneratedBall | None:
    """One draw of paper-point ball ``i`` through ``p_WS``, or None if its flight is not valid."""
    g = params.gravity
    p_W0 = _uniform(rng, pp.p_min, pp.p_max)
    w0 = rng.uniform(-pp.spin_max, pp.spin_max, size=3)
    k_apex = float(rng.uniform(1.2, 1.35))
    y_b = float(rng.uniform(-0.9, -0.45))
    t_after = k_apex * math.sqrt(2.0 * (p_WS[2] - params.radius) / g)
    # Speeds along y after and (faster, drag and table friction) before the bounce.
    v_after = (y_b - p_WS[1]) / t_after
    t_bounce = (p_W0[1] - y_b) / (1.15 * v_after)
    duration = t_bounce + t_after
    # First guess: a drag-free flight to the nominal bounce point.
    x_b = p_W0[0] + (p_WS[0] - p_W0[0]) * t_bounce / duration
    p_W_b = np.array([x_b, y_b, params.radius])
    guess = ballistic_velocity(p_W0, p_W_b, t_bounce, g)
    v0 = shoot_velocity(p_W0, w0, p_WS, duration, guess, params, with_table=True)
    if v0 is None:
        return None
    state = record_from_state(f"paper_{name}_{i:04d}", np.concatenate([p_W0, v0, w0]))
    _, _, bounces = rollout(state, duration, 0.001, params)
    if len(bounces) != 1:
        return None
    p_b = bounces[0][1]
    if -TABLE_HALF_LENGTH < p_b[1] < 0.0 and abs(p_b[0]) < TABLE_HALF_WIDTH:
        return GeneratedBall(state["id"], state, duration, p_WS)
    return None


def file_balls(
    path: str | Path, count: int = 0, first: int = 0, incoming_only: bool = True
) -> list[tuple[str, dict]]:
    """Ball states from a file in the rally format (contract 2).

    Args:
        path: The JSON file.
        count: Number of balls (0: all remaining).
        first: Index of the first record used.
        incoming_only: Skip records that do not move toward the robot (vel_y >= 0); the number
            skipped is logged.

    Returns:
        ``(id, state)`` pairs, ids as strings.
    """
    kept: list[dict] = []
    skipped = 0
    for record in load_ball_states(path)[first:]:
        if count and len(kept) == count:
            break
        if incoming_only and record["vel_y"] >= 0.0:
            skipped += 1
            continue
        kept.append(record)
    if incoming_only:
        _LOGGER.info("%s: skipped %d records not moving toward the robot (vel_y >= 0)", path,
                     skipped)
    return [(str(r["id"]), r) for r in kept]
