"""Rallies: two simulated robots play each other until a miss (``pingpong rally``, contract 7).

`RallySimulation` holds the two-robot diagram; `Referee` follows the ball's events; `play`
runs the rallies of a serves file (in parallel, with a progress bar) and writes the JSON of
contract 7.
"""

from ._play import load_rally_models, play
from ._plots import plot_landing_points, plot_rally_lengths, write_rally_plots
from ._referee import END_REASONS, FAR, NEAR, SIDES, Hit, Referee
from ._results import RallyResult, rally_record, rally_summary
from ._simulation import FAR_PREFIX, X_WF, RallySimulation, opponent_scenario

__all__ = [
    "END_REASONS",
    "FAR",
    "FAR_PREFIX",
    "NEAR",
    "SIDES",
    "X_WF",
    "Hit",
    "RallyResult",
    "RallySimulation",
    "Referee",
    "load_rally_models",
    "opponent_scenario",
    "play",
    "plot_landing_points",
    "plot_rally_lengths",
    "rally_record",
    "rally_summary",
    "write_rally_plots",
]
