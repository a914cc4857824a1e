"""Kinematic robot, success rule and kick of the SSL shooting task.

The robot follows the DMP rollout (x, y, W) over [0, τ] (a kinematic omnidirectional base: the
three DoFs are decoupled, paper §5.1); then its own position controller settles it on the
commanded goal (:func:`settle`: critically damped, by default ω = 12 rad/s for 0.6 s), because a
DMP is not exactly at its goal at t = τ when the goal differs from the demonstrated one. Peak
speeds are reported, not limited. The commanded run passes :func:`check_path` when the robot
never touches the ball on the way (centre distance ≥ robot + ball radius at every sample),
ends at the shooting pose (position and heading within tolerance) and has stopped there.
Each kick (:func:`kick_margins`) rolls the ball straight from the robot's actual final pose;
it scores if the ball crosses the goal line inside the goal mouth. The per-trial execution
noise is in :mod:`pingpong.robocup.trials`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pingpong.exceptions import PingpongError

from .config import ExecutionParams, FieldParams, Tolerances
from .field import shooting_pose

__all__ = [
    "REASONS",
    "Outcome",
    "SimulationError",
    "check_path",
    "kick",
    "kick_margins",
    "on_field",
    "settle",
    "wrap_angle",
]

#: Failure reasons of the commanded run, in the order they are checked (a vocabulary).
REASONS = ("ok", "touched_ball", "left_field", "missed_position", "missed_heading",
           "not_stopped")


class SimulationError(PingpongError):
    """Invalid input to the simulation (the message names the argument and its value)."""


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


def on_field(xy: np.ndarray, field: FieldParams) -> np.ndarray:
    """Whether each (x, y) in ``xy`` (shape (..., 2), m) lies on the field (shape (...,))."""
    return ((np.abs(xy[..., 0]) <= field.field_half_width) & (xy[..., 1] >= 0.0)
            & (xy[..., 1] <= field.field_half_length))


def _check_inputs(pose: np.ndarray, velocity: np.ndarray, ball: np.ndarray) -> None:
    if pose.ndim != 2 or pose.shape[1] != 3 or pose.shape[0] < 2:
        raise SimulationError(f"pose must have shape (T >= 2, 3), got {pose.shape}")
    if velocity.shape != pose.shape:
        raise SimulationError(f"velocity shape {velocity.shape} != pose shape {pose.shape}")
    if ball.shape != (2,):
        raise SimulationError(f"ball must have shape (2,), got {ball.shape}")
    if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(velocity))
            and np.all(np.isfinite(ball))):
        raise SimulationError("pose, velocity and ball must be finite")


def check_path(pose: np.ndarray, velocity: np.ndarray, ball: np.ndarray,
               tol: Tolerances | None = None, field: FieldParams | None = None) -> Outcome:
    """Apply the success rule to one sampled path.

    Args:
        pose: Robot poses (x, y, W), shape (T, 3), m and rad, sampled finely enough that the
            robot moves less than a few mm between samples.
        velocity: Their time derivatives, shape (T, 3), m/s and rad/s.
        ball: Ball centre (x, y), shape (2,), m.
        tol: Tolerances (default :class:`~.config.Tolerances`()).
        field: Geometry (default :class:`~.config.FieldParams`()).

    Returns:
        The :class:`Outcome`; the first failing check names the reason.

    Raises:
        SimulationError: Shapes are wrong or values not finite.
    """
    tol, field = tol or Tolerances(), field or FieldParams()
    pose = np.asarray(pose, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    ball = np.asarray(ball, dtype=float)
    _check_inputs(pose, velocity, ball)
    goal = shooting_pose(ball, field)
    dist = np.linalg.norm(pose[:, :2] - ball, axis=1)
    clearance = float(dist.min() - field.contact_distance)
    pos_err = float(np.linalg.norm(pose[-1, :2] - goal[:2]))
    head_err = float(np.degrees(abs(wrap_angle(pose[-1, 2] - goal[2]))))
    speed = np.linalg.norm(velocity[:, :2], axis=1)
    if clearance < 0.0:
        reason = "touched_ball"
    elif not np.all(on_field(pose[:, :2], field)):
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


def kick_margins(final_poses: np.ndarray, ball: np.ndarray, direction_noise: np.ndarray,
                 execution: ExecutionParams | None = None,
                 field: FieldParams | None = None) -> np.ndarray:
    """Where each kicked ball crosses the goal line, as a signed margin to the nearer post.

    The ball leaves at W + b·(normal − W) + ε, normal = direction robot centre → ball,
    b = ``execution.normal_blend``, ε = ``direction_noise``; it rolls straight (at any SSL
    kick speed it reaches the goal line from this grid, so the speed does not matter here).

    Args:
        final_poses: Robot poses at the kick (x, y, W), shape (n, 3), m and rad.
        ball: Ball centre (x, y), shape (2,), m.
        direction_noise: Kick direction errors ε, shape (n,), rad.
        execution: Kick model (default :class:`~.config.ExecutionParams`()).
        field: Geometry (default :class:`~.config.FieldParams`()).

    Returns:
        Margins, shape (n,), m: (goal half-width − ball radius) − |x_cross − target x|;
        ≥ 0 is a goal, < 0 wide by that much, −inf a ball not rolling towards the goal line.
    """
    execution, field = execution or ExecutionParams(), field or FieldParams()
    p = np.atleast_2d(np.asarray(final_poses, dtype=float))
    b = np.asarray(ball, dtype=float)
    rel = b - p[:, :2]
    normal = np.arctan2(rel[:, 1], rel[:, 0])
    phi = (p[:, 2] + execution.normal_blend * wrap_angle(normal - p[:, 2])
           + np.asarray(direction_noise, dtype=float))
    dy = np.sin(phi)
    target = field.target_xy
    towards = dy < -1e-9
    s = np.where(towards, (target[1] - b[1]) / np.where(towards, dy, -1.0), np.inf)
    x_cross = b[0] + s * np.cos(phi)
    half = field.goal_width / 2 - field.ball_radius
    with np.errstate(invalid="ignore"):
        return np.where(towards, half - np.abs(x_cross - target[0]), -np.inf)


def kick(final_pose: np.ndarray, ball: np.ndarray, rng: np.random.Generator, n_shots: int,
         execution: ExecutionParams | None = None, field: FieldParams | None = None) -> int:
    """Kick ``n_shots`` times from one pose with seeded direction noise and count goals.

    Args:
        final_pose: (x, y, W), shape (3,), m and rad.
        ball: Ball centre (x, y), shape (2,), m.
        rng: Seeded generator of the kick direction noise.
        n_shots: Shots, ≥ 1.
        execution: Kick model (default :class:`~.config.ExecutionParams`()).
        field: Geometry (default :class:`~.config.FieldParams`()).

    Returns:
        Goals scored, 0 … n_shots.

    Raises:
        SimulationError: ``n_shots`` is not an integer ≥ 1.
    """
    execution = execution or ExecutionParams()
    if int(n_shots) != n_shots or n_shots < 1:
        raise SimulationError(f"n_shots must be an integer >= 1, got {n_shots!r}")
    eps = rng.normal(0.0, math.radians(execution.kick_sigma_deg), int(n_shots))
    poses = np.repeat(np.asarray(final_pose, dtype=float)[None], int(n_shots), axis=0)
    return int((kick_margins(poses, ball, eps, execution, field) >= 0.0).sum())


def settle(t: np.ndarray, pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray,
           execution: ExecutionParams | None = None) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """Append the robot controller's settling on ``goal`` after the rollout ends.

    Each DoF follows e(s) = (e₀ + (ė₀ + ω e₀) s) exp(−ω s) from the rollout's last state
    (e = pose − goal), sampled with the rollout's step, for ``execution.settle_duration``
    seconds with ω = ``execution.settle_omega``.

    Args:
        t: Rollout times, shape (T,), s, uniform step.
        pose: Rollout poses, shape (T, 3), m and rad.
        velocity: Rollout velocities, shape (T, 3), m/s and rad/s.
        goal: Commanded goal pose, shape (3,), m and rad.
        execution: Controller (default :class:`~.config.ExecutionParams`()).

    Returns:
        (t, pose, velocity) with the settling samples appended, shapes (T + S,), (T + S, 3).

    Raises:
        SimulationError: The settling duration or ω is not positive, or shapes disagree.
    """
    execution = execution or ExecutionParams()
    duration, omega = execution.settle_duration, execution.settle_omega
    if not (duration > 0 and omega > 0):
        raise SimulationError(f"settle_duration and settle_omega must be > 0, got "
                              f"{duration!r}, {omega!r}")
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
