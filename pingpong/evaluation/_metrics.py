"""Per-ball metrics, the reachable criterion, and the evaluation summary (contract 3).

Reachable (stated once, geometric, on the TRUE flight without the robot — it does not look at
what the robot did): flying the initial state with the ball model of ``pingpong.ball``
(``advance``, 1 ms steps, up to ``simulation.max_time`` seconds), the ball

1. bounces exactly once on the robot's half of the table (y < 0) before step 2 — bounces on
   the opponent's half (a serve) are allowed, a net or floor stop is not;
2. then crosses the hitting plane y = ``predictor.y_strike`` moving toward the robot, at a time
   t_cross <= ``simulation.max_time`` (the simulated time budget of one ball);
3. at a crossing point inside the robot's striking box on that plane: the lateral and height
   ranges of its ``RobotDescription.workspace`` (``pingpong.robot``; the humanoid's: x from
   −0.40 to 0.80 m, ball centre 0.08 to 0.60 m above the table) — where an IK sweep of
   the arm on the hitting plane reaches a paddle normal toward +y with one of its faces. The
   criterion is the robot's reach, not the paper's striking region: a box around the paper's
   five points alone (|x − 0.115| ≤ 0.35 m) covers only the easy centre of the table and
   would count 38 of the first 100 rally balls where the arm can reach 68.

With ``predictor.strike_point: flight`` the criterion is the robot's reach on the flight
instead: `pingpong.strike.choose_strike_point` on the true initial state (true spin) finds a
point of the post-bounce flight that the robot reaches — base included, moving from rest at its
nominal stance after ``_FIRST_ESTIMATE`` plus its reaction time — with either face, within
``simulation.max_time``. Its reasons: ``no_bounce``, ``double_bounce``, ``late``, ``wide``,
``deep``, ``high``, ``low``.

A ball is legal when its true flight bounces on the robot's half (y < 0) before anything
stops it (a serve bounces on the server's half first). Rates are reported over all balls and,
beside them, over the legal and the reachable subsets.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from pingpong.ball import BallEvent, advance, state_from_record
from pingpong.robot import Face, RobotDescription, StrikingWorkspace, describe_robot, humanoid
from pingpong.scenario import Scenario
from pingpong.strike import choose_strike_point

from ._results import BallResult

__all__ = [
    "Reachability",
    "json_vector",
    "ball_metrics",
    "reachability",
    "summarize",
]

_REACH_DT = 0.001  # s, output step of the true flight
_FIRST_ESTIMATE = 0.05  # s from the ball's first state to the robot's first prediction


@dataclass
class Reachability:
    """The reachable criterion of one ball (module docstring).

    Attributes:
        reachable: All three conditions hold.
        reason: "ok" or the first condition that failed.
        t_cross: Time of the hitting-plane crossing after the bounce, s (None: none).
        p_W_cross: Ball centre at that crossing, (3,) m in W (None: none).
        t_bounce: Time of the bounce on the robot's half, s (None: none).
    """

    reachable: bool
    reason: str
    t_cross: float | None = None
    p_W_cross: list[float] | None = None
    t_bounce: float | None = None
    legal: bool = True


def _legal(state: dict, scenario: Scenario) -> bool:
    """The true flight bounces on the robot's half before a net, floor or the time limit."""
    params = scenario.ball
    h = min(_REACH_DT * 5, params.max_substep)
    X = state_from_record(state, scenario.ball)[None].copy()
    alive = np.ones(1, dtype=bool)
    events: list[BallEvent] = []
    for i in range(int(round(scenario.simulation.max_time / h))):
        X = advance(X, h, params, alive, t0=i * h, events=events)
        for e in events:
            if e.kind in ("net", "floor"):
                return False
            if e.kind == "table" and e.p_WB[1] < 0.0:
                return True
        if not alive[0]:
            break
    return False


def _flight_reachability(state: dict, scenario: Scenario, robot: RobotDescription,
                         legal: bool) -> Reachability:
    """The robot-based criterion of ``strike_point: flight`` (module docstring)."""
    choice = choose_strike_point(
        state_from_record(state, scenario.ball), 0.0, False, robot, (Face.FOREHAND, Face.BACKHAND),
        np.zeros(4), scenario.ball, scenario.predictor, scenario.planner.min_swing_time,
        t_base_free=_FIRST_ESTIMATE + robot.reaction_time)
    if isinstance(choice, str):
        return Reachability(False, choice, legal=legal)
    if choice.t > scenario.simulation.max_time:
        return Reachability(False, "late", choice.t, choice.p_WS.tolist(), legal=legal)
    return Reachability(True, "ok", choice.t, choice.p_WS.tolist(), legal=legal)


