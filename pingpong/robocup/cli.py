"""``python -m pingpong.robocup --out DIR [--seed N] [--shots 10] [--grid full|reduced]``.

Every argument is checked before any work starts: a bad one ends the program with exit status
2 and one line ``pingpong.robocup: error: <option>: <what is wrong, value>``, no traceback.
An unexpected exception (a bug) prints one line and exits 1; ``-v`` shows its traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from tqdm import tqdm

from pingpong.exceptions import PingpongError
from sadmp import SADMPError, StyleAdaptiveDMP

from .config import ExperimentParams
from .demos import DEFAULT_DEMOS, Demonstration, filter_demos, load_demos
from .experiment import METHODS, experiment_points, fit_model, run_experiment

__all__ = ["MAX_SHOTS", "OUTPUT_FILES", "UsageError", "main"]

_PROG = "pingpong.robocup"
#: Upper bound of ``--shots`` (the trials of one point are held in memory at once).
MAX_SHOTS = 1000
#: The files written into ``--out``.
OUTPUT_FILES = ("summary.json", "fig7_demos.png", "fig8_scores.png", "fig8_spread.png",
                "fig9_pca.png")


class UsageError(Exception):
    """A bad command-line argument.

    Attributes:
        option: The option, e.g. ``"--shots"``.
        problem: What is wrong, with the value.
    """

    def __init__(self, option: str, problem: str) -> None:
        super().__init__(f"{option}: {problem}")
        self.option = option
        self.problem = problem


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise :class:`UsageError` naming the option."""

    def error(self, message: str) -> NoReturn:
        """Turn argparse's message into a :class:`UsageError`."""
        m = re.match(r"argument ([^:]+): (.*)", message, re.S)
        if m:
            raise UsageError(m.group(1).split("/")[-1], m.group(2))
        m = re.match(r"the following arguments are required: (.*)", message)
        if m:
            raise UsageError(m.group(1).split(",")[0].strip(), "is required")
        m = re.match(r"unrecognized arguments: (.*)", message)
        if m:
            raise UsageError(m.group(1).split()[0], "unrecognized argument")
        m = re.match(r"ambiguous option: (\S+) (.*)", message)
        if m:
            raise UsageError(m.group(1).split("=")[0], f"ambiguous, {m.group(2)}")
        raise UsageError("arguments", message)


def _int_in(low: int, high: int | None = None) -> Callable[[str], int]:
    def parse(text: str) -> int:
        bound = f">= {low}" if high is None else f"in {low}..{high}"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer {bound}, got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be an integer {bound}, got {value}")
        return value
    return parse


def _parser() -> _Parser:
    ap = _Parser(prog="python -m pingpong.robocup", description=__doc__,
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True,
                    help="output directory (created if missing)")
    ap.add_argument("--seed", type=_int_in(0), default=0,
                    help="seed of k-means and of every trial, >= 0 (default 0)")
    ap.add_argument("--shots", type=_int_in(1, MAX_SHOTS), default=10,
                    help=f"noisy trials (kicks) per grid point, 1..{MAX_SHOTS} (default 10)")
    ap.add_argument("--grid", choices=("full", "reduced"), default="full",
                    help="all 53 grid points or the reduced grid (default full)")
    ap.add_argument("--demos", type=Path, default=DEFAULT_DEMOS,
                    help="demonstrations JSON (default: the bundled synthetic set)")
    ap.add_argument("-v", "--verbose", action="store_true",
                    help="log progress, and show the traceback of an internal error")
    return ap


def _check_demos(path: Path, params: ExperimentParams) -> tuple[list[Demonstration],
                                                                 StyleAdaptiveDMP]:
    """Load the demonstrations and fit the model once (the fit is the check)."""
    if not path.exists():
        raise UsageError("--demos", f"no such file: {str(path)!r}")
    if path.is_dir():
        raise UsageError("--demos", f"is a directory, not a file: {str(path)!r}")
    try:
        demos = load_demos(path)
        if len(demos) < params.n_styles:
            raise UsageError("--demos", f"needs at least {params.n_styles} demonstrations, "
                             f"got {len(demos)} in {str(path)!r}")
        filter_demos(demos, params.filter_cutoff_hz)
        return demos, fit_model(demos, params)
    except (PingpongError, SADMPError) as err:
        raise UsageError("--demos", f"unusable demonstrations: {err}") from err


