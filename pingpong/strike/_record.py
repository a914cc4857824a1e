"""What the planner did during one ball: the immutable record a `StrikeSystem` keeps."""

from __future__ import annotations

import dataclasses

import numpy as np

from pingpong._immutable import Immutable
from pingpong.perception import StrikePrediction

from ._plan import StrikePlan

__all__ = ["PlannerRecord"]


@dataclasses.dataclass(frozen=True)
class PlannerRecord(Immutable):
    """What the planner did during one ball (immutable; the system stores a new one on change).

    Attributes:
        latencies_s: Wall-clock time of each plan, estimate to joint spline [s].
        n_plans: Plans made (accepted plans).
        reason: The last reason no plan was made (None once a plan exists and no attempt
            failed after it).
        first_plan_reason: The reason of the first failed attempt before any plan, or None.
        plans: Every accepted plan, in order.
        predictions: (time [s], prediction) of every prediction made.
        last_estimate: (time [s], ball estimate (9,)) behind the last prediction, or None.
        postures_s: Wall-clock time of each attempt that solved only an impact posture, the
            plan following at the next attempt (`pingpong.strike.PlanOutcome.posture`) [s].

    """

    latencies_s: tuple[float, ...] = ()
    n_plans: int = 0
    reason: str | None = None
    first_plan_reason: str | None = None
    plans: tuple[StrikePlan, ...] = ()
    predictions: tuple[tuple[float, StrikePrediction], ...] = ()
    last_estimate: tuple[float, np.ndarray] | None = None
    postures_s: tuple[float, ...] = ()

    def failed(self, reason: str | None) -> PlannerRecord:
        """This record after an attempt that made no plan, for ``reason``."""
        first = self.first_plan_reason
        if self.n_plans == 0 and first is None:
            first = reason
        return self.replaced(reason=reason, first_plan_reason=first)

    def predicted(self, t: float, pred: StrikePrediction, t_est: float,
                  x_est: np.ndarray) -> PlannerRecord:
        """This record after a prediction at time t [s] from the estimate x_est (9,) at t_est."""
        return self.replaced(predictions=(*self.predictions, (t, pred)),
                             last_estimate=(t_est, x_est))

    def posture_solved(self, latency_s: float) -> PlannerRecord:
        """This record after an attempt that solved only an impact posture in ``latency_s``."""
        return self.replaced(postures_s=(*self.postures_s, latency_s))

    def planned(self, plan: StrikePlan, latency_s: float) -> PlannerRecord:
        """This record after an accepted plan that took ``latency_s`` [s]."""
        return self.replaced(latencies_s=(*self.latencies_s, latency_s),
                             n_plans=self.n_plans + 1, plans=(*self.plans, plan), reason=None)


