"""Why the balls that are not returned fail, ball by ball, from the diagram's logs.

Each ball of a scenario runs on one `StrikeSimulation` (the seeds of `pingpong evaluate`, so
the outcomes are those of the evaluation's JSON); at the final plan's impact time t_S the
arm's state is read from the logs and the ball is put in one class:

- ``returned``;
- ``no plan: KIND`` (the planner's last reason);
- ``torque``: a joint is more than ``--q-tol`` off its reference at t_S and a commanded
  torque was beyond an effort limit in the ``--window`` before it (the arm lags at its limit);
- ``tracking``: the same lag without a saturated torque;
- ``prediction``: the arm follows its plan, but the ball at t_S is farther than the blade's
  radius from the plan's striking point (the plan in force is off the ball);
- ``hit, not returned`` / ``missed``: none of the above.

One JSON line per ball (its class, the paddle speed planned and reached at t_S or the contact,
the face's error, the joint lag, the share of the swing's samples with a saturated torque),
then the count of each class over all balls and over the reachable ones.

Run:  python tests/benchmarks/diagnose_strikes.py SCENARIO [--scenario-file FILE]
          [--balls STATES.json] [--count N]
e.g.  python tests/benchmarks/diagnose_strikes.py xarm7 --scenario-file
          tests/data/arms/arms.yaml --balls scenarios/data/rallies_subset.json --count 30
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pingpong.evaluation import (  # noqa: E402
    StrikeSimulation,
    ball_seed,
    balls_for,
    load_strike_model,
    reachability,
)
from pingpong.scenario import load_scenario  # noqa: E402


def _at(t: np.ndarray, x: np.ndarray, t0: float) -> np.ndarray:
    """The row of log x (T, n) at time t0 [s] (the last sample at or before it)."""
    return x[max(0, min(int(np.searchsorted(t, t0, side="right")) - 1, len(t) - 1))]


def diagnose(sim: StrikeSimulation, ball_id: str, state: dict, seed: int,
             args: argparse.Namespace) -> dict:
    """Run one ball and classify it (module docstring)."""
    res = sim.run(ball_id, state, seed)
    context = sim.simulator.get_context()
    record = sim.strike.record(sim.player.strike_context(context))
    out = {"id": ball_id, "hit": res.hit, "returned": res.returned,
           "reachable": bool(reachability(state, sim.scenario, sim.robot).reachable)}
    if not record.plans:
        out["class"] = f"no plan: {(res.skipped_reason or '').split(':')[0]}"
        return out
    plan = record.plans[-1]
    slog = sim._logs.state.FindLog(context)
    t, (arm_x, _) = slog.sample_times(), sim.layout.split(slog.data().T)
    ref = sim._logs.reference.FindLog(context).data().T[:, sim.layout.arm]
    cmd = sim._logs.command.FindLog(context).data().T
    t_S = res.t_contact if res.t_contact is not None else plan.t_hit
    q, qd = _at(t, arm_x[:, :7], t_S), _at(t, arm_x[:, 7:14], t_S)
    lag = float(np.max(np.abs(q - _at(t, ref, t_S))))
    over = np.any(np.abs(cmd) > sim._effort * (1.0 + 1e-9), axis=1)
    swing = (t >= plan.t_start) & (t <= t_S)
    late = (t >= t_S - args.window) & (t <= t_S)
    sign = 1.0 if plan.face.value == "forehand" else -1.0
    n_W = sign * sim.kin.forward_kinematics(q).rotation().col(2)
    p_ball = np.array([np.interp(plan.t_hit, res.t_log, res.p_WB_log[:, i]) for i in range(3)])
    off_ball = float(np.linalg.norm(p_ball - plan.p_WS))
    if res.returned:
        kind = "returned"
    elif lag > args.q_tol:
        kind = "torque" if bool(np.any(over[late])) else "tracking"
    elif off_ball > sim.scenario.ball.paddle_radius:
        kind = "prediction"
    else:
        kind = "hit, not returned" if res.hit else "missed"
    out.update({
        "class": kind, "joint_space": bool(plan.joint_space),
        "speed_planned": round(float(np.linalg.norm(plan.v_WP_W)), 3),
        "speed_reached": round(float(np.linalg.norm(sim.kin.paddle_jacobian(q)[3:] @ qd)), 3),
        "face_error_deg": round(float(np.degrees(np.arccos(np.clip(n_W @ plan.n_W, -1, 1)))), 2),
        "joint_lag_rad": round(lag, 4), "ball_off_plan_m": round(off_ball, 4),
        "saturated_share": round(float(np.mean(over[swing])) if swing.any() else 0.0, 3),
        "last_plan_before_s": round(plan.t_hit - plan.t_start, 3)})
    return out


def main() -> None:
    """Parse the arguments, run every ball, print its line and the counts."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--scenario-file", default=None)
    parser.add_argument("--balls", default=None, help="rally-format states replacing the "
                        "scenario's balls")
    parser.add_argument("--count", type=int, default=None)
    parser.add_argument("--q-tol", type=float, default=0.05, help="rad, the joint lag of "
                        "'torque' and 'tracking'")
    parser.add_argument("--window", type=float, default=0.1, help="s before the impact "
                        "where a saturated torque makes a lag 'torque'")
    args = parser.parse_args()
    scenario = (load_scenario(args.scenario, args.scenario_file) if args.scenario_file
                else load_scenario(args.scenario))
    sim = StrikeSimulation(scenario, load_strike_model(scenario))
    counts: dict[str, collections.Counter] = {"all": collections.Counter(),
                                              "reachable": collections.Counter()}
    for index, (ball_id, state) in enumerate(balls_for(scenario, args.balls, args.count)):
        line = diagnose(sim, ball_id, state, ball_seed(scenario.random_seed, index), args)
        print(json.dumps(line), flush=True)
        counts["all"][line["class"]] += 1
        if line["reachable"]:
            counts["reachable"][line["class"]] += 1
    for name, counter in counts.items():
        print(f"{name} ({sum(counter.values())} balls): "
              + ", ".join(f"{k} {v}" for k, v in counter.most_common()))


if __name__ == "__main__":
    main()
