"""Benchmark: what the kept kernels of the robot and the strike system cost and save per ball.

Calculations that run compiled where Drake offers them from Python:

(a) the swing spline's evaluation at a stop's coming plant steps (q, q-dot, q-double-dot:
    ``HermiteSpline.reference``, the part of `pingpong.strike.PlanReference`'s evaluation
    that is compiled), against Drake's ``PiecewisePolynomial`` of the same spline
    (``HermiteSpline.to_drake``) at those times;
(b) one damped-least-squares iteration of a knot's refinement (`ArmKinematics.refine_dls`:
    the compiled chain's paddle pose and Jacobian, the step), against Drake's paddle pose and
    Jacobian alone (``ArmKinematics.forward_kinematics`` and ``paddle_jacobian``, the
    plant's ``CalcRelativeTransform`` and ``CalcJacobianSpatialVelocity``), a lower bound of
    an iteration on Drake's kinematics;
(c) the joint spline's construction (`pingpong.robot.joint_spline`) against Drake's
    ``PiecewisePolynomial.CubicWithContinuousSecondDerivatives`` on the same knots.

It runs ``--count`` balls of a scenario (after one warm-up ball), counts the calls of each
(stops filled, knots refined, splines built), and prints per call the kernel's time and the
alternative's, and per ball the time saved (calls x difference; for (b) one iteration per
knot, a lower bound) beside the ball's wall time.

Run:  python tests/benchmarks/bench_kernels.py [--scenario rally] [--count 3]
Progress goes to stderr, the table to stdout.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
from pydrake.trajectories import PiecewisePolynomial
from timing import scenario_and_model

import pingpong.evaluation._playback as playback
import pingpong.robot._trajectory as trajectory
from pingpong.evaluation import StrikeSimulation, ball_seed, balls_for
from pingpong.strike import StrikePlan


def _per_call(fn: Callable[[], object], repeats: int = 200) -> float:
    """The median time of one call of fn [s] (``repeats`` calls, in 5 batches)."""
    fn()
    batches = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        batches.append((time.perf_counter() - t0) / repeats)
    return statistics.median(batches)


def _counted(owner: object, name: str, counts: dict[str, int], key: str,
             size: Callable[..., int] = lambda *a, **k: 1) -> None:
    """Wrap ``owner.name`` to add ``size(*args)`` to ``counts[key]`` at each call."""
    original = getattr(owner, name)

    def wrapper(*args: object, **kwargs: object) -> object:
        counts[key] += size(*args, **kwargs)
        return original(*args, **kwargs)

    setattr(owner, name, wrapper)


def main() -> None:
    """Run the balls, time the calls, print the table."""
    args, scenario, model = scenario_and_model(__doc__, 3)
    sim = StrikeSimulation(scenario, model)
    balls = balls_for(scenario, count=args.count + 1)
    sim.run(balls[0][0], balls[0][1], ball_seed(scenario.random_seed, 0))  # warm-up
    counts = {"fills": 0, "knots": 0, "splines": 0}
    _counted(playback.ReferencePlayback, "fill", counts, "fills")
    _counted(trajectory, "guided_knots", counts, "knots", lambda *a, **k: a[1].shape[0] - 1)
    _counted(trajectory, "joint_spline", counts, "splines")
    walls, plans = [], []
    for i, (ball_id, state) in enumerate(balls[1:], start=1):
        t0 = time.perf_counter()
        sim.run(ball_id, state, ball_seed(scenario.random_seed, i))
        walls.append(time.perf_counter() - t0)
        context = sim.player.strike_context(sim.simulator.get_context())
        plans += sim.strike.record(context).plans
        print(f"bench_kernels: ball {i}/{args.count} {walls[-1]:.2f} s", file=sys.stderr)
    if not plans:
        sys.exit("bench_kernels: no plan in these balls")
    counts = dict(counts)  # (the balls' calls: the timings below call the wrapped functions)
    plan: StrikePlan = plans[-1]
    steps = sim.player.playback.steps
    times = plan.t_start + np.arange(steps) * scenario.simulation.time_step
    drake = plan.spline.to_drake()
    t_ref = _per_call(lambda: [plan.spline.reference(float(t)) for t in times])
    t_ref_drake = _per_call(lambda: [drake.EvalDerivative(float(t), d) for t in times
                                     for d in (0, 1, 2)], 20)
    kin = sim.kin
    q = plan.spline.value(plan.t_hit).ravel()
    p_WP, n_W = kin.forward_kinematics(q).translation(), plan.n_W
    n_iter = 50
    t_dls = _per_call(lambda: kin.refine_dls(q + 0.05, p_WP, n_W, plan.face,
                                             stop_tolerances=(0.0, 0.0), max_iterations=n_iter,
                                             clamp_iterations=0)) / n_iter
    t_dls_drake = _per_call(lambda: (kin.forward_kinematics(q), kin.paddle_jacobian(q)))
    t_knots, q_knots = plan.t_knots, np.array(plan.spline.vector_values(plan.t_knots)).T
    qd0 = plan.spline.EvalDerivative(t_knots[0], 1).ravel()
    qd1 = plan.spline.EvalDerivative(t_knots[-1], 1).ravel()
    t_spline = _per_call(lambda: trajectory.joint_spline(t_knots, q_knots, qd0, qd1))
    t_spline_drake = _per_call(lambda: PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        t_knots, q_knots.T, qd0.reshape(7, 1), qd1.reshape(7, 1)))
    n, wall = args.count, statistics.median(walls)
    rows = [("(a) spline at a stop's plant steps", counts["fills"], t_ref, t_ref_drake),
            ("(b) one refinement iteration (per knot)", counts["knots"], t_dls, t_dls_drake),
            ("(c) joint spline construction", counts["splines"], t_spline, t_spline_drake)]
    print(f"scenario {args.scenario}, {n} balls, wall time per ball median {wall:.3f} s; "
          f"a stop fills {steps} plant steps; a plan has {len(t_knots)} knots; "
          f"face {plan.face.name.lower()}")
    print(f"{'calculation':42s} {'calls/ball':>10s} {'kernel us':>10s} {'Drake us':>10s} "
          f"{'saved ms/ball':>13s} {'of wall':>8s}")
    for label, calls, ours, theirs in rows:
        saved = calls / n * (theirs - ours)
        print(f"{label:42s} {calls / n:10.1f} {ours * 1e6:10.1f} {theirs * 1e6:10.1f} "
              f"{saved * 1e3:13.2f} {saved / wall:8.1%}")


if __name__ == "__main__":
    main()
