"""The ``pingpong`` command line's arguments: the parser, its types and its subcommands.

Only the standard library and ``pingpong``'s light modules are imported here, so that the
arguments are parsed (and ``--help`` answered) before Drake or a compiled kernel is loaded.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NoReturn

import pingpong._interrupts as interrupts
from pingpong._cli_common import add_scenario_args, integer
from pingpong._cli_place import add_place_parser
from pingpong._cli_rally import add_rally_parser
from pingpong._cli_sweep import add_pool_args, add_sweep_parser

__all__ = ["Parser", "build_parser"]

_DESCRIPTION = """\
Simulated table-tennis strikes with style-adaptive movement primitives (SADMP) on Drake.

SCENARIO is a scenario name (pingpong list shows the shipped ones, or a name in
--scenario-file) or the path of a YAML file of named scenarios. Paths on the
command line are relative to the working directory, paths inside a YAML file to its folder.

Exit codes: 0 done; 2 invalid input (one line naming the option or field and the value);
130 interrupted by Ctrl-C (SIGINT), 143 by SIGTERM; 1 an internal error (-v: traceback).

evaluate, rally and sweep stream finished work to a log; on Ctrl-C or SIGTERM they write the
partial result ("interrupted": true) and --resume continues it (see their --help).
"""
_EVALUATE = """\
Simulate every ball of a scenario and write the metrics to OUT.json: {"summary": {...},
"balls": [{"id", "reachable", "hit", "returned", "landing_error_m", ...}, ...]}. Rates are over
all balls; "reachable" (in the arm's reach) counts the balls whose true flight, without the
robot, bounces once on the robot's half and crosses the hitting plane inside the arm's
workspace.
""" + interrupts.resume_help("ball's record", "OUT.json", "OUT.jsonl")


class Parser(argparse.ArgumentParser):
    """Usage errors as one line: ``pingpong <cmd>: error: <option>: <what is wrong>``."""

    def error(self, message: str) -> NoReturn:
        """Print the one-line error and exit with code 2."""
        message = message.removeprefix("argument ")
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``pingpong`` argument parser with its subcommands."""
    ap = Parser(prog="pingpong", description=_DESCRIPTION,
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-v", "--verbose", action="store_true",
                    help="debug logging, and the traceback of an internal error")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_run_and_evaluate(sub)
    add_sweep_parser(sub)
    add_rally_parser(sub)
    add_place_parser(sub)
    _add_list_plots_learn(sub)
    return ap


def _add_run_and_evaluate(sub: argparse._SubParsersAction) -> None:
    """The ``run`` and ``evaluate`` subcommands."""
    run = sub.add_parser("run", help="simulate a few balls (the main job)",
                         description="Simulate a few balls of a scenario through the strike "
                                     "pipeline and print the metrics.")
    add_scenario_args(run, "rally", "3 unless given; 'all' is every ball of the scenario")
    run.set_defaults(count=3)
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat (prints its URL)")
    run.add_argument("--record", type=Path, metavar="FILE.html",
                     help="write self-contained HTML recordings: FILE.html for the first ball, "
                          "FILE_2.html ... for the next ones")
    run.add_argument("--json", type=Path, metavar="OUT.json", help="also write the metrics")

    evp = sub.add_parser("evaluate", help="evaluate a method on every ball of a scenario",
                        description=_EVALUATE,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_args(evp, None, "'all' (the default) is every ball of the scenario (its "
                                 "balls.count), or of the --balls file")
    evp.add_argument("--json", type=Path, required=True, metavar="OUT.json", help="output JSON")
    evp.add_argument("--balls", type=Path, metavar="STATES.json",
                    help="ball states in the rally-file format, replacing the scenario's balls")
    evp.add_argument("--plots", type=Path, metavar="DIR", help="write figures into DIR")
    add_pool_args(evp, "worker processes (default 1; more than the usable CPUs are capped)",
                  "continue an interrupted run from OUT.jsonl (same command line)")


def _add_list_plots_learn(sub: argparse._SubParsersAction) -> None:
    """The ``list``, ``plots`` and ``learn`` subcommands."""
    li = sub.add_parser("list", help="the named scenarios, one a line",
                        description="Print each named scenario of the scenario file, one a "
                                    "line: NAME — its one-line description.")
    li.add_argument("--scenario-file", "--scenario_file", dest="scenario_file",
                    help="YAML file of named scenarios (default: the shipped strike.yaml)")
    pl = sub.add_parser("plots", help="figures from evaluation JSON files",
                        description="Write landing_<method>.png (a landing map per JSON file), "
                                    "hit_map.png (the hitting plane per method) and, when "
                                    "the records hold PCA coordinates, pca_styles.png "
                                    "(strikes in the PCA space of the styles) from the "
                                    "OUT.json files of pingpong evaluate, one per method.")
    pl.add_argument("json_files", nargs="+", type=Path, metavar="OUT.json")
    pl.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    pl.add_argument("--scenario-file", "--scenario_file", dest="scenario_file",
                    help="YAML file of named scenarios (default: the shipped strike.yaml)")
    pl.add_argument("--scenario-name", "--scenario_name", dest="scenario_name",
                    help="scenario giving the landing target and the model (default: rally)")

    le = sub.add_parser("learn", help="fit and save the SADMP strike model",
                        description="Fit the SADMP strike model from the demonstrations and "
                                    "save it (sadmp.save_model); a scenario's model: field "
                                    "can then name the file.")
    le.add_argument("--demos", type=Path, metavar="DEMOS.json",
                    help="demonstrations file (default: the shipped strokes.json)")
    le.add_argument("--out", type=Path, default=Path("strike_model.json"), metavar="MODEL.json",
                    help="output file (default: strike_model.json)")
    le.add_argument("--seed", type=integer(0, 2**32 - 1), default=0,
                    help="seed of the PDM's k-means (default 0)")
