"""Benchmark: the full IK's calls with the distance constraint lazy or always on.

Evaluates the first ``--count`` balls of a scenario in this process once per setting of
``ik.lazy_clearance`` (on: each seed first solved without the minimum-distance constraint; off:
always with it), with a timing wrapper around ``ArmKinematics.solve_pose`` and around the
nonlinear solver (``bench_ik_cap.TimedSolver``), and prints per setting: the calls, how many
solver runs each took, the median call and run, and the balls' hit and return rates and
landing error median (so that what the setting changes in the outcomes shows beside what it
saves).

Run:  python tests/benchmarks/bench_full_ik.py [--scenario rally] [--count 30] [--rounds 3]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench_ik_cap import TimedSolver  # noqa: E402

import pingpong.robot._kinematics as kinematics  # noqa: E402
from pingpong.evaluation import balls_for, evaluate, load_strike_model  # noqa: E402
from pingpong.robot import ArmKinematics  # noqa: E402
from pingpong.scenario import load_scenario  # noqa: E402

#: (wall time [s], success) of every solver run in this process (`bench_ik_cap.TimedSolver`,
#: installed for every kinematics `main` builds: they are shared across evaluations).
_RUNS: list[tuple[float, bool]] = []


def run(scenario_name: str, count: int, lazy: bool) -> dict:
    """Evaluate ``count`` balls with ``ik.lazy_clearance`` = ``lazy``; the calls' figures."""
    scenario = load_scenario(scenario_name)
    scenario = dataclasses.replace(scenario, ik=dataclasses.replace(scenario.ik,
                                                                    lazy_clearance=lazy))
    calls: list[dict] = []
    solve = ArmKinematics.solve_pose

    def timed(self: ArmKinematics, *args: object, **kwargs: object) -> object:
        start, t0 = len(_RUNS), time.perf_counter()
        try:
            return solve(self, *args, **kwargs)
        finally:
            calls.append({"runs": [t for t, _ in _RUNS[start:]],
                          "total": time.perf_counter() - t0})

    ArmKinematics.solve_pose = timed
    try:
        summary, _ = evaluate(scenario, balls_for(scenario, count=count), jobs=1,
                              progress=False, scenario_name=scenario_name,
                              model=load_strike_model(scenario))
    finally:
        ArmKinematics.solve_pose = solve
    solved = [c for c in calls if c["runs"]]
    runs = [r for c in solved for r in c["runs"]]
    return {"lazy": lazy, "calls": len(calls), "solved": len(solved),
            "two_or_more": sum(len(c["runs"]) >= 2 for c in solved),
            "call_median_s": float(np.median([c["total"] for c in solved])),
            "run_median_s": float(np.median(runs)), "runs": len(runs),
            "hit_rate": summary["hit_rate"], "return_rate": summary["return_rate"],
            "landing_error_median_m": summary["landing_error_median_m"]}


def main() -> None:
    """Both settings in alternation, ``--rounds`` times, and the table of their pooled calls."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--count", type=int, default=30)
    parser.add_argument("--rounds", type=int, default=3,
                        help="alternations of the two settings (this machine's speed drifts)")
    args = parser.parse_args()
    select = kinematics.select_solver
    kinematics.select_solver = lambda: TimedSolver(select(), _RUNS)
    try:
        pooled = _rounds(args)
    finally:
        kinematics.select_solver = select
    _table(args, pooled)


def _rounds(args: argparse.Namespace) -> dict[bool, list[dict]]:
    """The warm-up, then both settings in alternation ``args.rounds`` times."""
    run(args.scenario, 1, True)  # the process's warm-up ball (evaluation) and one ball, dropped
    pooled: dict[bool, list[dict]] = {False: [], True: []}
    for k in range(args.rounds):
        for lazy in (False, True):
            print(f"[bench_full_ik] round {k + 1}: lazy_clearance={lazy}, {args.count} balls",
                  file=sys.stderr, flush=True)
            pooled[lazy].append(run(args.scenario, args.count, lazy))
    return pooled


def _table(args: argparse.Namespace, pooled: dict[bool, list[dict]]) -> None:
    """Print the pooled calls of both settings (stdout)."""
    print(f"`{args.scenario}`, {args.count} balls, {args.rounds} rounds of both settings in "
          "alternation, one process\n")
    print("| ik.lazy_clearance | solve_pose calls (with a run) | of them with 2+ runs | "
          "call median | solver runs, median | hit / return rate | landing error median |")
    print("|---|---|---|---|---|---|---|")
    medians = {}
    for lazy, rounds in pooled.items():
        r = rounds[0]
        medians[lazy] = (float(np.median([x["call_median_s"] for x in rounds])),
                         float(np.median([x["run_median_s"] for x in rounds])))
        print(f"| {lazy} | {r['calls']} ({r['solved']}) | {r['two_or_more']} | "
              f"{medians[lazy][0] * 1e3:.2f} ms | {r['runs']}, {medians[lazy][1] * 1e3:.2f} ms"
              f" | {r['hit_rate']:.1%} / {r['return_rate']:.1%} | "
              f"{r['landing_error_median_m']:.4f} m |")
    call = [x["call_median_s"] / y["call_median_s"] for x, y in zip(pooled[True],
                                                                     pooled[False], strict=True)]
    keys = ("calls", "solved", "two_or_more", "runs", "hit_rate")
    same = all([x[k] for k in keys] == [rounds[0][k] for k in keys]
               for rounds in pooled.values() for x in rounds)
    print(f"\nlazy / always, call median per round: {', '.join(f'{c:.2f}x' for c in call)} "
          f"(counts and outcomes of the first round; "
          f"{'every round gives the same' if same else 'THE ROUNDS DIFFER'})")


if __name__ == "__main__":
    main()
