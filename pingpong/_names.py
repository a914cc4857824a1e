"""Names the command line needs before anything heavy is imported.

``pingpong --help``, ``pingpong list`` and argument errors answer from these alone (no Drake, no
compiled kernel): the strike methods' and executors' names, the shipped scenario file, and each
named scenario's one-line description. The registries that implement the names
(``pingpong.strike.METHODS``, ``pingpong.evaluation.EXECUTORS``) are built from these tuples.
"""

from __future__ import annotations

from pathlib import Path

from pingpong._resources import data_path

__all__ = ["EXECUTOR_NAMES", "METHOD_NAMES", "SCENARIO_FILE", "SERVES_FILE",
           "scenario_descriptions"]

#: Strike methods: the paper's eq. 13 blend (default); the paper's baseline (weights of the
#: demonstration whose goal is nearest); one style only.
METHOD_NAMES: tuple[str, ...] = ("sadmp", "nearest_dmp", "forehand_only", "backhand_only")
#: Executor kinds of ``--executor``: local worker processes, or Ray actors.
EXECUTOR_NAMES: tuple[str, ...] = ("local", "ray")
#: The shipped named scenarios.
SCENARIO_FILE = data_path("scenarios", "strike.yaml")
#: The real serves of the bundled data (``scenarios/data/README.md``).
SERVES_FILE = data_path("scenarios", "data", "serves.json")


def scenario_descriptions(file: str | Path = SCENARIO_FILE) -> dict[str, str]:
    """Each named scenario of a YAML file with its ``description`` field.

    The file's one parse (`pingpong._scenario_file`, no typed load): the listing must answer
    in well under a second.

    Args:
        file: A YAML file of named scenarios.

    Returns:
        ``{name: description}`` in file order (``""`` where a scenario has none).

    Raises:
        ScenarioError: The file cannot be read, has a key given twice, or is not a mapping of
            named scenarios.
    """
    from pingpong._scenario_file import read_scenario_file

    data = read_scenario_file(file)
    return {str(name): " ".join(str((body or {}).get("description", "")).split())
            if isinstance(body, dict | None) else "" for name, body in data.items()}
