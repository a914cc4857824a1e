"""``pingpong rally`` (contract 7): two robots play each other, one rally per serve."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import pingpong._interrupts as interrupts
import pingpong._outputs as outputs
from pingpong._cli_common import add_scenario_args, integer
from pingpong._cli_sweep import add_pool_args, executor_options
from pingpong._names import METHOD_NAMES, SERVES_FILE

if TYPE_CHECKING:
    from pingpong.scenario import Scenario

__all__ = ["DEFAULT_SERVES", "add_rally_parser", "cmd_rally"]

#: The real serves of the bundled data (scenarios/data/README.md).
DEFAULT_SERVES = SERVES_FILE

_RALLY = f"""\
Play rallies between two simulated robots: the scenario's robot at the near end and, at the
far end, the same robot mirrored (or the scenario's rally.opponent_robot). Each serve of
--serves (rally-file format, coming to the near robot; default {DEFAULT_SERVES.name}, the
real serves of the bundled data) starts one rally, which runs until a miss, a fault (net, out,
own half, a double bounce, a volley) or --max-hits returns. Writes OUT.json: {{"summary":
{{"rallies", "hits_median", "hits_mean", "hits_max", "landing_error_median_m", "returns_near",
"returns_far", "hit_rate", "return_rate", "end_reasons", ...}}, "rallies": [{{"id", "hits",
"ended_by", "end_reason", "contacts": [...]}}, ...]}}; "hits" counts the returns that cleared
the net and landed on the other half.

""" + interrupts.resume_help("rally's record", "OUT.json", "OUT.jsonl")


def add_rally_parser(sub: argparse._SubParsersAction) -> None:
    """The ``rally`` subcommand and its arguments, on the ``pingpong`` parser's subparsers."""
    ra = sub.add_parser("rally", help="two robots play rallies, one per serve",
                        description=_RALLY, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_args(ra, "rally", "number of serves (default: all of --serves)", method=False)
    ra.add_argument("--method", choices=METHOD_NAMES,
                    help="strike method of both robots (replaces the scenario's)")
    ra.add_argument("--serves", type=Path, metavar="STATES.json",
                    help="serves in the rally-file format (default: the bundled real serves)")
    ra.add_argument("--max-hits", "--max_hits", dest="max_hits", type=integer(1), metavar="K",
                    help="stop a rally after K returns (default: the scenario's rally.max_hits)")
    ra.add_argument("--json", type=Path, required=True, metavar="OUT.json", help="output JSON")
    ra.add_argument("--plots", type=Path, metavar="DIR",
                    help="write rally_lengths_<method>.png and rally_landing_<method>.png")
    ra.add_argument("--record", type=Path, metavar="FILE.html",
                    help="write a Meshcat recording of the first rally (runs one job)")
    add_pool_args(ra, "rallies in parallel (default 1)",
                  "continue an interrupted run from OUT.jsonl (same command line)")


def _summary_lines(summary: dict) -> list[str]:
    """The summary as a few lines of text."""
    err = summary["landing_error_median_m"]
    rate = summary["return_rate"]
    return [
        f"method {summary['method']}  rallies {summary['rallies']}  max hits "
        f"{summary['max_hits']}",
        f"returns per rally: median {summary['hits_median']}  mean {summary['hits_mean']}  "
        f"max {summary['hits_max']}  (near {summary['returns_near']}, far "
        f"{summary['returns_far']})",
        "return rate " + ("n/a" if rate is None else f"{100 * rate:.1f} %") + " of "
        f"{summary['chances']} balls received  landing error median "
        + ("n/a" if err is None else f"{100 * err:.1f} cm"),
        "rallies ended by: " + ", ".join(f"{k} {v}" for k, v in
                                         summary["end_reasons"].items()),
    ]


def cmd_rally(args: argparse.Namespace,
              resolve: Callable[[str | None, str | None, str | None], tuple[str, Scenario]],
              serves_of: Callable[[Scenario, Path, int | None], list]) -> int:
    """``pingpong rally``: check everything, play the rallies, write the JSON and plots.

    Args:
        args: The parsed command line.
        resolve: ``resolve(SCENARIO, --scenario-file, --scenario-name)`` -> (name, scenario).
        serves_of: ``serves_of(scenario, file, count)`` -> the (id, state) balls of the
            ``--serves`` file moving toward the near robot (errors name ``--serves``).

    Returns:
        Exit code 0, or 130 (Ctrl-C) or 143 (SIGTERM) after writing the partial OUT.json.
    """
    from pingpong import evaluation as ev

    out = outputs.check_output_file(args.json, "--json")
    log = outputs.check_output_file(ev.log_path_for(out), "--json (its per-rally log)")
    plots = args.plots and outputs.check_output_dir(args.plots, "--plots")
    record = args.record and outputs.check_output_file(args.record, "--record")
    kind = executor_options(args)
    name, scenario = resolve(args.scenario, args.scenario_file, args.scenario_name)
    serves = serves_of(scenario, args.serves or DEFAULT_SERVES, args.count)
    meshcat, after = None, None
    if record:
        from pingpong.viz import start_meshcat

        meshcat = start_meshcat()
        serves = serves[:1]

        def after(_index: int, _result: object) -> None:
            outputs.write_text(record, meshcat.StaticHtml(), "--record")

    with outputs.lock_outputs((out, "--json"), (log, "--json (its per-rally log)")):
        try:
            summary, records = _play(args, scenario, serves, kind, meshcat, after, log)
        except interrupts.Interrupted as stop:
            with interrupts.held_signals():  # a second Ctrl-C must not cut the file
                stop.partial["summary"]["scenario_name"] = name
                outputs.write_json(out, stop.partial, "--json")
            print(f"pingpong rally: {stop}; partial results in {out} (per-rally log {log}; "
                  "--resume continues)", file=sys.stderr)
            return stop.exit_code
        summary["scenario_name"] = name
        outputs.write_json(out, {"summary": summary, "rallies": records}, "--json")
    print("\n".join(_summary_lines(summary)))
    print(f"wrote {out}")
    if record:
        print(f"wrote recording {record}")
    if plots:
        from pingpong import rally

        for path in rally.write_rally_plots(plots, records, summary["method"]):
            print(f"wrote {path}")
    return 0


def _play(args: argparse.Namespace, scenario: Scenario, serves: list, kind: str,
          meshcat: object | None, after: Callable | None, log: Path) -> tuple[dict, list[dict]]:
    """``pingpong.rally.play`` with the command line's options, streaming to ``log``."""
    from pingpong import rally

    return rally.play(scenario, serves, max_hits=args.max_hits, method=args.method,
                      jobs=args.jobs, executor=kind, progress=not args.no_progress,
                      meshcat=meshcat, after_rally=after, log_path=log, resume=args.resume)
