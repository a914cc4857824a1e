"""Whether a plan in force still serves a new prediction of the ball.

The strike system keeps the swing in force (`keeps`) while the new prediction is inside the
lock window or near the plan's striking point and time; the planner tries harder for a ball
the plan in force does not meet (`misses_ball`).
"""

from __future__ import annotations

import numpy as np

from pingpong.perception import StrikePrediction

from ._params import PlannerParams
from ._plan import StrikePlan

__all__ = ["keeps", "misses_ball"]


def misses_ball(plan: StrikePlan | None, pred: StrikePrediction, paddle_radius: float) -> bool:
    """Whether the plan in force misses the predicted ball (none in force: it misses).

    It misses when the ball, at the plan's impact time (its flight near t_S taken as
    straight), lies farther than the blade's radius [m] from the plan's striking point.
    """
    if plan is None:
        return True
    p_ball = pred.p_WS + pred.v_in * (plan.t_hit - pred.t_S)
    return float(np.linalg.norm(p_ball - plan.p_WS)) > paddle_radius


def keeps(plan: StrikePlan, pred: StrikePrediction, t_plan: float, p: PlannerParams) -> bool:
    """Whether the swing in force stays for a new prediction, made for t_plan [s].

    It stays when the prediction is within ``replan_tolerance`` of the plan's striking point
    and time, or puts the impact inside the lock window (less than ``lock_time`` after
    t_plan).
    """
    return bool(pred.t_S - t_plan < p.lock_time or (
        np.linalg.norm(pred.p_WS - plan.p_WS) < p.replan_tolerance
        and abs(pred.t_S - plan.t_hit) < p.replan_tolerance))
