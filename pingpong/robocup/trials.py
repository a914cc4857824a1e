"""The ``shots`` trials at one grid point: the commanded path executed with seeded noise.

The paper repeats the whole shooting task 10 times per grid point and counts the goals
(Zhao et al. 2014, §5.1.2, Figure 8). On a real robot the repetitions differ because the robot
never executes the commanded path exactly, so a trial can touch a ball the commanded path
clears by a few millimetres, and the kick leaves from a slightly wrong pose in a slightly wrong
direction. Each trial k here (sizes in :class:`~.config.ExecutionParams`, all assumptions of
the order of an SSL robot's, see there):

* **final pose error** — the robot converges on a pose offset from the commanded goal by
  δ_k ~ N(0, diag(σ_p², σ_p², σ_W²)); the offset grows along the run as minimum-jerk in t/τ
  (zero at the known start, complete at τ and during the settling);
* **tracking error** on the way — per DoF a smooth Gaussian process (unit variance, Gaussian
  correlation of ``tracking_correlation`` seconds) scaled by ``tracking_gain`` × the current
  speed, so it vanishes when the robot is slow or at rest;
* **kick direction error** — ε_k ~ N(0, σ_kick²) on top of the actual final heading and the
  contact normal (:func:`~.simulate.kick_margins`).

A trial is ``touched_ball`` if its path comes closer than robot + ball radius to the ball (the
ball is knocked away: no goal), ``left_field`` if it leaves the field, else the ball is kicked:
``goal`` or ``wide``. If the commanded run already fails the pose or stop rule
(:func:`~.simulate.check_path`), no trial kicks and every trial carries that reason.

The random numbers of trial set i are drawn from one Generator in a fixed order (final
offsets, kick errors, then the tracking noise), so both methods see the same final offsets and
kick errors at the same grid point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from sadmp import minimum_jerk

from .config import ExecutionParams, FieldParams
from .simulate import SimulationError, kick_margins, on_field

__all__ = ["TRIAL_OUTCOMES", "TrialNoise", "Trials", "draw_noise", "perturb", "run_trials"]

#: Outcomes of one trial (a vocabulary): a goal, a kick wide of the goal, or a failed run.
TRIAL_OUTCOMES = ("goal", "wide", "touched_ball", "left_field", "missed_position",
                  "missed_heading", "not_stopped")


@dataclass(frozen=True)
class TrialNoise:
    """The random draws of ``n`` trials.

    Attributes:
        final_offset: Final pose errors δ (x, y, W), shape (n, 3), m and rad.
        kick_error: Kick direction errors ε, shape (n,), rad.
        tracking: Unit-variance smooth tracking noise, shape (n, T, 3), dimensionless.
    """

    final_offset: np.ndarray
    kick_error: np.ndarray
    tracking: np.ndarray


@dataclass(frozen=True)
class Trials:
    """The trials at one grid point.

    Attributes:
        outcome: One of :data:`TRIAL_OUTCOMES` per trial, shape (n,).
        min_clearance: Per trial min over the path of (centre distance − contact distance),
            shape (n,), m.
        kick_margin: Per trial signed margin of the kick at the goal line (≥ 0: goal), shape
            (n,), m; NaN where the trial did not kick, −inf for a ball rolling away.
        final_pose: Per trial pose at the kick, shape (n, 3), m and rad.
    """

    outcome: np.ndarray
    min_clearance: np.ndarray
    kick_margin: np.ndarray
    final_pose: np.ndarray

    @property
    def score(self) -> int:
        """Goals, 0 … n."""
        return int(np.count_nonzero(self.outcome == "goal"))


def draw_noise(rng: np.random.Generator, n: int, n_samples: int, dt: float,
               execution: ExecutionParams | None = None) -> TrialNoise:
    """Draw the noise of ``n`` trials on a path of ``n_samples`` samples ``dt`` apart.

    Raises:
        SimulationError: ``n`` or ``n_samples`` < 1, or ``dt`` <= 0.
    """
    ex = execution or ExecutionParams()
    if int(n) != n or n < 1 or n_samples < 1 or not dt > 0:
        raise SimulationError(f"n >= 1, n_samples >= 1 and dt > 0 required, got {n!r}, "
                              f"{n_samples!r}, {dt!r}")
    sigma = np.array([ex.final_position_sigma, ex.final_position_sigma,
                      math.radians(ex.final_heading_sigma_deg)])
    offset = rng.normal(0.0, 1.0, (int(n), 3)) * sigma
    kick_error = rng.normal(0.0, math.radians(ex.kick_sigma_deg), int(n))
    white = rng.standard_normal((int(n), int(n_samples), 3))
    width = max(ex.tracking_correlation / dt, 1e-9)
    impulse = np.zeros(int(8 * width) + 1)
    impulse[len(impulse) // 2] = 1.0
    gain = 1.0 / math.sqrt(float(np.sum(gaussian_filter1d(impulse, width) ** 2)))
    tracking = gain * gaussian_filter1d(white, width, axis=1, mode="nearest")
    return TrialNoise(offset, kick_error, tracking)


def perturb(t: np.ndarray, pose: np.ndarray, velocity: np.ndarray, tau: float,
            noise: TrialNoise, execution: ExecutionParams | None = None) -> np.ndarray:
    """The executed paths of the trials.

    Args:
        t: Times, shape (T,), s, starting at 0.
        pose: Commanded poses, shape (T, 3), m and rad.
        velocity: Their derivatives, shape (T, 3), m/s and rad/s.
        tau: End of the DMP rollout (the final offset is complete from then on), s, > 0.
        noise: The draws of :func:`draw_noise` for T samples.
        execution: Noise sizes (default :class:`~.config.ExecutionParams`()).

    Returns:
        Executed poses, shape (n, T, 3), m and rad.
    """
    ex = execution or ExecutionParams()
    ramp = minimum_jerk(np.asarray(t, dtype=float) / tau)
    speed = np.linalg.norm(velocity[:, :2], axis=1)
    scale = np.column_stack([ex.tracking_gain * speed, ex.tracking_gain * speed,
                             ex.tracking_heading_gain * np.abs(velocity[:, 2])])
    return (pose[None] + ramp[None, :, None] * noise.final_offset[:, None, :]
            + scale[None] * noise.tracking)


def run_trials(t: np.ndarray, pose: np.ndarray, velocity: np.ndarray, tau: float,
               ball: np.ndarray, rng: np.random.Generator, n: int, nominal_reason: str = "ok",
               execution: ExecutionParams | None = None,
               field: FieldParams | None = None) -> Trials:
    """Execute the commanded run ``n`` times with seeded noise and kick.

    Args:
        t: Times of the commanded run (rollout and settling), shape (T,), s, uniform step.
        pose: Commanded poses, shape (T, 3), m and rad.
        velocity: Their derivatives, shape (T, 3), m/s and rad/s.
        tau: End of the DMP rollout, s.
        ball: Ball centre (x, y), shape (2,), m.
        rng: Seeded generator of all the trials' noise.
        n: Trials, ≥ 1.
        nominal_reason: :func:`~.simulate.check_path` reason of the commanded run; if it is a
            pose or stop failure no trial kicks.
        execution: Noise and kick model (default :class:`~.config.ExecutionParams`()).
        field: Geometry (default :class:`~.config.FieldParams`()).

    Returns:
        The :class:`Trials`.
    """
    ex, field = execution or ExecutionParams(), field or FieldParams()
    t, pose = np.asarray(t, dtype=float), np.asarray(pose, dtype=float)
    velocity, ball = np.asarray(velocity, dtype=float), np.asarray(ball, dtype=float)
    noise = draw_noise(rng, n, len(t), float(t[1] - t[0]), ex)
    paths = perturb(t, pose, velocity, tau, noise, ex)
    clearance = np.linalg.norm(paths[..., :2] - ball, axis=-1).min(axis=1)
    clearance = clearance - field.contact_distance
    outcome = np.full(int(n), "wide", dtype=object)
    margin = np.full(int(n), np.nan)
    if nominal_reason in ("missed_position", "missed_heading", "not_stopped"):
        outcome[:] = nominal_reason
    else:
        touched = clearance < 0.0
        left = ~touched & ~np.all(on_field(paths[..., :2], field), axis=1)
        kicked = ~(touched | left)
        outcome[touched], outcome[left] = "touched_ball", "left_field"
        margin[kicked] = kick_margins(paths[kicked, -1], ball, noise.kick_error[kicked], ex,
                                      field)
        outcome[kicked & (margin >= 0.0)] = "goal"
    return Trials(outcome.astype(str), clearance, margin, paths[:, -1].copy())
