"""The paper's RoboCup SSL shooting experiment (Zhao et al. 2014, §5.1, Figures 8 and 9).

An omnidirectional robot (x, y, W) on a quarter SSL field learns from synthetic demonstrations
for two ball positions (B1, H4) and must reach the shooting pose behind the ball at 53 grid
points without touching it, then kick. SADMP (eq. 13 per DoF) against the nearest-goal DMP.
Run ``python -m pingpong.robocup --out DIR``.
"""

from .demos import DEFAULT_DEMOS, Demonstration, filter_demos, generate_demos, load_demos
from .experiment import FIGURE9_GOALS, METHODS, ExperimentResult, fit_model, run_experiment
from .field import GridError, grid_point, grid_points, shooting_pose, start_pose
from .simulate import Outcome, SimulationError, Tolerances, check_path, kick, settle

__all__ = [
    "DEFAULT_DEMOS",
    "FIGURE9_GOALS",
    "METHODS",
    "Demonstration",
    "ExperimentResult",
    "GridError",
    "Outcome",
    "SimulationError",
    "Tolerances",
    "check_path",
    "filter_demos",
    "fit_model",
    "generate_demos",
    "grid_point",
    "grid_points",
    "kick",
    "load_demos",
    "run_experiment",
    "settle",
    "shooting_pose",
    "start_pose",
]
