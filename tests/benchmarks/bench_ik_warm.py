"""Benchmark: Drake's full IK against a warm-started damped least squares on the same poses.

Each call of the full IK (`ArmKinematics.solve_pose`, SNOPT, then polished) over ``--count``
balls of a scenario is followed by the refinement (`ArmKinematics.refine_dls`) from the same
seed to the same target, with many more iterations than the planner's (``--iterations``, of
them ``--clamped`` holding the joints at a limit): would a warm-started differential IK give
the full IK's poses? Prints how many calls it converges in (within the joint limits, clear of
the table and torso) and how far its pose lies from the full IK's (the largest joint
difference). The refinement runs after each full IK and changes no result of the run.

Run:  python tests/benchmarks/bench_ik_warm.py [--scenario rally] [--count 10]
          [--iterations 200] [--clamped 50]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import pingpong.robot._kinematics as kinematics_module  # noqa: E402
from pingpong.evaluation import balls_for, evaluate, load_strike_model  # noqa: E402
from pingpong.scenario import load_scenario  # noqa: E402


def main() -> None:
    """Run the balls with the comparison wrapped around the full IK; print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--count", type=int, default=10)
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--clamped", type=int, default=50)
    args = parser.parse_args()
    solve_pose = kinematics_module.ArmKinematics.solve_pose
    gaps: list[float | None] = []  # per solved call: the largest joint gap [rad], None: no DLS
    failed = [0]

    def compared(kin, p_WP, n_W, face, q_seed=None, q_previous=None, knot_index=0,
                 tolerances=None, max_seeds=None):
        try:
            q = solve_pose(kin, p_WP, n_W, face, q_seed, q_previous, knot_index, tolerances,
                           max_seeds)
        except Exception:
            failed[0] += 1
            raise
        polish = kin.options.dls_polish
        stop = None if tolerances is None else (polish * tolerances[0], polish * tolerances[1])
        q_dls, ok = kin.refine_dls(kin.posture if q_seed is None else q_seed, p_WP, n_W, face,
                                   stop_tolerances=stop, max_iterations=args.iterations,
                                   clamp_iterations=args.clamped)
        gaps.append(float(np.max(np.abs(q_dls - q))) if ok and kin.is_clear(q_dls) else None)
        return q

    kinematics_module.ArmKinematics.solve_pose = compared
    scenario = load_scenario(args.scenario)
    evaluate(scenario, balls_for(scenario, count=args.count), jobs=1, progress=False,
             scenario_name=args.scenario, model=load_strike_model(scenario))
    found = np.degrees([g for g in gaps if g is not None])
    print(f"{len(gaps) + failed[0]} full IK calls over {args.count} {args.scenario} balls, "
          f"{len(gaps)} solved; the refinement from the same seed ({args.iterations} "
          f"iterations, {args.clamped} clamped) converges in {len(found)}")
    if found.size:
        print(f"its pose against the full IK's, the largest joint difference: median "
              f"{np.median(found):.2f} deg, smallest {found.min():.3f} deg; within 0.01 deg: "
              f"{int((found < 0.01).sum())}, within 1 deg: {int((found < 1.0).sum())}")


if __name__ == "__main__":
    main()
