"""Benchmark: plan latency and per-ball cost in CPU time, for a machine shared with other jobs.

`bench_speed.py` times the wall clock, which on a loaded machine measures the other jobs. This
script times the thread's CPU time (``time.thread_time``) instead, over ``--count`` balls of a
scenario in this process (after one warm-up ball):

- each accepted plan's attempt (the span of its plan latency: the striking point's
  prediction, `predict_on_estimate`, and the planning), split into the two, and by the number
  of Gaussian components the ball filter carried;
- each ball, against the arm-only diagram of `bench_speed.py` (5 runs of 2 s before the
  balls) for the same simulated time, and all balls together (their CPU time over their
  simulated time);
- the planner's attempts (`StrikePlanner.plan_from_prediction`) by their outcome: a plan, or
  none (its reason's first word: ``ik_jump``, ``unreachable``, ``posture``, ...), as a share
  of all the balls' CPU time, with the calls of Drake's full IK (`ArmKinematics.solve_pose`)
  they made; and the planning of the attempts that made a plan, stage by stage (the return's
  requirement, the stance, the DMP path, its knots, the impact posture, the knots' IK, the
  paddle velocity at the impact).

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

import pingpong.robot._kinematics as kinematics_module  # noqa: E402
import pingpong.strike._planner as planner_module  # noqa: E402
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


#: The planning's stages: (where the name is looked up, its name).
_STAGES = ((planner_module.StrikePlanner, "_requirement"), (planner_module.StrikePlanner,
           "_stance_goal"), (planner_module, "dmp_path"), (planner_module.StrikePlanner, "_knots"),
           (planner_module, "solve_hit"), (planner_module, "strike_swing"),
           (planner_module, "with_paddle_velocity"))


def timed_stages(stages: dict[str, float]) -> None:
    """Wrap the planning's stages (`_STAGES`) so that each adds its CPU time [s] to
    ``stages[name]``."""
    def wrapped(f, name: str):
        def timed(*args, **kwargs):
            t0 = time.thread_time()
            try:
                return f(*args, **kwargs)
            finally:
                stages[name] = stages.get(name, 0.0) + time.thread_time() - t0

        return timed

    for owner, name in _STAGES:
        setattr(owner, name, wrapped(getattr(owner, name), name))


def timed_attempts(cpu: dict[str, list[tuple[float, int]]],
                   stages: list[dict[str, float]]) -> None:
    """Wrap the planner so that each attempt appends (its CPU time [s], its full IK calls) to
    ``cpu[outcome]`` ("plan", or the first word of the reason there is none), and each that
    made a plan its stages' CPU times [s] to ``stages``."""
    plan = planner_module.StrikePlanner.plan_from_prediction
    solve_pose = kinematics_module.ArmKinematics.solve_pose
    calls, current = [0], {}
    timed_stages(current)

    def counted(self, *args, **kwargs):
        calls[0] += 1
        return solve_pose(self, *args, **kwargs)

    def timed(self, *args, **kwargs):
        calls[0] = 0
        current.clear()
        t0 = time.thread_time()
        out = plan(self, *args, **kwargs)
        key = "plan" if out.plan is not None else str(out.reason).split(":")[0]
        cpu.setdefault(key, []).append((time.thread_time() - t0, calls[0]))
        if out.plan is not None:
            stages.append({**current, "attempt": cpu[key][-1][0]})
        return out

    planner_module.StrikePlanner.plan_from_prediction = timed
    kinematics_module.ArmKinematics.solve_pose = counted


def main() -> None:
    """Time the balls and print the table."""
    args, scenario, model = scenario_and_model(__doc__, 20)
    arm = arm_cpu_per_second()
    balls = balls_for(scenario, count=args.count + 1)
    evaluate(scenario, balls[:1], jobs=1, progress=False, scenario_name=args.scenario,
             model=model)
    rows: list[tuple[float, float, int]] = []
    timed_plans(rows)
    attempts: dict[str, list[tuple[float, int]]] = {}
    stages: list[dict[str, float]] = []
    timed_attempts(attempts, stages)
    ball_cpu, marks, sim_total = [], [time.thread_time()], [0.0]

    def after_ball(_: int, e) -> None:
        marks.append(time.thread_time())
        sim_t = float(e.result.t_log[-1]) if e.result.t_log is not None else 0.0
        if sim_t > 0.0:
            ball_cpu.append((marks[-1] - marks[-2]) / (sim_t * arm))
            sim_total[0] += sim_t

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
    total = marks[-1] - marks[0]
    print(f"\nall {len(ball_cpu)} balls: {total:.2f} s CPU for {sim_total[0]:.2f} s simulated, "
          f"{total / (sim_total[0] * arm):.2f}x the arm-only diagram\n")
    print("| planner's attempts | count | CPU [s] | of all the balls' CPU | median [ms] | "
          "full IK calls (attempts with one) |")
    print("|---|---|---|---|---|---|")
    for key, rows_k in sorted(attempts.items(), key=lambda kv: -sum(c for c, _ in kv[1])):
        cpu, full = np.array([c for c, _ in rows_k]), np.array([n for _, n in rows_k])
        print(f"| {key} | {len(cpu)} | {cpu.sum():.2f} | {cpu.sum() / total:.1%} | "
              f"{np.median(cpu) * ms:.2f} | {full.sum()} ({int((full > 0).sum())}) |")
    print(f"\n| the {len(stages)} attempts that made a plan, by stage | median [ms] | mean [ms] |")
    print("|---|---|---|")
    names = [name for _, name in _STAGES] + ["attempt"]
    for name in names:
        x = np.array([row.get(name, 0.0) for row in stages]) * ms
        print(f"| {name} | {np.median(x):.3f} | {x.mean():.3f} |")
    rest = np.array([row["attempt"] - sum(row.get(n, 0.0) for n in names[:-1])
                     for row in stages]) * ms
    print(f"| the rest of the attempt | {np.median(rest):.3f} | {rest.mean():.3f} |")
    print("\n| components in the filter | plans | latency median [ms] | prediction median [ms] |")
    print("|---|---|---|---|")
    for lo, hi in ((1, 2), (2, 5), (5, 10), (10, 30), (30, 50)):
        sel = (k >= lo) & (k < hi)
        if sel.any():
            print(f"| {lo}-{hi - 1} | {int(sel.sum())} | {np.median(lat[sel]) * ms:.2f} | "
                  f"{np.median(pred[sel]) * ms:.2f} |")


if __name__ == "__main__":
    main()
