"""Kinematic robot, success rule and kick of the SSL shooting task.

The robot follows the DMP rollout (x, y, W) exactly over [0, τ] (a kinematic omnidirectional
base: the three DoFs are decoupled, paper §5.1); then its own position controller settles it on
the commanded goal (:func:`settle`: critically damped, ω = 12 rad/s, 0.6 s), because a DMP is
not exactly at its goal at t = τ when the goal differs from the demonstrated one. Peak speeds
are reported, not limited. A run succeeds
when the robot never touches the ball on the way (centre distance ≥ robot + ball radius at
every sample), ends at the shooting pose (position and heading within tolerance) and has
stopped there. Then it kicks ``n_shots`` times with seeded noise; a shot scores if the ball
crosses the goal line inside the goal mouth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong.exceptions import PingpongError

from .field import (
    BALL_RADIUS,
    CONTACT_DISTANCE,
    FIELD_HALF_LENGTH,
    FIELD_HALF_WIDTH,
    GOAL_WIDTH,
    TARGET,
    shooting_pose,
)

__all__ = [
    "REASONS",
    "Outcome",
    "SimulationError",
    "Tolerances",
    "check_path",
    "kick",
    "settle",
    "wrap_angle",
]

#: Failure reasons, in the order they are checked.
REASONS = ("ok", "touched_ball", "left_field", "missed_position", "missed_heading",
           "not_stopped")


class SimulationError(PingpongError):
    """Invalid input to the simulation (the message names the argument and its value)."""


@dataclass(frozen=True)
class Tolerances:
    """Success rule and kick model parameters.

    Attributes:
        position: Final position error to the shooting pose, m.
        heading_deg: Final heading error to the ball→target direction, degrees.
        speed: Final translational speed, m/s.
        angular_speed: Final angular speed, rad/s.
        kick_sigma_deg: Standard deviation of the kick direction noise, degrees.
        normal_blend: The ball leaves at W + normal_blend·(contact-normal angle − W): 0 is a
            flat kicker (along the heading), 1 a round front (along the centre→ball line).
    """

    position: float = 0.02
    heading_deg: float = 5.0
    speed: float = 0.05
    angular_speed: float = 0.2
    kick_sigma_deg: float = 2.5
    normal_blend: float = 0.5


@dataclass(frozen=True)
class Outcome:
    """Result of one run to one ball.

    Attributes:
        success: Reached the pose without touching the ball.
        reason: One of :data:`REASONS`.
        min_clearance: min over the path of (centre distance − robot radius − ball radius), m.
        position_error: Final distance to the shooting pose, m.
        heading_error_deg: Final heading error, degrees.
        final_speed: Final translational speed, m/s.
        peak_speed: Peak translational speed on the way, m/s.
    """

    success: bool
    reason: str
    min_clearance: float
    position_error: float
    heading_error_deg: float
    final_speed: float
    peak_speed: float


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped to [−π, π), rad."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def check_path(pose: np.ndarray, velocity: np.ndarray, ball: np.ndarray,
               tol: Tolerances | None = None) -> Outcome:
    """Apply the success rule to one sampled path.

    Args:
        pose: Robot poses (x, y, W), shape (T, 3), m and rad, sampled finely enough that the
            robot moves less than a few mm between samples.
        velocity: Their time derivatives, shape (T, 3), m/s and rad/s.
        ball: Ball centre (x, y), shape (2,), m.
        tol: Tolerances (default :class:`Tolerances`()).

    Returns:
        The :class:`Outcome`; the first failing check names the reason.

    Raises:
        SimulationError: Shapes are wrong or values not finite.
    """
    tol = tol or Tolerances()
    pose = np.asarray(pose, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    ball = np.asarray(ball, dtype=float)
    if pose.ndim != 2 or pose.shape[1] != 3 or pose.shape[0] < 2:
        raise SimulationError(f"pose must have shape (T >= 2, 3), got {pose.shape}")
    if velocity.shape != pose.shape:
        raise SimulationError(f"velocity shape {velocity.shape} != pose shape {pose.shape}")
    if ball.shape != (2,):
        raise SimulationError(f"ball must have shape (2,), got {ball.shape}")
    if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(velocity))
            and np.all(np.isfinite(ball))):
        raise SimulationError("pose, velocity and ball must be finite")
    goal = shooting_pose(ball)
    dist = np.linalg.norm(pose[:, :2] - ball, axis=1)
    clearance = float(dist.min() - CONTACT_DISTANCE)
    pos_err = float(np.linalg.norm(pose[-1, :2] - goal[:2]))
    head_err = float(np.degrees(abs(wrap_angle(pose[-1, 2] - goal[2]))))
    speed = np.linalg.norm(velocity[:, :2], axis=1)
    on_field = np.all((np.abs(pose[:, 0]) <= FIELD_HALF_WIDTH) & (pose[:, 1] >= 0.0)
                      & (pose[:, 1] <= FIELD_HALF_LENGTH))
    if clearance < 0.0:
        reason = "touched_ball"
    elif not on_field:
        reason = "left_field"
    elif pos_err > tol.position:
        reason = "missed_position"
    elif head_err > tol.heading_deg:
        reason = "missed_heading"
    elif speed[-1] > tol.speed or abs(velocity[-1, 2]) > tol.angular_speed:
        reason = "not_stopped"
    else:
        reason = "ok"
    return Outcome(reason == "ok", reason, clearance, pos_err, head_err, float(speed[-1]),
                   float(speed.max()))


def kick(final_pose: np.ndarray, ball: np.ndarray, rng: np.random.Generator, n_shots: int,
         tol: Tolerances | None = None) -> int:
    """Kick ``n_shots`` times from ``final_pose`` and count goals.

    The ball leaves at W + b·(normal − W) + ε, normal = direction robot centre → ball,
    b = ``tol.normal_blend``, ε ~ N(0, σ_kick); it rolls straight and scores if it crosses
    the goal line (y = 0) with |x| ≤ goal half-width − ball radius.

    Args:
        final_pose: (x, y, W), shape (3,), m and rad.
        ball: Ball centre (x, y), shape (2,), m.
        rng: Seeded generator of the kick noise.
        n_shots: Shots, ≥ 1.
        tol: Kick parameters (default :class:`Tolerances`()).

    Returns:
        Goals scored, 0 … n_shots.
    """
    tol = tol or Tolerances()
    if int(n_shots) != n_shots or n_shots < 1:
        raise SimulationError(f"n_shots must be an integer >= 1, got {n_shots!r}")
    p = np.asarray(final_pose, dtype=float)
    b = np.asarray(ball, dtype=float)
    rel = b - p[:2]
    normal = math.atan2(rel[1], rel[0])
    base = p[2] + tol.normal_blend * float(wrap_angle(normal - p[2]))
    phi = base + rng.normal(0.0, math.radians(tol.kick_sigma_deg), int(n_shots))
    dy = np.sin(phi)
    towards = dy < -1e-9
    s = np.where(towards, (TARGET[1] - b[1]) / np.where(towards, dy, -1.0), np.inf)
    x_cross = b[0] + s * np.cos(phi)
    inside = towards & (np.abs(x_cross - TARGET[0]) <= GOAL_WIDTH / 2 - BALL_RADIUS)
    return int(inside.sum())


def settle(t: np.ndarray, pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray,
           duration: float = 0.6, omega: float = 12.0) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]:
    """Append the robot controller's settling on ``goal`` after the rollout ends.

    Each DoF follows e(s) = (e₀ + (ė₀ + ω e₀) s) exp(−ω s) from the rollout's last state
    (e = pose − goal), sampled with the rollout's step, for ``duration`` seconds.

    Args:
        t: Rollout times, shape (T,), s, uniform step.
        pose: Rollout poses, shape (T, 3), m and rad.
        velocity: Rollout velocities, shape (T, 3), m/s and rad/s.
        goal: Commanded goal pose, shape (3,), m and rad.
        duration: Settling time, s, > 0.
        omega: Natural frequency of the settling controller, rad/s, > 0.

    Returns:
        (t, pose, velocity) with the settling samples appended, shapes (T + S,), (T + S, 3).

    Raises:
        SimulationError: ``duration`` or ``omega`` is not positive, or shapes disagree.
    """
    if not (duration > 0 and omega > 0):
        raise SimulationError(f"duration and omega must be > 0, got {duration!r}, {omega!r}")
    pose, velocity = np.asarray(pose, dtype=float), np.asarray(velocity, dtype=float)
    if pose.shape != velocity.shape or pose.shape[0] != len(t) or len(t) < 2:
        raise SimulationError(f"t {np.shape(t)}, pose {pose.shape} and velocity "
                              f"{velocity.shape} must be (T,), (T, 3), (T, 3)")
    dt = float(t[1] - t[0])
    s = dt * np.arange(1, int(round(duration / dt)) + 1)[:, None]
    e0 = pose[-1] - np.asarray(goal, dtype=float)
    ed0 = velocity[-1]
    decay = np.exp(-omega * s)
    e = (e0 + (ed0 + omega * e0) * s) * decay
    ed = (ed0 - omega * (ed0 + omega * e0) * s) * decay
    return (np.concatenate([t, t[-1] + s[:, 0]]), np.concatenate([pose, goal + e]),
            np.concatenate([velocity, ed]))
