"""The ``pingpong`` command line: run, evaluate, plots, learn (thin: the logic is in modules).

``pingpong run [SCENARIO]`` — the main job: a few balls of a scenario through the closed-loop
simulation, optionally live in Meshcat or recorded to one HTML file; prints the metrics.
``pingpong evaluate SCENARIO --json OUT.json`` — contract 3 (DESIGN.md).
``pingpong plots JSON... --out DIR`` — the comparison figures from evaluation JSON files.
``pingpong learn`` — fit the SADMP strike model from the demonstrations and save it.

SCENARIO is a name in ``scenarios/strike.yaml`` (or in ``--scenario-file``), or a path to a YAML
file of named scenarios (the first one unless ``--scenario-name``). Invalid input exits with
code 2 and a message naming the field and the value.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

from pingpong.exceptions import PingpongError
from pingpong.scenario import METHODS, SCENARIO_FILE, Scenario, ScenarioError

__all__ = ["main", "resolve_scenario"]


def resolve_scenario(
    scenario: str | None, scenario_file: str | None, scenario_name: str | None
) -> tuple[str, Scenario]:
    """Load the scenario named on the command line.

    Args:
        scenario: A scenario name, or a path to a YAML file (ends in .yaml/.yml or exists).
        scenario_file: The file holding named scenarios (default: the shipped one).
        scenario_name: The scenario's name inside the file (default: ``scenario`` or the first).

    Returns:
        (name, validated scenario).
    """
    from pingpong.scenario import load_scenario, scenario_names

    file: str | Path = scenario_file or SCENARIO_FILE
    name = scenario_name
    if scenario and (scenario.endswith((".yaml", ".yml")) or Path(scenario).is_file()):
        file = scenario
    elif scenario:
        name = name or scenario
    if not Path(file).is_file():
        raise ScenarioError(f"scenario file: {str(file)!r} does not exist")
    name = name or scenario_names(file)[0]
    return name, load_scenario(name, file)


def _add_scenario_args(p: argparse.ArgumentParser, default: str | None) -> None:
    """Scenario selection arguments shared by ``run`` and ``evaluate``."""
    p.add_argument("scenario", nargs="?" if default else None, default=default,
                   help="scenario name in the scenario file, or a YAML file of named scenarios"
                        + (f" (default: {default})" if default else ""))
    p.add_argument("--scenario-file", "--scenario_file", dest="scenario_file",
                   help=f"YAML file of named scenarios (default: {SCENARIO_FILE})")
    p.add_argument("--scenario-name", "--scenario_name", dest="scenario_name",
                   help="scenario inside a YAML file (default: the first)")
    p.add_argument("--count", type=int,
                   help="number of balls (replaces balls.count" + ("; default 3)" if default
                                                                   else ")"))
    p.add_argument("--method", choices=METHODS, help="strike method (replaces method)")


def _parser() -> argparse.ArgumentParser:
    """The argument parser with its subcommands."""
    ap = argparse.ArgumentParser(prog="pingpong", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = ap.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a few balls (the main job)",
                         description="Simulate a few balls of a scenario through the strike "
                                     "pipeline and print the metrics.")
    _add_scenario_args(run, default="rally")
    run.set_defaults(count=None)
    run.add_argument("--meshcat", action="store_true", help="show the run live in Meshcat")
    run.add_argument("--record", type=Path, metavar="FILE.html",
                     help="write self-contained HTML recordings: FILE.html for the first ball, "
                          "FILE_2.html ... for the next ones")
    run.add_argument("--json", type=Path, metavar="OUT.json", help="also write the metrics")

    ev = sub.add_parser("evaluate", help="evaluate a method on a scenario (contract 3)",
                        description="Simulate every ball of a scenario, write the metrics JSON "
                                    "(contract 3) and optionally the figures.")
    _add_scenario_args(ev, default=None)
    ev.add_argument("--json", type=Path, required=True, metavar="OUT.json", help="output JSON")
    ev.add_argument("--balls", type=Path, metavar="STATES.json",
                    help="ball states in the rally format, replacing the scenario's balls")
    ev.add_argument("--plots", type=Path, metavar="DIR", help="write figures into DIR")
    ev.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")

    pl = sub.add_parser("plots", help="comparison figures from evaluation JSON files",
                        description="Landing map, hit map per method and PCA figure from the "
                                    "JSON files of `pingpong evaluate`.")
    pl.add_argument("json_files", nargs="+", type=Path, metavar="JSON")
    pl.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    pl.add_argument("--scenario-file", "--scenario_file", dest="scenario_file")
    pl.add_argument("--scenario-name", "--scenario_name", dest="scenario_name",
                    help="scenario whose model draws the PCA space (default: rally)")

    le = sub.add_parser("learn", help="fit and save the SADMP strike model",
                        description="Fit the SADMP strike model from the demonstrations and "
                                    "save it (sadmp.save_model).")
    le.add_argument("--demos", type=Path, help="demonstrations file (default: the scenario's)")
    le.add_argument("--out", type=Path, default=Path("strike_model.json"), metavar="MODEL.json")
    le.add_argument("--seed", type=int, default=0, help="seed of the PDM's k-means")
    return ap


def _print_summary(summary: dict) -> None:
    """Print the headline numbers of a summary."""
    def pct(v: float | None) -> str:
        return "n/a" if v is None else f"{100.0 * v:.1f} %"

    def ms(v: float | None) -> str:
        return "n/a" if v is None else f"{1e3 * v:.1f} ms"

    def mm(v: float | None) -> str:
        return "n/a" if v is None else f"{1e3 * v:.1f} mm"

    print(f"scenario {summary['scenario']}  method {summary['method']}  seed {summary['seed']}")
    print(f"balls {summary['balls']}  reachable {summary['reachable']}  "
          f"swung {summary['swung']}")
    print(f"hit rate     {pct(summary['hit_rate'])} of all, "
          f"{pct(summary['hit_rate_reachable'])} of reachable")
    print(f"return rate  {pct(summary['return_rate'])} of all, "
          f"{pct(summary['return_rate_reachable'])} of reachable")
    le = summary["landing_error_median_m"]
    print(f"landing error median {'n/a' if le is None else f'{le:.3f} m'}  "
          f"contact offset median {mm(summary['contact_offset_median_m'])}"
          f"  timing error median {ms(summary['timing_error_median_s'])}")
    print(f"planning latency median {ms(summary['planning_latency_median_s'])} "
          f"(p95 {ms(summary['planning_latency_p95_s'])})  time per ball "
          f"{summary['time_per_ball_s']} s  wall time {summary['wall_time_s']} s")


def _write_json(path: Path, summary: dict, records: list[dict]) -> None:
    """Write the contract-3 JSON (NaN is refused: values are None where undefined)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"summary": summary, "balls": records}, indent=1,
                               allow_nan=False) + "\n", encoding="utf-8")


