"""Benchmark of issue 12 ("Speed and scale"): plan latency, per-ball cost, throughput, sadmp.

Every ratio is taken against a baseline measured in the same run, on the same machine (sampled
before and after the balls; the median of the samples):

(a) the plan latency distribution (median, p95, p99, max over every plan of every ball, the
    first included) on the ``rally`` scenario, and its ratio to one full SNOPT IK solve
    (``ArmKinematics.solve_pose``, warm-started; the reference for the machine's speed), and
    how many planning attempts needed Drake's full IK once, or more often (the tail), and the
    latency over every planning attempt, the failed ones (no plan) included: a real loop's
    planner is busy for those too;
(b) the per-ball wall time divided by the arm-only simulation of the same simulated time (the
    diagram of ``tests/benchmarks/bench_arm.py``: the arm tracking a forehand swing, 1 ms step,
    its real-time factor measured here): each ball against the arm-only runs timed right before
    and right after it (`ArmClock`: one 2 s run between every two balls), which the target is
    judged on; and, beside it, every ball against the median of all the runs (one moment of
    the machine for all the balls);
(c) balls per second for 1 local worker, 2 local workers and Ray with 2 workers (worker
    start-up included; and without it, from the per-ball wall times);
(d) the sadmp rollout margin over movement_primitives (``bench_sadmp.main``, reused).

Targets: plan latency median <= 2 ms, p95 <= 6.7 ms (issue 29) and p99 <= 6.7 ms (issue 12)
over the 100-ball rally evaluation; per-ball wall time <= 4x the arm-only simulation; sadmp
>= 100x.

Run:  python tests/benchmarks/bench_speed.py [--count 10] [--json OUT.json]
          [--skip-throughput] [--skip-ray] [--clamp N]
``--clamp N`` runs the scenario with ``ik.dls_clamp_iterations: N`` (off by default: it changes
the knots where a refinement stalls at a joint limit, hence some balls' landings).
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Diagram

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_sadmp  # noqa: E402

from pingpong.evaluation import balls_for, evaluate, load_strike_model  # noqa: E402
from pingpong.robot import (  # noqa: E402
    PAPER_STRIKING_FACES,
    ArmKinematics,
    JointTrajectory,
    build_arm_diagram,
    describe_robot,
    forehand_swing_targets,
    paper_striking_points_W,
    trajectory_ik,
)
from pingpong.scenario import Scenario  # noqa: E402
from pingpong.scenario import load_scenario as _load_scenario  # noqa: E402
from pingpong.strike import StrikePlanner  # noqa: E402

LATENCY_TARGET_MEDIAN_S = 2e-3
LATENCY_TARGET_P99_S = 6.7e-3
LATENCY_TARGET_P95_S = 6.7e-3  # (issue 29 states its tail as the p95, issue 12 as the p99)
COST_TARGET = 4.0
SADMP_TARGET = 100.0


_CLAMP: dict[str, int] = {}  # ik.dls_clamp_iterations of every loaded scenario (--clamp)


def load_scenario(name: str) -> Scenario:
    """The named scenario, with ``--clamp``'s IK option if given."""
    scenario = _load_scenario(name)
    if "clamp" in _CLAMP:
        scenario = dataclasses.replace(scenario, ik=dataclasses.replace(
            scenario.ik, dls_clamp_iterations=_CLAMP["clamp"]))
    return scenario


