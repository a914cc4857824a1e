"""The ``pingpong`` command line: run, evaluate, sweep, rally, place, plots, learn, list.

The arguments are parsed before anything heavy is imported (Drake, the compiled kernels):
``--help``, ``list`` and argument errors answer at once. Every input path and output
location is checked before anything is simulated. One error path:
a user error exits with code 2 and one line ``pingpong <cmd>: error: <field>: <what is wrong>``;
Ctrl-C (SIGINT) exits with 130 and SIGTERM with 143 after writing the partial results; anything
else is a bug (exit 1, the traceback with ``-v``). Outputs are written by ``pingpong._outputs``.
"""

from __future__ import annotations

import argparse
import logging
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import TYPE_CHECKING

import pingpong._interrupts as interrupts
import pingpong._outputs as outputs
from pingpong._cli_args import build_parser
from pingpong._cli_place import cmd_place
from pingpong._cli_rally import cmd_rally
from pingpong._cli_sweep import cmd_sweep, executor_options
from pingpong._names import SCENARIO_FILE, scenario_descriptions
from pingpong.exceptions import PingpongError, ScenarioError

if TYPE_CHECKING:
    from pingpong.scenario import Scenario

__all__ = ["main", "resolve_scenario"]

def resolve_scenario(
    scenario: str | None, scenario_file: str | None, scenario_name: str | None
) -> tuple[str, Scenario]:
    """Load the scenario named on the command line.

    Args:
        scenario: A scenario name, or a path to a YAML file (ends in .yaml/.yml or exists),
            relative to the working directory.
        scenario_file: The file holding named scenarios (default: the shipped one).
        scenario_name: The scenario's name inside the file (default: ``scenario`` or the first).

    Returns:
        (name, validated scenario).

    Raises:
        ScenarioError: A missing file, an unknown name or an invalid field.
    """
    from pingpong.scenario import load_scenario, scenario_names

    file, what, name = Path(scenario_file or SCENARIO_FILE), "--scenario-file", scenario_name
    if scenario and (scenario.endswith((".yaml", ".yml")) or Path(scenario).is_file()):
        file, what = Path(scenario), "SCENARIO"
    elif scenario:
        name = name or scenario
    file = _input_file(file, what)
    names = scenario_names(file)
    if name is not None and name not in names:
        option = "--scenario-name" if scenario_name else "SCENARIO"
        raise ScenarioError(f"{option}: scenario {name!r} is not in {file}; choose one of "
                            f"{', '.join(names)}")
    return name or names[0], load_scenario(name or names[0], file)


def _input_file(path: Path | None, what: str) -> Path | None:
    """An input file made absolute; ScenarioError if it is missing or a folder."""
    if path is None:
        return None
    if not path.is_file():  # a pipe (/dev/stdin, <(cat f)) or a device is read once, kept
        if outputs.is_special(path):
            return outputs.readable_input(path, what).absolute()
        why = "is a folder, not a file" if path.is_dir() else "file not found"
        raise ScenarioError(f"{what}: {why}, got {str(path)!r}")
    return path.absolute()


def _balls(scenario: Scenario, override: Path | None, count: int | None,
           option: str = "--balls") -> list:
    """The scenario's balls, or those of file ``override`` of ``option`` (>= 1, else an error)."""
    from pingpong.ball import BallDataError, load_ball_states
    from pingpong.evaluation import balls_for

    if override is None:
        balls = balls_for(scenario, count=count)
        if not balls:
            raise ScenarioError("balls: the scenario gives no ball, got 0")
    else:
        try:
            n = len(load_ball_states(override))
            balls = balls_for(scenario, override_file=override, count=count or 0)
        except BallDataError as err:
            raise ScenarioError(f"{option}: {err}") from err
        if not balls:
            raise ScenarioError(f"{option}: no ball moves toward the robot (vel_y < 0) in "
                                f"{str(override)!r}, got {n} records")
    if count is not None and len(balls) < count:  # never fewer balls than asked for
        where = "of the scenario" if override is None else f"in {str(override)!r}"
        raise ScenarioError(f"--count: must be <= {len(balls)} (the balls {where}), got {count}")
    return balls


def _serves(scenario: Scenario, path: Path, count: int | None) -> list:
    """The serves of ``--serves``: its balls coming to the near robot (errors name it)."""
    return _balls(scenario, _input_file(path, "--serves"), count, "--serves")


