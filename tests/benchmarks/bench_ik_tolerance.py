"""Benchmark: the full IK's time and solutions under SNOPT optimality tolerances.

Records every full IK solve (`ArmKinematics.solve_pose`: target, seed, continuity target,
tolerances, seed cap, the IK scene's stance and lean) of N evaluated balls of a scenario, then
replays the same solves, one tolerance after another (`IkOptions.optimality_tolerance`), in this
process. Prints, per tolerance: the solves that succeed and fail, their total and typical times,
the successes that flip against the first tolerance (the baseline; 0 leaves SNOPT's own)
and how far the solutions move from the baseline's (max |dq| per solve).

Run:  python tests/benchmarks/bench_ik_tolerance.py [--scenario rally] [--count 100]
          [--tolerances 0,1e-4,1e-3]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time

import numpy as np

from pingpong.evaluation import balls_for, evaluate, load_strike_model
from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import ArmKinematics, describe_robot
from pingpong.scenario import load_scenario


def progress(message: str) -> None:
    """One progress line on stderr."""
    print(f"[bench_ik_tolerance {time.strftime('%H:%M:%S')}] {message}", file=sys.stderr,
          flush=True)


def record_solves(scenario_name: str, count: int) -> list[dict]:
    """The full IK solves of ``count`` balls of the scenario (evaluated in this process)."""
    calls: list[dict] = []
    solve = ArmKinematics.solve_pose

    def recorded(self, p_WP, n_W, face, q_seed=None, q_previous=None, knot_index=0,
                 tolerances=None, max_seeds=None):
        calls.append({"args": (np.array(p_WP), np.array(n_W), face,
                               None if q_seed is None else np.array(q_seed),
                               None if q_previous is None else np.array(q_previous),
                               knot_index, tolerances, max_seeds),
                      "stance": np.array(self.stance), "lean": float(self.lean_angle)})
        return solve(self, p_WP, n_W, face, q_seed, q_previous, knot_index, tolerances,
                     max_seeds)

    scenario = load_scenario(scenario_name)
    balls = balls_for(scenario, count=count)
    progress(f"{scenario_name}: recording the full IK solves of {len(balls)} balls")
    ArmKinematics.solve_pose = recorded
    try:
        evaluate(scenario, balls, jobs=1, progress=False, scenario_name=scenario_name,
                 model=load_strike_model(scenario))
    finally:
        ArmKinematics.solve_pose = solve
    progress(f"{len(calls)} solves recorded")
    return calls


def replay(scenario_name: str, calls: list[dict], tolerance: float
           ) -> list[tuple[float, np.ndarray | None]]:
    """(time [s], solution or None) of each recorded solve, at ``tolerance``."""
    scenario = load_scenario(scenario_name)
    robot = describe_robot(scenario.robot)
    options = dataclasses.replace(scenario.ik, optimality_tolerance=tolerance)
    kin = ArmKinematics(options, robot.spec, robot.posture, robot.seeds)
    out = []
    for call in calls:
        kin.set_stance(call["stance"], call["lean"])
        t0 = time.perf_counter()
        try:
            q = kin.solve_pose(*call["args"])
        except UnreachablePoseError:
            q = None
        out.append((time.perf_counter() - t0, q))
    return out


def row(tolerance: float, runs: list, base: list) -> str:
    """One markdown row: successes, failures, times, flips and solution moves."""
    ok = [t for t, q in runs if q is not None]
    bad = [t for t, q in runs if q is None]
    flips = sum((a[1] is None) != (b[1] is None) for a, b in zip(base, runs, strict=True))
    moves = [float(np.max(np.abs(a[1] - b[1]))) for a, b in zip(base, runs, strict=True)
             if a[1] is not None and b[1] is not None]
    q50, q90, q99, qmax = np.percentile(moves, [50, 90, 99, 100])
    return (f"| {tolerance:g} | {len(ok)} | {sum(ok):.2f} s ({statistics.median(ok) * 1e3:.2f} / "
            f"{np.percentile(ok, 90) * 1e3:.2f} ms) | {len(bad)} | {sum(bad):.2f} s | {flips} | "
            f"{q50:.1e} / {q90:.1e} / {q99:.1e} / {qmax:.2f} rad |")


def main() -> None:
    """Record, replay at each tolerance, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--tolerances", default="0,1e-4,1e-3")
    args = parser.parse_args()
    tolerances = [float(x) for x in args.tolerances.split(",")]
    calls = record_solves(args.scenario, args.count)
    runs = {}
    for tolerance in tolerances:
        runs[tolerance] = replay(args.scenario, calls, tolerance)
        progress(f"replayed at {tolerance:g}")
    print(f"scenario {args.scenario}, {len(calls)} full IK solves of {args.count} balls; "
          f"baseline {tolerances[0]:g}\n")
    print("| optimality tolerance | succeed | their time (median / p90) | fail | their time | "
          "success flips | solution move max abs dq (median / p90 / p99 / max) |")
    print("|---|---:|---|---:|---|---:|---|")
    for tolerance in tolerances:
        print(row(tolerance, runs[tolerance], runs[tolerances[0]]))


if __name__ == "__main__":
    main()
