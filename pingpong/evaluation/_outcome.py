"""A ball's result from the planner's record, the ball's events and the diagram's logs."""

from __future__ import annotations

import logging
import math

import numpy as np

import pingpong.ball as ballmod
from pingpong.robot import ArmKinematics
from pingpong.scenario import Scenario
from pingpong.strike import PlannerRecord, StrikePlan
from sadmp import SADMPError, StyleAdaptiveDMP

from ._results import BallResult

__all__ = ["fill_contact", "fill_planned_path", "landing_after", "result_from_record"]

_LOG = logging.getLogger(__name__)


def result_from_record(record: PlannerRecord, method: str, ball_id: str) -> BallResult:
    """A BallResult with the planner's part filled (plans, the last plan, or why none)."""
    res = BallResult(id=str(ball_id), method=method)
    res.planning_latency_s = list(record.latencies_s)
    res.n_plans = record.n_plans
    plan = record.plans[-1] if record.plans else None
    if plan is None:
        # The last attempt's reason: it used the best estimate.
        res.skipped_reason = record.reason or record.first_plan_reason or (
            "no_estimate: the ball was never tracked moving toward the robot")
    else:
        res.face = plan.face.value
        res.t_hit_planned = plan.t_hit
        res.p_WS_planned = plan.p_WS.tolist()
        res.style_coefficients = np.asarray(plan.style_coefficients).tolist()
    return res


def fill_contact(res: BallResult, scenario: Scenario, contact: ballmod.BallEvent,
                  events: list[ballmod.BallEvent], x_end: np.ndarray, t_end: float) -> None:
    """The contact, the landing after it and whether the ball was returned.

    A contact counts as a hit only after exactly one bounce on the robot's half (y < 0): the
    rules make a touch before it (``volley``) or after a second (``double_bounce``) a fault,
    kept in ``contact_fault`` with its time and point, but neither a hit nor a return.
    """
    res.t_contact = float(contact.t)
    res.p_W_contact = np.asarray(contact.p_WB).tolist()
    res.contact_offset_m = float(np.linalg.norm(contact.offset_P))
    near = sum(1 for e in events if e.kind == "table" and e.t < contact.t and e.p_WB[1] < 0.0)
    if near != 1:
        res.contact_fault = "volley" if near == 0 else "double_bounce"
        return
    res.hit = True
    landing, cleared = landing_after(events, x_end, t_end, scenario, contact.t)
    res.net_cleared = cleared
    if landing is not None:
        res.p_W_landing = landing.tolist()
        res.landing_error_m = float(np.hypot(landing[0] - res.landing_target[0],
                                             landing[1] - res.landing_target[1]))
        res.returned = bool(cleared and 0.0 < landing[1] <= ballmod.TABLE_HALF_LENGTH
                            and abs(landing[0]) <= ballmod.TABLE_HALF_WIDTH)


def landing_after(events: list[ballmod.BallEvent], x_end: np.ndarray, t_end: float,
             scenario: Scenario, t_contact: float) -> tuple[np.ndarray | None, bool]:
    """First table bounce after the contact and whether the ball crossed y = 0 above the net."""
    after = [e for e in events if e.t > t_contact]
    if not any(e.kind in ("table", "net", "floor") for e in after):
        # (Only the first event counts, and the states up to it: the rollout stops there.)
        _, states, more = ballmod.simulate(x_end, scenario.simulation.landing_horizon, 0.002,
                                           scenario.ball, until_event=True)
        after += [ballmod.BallEvent(e.kind, e.t + t_end, e.p_WB) for e in more]
        crossed = bool(np.any(states[:, 1] > 0.0)) or x_end[1] > 0.0
    else:
        crossed = x_end[1] > 0.0
    for e in after:
        if e.kind == "net" or e.kind == "floor":
            return None, False
        if e.kind == "table":
            return np.asarray(e.p_WB), bool(e.p_WB[1] > 0.0 and crossed)
    return None, crossed


def fill_planned_path(res: BallResult, kin: ArmKinematics, model: StyleAdaptiveDMP,
                       plan: StrikePlan, t_ref: np.ndarray, q_ref: np.ndarray,
                       ball_id: str) -> None:
    """The planned paddle path from the swing start and its PCA embedding.

    Args:
        res: The result to fill.
        kin: Kinematics for the paddle positions of the reference.
        model: The strike model (its PDM embeds the path).
        plan: The final plan.
        t_ref: Times of the logged reference, shape (N,) [s].
        q_ref: Logged reference joint angles, shape (N, 7) [rad].
        ball_id: The ball's id (for the log).
    """
    t0 = plan.swing_start[0]
    keep = (t_ref >= t0 - 1e-9) & (t_ref <= plan.t_end + 1e-9)
    t_keep = t_ref[keep]
    p_ref = np.array([kin.forward_kinematics(q).translation() for q in q_ref[keep][::5]])
    t_sub = t_keep[::5]
    # The planned path from the swing start: the executed reference, then the final plan.
    tail = plan.t_knots > (t_sub[-1] if t_sub.size else -math.inf)
    res.p_WP_planned = np.vstack([p_ref.reshape(-1, 3), plan.p_WP_path[tail]])
    t_all = np.concatenate([t_sub, plan.t_knots[tail]])
    upto = t_all <= plan.t_hit + 1e-9
    if np.count_nonzero(upto) >= 4:
        path = (t_all[upto] - t_all[upto][0], res.p_WP_planned[upto])
        try:
            res.pca_embedding = model.pdm_.transform([path])[0].tolist()
        except (SADMPError, ValueError) as err:  # a degenerate path
            _LOG.warning("ball %s: no PCA embedding (%s)", ball_id, err)