def _cmd_run(args: argparse.Namespace) -> int:
    """``pingpong run``."""
    from pingpong import evaluation as ev

    out = args.json and ev.check_output_file(args.json, "--json")
    record = args.record and ev.check_output_file(args.record, "--record")
    name, scenario = resolve_scenario(args.scenario, args.scenario_file, args.scenario_name)
    balls = _balls(scenario, None, args.count)
    meshcat, written = None, []
    if args.meshcat or record:
        from pingpong.viz import start_meshcat

        meshcat = start_meshcat()
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", flush=True)

    def save_recording(index: int, _: object) -> None:
        # simulate_ball records each ball into the Meshcat animation; one HTML file per ball.
        path = record if index == 0 else record.with_name(
            f"{record.stem}_{index + 1}{record.suffix}")
        written.append(outputs.write_text(path, meshcat.StaticHtml(), "--record"))

    summary, done = ev.evaluate(scenario, balls, method=args.method, jobs=1, progress=True,
                                scenario_name=name, meshcat=meshcat,
                                after_ball=save_recording if record else None)
    print("\n".join([*(ev.ball_line(e.record) for e in done),
                     f"(in the arm's reach: {summary['reachable_criterion']})",
                     *ev.summary_lines(summary)]))
    if out:
        outputs.write_json(out, {"summary": summary, "balls": [e.record for e in done]}, "--json")
        print(f"wrote {out}")
    for path in written:
        print(f"wrote recording {path}")
    if args.meshcat and sys.stdin.isatty():
        input(f"Meshcat still at {meshcat.web_url()}; press Enter to quit. ")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    """``pingpong evaluate``."""
    from pingpong import evaluation as ev

    out = ev.check_output_file(args.json, "--json")
    log = ev.check_output_file(ev.log_path_for(out), "--json (its per-ball log OUT.jsonl)")
    plots = args.plots and ev.check_output_dir(args.plots, "--plots")
    override = _input_file(args.balls, "--balls")
    kind = executor_options(args)
    name, scenario = resolve_scenario(args.scenario, args.scenario_file, args.scenario_name)
    balls = _balls(scenario, override, args.count)
    if args.resume and not log.is_file():
        logging.getLogger("pingpong").warning("--resume: no %s yet; starting from the first "
                                              "ball", log)
    with outputs.lock_outputs((out, "--json"), (log, "--json (its per-ball log)")):
        try:
            summary, done = ev.evaluate(scenario, balls, method=args.method, jobs=args.jobs,
                                        progress=not args.no_progress, scenario_name=name,
                                        log_path=log, resume=args.resume, executor=kind)
        except ev.EvaluationInterrupted as stop:
            with interrupts.held_signals():  # a second Ctrl-C must not cut the files
                partial = {"summary": stop.summary, "balls": [e.record for e in stop.balls]}
                outputs.write_json(out, partial, "--json")
            print(f"pingpong evaluate: interrupted after {stop.summary['balls']} of "
                  f"{len(balls)} balls; partial results in {out} (per-ball log {log}; --resume "
                  "continues)", file=sys.stderr)
            return stop.exit_code
        records = [e.record for e in done]
        outputs.write_json(out, {"summary": summary, "balls": records}, "--json")
    print("\n".join(ev.summary_lines(summary)))
    print(f"wrote {out} (per-ball log {log})")
    if plots:
        for path in ev.write_evaluation_plots(plots, summary, records, scenario):
            print(f"wrote {path}")
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    """``pingpong list``."""
    file = _input_file(Path(args.scenario_file), "--scenario-file") if args.scenario_file \
        else SCENARIO_FILE
    for name, text in scenario_descriptions(file).items():
        print(f"{name} — {text or '(no description)'}")
    return 0


def _cmd_plots(args: argparse.Namespace) -> int:
    """``pingpong plots``."""
    from pingpong import evaluation as ev

    out = ev.check_output_dir(args.out, "--out")
    evaluations = ev.read_evaluations([_input_file(p, "OUT.json") for p in args.json_files])
    _, scenario = resolve_scenario(None, args.scenario_file, args.scenario_name or "rally")
    for data in evaluations:
        method, title = data["summary"]["method"], data["summary"].get("scenario", "")
        path = ev.plot_landing_map(data["balls"], scenario.planner.landing_target,
                                   out / f"landing_{method}.png", f"{title} / {method}: landing")
        print(f"wrote {path}")
    for path in ev.write_comparison_plots(out, evaluations, scenario):
        print(f"wrote {path}")
    return 0


