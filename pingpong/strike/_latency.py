"""The loop's latencies after the camera's: planning and actuation (a scenario section)."""

from __future__ import annotations

import dataclasses

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

__all__ = ["PLANNING_MODES", "LatencyParams"]

#: ``fixed``: a plan takes effect ``planning`` s after the capture that produced it (runs stay
#: deterministic); ``measured``: after the wall-clock time the plan took (never less than
#: ``planning``, which is then the time the plan is computed for).
PLANNING_MODES = ("fixed", "measured")


@dataclasses.dataclass
class LatencyParams(Checked):
    """Planning latency and actuation delay (the camera's latency is ``camera.latency``).

    End to end, a capture at time t moves the arm from t + camera.latency + planning +
    actuation on: a plan is computed for that instant (it starts from the reference the arm
    will be following then) and the reference reaches the controller ``actuation`` s after it
    is sent.
    """

    _error = ScenarioError

    planning: float = param(0.0, ge=0.0, le=0.2, unit="s")  # modelled compute time of one plan
    # fixed | measured (PLANNING_MODES)
    planning_mode: str = param("fixed", choices=PLANNING_MODES)
    # s, from the reference sent to the controller receiving it
    actuation: float = param(0.0, ge=0.0, le=0.2, unit="s")
