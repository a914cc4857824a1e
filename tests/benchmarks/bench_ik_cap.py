"""Benchmark: the full IK's successful and failed runs under iteration caps (ik.major_iterations).

Evaluates the first rally balls of the ``rally`` scenario in this process once per cap, with
a timing wrapper around the nonlinear solver, and prints per cap: how many runs succeeded and
failed, their total and median time and the slowest, and the balls' hit and return rates and
landing error median (so a cap that changes outcomes shows). 1000 is SNOPT's own default
(``max(1000, 3 max(m, n))`` for these small programs).

Run:  python tests/benchmarks/bench_ik_cap.py [--count 20] [--caps 100 300 1000]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

import pingpong.robot._kinematics as kinematics
from pingpong.evaluation import balls_for, evaluate
from pingpong.scenario import load_scenario


class TimedSolver:
    """A solver that records (wall time [s], success) of every Solve (`bench_full_ik` too)."""

    def __init__(self, inner: object, runs: list[tuple[float, bool]]) -> None:
        self.inner, self.runs = inner, runs

    def Solve(self, prog, x0, options):  # noqa: N802 (Drake's name)
        t0 = time.perf_counter()
        result = self.inner.Solve(prog, x0, options)
        self.runs.append((time.perf_counter() - t0, result.is_success()))
        return result

    def solver_id(self):
        return self.inner.solver_id()


def _row(cap: int, count: int) -> str:
    """One table row: the runs and outcomes of ``count`` balls with the cap."""
    runs: list[tuple[float, bool]] = []
    select = kinematics.select_solver
    kinematics.select_solver = lambda: TimedSolver(select(), runs)
    try:
        scenario = load_scenario("rally")
        scenario = dataclasses.replace(scenario, ik=dataclasses.replace(scenario.ik,
                                                                       major_iterations=cap))
        summary, _ = evaluate(scenario, balls_for(scenario)[:count], progress=False)
    finally:
        kinematics.select_solver = select
    t = np.array([r[0] for r in runs]) * 1e3
    ok = np.array([r[1] for r in runs], dtype=bool)

    def cell(mask: np.ndarray) -> str:
        if not mask.any():
            return "0"
        v = t[mask]
        return (f"{int(mask.sum())}: {v.sum():.0f} ms (median {np.median(v):.1f}, "
                f"max {v.max():.1f})")

    return (f"| {cap} | {cell(ok)} | {cell(~ok)} | {100 * summary['hit_rate']:.1f} % | "
            f"{100 * summary['return_rate']:.1f} % | {summary['landing_error_median_m']:.4f} m |")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=20, help="rally balls per cap")
    ap.add_argument("--caps", type=int, nargs="+", default=[100, 300, 1000])
    args = ap.parse_args(argv)
    if args.count < 1:
        ap.error(f"--count: must be >= 1, got {args.count}")
    if min(args.caps) < 1:
        ap.error(f"--caps: every cap must be >= 1, got {args.caps}")
    rows = []
    for cap in args.caps:
        print(f"[bench_ik_cap] cap {cap}, {args.count} balls", file=sys.stderr)
        rows.append(_row(cap, args.count))
    print("| cap | successful runs | failed runs | hit | returned | landing error median |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
