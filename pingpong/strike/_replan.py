"""Whether a plan in force still serves a new prediction of the ball.

The strike system keeps the swing in force (`keeps`) while the new prediction is inside the
lock window, or near the plan's striking point and time and returned by the plan near the
target; the planner tries harder for a ball the plan in force does not meet (`misses_ball`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from pingpong.perception import StrikePrediction

from ._plan import StrikePlan
from ._requirement import return_landing

if TYPE_CHECKING:
    from ._planner import StrikePlanner

__all__ = ["keeps", "landing_miss", "misses_ball"]


def misses_ball(plan: StrikePlan | None, pred: StrikePrediction, paddle_radius: float) -> bool:
    """Whether the plan in force misses the predicted ball (none in force: it misses).

    It misses when the ball, at the plan's impact time (its flight near t_S taken as
    straight), lies farther than the blade's radius [m] from the plan's striking point.
    """
    if plan is None:
        return True
    p_ball = pred.p_WS + pred.v_in * (plan.t_hit - pred.t_S)
    return float(np.linalg.norm(p_ball - plan.p_WS)) > paddle_radius


def landing_miss(planner: StrikePlanner, plan: StrikePlan, pred: StrikePrediction,
                 target: np.ndarray | None) -> float:
    """How far from the target [m] (x, y) the plan in force returns the predicted ball.

    The plan's face normal and commanded velocity at its impact strike the predicted ball at
    its striking point (`return_landing`); ``target`` (3,) [m] in W (None: the planner's
    ``landing_target``). Infinite where the return does not land.
    """
    target = planner.params.landing_target if target is None else target
    p_land = return_landing(pred.p_WS, pred.v_in, pred.w_in, plan.n_W, plan.v_WP_W,
                            planner.ball_params, planner.striking, planner.params.shooting)
    miss = float(np.hypot(p_land[0] - target[0], p_land[1] - target[1]))
    return miss if math.isfinite(miss) else math.inf


def keeps(plan: StrikePlan, pred: StrikePrediction, t_plan: float, planner: StrikePlanner,
          target: np.ndarray | None) -> bool:
    """Whether the swing in force stays for a new prediction, made for t_plan [s].

    It stays when the prediction puts the impact inside the lock window (less than
    ``lock_time`` after t_plan), or is within ``replan_tolerance`` of the plan's striking
    point and time and the plan returns the predicted ball within ``replan_landing`` of the
    target (``planner.landing_miss``, computed only then).
    """
    p = planner.params
    if pred.t_S - t_plan < p.lock_time:
        return True
    near = (np.linalg.norm(pred.p_WS - plan.p_WS) < p.replan_tolerance
            and abs(pred.t_S - plan.t_hit) < p.replan_tolerance)
    return bool(near and planner.landing_miss(plan, pred, target) <= p.replan_landing)