def _cmd_learn(args: argparse.Namespace) -> int:
    """``pingpong learn``."""
    import sadmp
    from pingpong import evaluation as ev
    from pingpong.learning import DEMONSTRATIONS_FILE, learn_strike_model, load_demonstrations

    out = ev.check_output_file(args.out, "--out")
    demos_path = _input_file(args.demos, "--demos") or DEMONSTRATIONS_FILE
    t0 = time.perf_counter()
    model = learn_strike_model(load_demonstrations(demos_path), seed=args.seed)
    with tempfile.TemporaryDirectory(prefix="pingpong-learn-") as folder:  # then as any output
        sadmp.save_model(model, Path(folder) / "model.json")
        outputs.write_bytes(out, (Path(folder) / "model.json").read_bytes(), "--out")
    print(f"learned from {demos_path} in {time.perf_counter() - t0:.2f} s; wrote {out}")
    return 0


class _Brief(logging.Formatter):
    """Log lines in the command's voice: ``pingpong evaluate: warning: ...``."""

    def __init__(self, prog: str) -> None:
        super().__init__()
        self.prog = prog

    def format(self, record: logging.LogRecord) -> str:  # noqa: D102
        return f"{self.prog}: {record.levelname.lower()}: {record.getMessage()}"


def _configure_logging(prog: str, verbose: bool) -> None:
    """Warnings (and a few info lines) in the command's voice; ``-v``: debug, logger names."""
    handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s") if verbose
                         else _Brief(prog))
    logging.basicConfig(level=logging.WARNING, handlers=[handler], force=True)
    logging.getLogger("pingpong").setLevel(logging.DEBUG if verbose else logging.WARNING)
    if not verbose:
        for name in ("pingpong.ball._sources", "pingpong.evaluation._evaluate",
                     "pingpong._compilation"):
            logging.getLogger(name).setLevel(logging.INFO)
        # Camera dropouts reach the estimator as NaN samples by design: one warning each.
        logging.getLogger("pingpong.perception._estimator").setLevel(logging.ERROR)


def _is_user_error(err: BaseException) -> bool:
    """Invalid input or an environment problem (not a bug of this program)."""
    sadmp_error = getattr(sys.modules.get("sadmp"), "SADMPError", ())
    return isinstance(err, PingpongError | OSError) or bool(
        sadmp_error and isinstance(err, sadmp_error))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pingpong`` console script.

    Args:
        argv: Arguments (default: ``sys.argv[1:]``).

    Returns:
        Exit code: 0 done, 2 invalid input (one line), 130 Ctrl-C, 143 SIGTERM, 1 a bug.
    """
    args = build_parser().parse_args(argv)
    prog = f"pingpong {args.command}"
    _configure_logging(prog, args.verbose)
    commands = {"run": _cmd_run, "evaluate": _cmd_evaluate, "plots": _cmd_plots,
                "list": _cmd_list, "place": cmd_place,
                "learn": _cmd_learn, "sweep": lambda a: cmd_sweep(a, resolve_scenario),
                "rally": lambda a: cmd_rally(a, resolve_scenario, _serves)}
    try:
        with interrupts.interrupts():  # SIGTERM as Ctrl-C: the commands write partial results
            return commands[args.command](args)
    except KeyboardInterrupt as stop:
        print(f"{prog}: interrupted", file=sys.stderr)
        return interrupts.exit_code(stop)
    except Exception as err:  # noqa: BLE001 - the one place that turns errors into exit codes
        stop = interrupts.interrupt_of(err)
        if stop is not None:  # a signal as a compiled call returned
            print(f"{prog}: interrupted", file=sys.stderr)
            return interrupts.exit_code(stop)
        message = (outputs.describe_error(err) if isinstance(err, OSError)
                   else " ".join(str(err).split()) or type(err).__name__)
        if _is_user_error(err):
            print(f"{prog}: error: {message}", file=sys.stderr)
            return 2
        if args.verbose:
            traceback.print_exc()
        print(f"{prog}: internal error: {type(err).__name__}: {message}"
              + ("" if args.verbose else " (run with -v for the traceback)"), file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
