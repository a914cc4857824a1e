"""``pingpong sweep`` and the executor options of ``evaluate`` (kept apart from ``cli``)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import pingpong._interrupts as interrupts
import pingpong._outputs as outputs
from pingpong._cli_common import add_scenario_args, integer
from pingpong._names import EXECUTOR_NAMES, METHOD_NAMES
from pingpong.exceptions import PingpongError

if TYPE_CHECKING:
    from pingpong.scenario import Scenario

__all__ = ["add_executor_args", "add_pool_args", "add_sweep_parser", "cmd_sweep",
           "executor_options"]

_SWEEP = """\
Evaluate a grid: every method of --methods with every combination of the --set values, all
the balls of all the cells in one pool of workers. Writes into DIR one JSON per cell (the
format of pingpong evaluate --json, named <method>__<field>=<value>....json), summary.md (one
row per cell: method, overrides, balls, reachable, hit rate, return rate, landing error
median; also printed) and sweep.png (hit and return rate per cell). Each cell gives what
pingpong evaluate gives for that method and those fields.

{RESUME}

--set takes a dotted scenario field and comma-separated values, e.g. camera.sigma=0.001,0.004
(m), camera.latency=0,0.02 (s), planner.landing_target[1]=0.5,0.9 (one list component).
""".replace("{RESUME}", interrupts.resume_help("ball of a cell", "DIR", "DIR/sweep.jsonl"))


def add_executor_args(p: argparse.ArgumentParser) -> None:
    """``--executor`` and ``--ray-address`` (for ``evaluate`` and ``sweep``)."""
    p.add_argument("--executor", choices=list(EXECUTOR_NAMES), default="local",
                   help="where --jobs N > 1 runs: local worker processes (default) or Ray "
                        "actors (needs the cluster extra: pip install -e \".[cluster]\")")
    p.add_argument("--ray-address", "--ray_address", dest="ray_address", metavar="ADDR",
                   help="Ray cluster to use with --executor ray, e.g. HEAD:6379 (default: "
                        "the RAY_ADDRESS environment variable, else a local Ray instance "
                        "of --jobs CPUs)")


def add_pool_args(p: argparse.ArgumentParser, jobs: str, resume: str) -> None:
    """``--jobs``, the executor options, ``--resume`` and ``--no-progress`` of a pooled run.

    Args:
        p: The subcommand's parser.
        jobs: The help text of ``--jobs``.
        resume: The help text of ``--resume``.
    """
    p.add_argument("--jobs", type=integer(1), default=1, metavar="N", help=jobs)
    add_executor_args(p)
    p.add_argument("--resume", action="store_true", help=resume)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def executor_options(args: argparse.Namespace) -> str:
    """Check the executor options before anything runs; ``--ray-address`` into RAY_ADDRESS.

    Returns:
        The executor kind.

    Raises:
        PingpongError: Ray asked for but not installed, or --ray-address without Ray.
    """
    from pingpong.evaluation import check_executor

    if args.ray_address is not None and args.executor != "ray":
        raise PingpongError(f"--ray-address: needs --executor ray, got --executor "
                            f"{args.executor}")
    if args.ray_address is not None and not args.ray_address.strip():
        raise PingpongError("--ray-address: must be a Ray address such as HEAD:6379, got ''")
    kind = check_executor(args.executor)
    if args.ray_address:  # read by the Ray executor (as by ray.init)
        os.environ["RAY_ADDRESS"] = args.ray_address.strip()
    return kind


def _methods(text: str) -> list[str]:
    """An argparse type: comma-separated strike methods, each known and given once."""
    methods = [m.strip() for m in text.split(",")]
    bad = [m for m in methods if m not in METHOD_NAMES]
    if bad or len(set(methods)) < len(methods):
        why = f"unknown {bad[0]!r}" if bad else "a method is given twice"
        raise argparse.ArgumentTypeError(f"must be some of {', '.join(METHOD_NAMES)}, each once "
                                         f"({why}), got {text!r}")
    return methods


def add_sweep_parser(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand and its arguments, on the ``pingpong`` parser's subparsers."""
    sw = sub.add_parser("sweep", help="evaluate a grid of methods and scenario fields",
                        description=_SWEEP, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_args(sw, None, "'all' (the default) is every ball of the scenario, per cell",
                      method=False)
    sw.add_argument("--methods", type=_methods, required=True, metavar="M1,M2",
                    help="comma-separated strike methods (one row of cells each)")
    sw.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="FIELD=V1,V2", help="a scenario field and its values (repeatable)")
    sw.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    add_pool_args(sw, "workers of the one pool (default 1; local processes above the "
                  "usable CPUs are capped)",
                  "continue an interrupted sweep from DIR/sweep.jsonl (same command line)")


def cmd_sweep(args: argparse.Namespace,
              resolve: Callable[[str | None, str | None, str | None],
                                tuple[str, Scenario]]) -> int:
    """``pingpong sweep``: check everything, run the one pool, write and print the table.

    Args:
        args: The parsed command line.
        resolve: ``resolve(SCENARIO, --scenario-file, --scenario-name)`` -> ``(name,
            scenario)`` (``pingpong.cli.resolve_scenario``).

    Returns:
        Exit code 0, or 130 (Ctrl-C) or 143 (SIGTERM) after writing the partial cells.
    """
    from pingpong import evaluation as ev

    out = outputs.check_output_dir(args.out, "--out")
    kind = executor_options(args)
    name, scenario = resolve(args.scenario, args.scenario_file, args.scenario_name)
    cells = ev.sweep_cells(scenario, args.methods, ev.parse_overrides(args.overrides, scenario),
                           args.count)
    outputs.check_output_dir(out, "--out", create=True)  # all is valid: now the folder
    log = out / "sweep.jsonl"
    with outputs.lock_outputs((out, "--out")):
        try:
            results = ev.run_sweep(cells, jobs=args.jobs, executor=kind, scenario_name=name,
                                   progress=not args.no_progress, log_path=log,
                                   resume=args.resume)
        except interrupts.Interrupted as stop:
            with interrupts.held_signals():  # a second Ctrl-C must not cut the files
                ev.write_sweep(out, cells, stop.partial)
            print(f"pingpong sweep: {stop}; partial cells in {out} (log {log}; --resume "
                  "continues)", file=sys.stderr)
            return stop.exit_code
        paths = ev.write_sweep(out, cells, results)
    print("\n".join(ev.sweep_table(results)))
    print(f"wrote {len(cells)} cell files, {paths[-2].name} and {paths[-1].name} in {out}")
    return 0
