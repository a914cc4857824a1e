"""Incoming balls drawn like elite players' strokes, YAML tag ``!Strokes``.

Speed and spin are drawn from log-normal distributions with the quantiles measured on
elite and professional match strokes (docs/physics.md): speed median 9 m/s and 90th
percentile 18 m/s (truncated to [speed_min, speed_max], 28 m/s at the top), spin median
280 rad/s and 90th percentile 700 rad/s (truncated to [spin_min, spin_max], above 1,000
rad/s at the top). A stroke faster than ``push_speed`` is a topspin drive (spin about the +x
axis of W for a ball flying toward -y: its lift points down); a slower one is a backspin push
or, with probability ``serve_fraction``, a sidespin serve (spin mostly about z, with some
backspin). The spin axis is tilted by a normal draw of ``axis_sigma_deg``. The landing point
(first bounce, ball centre at z = radius) is uniform on the robot's half within ``margin`` of
the edges; the strike point is uniform in the box ``p_min``..``p_max`` on the opponent's side.
The initial velocity of the drawn speed is solved by shooting (`shoot_position`, the flight
time adjusted so that the speed is the drawn one); a draw whose flight does not land there
first (net, or no solution) is drawn again from the same generator (deterministic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

from ._shooting import ShootingError, ShootingOptions, ballistic_velocity, shoot_position
from ._sources import GeneratedBall, record_from_state
from ._table import NET_HEIGHT, TABLE_HALF_LENGTH, TABLE_HALF_WIDTH, BallParams

__all__ = ["Strokes", "stroke_balls"]

_Z90 = 1.2815515655446004  # the standard normal's 90th percentile
_OPTIONS = ShootingOptions(fd_step=1e-6, max_iterations=12, tolerance=1e-4, norm_ord=2)
_MAX_DRAWS = 200


@dataclass
class Strokes(Checked):
    """Elite strokes as incoming balls (module docstring), YAML tag ``!Strokes``."""

    _error = ScenarioError

    count: int = param(60, ge=1, le=100_000)  # number of balls
    speed_median: float = param(9.0, gt=0.0, le=40.0, unit="m/s")  # median stroke speed
    speed_p90: float = param(18.0, gt=0.0, le=40.0, unit="m/s")  # its 90th percentile
    speed_min: float = param(3.0, gt=0.0, le=40.0, at_most="speed_max", unit="m/s")  # truncation
    speed_max: float = param(28.0, gt=0.0, le=40.0, unit="m/s")  # truncation
    spin_median: float = param(280.0, gt=0.0, le=2000.0, unit="rad/s")  # median |w|
    spin_p90: float = param(700.0, gt=0.0, le=2000.0, unit="rad/s")  # its 90th percentile
    spin_min: float = param(20.0, ge=0.0, le=2000.0, at_most="spin_max", unit="rad/s")  # truncation
    spin_max: float = param(1100.0, gt=0.0, le=2000.0, unit="rad/s")  # truncation
    # m/s, slower strokes are pushes or serves
    push_speed: float = param(7.0, ge=0.0, le=40.0, unit="m/s")
    # -, share of serves among the slow strokes
    serve_fraction: float = param(0.5, ge=0.0, le=1.0)
    # deg, spread of the spin axis
    axis_sigma_deg: float = param(15.0, ge=0.0, le=90.0, unit="deg")
    # m, landing points this far inside the robot's half
    margin: float = param(0.08, ge=0.0, le=0.5, unit="m")
    # Strike point on the opponent's side, lower and upper corners [m] (frame W).
    p_min: list[float] = param([-0.6, 1.2, 0.05], length=3, at_most="p_max", unit="m")
    p_max: list[float] = param([0.6, 2.2, 0.45], length=3, unit="m")


def _lognormal(rng: np.random.Generator, median: float, p90: float, lo: float,
               hi: float) -> float:
    """A log-normal draw with that median and 90th percentile, redrawn into [lo, hi]."""
    sigma = math.log(p90 / median) / _Z90
    for _ in range(1000):
        value = float(median * math.exp(sigma * rng.standard_normal()))
        if lo <= value <= hi:
            return value
    return min(max(median, lo), hi)


def _spin(rng: np.random.Generator, src: Strokes, speed: float) -> tuple[str, np.ndarray]:
    """The stroke's kind and spin w_WB (3,) [rad/s] for a ball flying toward -y."""
    magnitude = _lognormal(rng, src.spin_median, src.spin_p90, src.spin_min, src.spin_max)
    if speed >= src.push_speed:
        kind, axis = "drive", np.array([1.0, 0.0, 0.0])
    elif rng.uniform() < src.serve_fraction:
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        kind, axis = "serve", np.array([-0.4, 0.0, side])
    else:
        kind, axis = "push", np.array([-1.0, 0.0, 0.0])
    axis = axis / np.linalg.norm(axis) + math.radians(src.axis_sigma_deg) * rng.standard_normal(3)
    return kind, magnitude * axis / np.linalg.norm(axis)


