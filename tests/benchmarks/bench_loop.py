"""Benchmark: where a ball's closed-loop time goes, per plant step, against arm-only diagrams.

Runs ``--count`` balls of a scenario in this process (after two warm-up balls) with a timing
wrapper around each part in Python: the strike system's capture and reference, the ball's
periods between the simulator's stops (`IntervalBall`) and the result collection. Inside the
capture it also times planning, prediction and the estimator. The wrappers change no result;
each costs well under a microsecond a call.

It prints, per 1 ms plant step of the balls' simulated time: the wall time of each part [us]
(the camera's captures add partial simulator steps, counted in), its share, and the rest
(Drake's C++ and the calls into Python), beside two baselines measured in the same run: the
arm-only diagram of ``bench_speed.py`` (the fixed humanoid tracking a forehand swing) and the
scenario's own robot (its stepping base and lean, the same controller) holding its ready
posture, both without ball or planning.

Run:  python tests/benchmarks/bench_loop.py [--scenario rally] [--count 10]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import collections
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench_speed import arm_real_time_factor, progress  # noqa: E402
from timing import scenario_and_model, timed  # noqa: E402

import pingpong.evaluation._interval as interval  # noqa: E402
import pingpong.evaluation._simulate as simulate  # noqa: E402
import pingpong.perception._estimator as estimator  # noqa: E402
import pingpong.strike._planner as planner  # noqa: E402
import pingpong.strike._system as strike_system  # noqa: E402
from pingpong.evaluation import balls_for, load_strike_model, run_ball  # noqa: E402
from pingpong.scenario import Scenario  # noqa: E402

#: (class, method, row label, nested in the strike step) of every part timed.
_PARTS = (
    (strike_system.StrikeSystem, "capture", "strike system: capture (camera, estimator, "
     "planning)", False),
    (strike_system.StrikeSystem, "_maybe_plan", "  of which prediction and planning", True),
    (planner.StrikePlanner, "plan_from_prediction", "    of which plan_from_prediction", True),
    (estimator.BallEstimator, "update", "  of which the estimator's updates", True),
    (strike_system.StrikeSystem, "_calc_reference", "strike system: reference output", False),
    (interval.IntervalBall, "advance", "ball: the periods between two stops (IntervalBall)",
     False),
    (interval.IntervalBall, "_apply", "  of which the periods on the Python path (not cleared "
     "in one compiled run)", True),
    (simulate.StrikeSimulation, "_collect", "result collection (once per ball)", False),
)


def robot_hold_factor(scenario: Scenario, repeats: int = 3, duration: float = 1.0
                      ) -> list[float]:
    """Real-time factors of the scenario's robot (plant and controller) holding its ready
    posture, 1 ms step, without ball or planning."""
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from pingpong.robot import add_arm_and_table, add_arm_controller, describe_robot

    robot = describe_robot(scenario.robot)
    planner_ready = planner.StrikePlanner(load_strike_model(scenario), None, robot=robot).q_ready
    factors = []
    for _ in range(repeats):
        builder = DiagramBuilder()
        scene = add_arm_and_table(builder, time_step=scenario.simulation.time_step,
                                  robot=scenario.robot)
        control = add_arm_controller(builder, scene, scenario.simulation.controller)
        q = np.zeros(scene.layout.n)
        q[scene.layout.arm] = planner_ready
        source = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(2 * q.size)])))
        builder.Connect(source.get_output_port(), control.reference)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        ResetIntegratorFromFlags(simulator, "explicit_euler", scenario.simulation.time_step)
        context = simulator.get_mutable_context()
        scene.plant.SetPositions(scene.plant.GetMyMutableContextFromRoot(context), q)
        simulator.Initialize()
        t0 = time.perf_counter()
        simulator.AdvanceTo(duration)
        factors.append(duration / (time.perf_counter() - t0))
    return factors


def main() -> None:
    """Time the parts over ``--count`` balls and print the table."""
    args, scenario, model = scenario_and_model(__doc__, 10)
    balls = balls_for(scenario, count=args.count + 2)
    totals: collections.Counter = collections.Counter()
    calls: collections.Counter = collections.Counter()
    for cls, name, label, _ in _PARTS:
        setattr(cls, name, timed(getattr(cls, name), totals, label, calls))
    progress("two warm-up balls")
    for i, (ball_id, state) in enumerate(balls[:2]):
        run_ball(scenario, model, i, ball_id, state)
    totals.clear()
    calls.clear()
    progress(f"{len(balls) - 2} balls of {args.scenario}")
    simulated, t0 = 0.0, time.perf_counter()
    for i, (ball_id, state) in enumerate(balls[2:], start=2):
        done = run_ball(scenario, model, i, ball_id, state)
        simulated += float(done.result.t_log[-1])
    wall = time.perf_counter() - t0
    progress("baselines")
    arm = float(np.median(arm_real_time_factor(repeats=3)))
    own = float(np.median(robot_hold_factor(scenario)))
    ms = simulated * 1e3  # plant steps of 1 ms
    print(f"{len(balls) - 2} balls of `{args.scenario}`, {simulated:.2f} s simulated, "
          f"{wall:.2f} s wall: {wall / len(balls[2:]):.3f} s a ball, "
          f"{wall / simulated:.3f} s per simulated second\n")
    print("| part | us per plant step (1 ms) | share | calls per step |")
    print("|---|---:|---:|---:|")
    outer = 0.0
    for _, _, label, nested in _PARTS:
        if not calls[label]:
            continue
        if not nested:
            outer += totals[label]
        print(f"| {label} | {totals[label] / ms * 1e6:.1f} | "
              f"{100.0 * totals[label] / wall:.1f} % | {calls[label] / ms:.2f} |")
    rest = wall - outer
    print(f"| the rest (Drake's C++, the calls into Python, the simulator's loop) | "
          f"{rest / ms * 1e6:.1f} | {100.0 * rest / wall:.1f} % | — |")
    print(f"| **the closed loop** | **{wall / ms * 1e6:.1f}** | 100 % | — |")
    print(f"| arm-only diagram of bench_speed (baseline) | {1e3 / arm:.1f} | — | — |")
    print(f"| the scenario's robot holding its posture, no ball or planning | {1e3 / own:.1f} "
          f"| — | — |")
    print(f"\nThe closed loop costs {wall / simulated * arm:.1f}x the arm-only diagram and "
          f"{wall / simulated * own:.1f}x the scenario's robot alone per simulated second.")
    sim_steps = calls[_PARTS[0][2]]  # the per-step event runs at every simulator step
    if sim_steps:
        print(f"({wall / sim_steps * 1e6:.0f} us per simulator step, {sim_steps / ms:.2f} "
              "simulator steps per plant step: the camera's captures add partial steps.)")


if __name__ == "__main__":
    main()
