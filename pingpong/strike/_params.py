"""Strike-planning parameters (each a scenario field, ``planner:`` in a scenario YAML)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from pingpong.exceptions import ScenarioError

__all__ = ["FollowThroughParams", "KnotIkParams", "PlannerParams", "ReturnShootingParams"]


@dataclass
class KnotIkParams:
    """IK of the paddle path's knots (`pingpong.robot.trajectory_ik`)."""

    position_tol: float = 5e-4  # m, blade-centre tolerance of a knot near the impact
    angle_tol: float = 2e-3  # rad, face-normal tolerance of a knot near the impact
    # m, blade-centre tolerance of knots farther than impact_window from the impact.
    approach_position_tol: float = 2e-3
    # rad, face-normal tolerance of those knots: the backswing's normal is free-er, which keeps
    # the DLS on one IK branch where the wrist's pitch limit binds (instead of a full re-solve).
    approach_angle_tol: float = 0.25
    impact_window: float = 0.045  # s, knots this close to the impact use the tight tolerances
    limit_zone: float = 0.3  # rad, a joint this close to a limit is pushed away (null space)
    limit_gain: float = 0.5  # -, fraction of the intrusion into limit_zone removed per iteration
    # -, a plan whose knots need a joint faster than this times its velocity limit (an IK branch
    # jump) is refused; the previous plan, if any, stays in force.
    knot_speed_factor: float = 1.5
    # A first, cheap try of each swing's knots: a refinement that stalls where a joint limit
    # binds goes on this many iterations with that joint held at its limit (instead of handing
    # the knot to Drake's full IK). A swing this try leaves jumping or unreached is solved
    # again without it (the full IK where a refinement stalls). First and rescue plans only
    # (an improving re-plan keeps to the plain refinement). 0: no such try.
    clamp_first: int = 12


@dataclass
class ReturnShootingParams:
    """The planner's (fast) shooting of the return flight (`pingpong.ball.shoot`)."""

    step: float = 0.06  # s, RK4 step of the shooting flights
    max_iterations: int = 8  # Newton iterations per shooting
    fd_step: float = 1e-3  # m/s, forward-difference step of the shooting's Jacobian


@dataclass
class FollowThroughParams:
    """Geometry of the follow-through after the impact (as in the demonstrations)."""

    # -, the blade centre travels this fraction of follow_through * v_WP_W along x and z of W.
    travel: float = 0.3
    pull_back: float = 0.05  # m, and this much toward the robot (-y of W)
    # -, the face normal turns this fraction of the way from n_W back to the ready normal.
    normal_return: float = 0.4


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
    ik: KnotIkParams = field(default_factory=KnotIkParams)  # knot IK tolerances and limits
    shooting: ReturnShootingParams = field(default_factory=ReturnShootingParams)
    follow: FollowThroughParams = field(default_factory=FollowThroughParams)

    def validate(self) -> PlannerParams:
        """Check every field.

        Returns:
            self.

        Raises:
            ScenarioError: Naming the first invalid field, ``planner.<field>`` (nested:
                ``planner.ik.<field>``), and its value.

        """
        target = self.landing_target
        if len(target) != 3:
            raise ScenarioError(f"planner.landing_target: needs 3 numbers, got {target}")
        if not target[1] > 0.0:
            raise ScenarioError("planner.landing_target: must lie on the opponent's half "
                                f"(y > 0), got {target}")
        _positive(self, "planner", skip=("landing_target", "ik", "shooting", "follow"))
        _positive(self.ik, "planner.ik", non_negative=("limit_gain", "clamp_first"))
        _positive(self.shooting, "planner.shooting")
        _positive(self.follow, "planner.follow", non_negative=("travel", "pull_back",
                                                               "normal_return"))
        if self.follow.normal_return > 1.0:
            raise ScenarioError("planner.follow.normal_return: must be <= 1, got "
                                f"{self.follow.normal_return!r}")
        return self


def _positive(obj: object, prefix: str, skip: tuple[str, ...] = (),
              non_negative: tuple[str, ...] = ()) -> None:
    """Raise `ScenarioError` for the first numeric field of ``obj`` not > 0 (or >= 0)."""
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        value = getattr(obj, f.name)
        if f.name in non_negative:
            if not (math.isfinite(value) and value >= 0.0):
                raise ScenarioError(f"{prefix}.{f.name}: must be >= 0, got {value!r}")
        elif not (math.isfinite(value) and value > 0.0):
            raise ScenarioError(f"{prefix}.{f.name}: must be > 0, got {value!r}")