def _cmd_run(args: argparse.Namespace) -> int:
    """``pingpong run``."""
    from pingpong.evaluation import balls_for, evaluate

    name, scenario = resolve_scenario(args.scenario, args.scenario_file, args.scenario_name)
    balls = balls_for(scenario, count=3 if args.count is None else args.count)
    meshcat = None
    if args.meshcat or args.record:
        from pingpong.viz import start_meshcat

        meshcat = start_meshcat()
        print(f"Meshcat: {meshcat.web_url()}", flush=True)
    written: list[Path] = []

    def save_recording(index: int, _: object) -> None:
        # simulate_ball records each ball into the Meshcat animation; one HTML file per ball.
        path = args.record if index == 0 else args.record.with_name(
            f"{args.record.stem}_{index + 1}{args.record.suffix}")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(meshcat.StaticHtml(), encoding="utf-8")
        written.append(path)

    summary, done = evaluate(scenario, balls, method=args.method, jobs=1, progress=True,
                             scenario_name=name, meshcat=meshcat,
                             after_ball=save_recording if args.record else None)
    for e in done:
        r = e.record
        landing = "n/a" if r["landing_error_m"] is None else f"{r['landing_error_m']:.3f} m"
        print(f"ball {r['id']}: reachable {r['reachable']}  hit {r['hit']}  "
              f"returned {r['returned']}  face {r['face']}  landing error {landing}  "
              f"({r['skipped_reason'] or 'swung'})")
    _print_summary(summary)
    if args.json:
        _write_json(args.json, summary, [e.record for e in done])
        print(f"wrote {args.json}")
    for path in written:
        print(f"wrote recording {path}")
    if args.meshcat and sys.stdin.isatty():
        input(f"Meshcat still at {meshcat.web_url()}; press Enter to quit. ")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    """``pingpong evaluate``."""
    from pingpong.evaluation import balls_for, evaluate

    name, scenario = resolve_scenario(args.scenario, args.scenario_file, args.scenario_name)
    balls = balls_for(scenario, override_file=args.balls, count=args.count)
    summary, done = evaluate(scenario, balls, method=args.method, jobs=args.jobs,
                             progress=not args.no_progress, scenario_name=name)
    records = [e.record for e in done]
    _write_json(args.json, summary, records)
    _print_summary(summary)
    print(f"wrote {args.json}")
    if args.plots:
        from pingpong.evaluation import write_evaluation_plots

        for path in write_evaluation_plots(args.plots, summary, records, scenario):
            print(f"wrote {path}")
    return 0


def _cmd_plots(args: argparse.Namespace) -> int:
    """``pingpong plots``."""
    from pingpong.evaluation import write_comparison_plots

    evaluations = []
    for path in args.json_files:
        try:
            evaluations.append(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, json.JSONDecodeError) as err:
            raise ScenarioError(f"json: cannot read {str(path)!r}: {err}") from err
    _, scenario = resolve_scenario(None, args.scenario_file, args.scenario_name or "rally")
    for path in write_comparison_plots(args.out, evaluations, scenario):
        print(f"wrote {path}")
    return 0


def _cmd_learn(args: argparse.Namespace) -> int:
    """``pingpong learn``."""
    import sadmp
    from pingpong.learning import learn_strike_model, load_demonstrations
    from pingpong.scenario import resolve_path

    demos_path = args.demos or resolve_path(Scenario().demonstrations)
    t0 = time.perf_counter()
    model = learn_strike_model(load_demonstrations(demos_path), seed=args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    sadmp.save_model(model, args.out)
    print(f"learned from {demos_path} in {time.perf_counter() - t0:.2f} s; wrote {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pingpong`` console script.

    Args:
        argv: Arguments (default: ``sys.argv[1:]``).

    Returns:
        Exit code: 0 on success, 2 on invalid input (message on stderr).
    """
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger("pingpong").setLevel(logging.DEBUG if args.verbose else logging.WARNING)
    if not args.verbose:
        for name in ("pingpong.ball._sources", "pingpong.evaluation._evaluate"):
            logging.getLogger(name).setLevel(logging.INFO)
        # Camera dropouts reach the estimator as NaN samples by design: one warning each.
        logging.getLogger("pingpong.perception._estimator").setLevel(logging.ERROR)
    commands = {"run": _cmd_run, "evaluate": _cmd_evaluate, "plots": _cmd_plots,
                "learn": _cmd_learn}
    try:
        return commands[args.command](args)
    except (PingpongError, FileNotFoundError) as err:
        print(f"pingpong {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
