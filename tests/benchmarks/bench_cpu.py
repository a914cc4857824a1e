"""Benchmark: plan latency and per-ball cost in CPU time, for a machine shared with other jobs.

`bench_speed.py` times the wall clock, which on a loaded machine measures the other jobs. This
script times the thread's CPU time (``time.thread_time``) instead, over ``--count`` balls of a
scenario in this process (after one warm-up ball):

- each accepted plan's attempt (the span of its plan latency: the striking point's
  prediction, `predict_on_estimate`, and the planning), split into the two, and by the number
  of Gaussian components the ball filter carried;
- each ball, against the arm-only diagram of `bench_speed.py` (5 runs of 2 s before the
  balls) for the same simulated time.

The wrappers change no result. Compare two versions by running this script from both
checkouts at the same time.

Run:  python tests/benchmarks/bench_cpu.py [--scenario rally] [--count 20]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench_speed import _arm_simulator, _swing  # noqa: E402
from timing import scenario_and_model  # noqa: E402

import pingpong.strike._record as record_module  # noqa: E402
import pingpong.strike._system as system_module  # noqa: E402
from pingpong.evaluation import balls_for, evaluate  # noqa: E402


def arm_cpu_per_second(runs: int = 5, duration: float = 2.0) -> float:
    """CPU time [s] per simulated second of the arm-only diagram (median of ``runs``)."""
    simulator, _ = _arm_simulator(_swing())
    out = []
    for _ in range(runs):
        simulator.get_mutable_context().SetTime(0.0)
        simulator.Initialize()
        t0 = time.thread_time()
        simulator.AdvanceTo(duration)
        out.append((time.thread_time() - t0) / duration)
    return statistics.median(out)


def timed_plans(rows: list[tuple[float, float, int]]) -> None:
    """Wrap the strike system so that each accepted plan appends (attempt, prediction [s] CPU,
    components) to ``rows``."""
    last: dict = {}
    predict, planned = system_module.predict_on_estimate, record_module.PlannerRecord.planned
    maybe_plan = system_module.StrikeSystem._maybe_plan

    def timed_predict(planner, predictor, est, *args):
        t0 = time.thread_time()
        out = predict(planner, predictor, est, *args)
        last.update(predict=time.thread_time() - t0, k=est.n_components)
        return out

    def flagged(self, plan, latency_s):
        last["planned"] = True
        return planned(self, plan, latency_s)

    def timed_maybe_plan(self, *args):
        last["planned"] = False
        t0 = time.thread_time()
        out = maybe_plan(self, *args)
        if last["planned"]:
            rows.append((time.thread_time() - t0, last["predict"], last["k"]))
        return out

    system_module.predict_on_estimate = timed_predict
    record_module.PlannerRecord.planned = flagged
    system_module.StrikeSystem._maybe_plan = timed_maybe_plan


def main() -> None:
    """Time the balls and print the table."""
    args, scenario, model = scenario_and_model(__doc__, 20)
    arm = arm_cpu_per_second()
    balls = balls_for(scenario, count=args.count + 1)
    evaluate(scenario, balls[:1], jobs=1, progress=False, scenario_name=args.scenario,
             model=model)
    rows: list[tuple[float, float, int]] = []
    timed_plans(rows)
    ball_cpu, marks = [], [time.thread_time()]

    def after_ball(_: int, e) -> None:
        marks.append(time.thread_time())
        sim_t = float(e.result.t_log[-1]) if e.result.t_log is not None else 0.0
        if sim_t > 0.0:
            ball_cpu.append((marks[-1] - marks[-2]) / (sim_t * arm))

    evaluate(scenario, balls[1:], jobs=1, progress=False, scenario_name=args.scenario,
             model=model, after_ball=after_ball)
    lat, pred, k = (np.array(c) for c in zip(*rows, strict=True))
    ms = 1e3
    print(f"scenario {args.scenario}, {args.count} balls, CPU time (time.thread_time)\n")
    print("| measurement | median | p95 | p99 |\n|---|---|---|---|")
    for name, x in ((f"plan latency ({len(lat)} plans) [ms]", lat * ms),
                    ("of it, the prediction [ms]", pred * ms),
                    ("of it, the rest (planning) [ms]", (lat - pred) * ms)):
        print(f"| {name} | {np.median(x):.2f} | {np.percentile(x, 95):.2f} | "
              f"{np.percentile(x, 99):.2f} |")
    print(f"| per ball against the arm-only diagram ({arm * ms:.0f} ms CPU per simulated s) | "
          f"{np.median(ball_cpu):.2f}x | {np.percentile(ball_cpu, 95):.2f}x | |")
    print("\n| components in the filter | plans | latency median [ms] | prediction median [ms] |")
    print("|---|---|---|---|")
    for lo, hi in ((1, 2), (2, 5), (5, 10), (10, 30), (30, 50)):
        sel = (k >= lo) & (k < hi)
        if sel.any():
            print(f"| {lo}-{hi - 1} | {int(sel.sum())} | {np.median(lat[sel]) * ms:.2f} | "
                  f"{np.median(pred[sel]) * ms:.2f} |")


if __name__ == "__main__":
    main()
