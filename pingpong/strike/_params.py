"""Strike-planning parameters (each a scenario field)."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["PlannerParams"]


@dataclass
class PlannerParams:
    """Strike planning (each a scenario parameter)."""

    landing_target: list[float] = field(default_factory=lambda: [0.0, 0.8, 0.0])  # m, W
    lock_time: float = 0.06  # s before the hit after which the plan is no longer changed
    replan_period: float = 0.02  # s, shortest time between two re-plans
    min_swing_time: float = 0.12  # s, a ball arriving sooner than this after the first plan
    follow_through: float = 0.12  # s of deceleration after the hit
    return_time: float = 0.6  # s to go back to the ready posture after the follow-through
    knot_dt: float = 0.02  # s between IK knots of the paddle path
    dmp_dt: float = 0.002  # s, grid of the DMP rollout
    swing_time: float = 0.45  # s, swing from the ready posture to the impact when time allows
    replan_tolerance: float = 0.005  # m, re-plan only if p_WS moved more (or t_S by this / 1 m/s)
