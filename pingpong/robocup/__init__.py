"""The paper's RoboCup SSL shooting experiment (Zhao et al. 2014, §5.1, Figures 8 and 9).

An omnidirectional robot (x, y, W) on a quarter SSL field learns from synthetic demonstrations
for two ball positions (B1, H4) and must reach the shooting pose behind the ball at 53 grid
points without touching it, then kick. SADMP (eq. 13 per DoF) against the nearest-goal DMP.
Each grid point is tried ``shots`` times with seeded execution noise (:mod:`.trials`), so the
scores are graded. Every parameter is a field of a dataclass in :mod:`.config`.
Run ``python -m pingpong.robocup --out DIR``.
"""

from .config import (
    ConfigError,
    DemoParams,
    ExecutionParams,
    ExperimentParams,
    FieldParams,
    StyleShape,
    Tolerances,
)
from .demos import (
    DEFAULT_DEMOS,
    DemoDataError,
    Demonstration,
    filter_demos,
    generate_demos,
    load_demos,
    save_demos,
)
from .experiment import METHODS, ExperimentResult, experiment_points, fit_model, run_experiment
from .field import GridError, GridPoint, grid_point, grid_points, shooting_pose, start_pose
from .simulate import (
    REASONS,
    Outcome,
    SimulationError,
    check_path,
    kick,
    kick_margins,
    settle,
)
from .trials import TRIAL_OUTCOMES, Trials, run_trials

__all__ = [
    "DEFAULT_DEMOS",
    "METHODS",
    "REASONS",
    "TRIAL_OUTCOMES",
    "ConfigError",
    "DemoDataError",
    "DemoParams",
    "Demonstration",
    "ExecutionParams",
    "ExperimentParams",
    "ExperimentResult",
    "FieldParams",
    "GridError",
    "GridPoint",
    "Outcome",
    "SimulationError",
    "StyleShape",
    "Tolerances",
    "Trials",
    "check_path",
    "experiment_points",
    "filter_demos",
    "fit_model",
    "generate_demos",
    "grid_point",
    "grid_points",
    "kick",
    "kick_margins",
    "load_demos",
    "run_experiment",
    "run_trials",
    "save_demos",
    "settle",
    "shooting_pose",
    "start_pose",
]
