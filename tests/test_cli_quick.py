"""The command line answers before importing Drake: help, the scenario list, argument errors."""

from __future__ import annotations

import subprocess
import sys

import pytest
from cli_helpers import PINGPONG

from pingpong._names import METHOD_NAMES, SCENARIO_FILE, scenario_descriptions
from pingpong.scenario import load_scenario, scenario_names

#: Runs the CLI in-process, then reports which heavy modules the call imported.
_PROBE = """
import sys
from pingpong.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
heavy = sorted(m for m in ("pydrake", "numba", "pingpong.ball", "pingpong.strike", "sadmp")
               if m in sys.modules)
print("HEAVY", ",".join(heavy), "CODE", code, file=sys.stderr)
"""


@pytest.mark.parametrize("argv", [["--help"], ["list"], ["evaluate", "--help"],
                                  ["evaluate", "rally"], ["run", "--count", "0"],
                                  ["rally", "--method", "bogus", "--json", "x.json"],
                                  ["place", "--help"],
                                  ["frobnicate"]])
def test_parsing_and_listing_import_nothing_heavy(argv: list[str]) -> None:
    """--help, ``list`` and every argument error finish without importing Drake, numba, the
    ball or strike packages or sadmp (that is what keeps them under a second)."""
    proc = subprocess.run([sys.executable, "-c", _PROBE, *argv], capture_output=True,
                          text=True, timeout=60)
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith("HEAVY  CODE"), line
    assert line.split()[-1] in ("0", "2"), proc.stderr


def test_list_prints_every_named_scenario_with_its_description() -> None:
    """``pingpong list``: one line per named scenario of the shipped file, ``name — text``, in
    file order, each shipped scenario with a description."""
    proc = subprocess.run([*PINGPONG, "list"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert [line.split(" — ")[0] for line in lines] == scenario_names(SCENARIO_FILE)
    assert all(len(line.split(" — ")[1]) > 10 for line in lines)


def test_description_is_a_typed_scenario_field() -> None:
    """The listed description is the scenario's own ``description`` field (one source)."""
    texts = scenario_descriptions(SCENARIO_FILE)
    assert load_scenario("rally_serves").description == texts["rally_serves"]


def test_method_names_are_the_registry_of_strike_methods() -> None:
    """The CLI's method names are exactly those of the strike registry."""
    from pingpong.strike import METHODS

    assert tuple(METHODS) == METHOD_NAMES