def progress(message: str) -> None:
    """One progress line on stderr."""
    print(f"[bench_speed {time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def full_ik_solve_s(scenario_name: str, repeats: int = 5) -> list[float]:
    """Times of full (SNOPT) IK solves of the scenario's arm, warm-started [s].

    The paper's three striking points, each solved from its own solution as seed toward a
    target 3 mm away (as ``bench_arm.py`` does), with the minimum-distance constraint in every
    run (``ik.lazy_clearance`` off): the same computation whatever the planner's options, so
    that it stays a reference for the machine's speed.
    """
    scenario = load_scenario(scenario_name)
    robot = describe_robot(scenario.robot)
    kin = ArmKinematics(dataclasses.replace(scenario.ik, lazy_clearance=False), robot.spec,
                        robot.posture, robot.seeds)
    n_W = np.array([0.0, 1.0, 0.0])
    offset = np.array([0.0, -0.003, 0.0])
    points = paper_striking_points_W()
    seeds = {k: kin.solve_pose(p, n_W, PAPER_STRIKING_FACES[k]) for k, p in points.items()}
    samples = []
    for _ in range(repeats):
        for k, p in points.items():
            t0 = time.perf_counter()
            kin.solve_pose(p + offset, n_W, PAPER_STRIKING_FACES[k], q_seed=seeds[k])
            samples.append(time.perf_counter() - t0)
    progress(f"full IK solve ({kin.solver_name}): median {statistics.median(samples) * 1e3:.2f} ms")
    return samples


def _swing() -> JointTrajectory:
    """The arm-only diagram's joint trajectory: a forehand swing, its knots by the IK."""
    kin = ArmKinematics()
    times, p_WP, n_W, face = forehand_swing_targets(0.3, 16)
    return trajectory_ik(kin, times, p_WP, n_W, face)


def _arm_simulator(traj: JointTrajectory) -> tuple[Simulator, Diagram]:
    """The arm-only diagram (the arm tracking ``traj``, 1 ms step) and its simulator."""
    built = build_arm_diagram(traj, 1e-3)
    simulator = Simulator(built.diagram)
    ResetIntegratorFromFlags(simulator, "explicit_euler", 1e-3)
    return simulator, built.diagram


def arm_real_time_factor(repeats: int = 5, duration: float = 2.0) -> list[float]:
    """Simulated seconds per wall second of the arm-only diagram, ``repeats`` runs (each on a
    diagram of its own)."""
    traj = _swing()
    factors = []
    for _ in range(repeats):
        simulator, _ = _arm_simulator(traj)
        simulator.Initialize()
        t0 = time.perf_counter()
        simulator.AdvanceTo(duration)
        factors.append(duration / (time.perf_counter() - t0))
    progress(f"arm-only simulation: median {statistics.median(factors):.1f}x real time")
    return factors


class ArmClock:
    """The arm-only diagram's wall time per simulated second, sampled between the balls.

    One diagram (`arm_real_time_factor`'s), built once; each `sample` resets it to its
    defaults and times one ``duration`` run of it.
    """

    def __init__(self, duration: float = 2.0) -> None:
        self._simulator, self._diagram = _arm_simulator(_swing())
        self.duration = duration
        self.samples: list[float] = []  # [s wall per s simulated]

    def sample(self) -> float:
        """Time one run; append and return its wall time per simulated second."""
        context = self._simulator.get_mutable_context()
        self._diagram.SetDefaultContext(context)
        context.SetTime(0.0)
        self._simulator.Initialize()
        t0 = time.perf_counter()
        self._simulator.AdvanceTo(self.duration)
        self.samples.append((time.perf_counter() - t0) / self.duration)
        return self.samples[-1]


@contextlib.contextmanager
def counting_full_solves(counts: list[int], attempts: list[tuple[float, str]],
                         times: list[float]):
    """Append to ``counts`` the full IK solves (``solve_pose`` calls) of each planning attempt,
    to ``attempts`` its latency [s] and what it gave: "plan", "posture" (an impact posture
    solved ahead of its plan, `PlanOutcome.posture`) or "none", and to ``times`` its simulated
    time t_now [s] (a new ball starts again near 0).

    (Wrappers around `ArmKinematics.solve_pose` and `StrikePlanner.plan_from_prediction` in
    this process; they count and change nothing.)
    """
    solve, plan = ArmKinematics.solve_pose, StrikePlanner.plan_from_prediction
    current = [0]

    def counted_solve(self, *args, **kwargs):
        current[0] += 1
        return solve(self, *args, **kwargs)

    def counted_plan(self, *args, **kwargs):
        current[0] = 0
        times.append(float(args[0]))
        t0 = time.perf_counter()
        out = None
        try:
            out = plan(self, *args, **kwargs)
            return out
        finally:
            counts.append(current[0])
            kind = ("none" if out is None or (out.plan is None and out.posture is None)
                    else "plan" if out.plan is not None else "posture")
            attempts.append((time.perf_counter() - t0 if out is None else out.latency_s, kind))

    ArmKinematics.solve_pose, StrikePlanner.plan_from_prediction = counted_solve, counted_plan
    try:
        yield
    finally:
        ArmKinematics.solve_pose, StrikePlanner.plan_from_prediction = solve, plan


def rally_inline(scenario_name: str, count: int, full_solves: list[int],
                 attempts: list[tuple[float, str]], times: list[float],
                 clock: ArmClock) -> tuple[dict, list]:
    """Evaluate ``count`` balls in this process (1 worker): (summary, evaluated balls).

    ``full_solves``, ``attempts`` and ``times`` receive each planning attempt's full IK solves,
    latency, success and simulated time (`counting_full_solves`). The process's diagram is
    built (and flies its warm-up ball, `pingpong.evaluation`) on the first ball before the
    counting starts. ``clock`` is sampled before the first ball and after each ball (its
    samples i and i + 1 bracket ball i).
    """
    scenario = load_scenario(scenario_name)
    balls = balls_for(scenario, count=count)
    model = load_strike_model(scenario)
    evaluate(scenario, balls[:1], jobs=1, progress=False, scenario_name=scenario_name,
             model=model)
    progress(f"{scenario_name}: {len(balls)} balls in this process, an arm-only run between "
             "every two")
    clock.sample()
    with counting_full_solves(full_solves, attempts, times):
        return evaluate(scenario, balls, jobs=1, progress=False, scenario_name=scenario_name,
                        model=model, after_ball=lambda i, e: clock.sample())


def full_solve_rows(counts: list[int]) -> tuple[list[tuple[str, str, str, str]], dict]:
    """How many planning attempts needed Drake's full IK once, or more often."""
    c = np.array(counts)
    stats = {"attempts": int(c.size), "with_one": int(np.sum(c == 1)),
             "with_more": int(np.sum(c >= 2)), "solves": int(c.sum())}
    share = f"{100.0 * stats['with_one'] / max(c.size, 1):.1f} % / "
    share += f"{100.0 * stats['with_more'] / max(c.size, 1):.1f} %"
    return [(f"planning attempts with 1 / with >= 2 full IK solves (of {c.size})",
             f"{stats['with_one']} / {stats['with_more']} ({stats['solves']} solves)", share,
             "")], stats


def attempt_rows(attempts: list[tuple[float, str]], solves: list[int], t_ik: float
                 ) -> tuple[list[tuple[str, str, str, str]], dict]:
    """The latency over every planning attempt (no target of its own): plans, impact postures
    solved ahead of their plan, and failed attempts; and the attempts longer than one camera
    period with their full IK solves."""
    lat = np.array([a[0] for a in attempts])
    kinds = [a[1] for a in attempts]
    failed, postures = kinds.count("none"), kinds.count("posture")
    stats = {"attempts": int(lat.size), "failed": failed, "postures": postures,
             "median_s": float(np.median(lat)), "p95_s": float(np.percentile(lat, 95)),
             "p99_s": float(np.percentile(lat, 99)), "max_s": float(lat.max())}
    figure = " / ".join(f"{stats[k] * 1e3:.2f}" for k in ("median_s", "p95_s", "p99_s", "max_s"))
    slow = {kind: sorted((n for (t, k), n in zip(attempts, solves, strict=True)
                          if k == kind and t > LATENCY_TARGET_P99_S), reverse=True)
            for kind in ("plan", "posture", "none")}
    stats["slow_plans_solves"], stats["slow_failed_solves"] = slow["plan"], slow["none"]
    stats["slow_postures"] = len(slow["posture"])
    post = np.array([t for t, k in attempts if k == "posture"])
    rows = [(f"planning attempts, all: median / p95 / p99 / max ({lat.size}: {failed} failed, "
             f"{postures} impact postures ahead of their plan)", f"{figure} ms",
             f"{stats['p99_s'] / t_ik:.1f}x (p99)", "")]
    if post.size:
        stats["posture_median_s"] = float(np.median(post))
        stats["posture_max_s"] = float(post.max())
        rows.append((f"impact postures ahead of their plan: median / max ({post.size})",
                     f"{np.median(post) * 1e3:.2f} / {post.max() * 1e3:.2f} ms",
                     f"{np.median(post) / t_ik:.1f}x", ""))
    rows.append((f"attempts over {LATENCY_TARGET_P99_S * 1e3:.1f} ms: plans / postures / failed "
                 "(how many had n full IK solves: n x count)",
                 f"{len(slow['plan'])} ({_tally(slow['plan'])}) / {len(slow['posture'])} / "
                 f"{len(slow['none'])} ({_tally(slow['none'])})", "", ""))
    return rows, stats


def failure_rows(attempts: list[tuple[float, str]], times: list[float]
                 ) -> tuple[list[tuple[str, str, str, str]], dict]:
    """Failed attempts (no plan, no posture): their share of the planning time, how many came
    right after a failed attempt of the same ball, and the plans after 3 or more failures in a
    row (what a back-off would delay). A ball's attempts are those until t_now falls back."""
    total = sum(t for t, _ in attempts)
    failed = sum(t for t, k in attempts if k == "none")
    after_failure, late_plans, streak, last, t_prev = 0, 0, 0, None, -1.0
    for (_, kind), t_now in zip(attempts, times, strict=True):
        if t_now < t_prev:  # the next ball
            streak, last = 0, None
        t_prev = t_now
        if kind == "posture":
            continue
        after_failure += kind == "none" and last == "none"
        late_plans += kind == "plan" and streak >= 3
        streak = streak + 1 if kind == "none" else 0
        last = kind
    stats = {"failed_time_s": failed, "planning_time_s": total,
             "failed_after_failure": after_failure, "plans_after_3_failures": late_plans}
    return [("failed attempts: time / all planning time; right after a failed one of the same "
             "ball; plans after >= 3 failures in a row",
             f"{failed:.2f} / {total:.2f} s; {after_failure}; {late_plans}",
             f"{failed / max(total, 1e-12):.0%}", "")], stats


def _tally(counts: list[int]) -> str:
    """"n x count" for each number n of full IK solves, fewest first ("-" if none)."""
    values, tallies = np.unique(np.array(counts, dtype=int), return_counts=True)
    return ", ".join(f"{v} x {c}" for v, c in zip(values, tallies, strict=True)) or "-"


def latency_rows(done: list, t_ik: float) -> tuple[list[tuple[str, str, str, str]], dict]:
    """(a): the plan latency distribution over every plan, and its ratio to one IK solve."""
    lat = np.array([s for e in done for s in e.result.planning_latency_s])
    first = np.array([e.result.planning_latency_s[0] for e in done if e.result.planning_latency_s])
    stats = {"n_plans": int(lat.size), "median_s": float(np.median(lat)),
             "p95_s": float(np.percentile(lat, 95)), "p99_s": float(np.percentile(lat, 99)),
             "max_s": float(lat.max()), "first_plan_median_s": float(np.median(first)),
             "full_ik_solve_s": t_ik}
    rows = [("full SNOPT IK solve, warm start (baseline)", f"{t_ik * 1e3:.2f} ms", "1.00x", "")]
    for key, target in (("median_s", LATENCY_TARGET_MEDIAN_S), ("p95_s", LATENCY_TARGET_P95_S),
                        ("p99_s", LATENCY_TARGET_P99_S), ("max_s", None),
                        ("first_plan_median_s", None)):
        goal = "" if target is None else (
            f"<= {target * 1e3:.1f} ms: " + ("met" if stats[key] <= target else "NOT met"))
        n = first.size if key.startswith("first") else lat.size
        what = "first plans" if key.startswith("first") else "plans"
        rows.append((f"plan latency {key[:-2].replace('_', ' ')} ({n} {what})",
                     f"{stats[key] * 1e3:.2f} ms", f"{stats[key] / t_ik:.1f}x", goal))
    return rows, stats


def cost_rows(done: list, rt_arm: float, paired: list[float]
              ) -> tuple[list[tuple[str, str, str, str]], dict]:
    """(b): per-ball wall time over the arm-only simulation of the same simulated time.

    ``paired`` holds the arm-only wall time per simulated second before the first ball and
    after each (`ArmClock.samples`); ball i is taken against the mean of samples i and i + 1.
    ``rt_arm`` is the median real-time factor of all the arm-only runs.
    """
    if len(paired) != len(done) + 1:
        raise ValueError(f"cost_rows: paired has {len(paired)} samples for {len(done)} balls "
                         f"(one before the first ball and one after each are needed)")
    ratios, pairs, walls, sims = [], [], [], []
    for i, e in enumerate(done):
        sim_t = float(e.result.t_log[-1]) if e.result.t_log is not None and e.result.t_log.size \
            else 0.0
        wall = float(e.record["wall_time_s"])
        walls.append(wall)
        sims.append(sim_t)
        if sim_t > 0.0:
            ratios.append(wall / (sim_t / rt_arm))
            pairs.append(wall / (sim_t * 0.5 * (paired[i] + paired[i + 1])))
    stats = {"arm_real_time_factor": rt_arm, "ball_wall_median_s": statistics.median(walls),
             "ball_sim_median_s": statistics.median(sims),
             "cost_ratio_median": statistics.median(pairs), "cost_ratio_max": max(pairs),
             "cost_ratio_p90": float(np.percentile(pairs, 90)),
             "cost_ratio_global_median": statistics.median(ratios),
             "cost_ratio_global_max": max(ratios),
             "arm_paired_rt_median": 1.0 / statistics.median(paired),
             "arm_paired_rt_min": 1.0 / max(paired), "arm_paired_rt_max": 1.0 / min(paired)}
    met = "met" if stats["cost_ratio_median"] <= COST_TARGET else "NOT met"
    rows = [("arm-only simulation, 1 ms step (baseline: the median of all its runs)",
             f"{rt_arm:.1f}x real time", "1.00x", ""),
            (f"arm-only runs between the balls ({len(paired)}): median (min, max)",
             f"{stats['arm_paired_rt_median']:.1f}x ({stats['arm_paired_rt_min']:.1f}x, "
             f"{stats['arm_paired_rt_max']:.1f}x) real time", "", ""),
            (f"per-ball wall time (median of {len(walls)}; simulated "
             f"{stats['ball_sim_median_s']:.2f} s), each ball against the arm-only runs "
             "before and after it", f"{stats['ball_wall_median_s']:.2f} s",
             f"{stats['cost_ratio_median']:.2f}x (p90 {stats['cost_ratio_p90']:.2f}x, "
             f"max {stats['cost_ratio_max']:.2f}x)", f"<= {COST_TARGET:.0f}x: {met}"),
            ("per-ball wall time against the median of all the arm-only runs", "",
             f"{stats['cost_ratio_global_median']:.2f}x (max "
             f"{stats['cost_ratio_global_max']:.2f}x)", "")]
    return rows, stats


def throughput(scenario_name: str, count: int, jobs: int, executor: str) -> dict:
    """(c): balls per second of one evaluation (start-up included, and from per-ball walls)."""
    scenario = load_scenario(scenario_name)
    balls = balls_for(scenario, count=count)
    progress(f"throughput: {len(balls)} balls, {jobs} worker(s), executor {executor}")
    t0 = time.perf_counter()
    kwargs = {"model": load_strike_model(scenario)} if jobs == 1 else {}
    _, done = evaluate(scenario, balls, jobs=jobs, progress=False, executor=executor,
                       scenario_name=scenario_name, **kwargs)
    wall = time.perf_counter() - t0
    busy = sum(e.record["wall_time_s"] for e in done)
    return {"jobs": jobs, "executor": executor, "balls": len(done), "wall_s": wall,
            "balls_per_s": len(done) / wall, "balls_per_s_steady": jobs * len(done) / busy}


def sadmp_margin(repeats: int) -> dict:
    """(d): bench_sadmp's table (run by its own ``main``), its one-rollout margin."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sadmp.json"
        argv, sys.argv = sys.argv, ["bench_sadmp.py", "--repeats", str(repeats), "--json",
                                    str(out)]
        table = io.StringIO()
        try:
            with contextlib.redirect_stdout(table):
                bench_sadmp.main()
        finally:
            sys.argv = argv
        figures = json.loads(out.read_text())
    progress("sadmp table:\n" + table.getvalue().rstrip())
    roll = figures["one rollout (500 steps)"]
    return {"sadmp_s": roll["sadmp_s"], "baseline_s": roll["baseline_s"],
            "margin": roll["baseline_s"] / roll["sadmp_s"]}


def main() -> None:
    """Run (a)-(d) and print one markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=10, help="rally balls per evaluation")
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    parser.add_argument("--skip-throughput", action="store_true", help="skip (c)")
    parser.add_argument("--skip-ray", action="store_true", help="skip Ray in (c)")
    parser.add_argument("--sadmp-repeats", type=int, default=7, help="bench_sadmp --repeats")
    parser.add_argument("--clamp", type=int, default=None,
                        help="ik.dls_clamp_iterations (default: the scenario's, 0)")
    args = parser.parse_args()
    if args.count < 1:
        parser.error(f"--count: must be an integer >= 1, got {args.count}")
    if args.clamp is not None:
        _CLAMP["clamp"] = args.clamp

    # Both baselines are sampled before and after the balls (the median of all samples), so
    # that a load that changes during the run weighs on them as on the balls; the arm-only
    # diagram also runs between every two balls (the per-ball target's pairs).
    ik_samples, rt_samples = full_ik_solve_s(args.scenario), arm_real_time_factor()
    full_solves: list[int] = []
    attempts: list[tuple[float, str]] = []
    times: list[float] = []
    clock = ArmClock()
    _, done = rally_inline(args.scenario, args.count, full_solves, attempts, times, clock)
    ik_samples += full_ik_solve_s(args.scenario)
    rt_samples += arm_real_time_factor()
    t_ik, rt_arm = statistics.median(ik_samples), statistics.median(rt_samples)
    rows_a, lat = latency_rows(done, t_ik)
    rows_full, lat["full_ik"] = full_solve_rows(full_solves)
    rows_a += rows_full
    rows_att, lat["attempts"] = attempt_rows(attempts, full_solves, t_ik)
    rows_a += rows_att
    rows_fail, lat["failures"] = failure_rows(attempts, times)
    rows_a += rows_fail
    rows_b, cost = cost_rows(done, rt_arm, clock.samples)
    rows_c, runs = [], []
    if not args.skip_throughput:
        kinds = [(1, "local"), (2, "local")] + ([] if args.skip_ray else [(2, "ray")])
        for jobs, executor in kinds:
            run = throughput(args.scenario, args.count, jobs, executor)
            runs.append(run)
            rows_c.append((f"throughput, {jobs} worker(s), {executor} ({run['balls']} balls)",
                           f"{run['balls_per_s']:.3f} balls/s incl. start-up; "
                           f"{run['balls_per_s_steady']:.3f} steady",
                           f"{run['balls_per_s'] / runs[0]['balls_per_s']:.2f}x", ""))
    sad = sadmp_margin(args.sadmp_repeats)
    rows_d = [("sadmp one rollout vs movement_primitives",
               f"{sad['sadmp_s'] * 1e3:.3f} ms vs {sad['baseline_s'] * 1e3:.1f} ms",
               f"{sad['margin']:.0f}x",
               f">= {SADMP_TARGET:.0f}x: " + ("met" if sad["margin"] >= SADMP_TARGET
                                                else "NOT met"))]

    clamp = "" if args.clamp is None else f", ik.dls_clamp_iterations {args.clamp}"
    print(f"scenario {args.scenario}, {len(done)} balls{clamp}\n")
    print("| measurement | figure | ratio to baseline | target |")
    print("|---|---|---|---|")
    for row in rows_a + rows_b + rows_c + rows_d:
        print("| " + " | ".join(row) + " |")
    if args.json:
        args.json.write_text(json.dumps({"scenario": args.scenario, "count": len(done),
                                         "latency": lat, "cost": cost, "throughput": runs,
                                         "sadmp": sad}, indent=2))
        progress(f"wrote {args.json}")


if __name__ == "__main__":
    main()
