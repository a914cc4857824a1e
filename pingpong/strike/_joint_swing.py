"""A swing in joint space: the least joint motion to the impact, for an arm too slow for paths.

The planner's swing follows the strike method's paddle path (a DMP of the demonstrations, with
its backswing) in the time the ball leaves. An arm whose joints cannot follow the designed
strokes (`pingpong.robot.stroke_time_scale` > 1: the Panda, the xArm) then needs a joint
faster than ``knot_speed_factor`` times its limit somewhere on that path (``ik_jump``). The
swing here asks the least of its joints:

- the return is the one of the slowest paddle among the landing target and the same x at
  the shorter depths ``SLOW_ARM_TARGET_Y`` (`slowest_return`);
- the impact posture is moved along the IK's null space (the blade centre and face normal
  held; `slow_posture`) toward the current posture, weighting each joint by its velocity
  limit, which shortens the joint that limits the swing's time;
- the joint velocity at the impact is the one of least limit-weighted norm that gives the
  blade the return's velocity v_WP_W (the face's roll about its normal left free, as the
  IK leaves it; `impact_joint_velocity`);
- from the current reference now, each joint follows a trapezoidal velocity profile (a
  quarter of the time to change speed at each end) to the impact posture at t_S, arriving at
  that velocity; the follow-through brakes each joint to rest, in joint space, over the
  planner's ``follow_through`` time.

Any other arm falls back on this swing too where its path's knots jump and no plan in force
meets the ball, and refines a joint-space swing in force in joint space (the slowest return
and the slowed strokes stay a slow arm's).

The C2 spline through its knots is the plan; it is refused, like the path's, when a joint
between two knots is faster than ``knot_speed_factor`` times its limit. A re-plan that would
replace a plan in force that meets the ball is also refused when the arm's inverse dynamics
along it (every 10 ms, without the ball) needs a joint torque beyond its effort limit
(`planned_torque_ratio`): a late re-plan must not jerk the arm onto a slightly changed
prediction, the plan in force stays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pingpong.ball import BallParams
from pingpong.exceptions import UnreachablePoseError
from pingpong.perception import StrikePrediction
from pingpong.robot import (
    ArmKinematics,
    Face,
    JointTrajectory,
    RobotDescription,
    joint_spline,
    joint_torques,
    stroke_time_scale,
)

from ._knots import knot_speed_violation, solve_hit
from ._params import KnotIkParams, PlannerParams, ReturnShootingParams
from ._requirement import StrikeError, StrikingParams, fast_requirement
from ._requirement_types import FastRequirement

__all__ = ["from_now", "impact_joint_velocity", "is_slow_arm", "joint_space_swing",
           "least_acceleration", "planned_torque_ratio", "ramp_profile", "slow_arm_swing",
           "slow_posture", "slowest_return"]

#: m, the shorter landing depths (y in W) a slow arm's return may take (`slowest_return`)
SLOW_ARM_TARGET_Y = (0.5,)
_DAMPING = 1e-6  # -, damping of the weighted least-norm solves (of J W J^T)
#: -, a cruise is capped at this fraction of the knots' speed bound (knot_speed_factor x limit)
SPEED_CAP = 0.95
_POSTURE_STEPS = 8  # null-space steps of `slow_posture`, at most
_POSTURE_STEP = 0.08  # rad, the largest joint move of one null-space step
TORQUE_DT = 0.01  # s between the inverse-dynamics samples of `planned_torque_ratio`
TORQUE_MARGIN = 1.0  # -, a torque-limited swing keeps its joint torques within this x their limits


def _task_rows(kin: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """The Jacobian rows (5, 7) the IK holds: the blade centre's velocity and the normal's turn.

    The rotation rows are projected onto the plane normal to the face normal (the paddle
    frame's z), so the roll about the normal is left free.
    """
    J = kin.paddle_jacobian(q)
    z = kin.forward_kinematics(q).rotation().col(2)
    e1 = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(z, e1)
    return np.vstack([J[3:], e1 @ J[:3], e2 @ J[:3]])


def _weighted_least_norm(A: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The x minimising sum((x / w)^2) with A x = b (damped), x of shape (7,)."""
    W = np.diag(w * w)
    return W @ A.T @ np.linalg.solve(A @ W @ A.T + _DAMPING * np.eye(A.shape[0]), b)


def impact_joint_velocity(kin: ArmKinematics, q_hit: np.ndarray, v_WP_W: np.ndarray
                          ) -> np.ndarray:
    """The joint velocity (7,) [rad/s] of least limit-weighted norm giving the blade v_WP_W.

    v_WP_W (3,) [m/s] in W at q_hit (7,) [rad]; the face normal does not turn.
    """
    q_hit = np.asarray(q_hit, dtype=float)
    b = np.concatenate([np.asarray(v_WP_W, dtype=float), np.zeros(2)])
    return _weighted_least_norm(_task_rows(kin, q_hit), b, kin.limits.velocity)


def _slowness(q: np.ndarray, q_from: np.ndarray, limits: np.ndarray) -> float:
    """The largest joint distance over its velocity limit [s]."""
    return float(np.max(np.abs(q - q_from) / limits))


def slow_posture(kin: ArmKinematics, q_hit: np.ndarray, q_from: np.ndarray, p_WP: np.ndarray,
                 n_W: np.ndarray, face: Face, ik: KnotIkParams) -> np.ndarray:
    """An impact posture of the same blade pose whose slowest joint is nearer q_from.

    Steps along the null space of `_task_rows` down the limit-weighted distance to q_from
    (its largest terms first), each restored onto the pose by the DLS at the knot
    tolerances; kept while the largest joint distance over its limit shrinks and the
    posture stays clear of the table and the robot.

    Args:
        kin: The arm's kinematics.
        q_hit: An impact posture, shape (7,) [rad].
        q_from: The posture the swing starts from, shape (7,) [rad].
        p_WP: Blade-centre goal, shape (3,) [m], W.
        n_W: Face normal at the impact, shape (3,).
        face: The striking face.
        ik: The tolerances and the joint-limit push.

    Returns:
        The posture, shape (7,) [rad] (q_hit itself when no step helps).

    """
    limits = kin.limits.velocity
    q, best = np.asarray(q_hit, dtype=float), _slowness(q_hit, q_from, limits)
    for _ in range(_POSTURE_STEPS):
        A = _task_rows(kin, q)
        N = np.eye(7) - np.linalg.pinv(A) @ A
        d = (q - q_from) / limits
        step = -N @ (np.sign(d) * np.abs(d) ** 7 / limits)
        size = float(np.max(np.abs(step)))
        if size < 1e-12:
            break
        trial, ok = kin.refine_dls(q + step * (_POSTURE_STEP / size), p_WP, n_W, face,
                                   stop_tolerances=(ik.position_tol, ik.angle_tol),
                                   q_pull=q + step * (_POSTURE_STEP / size),
                                   limit_zone=ik.limit_zone, limit_gain=ik.limit_gain)
        slowness = _slowness(trial, q_from, limits)
        if not ok or slowness >= best or not kin.is_clear(trial):
            break
        q, best = trial, slowness
    return q


def _ramp_area(c: np.ndarray, v0: np.ndarray, v1: np.ndarray) -> np.ndarray:
    """-(c - v0)|c - v0| + (v1 - c)|v1 - c|: 2 A times a profile's displacement beyond c T."""
    return -(c - v0) * np.abs(c - v0) + (v1 - c) * np.abs(v1 - c)


def _bang_bang_peak(d: np.ndarray, v0: np.ndarray, v1: np.ndarray, T: float) -> np.ndarray:
    """The turning speed c of each joint's two-phase profile of equal |acceleration|.

    The speed goes linearly from v0 to c and from c to v1 in T at one |acceleration| A =
    (|c - v0| + |v1 - c|) / T, covering d. Beyond both ends (c >= v0, v1 for d above the
    single acceleration's (v0 + v1) T / 2, c <= both below it) the displacement
    c T + `_ramp_area` / (2 A) = d is the quadratic c^2 - 2 m c + (v0 + v1) m - (v0^2 + v1^2) / 2
    = 0 with m = d / T: c = m +- sqrt((m - v0)^2 / 2 + (m - v1)^2 / 2), the root on d's side.
    """
    m = d / T
    root = np.sqrt(0.5 * (m - v0) ** 2 + 0.5 * (m - v1) ** 2)
    return np.where(d > 0.5 * (v0 + v1) * T, m + root, m - root)


def least_acceleration(q0: np.ndarray, v0: np.ndarray, q1: np.ndarray, v1: np.ndarray,
                       T: float, v_max: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each joint's profile of least peak |acceleration| from (q0, v0) to (q1, v1) in T.

    Per joint (shapes (7,), rad, rad/s, s): the speed changes at one |acceleration| A from
    v0 to a cruise speed c, holds c, and changes at A to v1. Without a cruise (the least A:
    two phases, `_bang_bang_peak`) while |c| <= v_max; else c = +-v_max (v_max raised to
    |v0| and |v1|) with the A that arrives at q1, when that cruise fits in T.

    Returns:
        The cruise speeds c [rad/s] and the durations t1, t2 [s] of the first and last ramps.
    """
    d = q1 - q0
    c = _bang_bang_peak(d, v0, v1, T)
    cap = np.maximum(v_max, np.maximum(np.abs(v0), np.abs(v1)))
    capped = np.sign(c) * cap
    with np.errstate(divide="ignore", invalid="ignore"):
        A = _ramp_area(capped, v0, v1) / (2.0 * (d - capped * T))
    fits = ((np.abs(c) > cap) & (A > 0.0)
            & (np.abs(capped - v0) + np.abs(v1 - capped) <= np.where(A > 0.0, A, 1.0) * T))
    c = np.where(fits, capped, c)
    A_bang = np.maximum((np.abs(c - v0) + np.abs(v1 - c)) / T, 1e-12)
    A = np.where(fits, A, A_bang)
    return c, np.abs(c - v0) / A, np.abs(v1 - c) / A


def ramp_profile(t: np.ndarray, q0: np.ndarray, v0: np.ndarray, q1: np.ndarray,
                 v1: np.ndarray, T: float, v_max: np.ndarray) -> np.ndarray:
    """Joint angles (K, 7) [rad] at times t (K,) [s] of the `least_acceleration` profile.

    Per joint from (q0, v0) at 0 to (q1, v1) at T, the cruise speed within v_max (7,)
    [rad/s] where one fits (`least_acceleration`).
    """
    c, t1, t2 = least_acceleration(q0, v0, q1, v1, T, v_max)
    t = np.asarray(t, dtype=float)[:, None]
    a = np.minimum(t, t1)
    b = np.clip(t - t1, 0.0, np.maximum(T - t1 - t2, 0.0))
    e = np.clip(t - (T - t2), 0.0, t2)
    with np.errstate(divide="ignore", invalid="ignore"):
        a1 = np.where(t1 > 0.0, (c - v0) / t1, 0.0)
        a2 = np.where(t2 > 0.0, (v1 - c) / t2, 0.0)
    return q0 + v0 * a + 0.5 * a1 * a * a + c * b + c * e + 0.5 * a2 * e * e


def planned_torque_ratio(kin: ArmKinematics, swing: JointTrajectory) -> float:
    """The largest |joint torque| / effort limit of the arm's inverse dynamics along a swing.

    Sampled every ``TORQUE_DT`` from the swing's start to its end (q, q-dot, q-double-dot of
    its spline; gravity included, no external force); the base axes at zero.
    """
    effort, worst = kin.limits.effort, 0.0
    n = swing.spline.rows()
    for t in np.arange(swing.times[0], swing.times[-1] + 1e-9, TORQUE_DT):
        x = swing.spline.reference(t)  # [q, q-dot, q-double-dot]
        tau = joint_torques(kin, x[:n], x[n:2 * n], x[2 * n:])
        worst = max(worst, float(np.max(np.abs(tau) / effort)))
    return worst


def joint_space_swing(kin: ArmKinematics, t_now: float, start: np.ndarray,
                      q_hit: np.ndarray, v_WP_W: np.ndarray, t_hit: float, knot_dt: float,
                      follow_through: float, ik: KnotIkParams,
                      torque_limited: bool = False) -> JointTrajectory | str:
    """The joint-space swing (module docstring) to a posture, or why there is none.

    Args:
        kin: The arm's kinematics.
        t_now: The swing's start [s] (< t_hit).
        start: The reference there [q, q-dot, q-double-dot], shape (21,).
        q_hit: The impact posture (`slow_posture`), shape (7,) [rad].
        v_WP_W: The blade's velocity at the impact, shape (3,) [m/s], W.
        t_hit: Impact time [s].
        knot_dt: The knots' spacing [s].
        follow_through: The follow-through's duration [s].
        ik: The jump factor (``knot_speed_factor``).
        torque_limited: Refuse a swing beyond the effort limits (`planned_torque_ratio`).

    Returns:
        The knots and the C2 spline through them (from ``start``'s velocity, at rest at the
        follow-through's end), or ``"ik_jump: ... (joint-space swing)"``, ``"unreachable: ..."``
        (a knot beyond the joint limits), ``"torque: ..."``.

    """
    start = np.asarray(start, dtype=float)
    qd_hit = impact_joint_velocity(kin, q_hit, v_WP_W)
    T = t_hit - t_now
    t_app = np.linspace(0.0, T, max(2, math.ceil(T / knot_dt - 1e-9)) + 1)
    q_app = ramp_profile(t_app, start[:7], start[7:14], q_hit, qd_hit, T,
                         SPEED_CAP * ik.knot_speed_factor * kin.limits.velocity)
    # The follow-through: the speed falls from qd_hit to 0 as 1 - 3 s^2 + 2 s^3 (s = t / T_f).
    s = np.linspace(0.0, 1.0, max(2, math.ceil(follow_through / knot_dt - 1e-9)) + 1)[1:]
    q_ft = q_hit + np.outer(follow_through * (s - s**3 + 0.5 * s**4), qd_hit)
    times = np.concatenate([t_now + t_app, t_hit + follow_through * s])
    q_all = np.vstack([q_app, q_ft])
    lo, hi = kin.limits.lower, kin.limits.upper
    outside = np.flatnonzero(np.any((q_all < lo) | (q_all > hi), axis=1))
    if outside.size:
        return (f"unreachable: joint-space swing: knot {int(outside[0])} leaves the joint "
                "limits")
    # (Through the impact knot at q-dot_hit: the chords alone would give another velocity.)
    swing = JointTrajectory(times, q_all, joint_spline(times, q_all, start[7:14],
                                                       through=(t_app.size - 1, qd_hit)))
    reason = knot_speed_violation(swing, kin.limits.velocity, ik.knot_speed_factor)
    if reason is not None:
        return f"{reason} (joint-space swing)"
    ratio = planned_torque_ratio(kin, swing) if torque_limited else 0.0
    if ratio > TORQUE_MARGIN:
        return f"torque: the joint-space swing needs {ratio:.1f} x a joint's effort limit"
    return swing


def from_now(kin: ArmKinematics, traj: JointTrajectory
             ) -> tuple[np.ndarray, np.ndarray, tuple[float, np.ndarray]]:
    """A joint-space swing's knot times (K,) [s], blade centres there (K, 3) [m] and start."""
    p_knots = np.array([kin.forward_kinematics(q).translation() for q in traj.q_knots])
    return traj.times, p_knots, (float(traj.times[0]), p_knots[0])


def is_slow_arm(kin: ArmKinematics, q_ready: np.ndarray, robot: RobotDescription) -> bool:
    """Whether the arm's designed strokes are slowed to its limits (either style).

    `pingpong.robot.stroke_time_scale` > 1 at the ready posture q_ready (7,) [rad].
    """
    return any(stroke_time_scale(kin, style, face, q_ready, robot) > 1.0
               for style, face in (("forehand", Face.FOREHAND), ("backhand", Face.BACKHAND)))


def slow_arm_swing(kin: ArmKinematics, q_ready: np.ndarray, timing: tuple[float, float],
                   reference: np.ndarray, goal: np.ndarray, req: FastRequirement, face: Face,
                   q_hit_near: np.ndarray | None, params: PlannerParams, improving: bool
                   ) -> tuple[np.ndarray, JointTrajectory] | str | None:
    """A slow arm's swing in joint space from now to the impact, or why none (the planner's).

    Args:
        kin: The arm's kinematics.
        q_ready: The ready posture, shape (7,) [rad].
        timing: (now, the impact time t_S) [s].
        reference: The arm's reference now [q, q-dot, q-double-dot], shape (21,).
        goal: The blade centre's goal at t_S, shape (3,) [m], W.
        req: The return's requirement (paddle normal and velocity).
        face: The striking face.
        q_hit_near: An impact posture of this face from an earlier plan or attempt, or None.
        params: The planner's parameters (knot spacing, follow-through, IK).
        improving: The plan in force meets the ball: a swing beyond the effort limits is
            refused (`joint_space_swing`).

    Returns:
        (q_hit (7,) [rad], the swing), the reason it is refused, or None when the impact
        posture (`solve_hit`'s, moved by `slow_posture` toward the arm's posture now) is
        unreachable.

    """
    try:
        q_hit = solve_hit(kin, q_ready, goal, req.paddle_normal_W, face, q_hit_near, params.ik)
    except UnreachablePoseError:
        return None
    q_hit = slow_posture(kin, q_hit, reference[:7], goal, req.paddle_normal_W, face, params.ik)
    swing = joint_space_swing(kin, timing[0], reference, q_hit, req.v_WP_W, timing[1],
                              params.knot_dt, params.follow_through, params.ik,
                              torque_limited=improving)
    return swing if isinstance(swing, str) else (q_hit, swing)


def slowest_return(req: FastRequirement, pred: StrikePrediction, target: Sequence[float],
                   ball: BallParams, striking: StrikingParams, shooting: ReturnShootingParams
                   ) -> FastRequirement:
    """The return of the slowest paddle: to ``target`` (req) or to a shorter depth.

    Args:
        req: The requirement to the landing target.
        pred: The striking point, time and incoming ball.
        target: The landing target (x, y, z) [m] in W; the others keep its x and z, at the
            depths (y) ``SLOW_ARM_TARGET_Y`` shorter than it.
        ball: Ball coefficients.
        striking: Return-planning parameters.
        shooting: The fast shooting's parameters.

    Returns:
        The requirement of least |v_WP_W| among those the shooting finds.

    """
    for y in SLOW_ARM_TARGET_Y:
        if y >= target[1]:
            continue
        try:
            other = fast_requirement(pred.p_WS, pred.v_in, pred.w_in,
                                     np.array([target[0], y, target[2]]), ball, striking,
                                     None, shooting)
        except StrikeError:
            continue
        if np.linalg.norm(other.v_WP_W) < np.linalg.norm(req.v_WP_W):
            req = other
    return req