def _shoot(p0: np.ndarray, w: np.ndarray, p_land: np.ndarray, speed: float,
           params: BallParams) -> np.ndarray | None:
    """The velocity of about ``speed`` [m/s] that lands at p_land, or None (secant on time)."""
    distance = float(np.linalg.norm(p_land[0:2] - p0[0:2]))
    duration = distance / speed
    guess = ballistic_velocity(p0, p_land, duration, params.gravity)
    for _ in range(6):
        try:
            result = shoot_position(p0, w, guess, p_land, duration, params, False, _OPTIONS)
        except ShootingError:
            return None
        if not result.converged:
            return None
        got = float(np.linalg.norm(result.v))
        if abs(got - speed) < 0.02 * speed:
            return result.v
        duration *= got / speed
        guess = result.v * (speed / got)
        if not 0.05 < duration < 2.0:
            return None
    return None


def _draw(i: int, src: Strokes, params: BallParams,
          rng: np.random.Generator) -> GeneratedBall | None:
    """One draw of stroke ``i``: the ball, or None if its flight is not as drawn."""
    from ._advance import rollout

    speed = _lognormal(rng, src.speed_median, src.speed_p90, src.speed_min, src.speed_max)
    kind, w = _spin(rng, src, speed)
    p0 = rng.uniform(np.asarray(src.p_min, float), np.asarray(src.p_max, float))
    land = np.array([rng.uniform(-TABLE_HALF_WIDTH + src.margin, TABLE_HALF_WIDTH - src.margin),
                     rng.uniform(-TABLE_HALF_LENGTH + src.margin, -src.margin), params.radius])
    v0 = _shoot(p0, w, land, speed, params)
    if v0 is None:
        return None
    state = record_from_state(f"stroke_{kind}_{i:04d}", np.concatenate([p0, v0, w]))
    duration = float(np.linalg.norm(land[0:2] - p0[0:2])) / max(abs(v0[1]), 1e-3) + 0.5
    _, p, bounces = rollout(state, duration, 0.002, params)
    crossing = p[np.argmax(p[:, 1] < 0.0)] if np.any(p[:, 1] < 0.0) else None
    if (not bounces or np.linalg.norm(bounces[0][1][0:2] - land[0:2]) > 0.01
            or crossing is None or crossing[2] < NET_HEIGHT + params.radius):
        return None
    return GeneratedBall(state["id"], state, float(bounces[0][0]), land)


def stroke_balls(src: Strokes, params: BallParams, random_seed: int) -> list[GeneratedBall]:
    """Seeded elite strokes (module docstring), ``t_target`` the first bounce's time.

    Raises:
        ScenarioError: A stroke finds no valid flight in repeated draws.
    """
    rng = np.random.default_rng([random_seed, 3])
    out = []
    for i in range(src.count):
        for _ in range(_MAX_DRAWS):
            ball = _draw(i, src, params, rng)
            if ball is not None:
                out.append(ball)
                break
        else:
            raise ScenarioError(f"balls: !Strokes gives no valid flight with {src} in "
                                f"{_MAX_DRAWS} draws")
    return out