def reachability(state: dict, scenario: Scenario,
                 workspace: StrikingWorkspace | RobotDescription | None = None) -> Reachability:
    """Evaluate the reachable criterion on the true flight of ``state``.

    Args:
        state: Initial ball state (rally-file record, frame W).
        scenario: Supplies ``ball``, ``predictor`` and ``simulation.max_time``.
        workspace: The robot (or only its striking box, for the plane criterion); default:
            the scenario's robot.

    Returns:
        The criterion's outcome.
    """
    if workspace is None:
        workspace = describe_robot(scenario.robot)
    legal = _legal(state, scenario)
    if scenario.predictor.strike_point == "flight":
        if not isinstance(workspace, RobotDescription):
            raise TypeError("the flight criterion needs the robot, not only its box")
        return _flight_reachability(state, scenario, workspace, legal)
    box = workspace.workspace if isinstance(workspace, RobotDescription) else workspace
    result = _plane_reachability(state, scenario, box)
    result.legal = legal
    return result


def _plane_reachability(state: dict, scenario: Scenario,
                        box: StrikingWorkspace) -> Reachability:
    """The criterion of ``strike_point: plane`` (module docstring)."""
    y_S = scenario.predictor.y_strike
    params = scenario.ball
    h = min(_REACH_DT, params.max_substep)
    n_steps = int(round(scenario.simulation.max_time / h))
    X = state_from_record(state, scenario.ball)[None].copy()
    alive = np.ones(1, dtype=bool)
    events: list[BallEvent] = []
    t_cross = None
    for i in range(n_steps):
        X_next = advance(X, h, params, alive, t0=i * h, events=events)
        if X[0, 1] > y_S >= X_next[0, 1] and X_next[0, 4] < 0.0:
            frac = (X[0, 1] - y_S) / (X[0, 1] - X_next[0, 1])
            t_cross = (i + frac) * h
            p_W_cross = X[0, 0:3] + frac * (X_next[0, 0:3] - X[0, 0:3])
            break
        X = X_next
        if not alive[0]:
            break
    if t_cross is None:
        stop = next((e.kind for e in events if e.kind in ("net", "floor")), None)
        return Reachability(False, f"stopped by the {stop}" if stop else "never crosses plane")
    before = [e for e in events if e.t <= t_cross]
    if any(e.kind in ("net", "floor") for e in before):
        return Reachability(False, "stopped before the plane", t_cross, p_W_cross.tolist())
    ours = [e for e in before if e.kind == "table" and e.p_WB[1] < 0.0]
    t_bounce = ours[0].t if ours else None
    result = Reachability(False, "", t_cross, p_W_cross.tolist(), t_bounce)
    if len(ours) != 1:
        result.reason = f"{len(ours)} bounces on the robot's half before the plane"
    elif abs(p_W_cross[0] - box.x_centre) > box.half_width:
        result.reason = f"crosses outside the box at x = {p_W_cross[0]:.3f} m"
    elif not box.z_W[0] <= p_W_cross[2] <= box.z_W[1]:
        result.reason = f"crosses outside the box at z = {p_W_cross[2]:.3f} m"
    else:
        result.reachable, result.reason = True, "ok"
    return result


def _num(value: float | None, digits: int = 6) -> float | None:
    """A JSON-safe number: None for None/NaN/inf, else rounded."""
    if value is None or not math.isfinite(value):
        return None
    return round(float(value), digits)


def json_vector(value: list[float] | np.ndarray | None) -> list[float] | None:
    """A JSON-safe vector (rounded to 0.1 mm), None if absent or not finite."""
    if value is None:
        return None
    out = [float(v) for v in value]
    return [round(v, 5) for v in out] if all(math.isfinite(v) for v in out) else None


