"""The strike system's joint reference: the planning state's, in the plant's coordinates.

The planning state picks the plan in effect (a pending plan once due, the previous ball's plan
before this one swings: `PlanningState.reference`), the plan its piece (hold, swing spline,
return quintic, ready: `StrikePlan.reference`), the stepping base its axes' pieces, and the
layout scatters arm, base and lean into the plant's [q, v, v-dot] (`RobotLayout.compose`).
At each stop of the loop the reference playback asks for the plant steps to come (about nine
at 150 Hz captures and a 1 ms step).

It runs in Python. At 093967b, which had both, a stop's nine steps took 107 us of CPU time
here and 23 us in the compiled evaluation this replaces (its packing included): about 11 ms
of a rally ball's 0.37 s of CPU time (130 stops), under 5 % of a ball.
"""

from __future__ import annotations

import numpy as np

from pingpong.robot import RobotLayout

from ._system_state import PlanningState

__all__ = ["PlanReference"]


class PlanReference:
    """The plant reference of planning states.

    Holds the last value, keyed by the (immutable) planning state's identity and the time
    (Drake asks again at the same time and state).

    Args:
        ready: The arm's ready posture at rest (21,) [rad, rad/s, rad/s^2].
        layout: The plant's layout (None: the arm's own reference (21,)).
        actuation: The actuation delay [s]: the reference at t is the plan's at t + actuation.
    """

    def __init__(self, ready: np.ndarray, layout: RobotLayout | None, actuation: float) -> None:
        self.ready, self.layout, self.actuation = ready, layout, actuation
        self.ready_out = ready if layout is None else layout.compose(ready, None)
        self._last: tuple[float, PlanningState, np.ndarray] | None = None

    def __call__(self, planning: PlanningState, t: float) -> np.ndarray:
        """The reference [q, v, v-dot] (3 n,) (or (21,) without a layout) at time t [s]."""
        last = self._last
        if last is not None and last[0] == t and last[1] is planning:
            return last[2]
        if planning.plan is None and planning.hold is None and planning.pending is None:
            value = self.ready_out
        else:
            arm, base = planning.reference(t + self.actuation, self.ready)
            value = arm if self.layout is None else self.layout.compose(arm, base)
        self._last = (t, planning, value)
        return value

    def many(self, planning: PlanningState, times: np.ndarray) -> np.ndarray:
        """The references at each of ``times`` (K,) [s], shape (K, 3 n)."""
        return np.array([self(planning, float(t)) for t in times]).reshape(
            len(times), self.ready_out.size)

    def arm_and_base(self, planning: PlanningState, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The arm's (21,) and the base's (6,) or, with a lean, (9,) references at t [s].

        `PlanningState.reference` at the plans' own time (no actuation delay added).
        """
        return planning.reference(t, self.ready)
