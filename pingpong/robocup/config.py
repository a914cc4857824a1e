"""Every parameter of the SSL shooting experiment, as typed, documented, frozen dataclasses.

Nothing in :mod:`pingpong.robocup` reads a tunable module constant: each function takes the
dataclass it needs (``None`` = the defaults below, which reproduce the published run).

* :class:`FieldParams`: field, grid, robot and ball geometry (Zhao et al. 2014, §5.1).
* :class:`DemoParams` (with one :class:`StyleShape` per style): the synthetic demonstrations.
* :class:`Tolerances`: the success rule of one run (reach the pose, stop).
* :class:`ExecutionParams`: the robot's settling controller, the per-trial execution noise and
  the kick (what makes the 10 kicks at one grid point differ).
* :class:`ExperimentParams`: seed, shots, grid, learning and rollout settings, and the above.

Units are SI (m, s, rad) unless a field name ends in ``_deg`` (degrees).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pingpong.exceptions import PingpongError

__all__ = [
    "ConfigError",
    "DemoParams",
    "ExecutionParams",
    "ExperimentParams",
    "FieldParams",
    "StyleShape",
    "Tolerances",
]


class ConfigError(PingpongError):
    """A parameter is out of range (the message names the parameter and its value)."""


@dataclass(frozen=True)
class FieldParams:
    """Field, grid and body geometry; frame F (see :mod:`pingpong.robocup.field`)."""

    #: Robot footprint radius [m] (SSL robots are at most 0.18 m in diameter).
    robot_radius: float = 0.09
    #: Golf-ball radius [m] (42.67 mm diameter).
    ball_radius: float = 0.0213
    #: Gap between the robot disc and the ball disc at the shooting pose [m].
    pose_gap: float = 0.015
    #: Goal-mouth width [m] (SSL Division A goal).
    goal_width: float = 1.0
    #: Shooting target, the centre of the goal mouth, (x, y) in frame F [m].
    target: tuple[float, float] = (0.0, 0.0)
    #: Half the paper's field width (4.05 m): the field is |x| <= this [m].
    field_half_width: float = 4.05 / 2
    #: Half the paper's field length (6.05 m): the field is 0 <= y <= this [m].
    field_half_length: float = 6.05 / 2
    #: The quarter-field region drawn in the figures, (x_min, x_max, y_min, y_max) [m].
    region: tuple[float, float, float, float] = (-1.5, 1.5, 0.0, 2.1)
    #: Grid spacing along x and y [m].
    grid_spacing: float = 0.3
    #: y of grid row 0, the row nearest the goal [m].
    grid_first_row_y: float = 0.4
    #: Column letters, left to right along +x [-]; the middle column is at x = 0.
    columns: str = "ABCDEFGHI"
    #: Number of grid rows [-] (row digits 0 … rows − 1).
    rows: int = 6
    #: Grid point of the robot's start (the paper: E5, facing the target) [-].
    start_name: str = "E5"

    @property
    def contact_distance(self) -> float:
        """Centre-to-centre distance at which robot and ball touch, m."""
        return self.robot_radius + self.ball_radius

    @property
    def shoot_distance(self) -> float:
        """Centre distance robot–ball at the shooting pose, m."""
        return self.contact_distance + self.pose_gap

    @property
    def target_xy(self) -> np.ndarray:
        """The shooting target as an array, shape (2,), m."""
        return np.asarray(self.target, dtype=float)


@dataclass(frozen=True)
class StyleShape:
    """Shape of one demonstrated style (see :mod:`pingpong.robocup.demos`)."""

    #: Side of the start→approach chord the path bulges to [-]: −1 right, +1 left.
    side: float
    #: Nominal bulge of the path off the chord [m].
    bulge: float
    #: Nominal approach distance behind the shooting pose on the shooting line [m].
    approach: float


def _default_styles() -> dict[str, StyleShape]:
    return {"swing": StyleShape(-1.0, 0.22, 0.30), "over": StyleShape(1.0, 0.14, 0.24)}


@dataclass(frozen=True)
class DemoParams:
    """The seeded generator of the synthetic demonstrations (bundled data: the defaults)."""

    #: Seed of the numpy Generator [-] (the bundled ``demos.json`` uses 2014).
    seed: int = 2014
    #: Demonstrations per demonstrated ball [-].
    n_per_goal: int = 10
    #: Demonstrated balls and their style names, in generation order [-].
    goals: tuple[tuple[str, str], ...] = (("B1", "swing"), ("H4", "over"))
    #: Shape of each style, by style name [-].
    styles: dict[str, StyleShape] = dataclasses.field(default_factory=_default_styles)
    #: Sampling rate of the demonstrations (SSL-Vision: 60 Hz) [Hz].
    rate_hz: float = 60.0
    #: Standard deviation of the position measurement noise, per axis [m].
    position_noise: float = 0.0015
    #: Standard deviation of the heading measurement noise [deg].
    heading_noise_deg: float = 0.5
    #: Nominal duration of the motion (without lead-in and tail) [s].
    duration: float = 2.4
    #: Relative half-range of the uniform duration variation [-].
    duration_spread: float = 0.08
    #: Relative half-range of the uniform bulge and approach-distance variation [-].
    shape_spread: float = 0.15
    #: Half-range of the uniform variation of the bulge point along the chord (centre 0.5) [-].
    along_spread: float = 0.06
    #: Spline knot of the bulge point: (centre, half-range) as fractions of the duration [-].
    bulge_knot: tuple[float, float] = (0.42, 0.04)
    #: Spline knot of the approach point: (centre, half-range) as fractions of the duration [-].
    approach_knot: tuple[float, float] = (0.76, 0.03)
    #: Range of the still lead-in before the motion, (low, high) [s].
    lead_range: tuple[float, float] = (0.1, 0.3)
    #: Range of the still tail after the motion, (low, high) [s].
    tail_range: tuple[float, float] = (0.2, 0.3)
    #: Range of the end of the minimum-jerk heading turn, fractions of the duration [-].
    turn_end_range: tuple[float, float] = (0.60, 0.85)


@dataclass(frozen=True)
class Tolerances:
    """Success rule of the commanded (noise-free) run: reach the shooting pose and stop."""

    #: Final position error to the shooting pose [m].
    position: float = 0.02
    #: Final heading error to the ball→target direction [deg].
    heading_deg: float = 5.0
    #: Final translational speed [m/s].
    speed: float = 0.05
    #: Final angular speed [rad/s].
    angular_speed: float = 0.2


@dataclass(frozen=True)
class ExecutionParams:
    """The robot's controller, its execution noise per trial, and the kick.

    Each of the ``shots`` trials at a grid point executes the commanded path with its own
    seeded noise, so the trials differ where the margins are small (see
    :mod:`pingpong.robocup.trials`). The paper gives no noise figures; these sizes are
    **assumptions** chosen to be plausible for a vision-controlled SSL robot, not
    measurements and not fitted to the paper's 92 %: a final pose error of a few millimetres
    and about a degree (a few times the 1.5 mm / 0.5° vision noise the synthetic
    demonstrations assume), a tracking error of 2 cm per m/s of speed on the way, and a kick
    direction error of 2.5° (a flat kicker hitting a golf ball). The kick speed is not
    modelled: at the few metres per second of a shot a straight-rolling ball reaches the goal
    line from every grid point, so its variation could not change an outcome here.
    """

    #: Duration of the settling on the goal after the rollout ends [s].
    settle_duration: float = 0.6
    #: Natural frequency of the critically damped settling controller [rad/s].
    settle_omega: float = 12.0
    #: Std of the robot's final position error relative to the ball, per axis [m].
    final_position_sigma: float = 0.005
    #: Std of the robot's final heading error [deg].
    final_heading_sigma_deg: float = 1.0
    #: Std of the tracking error per unit speed on the way, x and y [m per m/s = s].
    tracking_gain: float = 0.02
    #: Std of the heading tracking error per unit angular speed [rad per rad/s = s].
    tracking_heading_gain: float = 0.02
    #: Correlation time of the tracking error (Gaussian kernel std) [s].
    tracking_correlation: float = 0.2
    #: Std of the kick direction noise [deg].
    kick_sigma_deg: float = 2.5
    #: The ball leaves at W + normal_blend·(contact-normal angle − W) [-]: 0 flat, 1 round.
    normal_blend: float = 0.5


def _reduced_grid() -> tuple[str, ...]:
    return ("B1", "H4", "C2", "E2", "E3", "F0", "G3", "D5", "B4", "A3", "A5")


@dataclass(frozen=True)
class ExperimentParams:
    """One run of the experiment: both methods on the grid."""

    #: Seed of k-means and of every trial (grid point i uses ``default_rng([seed, i])``) [-].
    seed: int = 0
    #: Trials (kicks) per grid point [-] (the paper: 10).
    shots: int = 10
    #: ``"full"`` (53 points) or ``"reduced"`` (:attr:`reduced_grid`) [-].
    grid: str = "full"
    #: The reduced grid for quick runs: the demonstrated balls, points between them, two
    #: points where the nearest-goal baseline fails on the full grid (B4, A3) and one where
    #: SADMP's commanded path clears the ball by 1 mm, so its trials are graded (A5) [-].
    reduced_grid: tuple[str, ...] = dataclasses.field(default_factory=_reduced_grid)
    #: Goals whose reproduced trajectories the paper's Figure 9 projects into PCA space [-].
    figure9_goals: tuple[str, ...] = ("C1", "C2", "D2", "E2", "E3", "F3", "G3", "G4")
    #: Rollout step [s].
    dt: float = 0.005
    #: DMP time integrated after τ [s]; 0 because sadmp's forcing term drifts after τ and
    #: the robot's controller settles instead.
    extra_time: float = 0.0
    #: PDM clusters (styles) [-].
    n_styles: int = 2
    #: Kernels per DoF [-].
    n_kernels: int = 30
    #: Cut-off of the zero-phase low-pass applied to the demonstrations before learning [Hz].
    filter_cutoff_hz: float = 5.0
    #: Field and body geometry.
    field: FieldParams = dataclasses.field(default_factory=FieldParams)
    #: Success rule of the commanded run.
    tolerances: Tolerances = dataclasses.field(default_factory=Tolerances)
    #: Controller, execution noise and kick.
    execution: ExecutionParams = dataclasses.field(default_factory=ExecutionParams)

    def __post_init__(self) -> None:
        """Check the run-level settings.

        Raises:
            ConfigError: ``seed`` < 0, ``shots`` < 1, an unknown ``grid`` or ``dt`` <= 0.
        """
        for name, low in (("seed", 0), ("shots", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ConfigError(f"{name} must be an integer >= {low}, got {value!r}")
        if self.grid not in ("full", "reduced"):
            raise ConfigError(f"grid must be 'full' or 'reduced', got {self.grid!r}")
        if not self.dt > 0:
            raise ConfigError(f"dt must be > 0, got {self.dt!r}")
