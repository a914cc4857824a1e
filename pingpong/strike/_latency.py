"""The loop's latencies after the camera's: planning and actuation (a scenario section)."""

from __future__ import annotations

import dataclasses
import math

from pingpong.exceptions import ScenarioError

__all__ = ["PLANNING_MODES", "LatencyParams"]

#: ``fixed``: a plan takes effect ``planning`` s after the capture that produced it (runs stay
#: deterministic); ``measured``: after the wall-clock time the plan took (never less than
#: ``planning``, which is then the time the plan is computed for).
PLANNING_MODES = ("fixed", "measured")


@dataclasses.dataclass
class LatencyParams:
    """Planning latency and actuation delay (the camera's latency is ``camera.latency``).

    End to end, a capture at time t moves the arm from t + camera.latency + planning +
    actuation on: a plan is computed for that instant (it starts from the reference the arm
    will be following then) and the reference reaches the controller ``actuation`` s after it
    is sent.
    """

    planning: float = 0.0  # s, modelled compute time of one plan
    planning_mode: str = "fixed"  # fixed | measured (PLANNING_MODES)
    actuation: float = 0.0  # s, from the reference sent to the controller receiving it

    def validate(self) -> LatencyParams:
        """Check every field; ScenarioError names ``latency.<field>`` and its value."""
        for name in ("planning", "actuation"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and 0.0 <= value <= 0.2):
                raise ScenarioError(f"latency.{name}: must be in [0, 0.2] s, got {value!r}")
        if self.planning_mode not in PLANNING_MODES:
            raise ScenarioError(f"latency.planning_mode: must be one of {PLANNING_MODES}, got "
                                f"{self.planning_mode!r}")
        return self