def _median(values: list[float]) -> float | None:
    """Median of finite values, None if there are none."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(finite)) if finite else None


def ball_metrics(result: BallResult, reach: Reachability, wall_time_s: float) -> dict:
    """The JSON record of one ball (contract 3 keys first).

    Args:
        result: What the simulation produced.
        reach: The reachable criterion on its true flight.
        wall_time_s: Wall-clock time of the ball's simulation, s.

    Returns:
        Dict of JSON-safe values (None where a value does not apply).
    """
    timing = None
    if result.hit and result.t_contact is not None and result.t_hit_planned is not None:
        timing = abs(result.t_contact - result.t_hit_planned)
    return {
        "id": result.id,
        "reachable": bool(reach.reachable),
        "hit": bool(result.hit),
        "contact_fault": result.contact_fault,
        "returned": bool(result.returned),
        "landing_error_m": _num(result.landing_error_m),
        "reachable_reason": reach.reason,
        "legal": bool(reach.legal),
        "method": result.method,
        "skipped_reason": result.skipped_reason,
        "face": result.face,
        "net_cleared": bool(result.net_cleared),
        "contact_offset_m": _num(result.contact_offset_m),
        "timing_error_s": _num(timing),
        "t_contact_s": _num(result.t_contact),
        "t_hit_planned_s": _num(result.t_hit_planned),
        "t_cross_true_s": _num(reach.t_cross),
        "p_W_cross_true": json_vector(reach.p_W_cross),
        "p_WS_planned": json_vector(result.p_WS_planned),
        "p_W_contact": json_vector(result.p_W_contact),
        "p_W_landing": json_vector(result.p_W_landing),
        "landing_target": json_vector(result.landing_target),
        "planning_latency_median_s": _num(_median(list(result.planning_latency_s))),
        "n_plans": int(result.n_plans),
        "peak_torque_ratio": _num(result.peak_torque_ratio, 4),
        "torque_over_limit": bool(result.torque_over_limit),
        "pca_embedding": json_vector(result.pca_embedding),
        "stance": json_vector(result.stance),
        "base_travel_m": _num(result.base_travel_m),
        "peak_base_speed": _num(result.peak_base_speed),
        "lean_deg": _num(result.lean_deg, 2),
        "camera_dropouts": int(result.camera_dropouts),
        "samples_gated": int(result.samples_gated),
        "wall_time_s": _num(wall_time_s, 4),
    }


def _rate(flags: list[bool]) -> float | None:
    """Fraction of true flags, None for an empty list."""
    return float(np.mean(flags)) if flags else None


def summarize(
    records: list[dict],
    results: list[BallResult],
    *,
    scenario_name: str,
    method: str,
    seed: int,
    jobs: int,
    wall_time_s: float,
    robot: RobotDescription | None = None,
    strike_point: str = "plane",
) -> dict:
    """The summary of an evaluation (contract 3: rates over all balls, reachable beside them).

    Args:
        records: Per-ball records from :func:`ball_metrics`, in ball order.
        results: The matching simulation results (for the planning latencies of every plan).
        scenario_name: Name of the scenario.
        method: Strike method evaluated.
        seed: The scenario's random seed.
        jobs: Worker processes used.
        wall_time_s: Wall-clock time of the whole evaluation, s.
        robot: The robot (for the criterion's text; the humanoid if None).
        strike_point: The scenario's ``predictor.strike_point``.

    Returns:
        Dict of JSON-safe values.
    """
    n = len(records)
    reach = [r for r in records if r["reachable"]]
    legal = [r for r in records if r.get("legal", True)]
    reasons: dict[str, int] = {}
    for r in legal:
        if not r["reachable"]:
            key = r["reachable_reason"].split(" at ")[0]
            reasons[key] = reasons.get(key, 0) + 1
    returned = [r for r in records if r["returned"]]
    latencies = [s for res in results for s in res.planning_latency_s]
    criterion = (
        "one bounce on the robot's half, then crossing y = y_strike within max_time at "
        f"{humanoid().workspace.describe()} (true flight, no robot)" if robot is None or
        robot.stepping is None and strike_point == "plane" else
        f"a point of the post-bounce flight that {robot.name} reaches, base included, within "
        "max_time (true flight)")
    if robot is not None and strike_point == "plane":
        criterion = criterion.replace(humanoid().workspace.describe(),
                                      robot.workspace.describe())
    return {
        "balls": n,
        "reachable": len(reach),
        "hit_rate": _num(_rate([r["hit"] for r in records])),
        "return_rate": _num(_rate([r["returned"] for r in records])),
        "landing_error_median_m": _num(_median([r["landing_error_m"] for r in returned])),
        "legal": len(legal),
        "hit_rate_legal": _num(_rate([r["hit"] for r in legal])),
        "return_rate_legal": _num(_rate([r["returned"] for r in legal])),
        "unreachable_legal_rate": _num(_rate([not r["reachable"] for r in legal])),
        "unreachable_reasons": dict(sorted(reasons.items())),
        "hit_rate_reachable": _num(_rate([r["hit"] for r in reach])),
        "return_rate_reachable": _num(_rate([r["returned"] for r in reach])),
        "hits": sum(r["hit"] for r in records),
        "returns": len(returned),
        "hits_reachable": sum(r["hit"] for r in reach),
        "returns_reachable": sum(r["returned"] for r in reach),
        "swung": sum(r["skipped_reason"] is None for r in records),
        "contact_offset_median_m": _num(_median([r["contact_offset_m"] for r in records
                                                 if r["hit"]])),
        "contact_faults": dict(sorted(Counter(r["contact_fault"] for r in records
                                              if r["contact_fault"]).items())),
        "timing_error_median_s": _num(_median([r["timing_error_s"] for r in records])),
        "planning_latency_median_s": _num(_median(latencies)),
        "planning_latency_p95_s": _num(float(np.percentile(latencies, 95)) if latencies
                                       else None),
        "torque_over_limit_rate": _num(_rate([r["torque_over_limit"] for r in records])),
        "peak_torque_ratio_max": _num(max((r["peak_torque_ratio"] or 0.0 for r in records),
                                          default=None), 4),
        "camera_dropouts": sum(r.get("camera_dropouts", 0) for r in records),
        "samples_gated": sum(r.get("samples_gated", 0) for r in records),
        "time_per_ball_s": _num(_median([r["wall_time_s"] for r in records]), 4),
        "wall_time_s": _num(wall_time_s, 3),
        "method": method,
        "scenario": scenario_name,
        "seed": int(seed),
        "jobs": int(jobs),
        "reachable_criterion": criterion,
    }
