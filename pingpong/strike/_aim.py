"""Where a return is aimed: a fixed point, a seeded random point, or a rule (a scenario section).

Every target lies on the opponent's half (y > 0 of the striker's frame W) at least ``margin``
from the table's edges and from the net.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pingpong._validation import Checked, param
from pingpong.ball import TABLE_HALF_LENGTH, TABLE_HALF_WIDTH
from pingpong.exceptions import ScenarioError
from pingpong.robot import Face, RobotDescription

__all__ = ["AIM_KINDS", "AimParams", "aim_against", "aim_target"]

#: ``fixed``: ``planner.landing_target``; ``random``: uniform in the region, from the run's
#: seed; ``forehand``: to the opponent's forehand side; ``away``: to the side of the table away
#: from the opponent's paddle (when it is within 5 cm of the middle: a seeded side).
AIM_KINDS = ("fixed", "random", "forehand", "away")


@dataclasses.dataclass
class AimParams(Checked):
    """The return target's rule (W of the striking robot: the opponent's half is y > 0)."""

    _error = ScenarioError

    kind: str = param("fixed", choices=AIM_KINDS)  # one of AIM_KINDS
    region_min: list[float] = param([-0.5, 0.3], length=2, unit="m")  # (x, y), random
    region_max: list[float] = param([0.5, 1.1], length=2, unit="m")  # (x, y), random
    # m, |x| of the forehand and away targets (y: landing_target's)
    side_x: float = param(0.45, ge=0.0, unit="m")
    # m every target keeps from the table's edges and from the net
    margin: float = param(0.1, ge=0.0, lt=0.5, unit="m")

    def _check_more(self) -> None:
        """side_x and the region inside the opponent's half less the margin, min <= max."""
        x_max, y_lo, y_hi = self._box()
        if not self.side_x <= x_max:
            raise ScenarioError(f"AimParams.side_x: must be in [0, {x_max:.3f}] m (the half's "
                                f"width less the margin), got {self.side_x!r}")
        for name in ("region_min", "region_max"):
            value = getattr(self, name)
            if abs(value[0]) > x_max + 1e-9 or not y_lo - 1e-9 <= value[1] <= y_hi + 1e-9:
                raise ScenarioError(
                    f"AimParams.{name}: must be (x, y) with |x| <= {x_max:.3f} m and {y_lo:.3f} "
                    f"<= y <= {y_hi:.3f} m (the opponent's half less the margin), got {value!r}")
        if any(lo > hi for lo, hi in zip(self.region_min, self.region_max, strict=True)):
            raise ScenarioError(f"AimParams.region_min: must not exceed AimParams.region_max, "
                                f"got {self.region_min!r} and {self.region_max!r}")

    def _box(self) -> tuple[float, float, float]:
        """|x| bound, lowest and highest y [m] of a target."""
        return (TABLE_HALF_WIDTH - self.margin, self.margin, TABLE_HALF_LENGTH - self.margin)


def aim_target(params: AimParams, landing_target: list[float], rng: np.random.Generator,
               opponent_forehand_x_W: float, opponent_paddle_x_W: float) -> np.ndarray:
    """The landing target of one return by the rule of ``params``.

    Args:
        params: The aim section.
        landing_target: The planner's fixed target (x, y, z) [m] (``fixed``; the y of the
            ``forehand`` and ``away`` targets).
        rng: The draws of ``random`` (and of ``away``'s side when the opponent is central).
        opponent_forehand_x_W: The x [m] in W of the opponent's comfortable forehand point.
        opponent_paddle_x_W: The x [m] in W of the opponent's paddle as the return is aimed.

    Returns:
        The target (3,) [m] in W, inside the half's margins.
    """
    x_max, y_lo, y_hi = params._box()
    x, y, z = (float(v) for v in landing_target)
    if params.kind == "random":
        x, y = rng.uniform(params.region_min, params.region_max)
    elif params.kind == "forehand":
        x = math.copysign(params.side_x, opponent_forehand_x_W)
    elif params.kind == "away":
        side = (-math.copysign(1.0, opponent_paddle_x_W) if abs(opponent_paddle_x_W) > 0.05
                else float(rng.choice([-1.0, 1.0])))
        x = side * params.side_x
    return np.array([float(np.clip(x, -x_max, x_max)), float(np.clip(y, y_lo, y_hi)), z])


def aim_against(params: AimParams, landing_target: list[float], rng: np.random.Generator,
                opponent: RobotDescription, opponent_paddle_x: float) -> np.ndarray:
    """`aim_target` against an opponent standing mirrored at the far end (W turned 180 deg).

    Args:
        params: The aim section.
        landing_target: The planner's fixed target (x, y, z) [m].
        rng: The aim's draws.
        opponent: The opponent robot (its comfortable forehand point in its own frame).
        opponent_paddle_x: The x [m] of the opponent's paddle in its own frame.

    Returns:
        The target (3,) [m] in the striker's W.
    """
    return aim_target(params, landing_target, rng, -float(opponent.comfort[Face.FOREHAND][0]),
                      -float(opponent_paddle_x))
