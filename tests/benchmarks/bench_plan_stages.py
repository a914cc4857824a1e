"""Benchmark: where a plan without Drake's full IK spends its time, stage by stage.

Runs ``--count`` balls of a scenario in this process (after one warm-up ball) with a timing
wrapper around the planner's stages (the return's requirement, the stance, the DMP path, the
knots' targets, the impact posture, the swing's knots and spline, the jump check). For every
planning attempt that gives a plan with no full IK solve (the common plan: the median plan is
one) it adds up each stage's wall time, and prints the plans' median and mean and each stage's
mean [us] and share. The wrappers change no result.

Compare two versions by running this script from both checkouts at the same time (one core
each): the machine's speed drifts between runs by more than most changes save.

Run:  python tests/benchmarks/bench_plan_stages.py [--scenario rally] [--count 25]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import collections
import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from timing import scenario_and_model, timed  # noqa: E402

import pingpong.robot._trajectory as trajectory  # noqa: E402
import pingpong.strike._knots as knots  # noqa: E402
import pingpong.strike._planner as planner  # noqa: E402
from pingpong.evaluation import balls_for, run_ball  # noqa: E402
from pingpong.robot import ArmKinematics  # noqa: E402

# (owner, attribute, label): the stages, outermost first (a stage's time includes its
# children's).
_STAGES = (
    (planner.StrikePlanner, "_requirement", "return requirement (shooting, face, spin)"),
    (planner.StrikePlanner, "_stance_goal", "stance and goal"),
    (planner, "dmp_path", "DMP path (SADMP rollout)"),
    (planner.StrikePlanner, "_knots", "knot targets (approach, follow-through, normals)"),
    (planner, "solve_hit", "impact posture (DLS)"),
    (planner, "strike_swing", "swing (knots, spline, jump check)"),
    (trajectory, "solve_knots", "  of which the knots' refinement"),
    (trajectory, "joint_spline", "  of which the joint spline"),
    (knots, "knot_speed_violation", "  of which the jump check"),
)


def _instrument() -> tuple[list[float], dict[str, float]]:
    """Wrap the stages and the planner; returns (plan latencies [s], stage sums [s])."""
    current: collections.Counter = collections.Counter()
    sums: dict[str, float] = collections.defaultdict(float)
    latencies: list[float] = []
    for owner, name, label in _STAGES:
        setattr(owner, name, timed(getattr(owner, name), current, label))
    solve, plan = ArmKinematics.solve_pose, planner.StrikePlanner.plan_from_prediction

    def counted_solve(self, *args, **kwargs):
        current["full IK solves"] += 1
        return solve(self, *args, **kwargs)

    def timed_plan(self, *args, **kwargs):
        current.clear()
        t0 = time.perf_counter()
        out = plan(self, *args, **kwargs)
        dt = time.perf_counter() - t0
        if out.plan is not None and current["full IK solves"] == 0:
            latencies.append(dt)
            for label, value in current.items():
                sums[label] += value
        return out

    ArmKinematics.solve_pose = counted_solve
    planner.StrikePlanner.plan_from_prediction = timed_plan
    return latencies, sums


def main() -> None:
    """Time ``--count`` balls' plans stage by stage and print the table."""
    logging.disable(logging.WARNING)
    args, scenario, model = scenario_and_model(__doc__, 25)
    balls = balls_for(scenario, count=args.count + 1)
    run_ball(scenario, model, 0, *balls[0])  # warm-up (not counted)
    latencies, sums = _instrument()
    for i, (ball_id, state) in enumerate(balls[1:], start=1):
        run_ball(scenario, model, i, ball_id, state)
        print(f"[bench_plan_stages] ball {i}/{args.count}", file=sys.stderr)
    n = len(latencies)
    mean = float(np.mean(latencies))
    print(f"`{args.scenario}`, {args.count} balls: {n} plans without a full IK solve, "
          f"median {np.median(latencies) * 1e3:.3f} ms, mean {mean * 1e3:.3f} ms\n")
    print("| stage | mean per plan [us] | share of the mean plan |\n|---|---:|---:|")
    for _, _, label in _STAGES:
        print(f"| {label} | {sums[label] / n * 1e6:.1f} | {sums[label] / n / mean:.1%} |")


if __name__ == "__main__":
    main()
