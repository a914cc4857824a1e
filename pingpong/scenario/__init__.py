"""Typed strike scenarios, read from YAML.

One YAML file holds named scenarios (top-level keys); each is a :class:`Scenario`, and any
field left out keeps its default. A relative path in a YAML file is relative to its folder; a
default path names the shipped data (``scenarios/`` of the repository or package). Every random
draw of a run goes through ``random_seed``. Each field's rule (range, unit, type) is declared
beside it in its section's class and checked as the object is made, by the reader and the
Python API alike, so a scenario is checked before anything runs (``pingpong._validation``).
"""

from pingpong.exceptions import ScenarioError

from ._scenario import METHODS, REPO_ROOT, SCENARIO_FILE, RallyParams, Scenario, SimulationParams
from ._yaml import load_scenario, replace, resolve_path, scenario_names

__all__ = [
    "METHODS",
    "REPO_ROOT",
    "SCENARIO_FILE",
    "Scenario",
    "ScenarioError",
    "RallyParams",
    "SimulationParams",
    "load_scenario",
    "replace",
    "resolve_path",
    "scenario_names",
]