def _check_out(out: Path) -> None:
    """``out`` is, or can be made, a writable directory whose output names are free."""
    if out.exists() and not out.is_dir():
        raise UsageError("--out", f"exists and is not a directory: {str(out)!r}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError("--out", f"cannot create directory {str(out)!r}: "
                         f"{err.strerror or err}") from err
    if not os.access(out, os.W_OK | os.X_OK):
        raise UsageError("--out", f"directory is not writable: {str(out)!r}")
    for name in OUTPUT_FILES:
        if (out / name).exists() and not (out / name).is_file():
            raise UsageError("--out", f"{name} exists and is not a file in {str(out)!r}")


@dataclass(frozen=True)
class _Checked:
    args: argparse.Namespace
    params: ExperimentParams
    demos: list[Demonstration]
    model: StyleAdaptiveDMP


def _validate(argv: list[str] | None) -> _Checked:
    """Parse and check every argument; creates ``--out`` last, when all else is valid."""
    args = _parser().parse_args(argv)
    params = ExperimentParams(seed=args.seed, shots=args.shots, grid=args.grid)
    experiment_points(params)
    demos, model = _check_demos(args.demos, params)
    _check_out(args.out)
    return _Checked(args, params, demos, model)


def _run(c: _Checked) -> None:
    from .plots import plot_demos, plot_pca, plot_score_maps, plot_spread

    t0 = time.perf_counter()
    n = len(experiment_points(c.params)) * len(METHODS)
    with tqdm(total=n, desc="runs", unit="run", disable=None) as bar:
        result = run_experiment(c.demos, c.params, progress=bar.update, model=c.model)
    out = c.args.out
    (out / "summary.json").write_text(json.dumps(result.summary, indent=1) + "\n",
                                      encoding="utf-8")
    figs = [plot_demos(result, out / "fig7_demos.png"),
            plot_score_maps(result, out / "fig8_scores.png"),
            plot_spread(result, out / "fig8_spread.png"),
            plot_pca(result, out / "fig9_pca.png")]
    s = result.summary
    for m in METHODS:
        info = s["methods"][m]
        print(f"{m:8s} mean score {info['mean_score_percent']:6.2f} % "
              f"(s.e. {info['standard_error_percent']:.2f} %), points graded "
              f"{info['n_graded_points']}, 0/{c.params.shots} {info['n_zero_points']}, "
              f"{c.params.shots}/{c.params.shots} {info['n_full_points']}; "
              f"trials {info['trial_outcomes']}")
    print(f"PDM: first two components {s['pdm']['first_two_percent']:.2f} % of the variance")
    print(f"wrote {out / 'summary.json'}, " + ", ".join(str(f) for f in figs))
    print(f"run time {time.perf_counter() - t0:.1f} s")


def main(argv: list[str] | None = None) -> int:
    """Run the experiment, write ``summary.json`` and the figures into ``--out``.

    Returns:
        0 on success, 2 for a bad argument, 1 for an internal error, 130 if interrupted.
    """
    words = sys.argv[1:] if argv is None else argv
    verbose = any(w in ("-v", "--verbose") for w in words)
    try:
        checked = _validate(argv)
        logging.basicConfig(level=logging.WARNING)
        if checked.args.verbose:
            logging.getLogger("pingpong.robocup").setLevel(logging.INFO)
        _run(checked)
    except UsageError as err:
        print(f"{_PROG}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{_PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if verbose:
            raise
        print(f"{_PROG}: internal error: {type(err).__name__}: {err} (a bug; run with -v "
              "for the traceback)", file=sys.stderr)
        return 1
    return 0
