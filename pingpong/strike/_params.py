"""Strike-planning parameters (each a scenario field, ``planner:`` in a scenario YAML)."""

from __future__ import annotations

from dataclasses import dataclass, field

from pingpong._validation import Bound, Checked, param
from pingpong.ball import TABLE_HALF_LENGTH, TABLE_HALF_WIDTH
from pingpong.exceptions import ScenarioError

__all__ = ["FollowThroughParams", "KnotIkParams", "PlannerParams", "ReturnShootingParams"]


@dataclass
class KnotIkParams(Checked):
    """IK of the paddle path's knots (`pingpong.robot.trajectory_ik`)."""

    _error = ScenarioError

    # m, blade-centre tolerance of a knot near the impact
    position_tol: float = param(5e-4, gt=0.0, unit="m")
    # rad, face-normal tolerance of a knot near the impact
    angle_tol: float = param(2e-3, gt=0.0, unit="rad")
    # m, blade-centre tolerance of knots farther than impact_window from the impact.
    approach_position_tol: float = param(2e-3, gt=0.0, unit="m")
    # rad, face-normal tolerance of those knots: the backswing's normal is free-er, which keeps
    # the DLS on one IK branch where the wrist's pitch limit binds (instead of a full re-solve).
    approach_angle_tol: float = param(0.25, gt=0.0, unit="rad")
    # s, knots this close to the impact use the tight tolerances
    impact_window: float = param(0.045, gt=0.0, unit="s")
    # rad, a joint this close to a limit is pushed away (null space)
    limit_zone: float = param(0.3, gt=0.0, unit="rad")
    # -, fraction of the intrusion into limit_zone removed per iteration
    limit_gain: float = param(0.5, ge=0.0)
    # -, a plan whose knots need a joint faster than this times its velocity limit (an IK branch
    # jump) is refused; the previous plan, if any, stays in force.
    knot_speed_factor: float = param(1.5, gt=0.0)
    # A first, cheap try of each swing's knots: a refinement that stalls where a joint limit
    # binds goes on this many iterations with that joint held at its limit (instead of handing
    # the knot to Drake's full IK). A swing this try leaves jumping or unreached is solved
    # again without it (the full IK where a refinement stalls). First and rescue plans only
    # (an improving re-plan keeps to the plain refinement). 0: no such try.
    clamp_first: int = param(12, ge=0)


@dataclass
class ReturnShootingParams(Checked):
    """The planner's (fast) shooting of the return flight (`pingpong.ball.shoot`)."""

    _error = ScenarioError

    step: float = param(0.06, gt=0.0, unit="s")  # s, RK4 step of the shooting flights
    max_iterations: int = param(8, gt=0)  # Newton iterations per shooting
    # m/s, forward-difference step of the shooting's Jacobian
    fd_step: float = param(1e-3, gt=0.0, unit="m/s")


@dataclass
class FollowThroughParams(Checked):
    """Geometry of the follow-through after the impact (as in the demonstrations)."""

    _error = ScenarioError

    # -, the blade centre travels this fraction of follow_through * v_WP_W along x and z of W.
    travel: float = param(0.3, ge=0.0)
    pull_back: float = param(0.05, ge=0.0, unit="m")  # m, and this much toward the robot (-y of W)
    # -, the face normal turns this fraction of the way from n_W back to the ready normal.
    normal_return: float = param(0.4, ge=0.0, le=1.0)


@dataclass
class PlannerParams(Checked):
    """Strike planning (each a scenario parameter)."""

    _error = ScenarioError

    landing_target: list[float] = param(  # m, W
        [0.0, 0.8, 0.0], length=3, unit="m",
        parts=(Bound.of(ge=-TABLE_HALF_WIDTH, le=TABLE_HALF_WIDTH),
               Bound.of(gt=0.0, le=TABLE_HALF_LENGTH), Bound.of(ge=-1.0, le=1.0)),
        note=f" (on the opponent's half of the table: |x| <= {TABLE_HALF_WIDTH} m, "
             f"0 < y <= {TABLE_HALF_LENGTH} m)")
    # s before the hit after which the plan is no longer changed
    lock_time: float = param(0.06, ge=0.0, le=1.0, unit="s")
    replan_period: float = param(0.02, gt=0.0, le=1.0, unit="s")  # shortest time between re-plans
    # s, a ball arriving sooner than this after the first plan
    min_swing_time: float = param(0.12, gt=0.0, le=2.0, unit="s")
    follow_through: float = param(0.12, gt=0.0, le=2.0, unit="s")  # of deceleration after the hit
    # s to go back to the ready posture after the follow-through
    return_time: float = param(0.6, gt=0.0, le=5.0, unit="s")
    knot_dt: float = param(0.02, gt=0.0, le=0.1, unit="s")  # between IK knots of the paddle path
    dmp_dt: float = param(0.002, gt=0.0, le=0.01, unit="s")  # grid of the DMP rollout
    # s, swing from the ready posture to the impact when time allows
    swing_time: float = param(0.45, gt=0.0, le=2.0, unit="s")
    # m, re-plan only if p_WS moved more (or t_S by this / 1 m/s)
    replan_tolerance: float = param(0.005, ge=0.0, le=1.0, unit="m")
    ik: KnotIkParams = field(default_factory=KnotIkParams)  # knot IK tolerances and limits
    shooting: ReturnShootingParams = field(default_factory=ReturnShootingParams)
    follow: FollowThroughParams = field(default_factory=FollowThroughParams)
