"""Joint angles of a swing: the impact posture and the IK of the paddle path's knots.

The knots are solved by `pingpong.robot.trajectory_ik` with the guide of `swing_guide`:
up to the impact each knot's damped least squares starts from a joint-space minimum-jerk blend
of the first knot's q to the impact's q_hit plus the previous knot's offset from that blend (and
is pulled toward the blend in the null space), so the joint path stays on one IK branch; after
the impact it starts from the extrapolated previous knots (pulled toward q_hit). Knots within
``impact_window`` of the impact use the tight tolerances; a knot the refinement cannot reach is
solved by Drake's full IK. A candidate swing that serves only if its knots do not jump (another
impact posture's, or the last resort at the knots' own tolerances: `strike_swing`) is abandoned
at the first full IK after its knots already jump (`solve_swing`'s ``abandon_jumps``): the full
IK of its remaining knots cannot make it serve.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

import sadmp
from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import (
    ArmKinematics,
    Face,
    GuideArrays,
    JointTrajectory,
    KnotRefinement,
    trajectory_ik,
)

from ._knot_jumps import KnotJumpError, jump_check, knot_speed_violation, largest_jump
from ._params import KnotIkParams

__all__ = ["knot_speed_violation", "solve_hit", "solve_swing", "strike_swing", "swing_guide",
           "swing_on_branch"]


def swing_guide(times: np.ndarray, q_first: np.ndarray, q_hit: np.ndarray, t_hit: float,
                ik: KnotIkParams, retries: np.ndarray | None = None) -> GuideArrays:
    """The swing's knot guide (the module docstring), as `pingpong.robot.GuideArrays`.

    Args:
        times: Knot times, shape (K,) [s].
        q_first: Joint angles of the first knot, shape (7,) [rad].
        q_hit: Joint angles at the impact, shape (7,) [rad].
        t_hit: Impact time [s].
        ik: Tolerances near and away from the impact.
        retries: Second starts of the knots (`pingpong.robot.GuideArrays`), shape (K, 7)
            [rad], or None.

    Returns:
        Up to the impact: mode 0 on the minimum-jerk blend, pulled toward it; after it: mode 1
        (extrapolation), pulled toward q_hit; the tight tolerances within ``impact_window``.

    """
    times = np.ascontiguousarray(times, dtype=float)
    span = max(t_hit - times[0], 1e-6)
    # (numpy's powers in the minimum-jerk timing; the arithmetic around them compiled)
    timing = sadmp.minimum_jerk((times - times[0]) / span)
    modes, blend, pulls, tolerances = _guide_kernel(
        times, np.ascontiguousarray(q_first, dtype=float), np.ascontiguousarray(q_hit, dtype=float),
        float(t_hit), np.ascontiguousarray(timing, dtype=float), float(ik.impact_window),
        float(ik.position_tol), float(ik.angle_tol), float(ik.approach_position_tol),
        float(ik.approach_angle_tol))
    return GuideArrays(modes, blend, pulls, tolerances, retries)


@numba.njit("Tuple((int64[::1], float64[:, ::1], float64[:, ::1], float64[:, ::1]))("
            "float64[::1], float64[::1], float64[::1], float64, float64[::1], float64, float64, "
            "float64, float64, float64)", cache=True, nogil=True)
def _guide_kernel(times: np.ndarray, q_first: np.ndarray, q_hit: np.ndarray, t_hit: float,
                  timing: np.ndarray, window: float, position_tol: float, angle_tol: float,
                  approach_position_tol: float, approach_angle_tol: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`swing_guide`'s arrays from the minimum-jerk ``timing`` (K,) of the knot times (K,) [s].

    numpy's expressions element by element (the same floats): the blend q_first + timing_k
    (q_hit - q_first), the pulls (the blend up to the impact, q_hit after), the tolerances
    (tight within ``window`` [s] of t_hit) and the modes (0 up to the impact, 1 after).
    """
    K, n = times.shape[0], q_first.shape[0]
    modes = np.empty(K, dtype=np.int64)
    blend, pulls, tolerances = np.empty((K, n)), np.empty((K, n)), np.empty((K, 2))
    delta = q_hit - q_first
    t_last = t_hit + 1e-9
    for k in range(K):
        before = times[k] <= t_last
        modes[k] = 0 if before else 1
        for j in range(n):
            blend[k, j] = q_first[j] + timing[k] * delta[j]
            pulls[k, j] = blend[k, j] if before else q_hit[j]
        if abs(times[k] - t_hit) <= window:
            tolerances[k, 0], tolerances[k, 1] = position_tol, angle_tol
        else:
            tolerances[k, 0], tolerances[k, 1] = approach_position_tol, approach_angle_tol
    return modes, blend, pulls, tolerances


def _refinement(kin: ArmKinematics, ik: KnotIkParams, at_knot_tolerances: bool = False,
                improving: bool = False, clamp: bool = False) -> KnotRefinement:
    """The planner's refinement: joint-limit push, no limit-margin check.

    ``at_knot_tolerances``: a knot the refinement misses is solved by the full IK to its own
    tolerances (`KnotRefinement.full_at_knot_tolerances`), not the IK's. ``improving``: the
    full IK of a knot tries its warm start only (`KnotRefinement.full_seeds`). ``clamp`` (the
    cheap try): a refinement that stalls goes on ``ik.clamp_first`` iterations with the joints
    at a limit held (`KnotRefinement.clamp_iterations`; else the IK options'), and a knot it
    still misses raises `UnreachablePoseError` instead of going to the full IK.
    """
    return KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                          max_iterations=kin.options.dls_max_iterations,
                          check_limit_margin=False, full_at_knot_tolerances=at_knot_tolerances,
                          full_seeds=1 if improving else None,
                          clamp_iterations=ik.clamp_first if clamp else None,
                          full_ik=not clamp)


def _refine(kin: ArmKinematics, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray, face: Face,
            q_pull: np.ndarray, ik: KnotIkParams) -> tuple[np.ndarray, bool]:
    """DLS to the impact pose at the tight knot tolerances (no collision check)."""
    r = _refinement(kin, ik)
    return kin.refine_dls(q, p_WP, n_W, face, stop_tolerances=(ik.position_tol, ik.angle_tol),
                          q_pull=q_pull, limit_zone=r.limit_zone, limit_gain=r.limit_gain,
                          max_iterations=r.max_iterations)


def solve_hit(kin: ArmKinematics, q_ready: np.ndarray, p_goal_W: np.ndarray, n_W: np.ndarray,
              face: Face, q_hit_previous: np.ndarray | None, ik: KnotIkParams,
              improving: bool = False) -> np.ndarray:
    """Joint angles at the impact.

    With the previous plan's impact posture (same face): DLS from it, else Drake's full IK
    seeded there. Otherwise (first plan, or a face change) the candidates are Drake's full IK
    (seeded at and pulled toward the ready posture) and a DLS straight from the ready posture
    (often a nearer branch); the one nearest the ready posture (largest joint difference) wins.

    Args:
        kin: The arm's kinematics.
        q_ready: The ready posture, shape (7,) [rad].
        p_goal_W: Blade-centre goal, shape (3,) [m], W.
        n_W: Face normal at the impact, shape (3,).
        face: The striking face.
        q_hit_previous: The previous plan's impact posture if it used this face, or None.
        ik: Tolerances and joint-limit push.
        improving: Drake's full IK seeded at the previous posture tries that seed only.

    Returns:
        q_hit, shape (7,) [rad].

    Raises:
        UnreachablePoseError: Drake's full IK finds no posture.

    """
    if q_hit_previous is not None:
        q, ok = _refine(kin, q_hit_previous, p_goal_W, n_W, face, q_hit_previous, ik)
        if ok and kin.is_clear(q):
            return q
        return kin.solve_pose(p_goal_W, n_W, face, q_seed=q_hit_previous,
                              q_previous=q_hit_previous, max_seeds=1 if improving else None)
    candidates = [kin.solve_pose(p_goal_W, n_W, face, q_seed=q_ready, q_previous=q_ready)]
    q = q_ready
    for _ in range(4):
        q, ok = _refine(kin, q, p_goal_W, n_W, face, q_ready, ik)
        if ok:
            if kin.is_clear(q):
                candidates.append(q)
            break
    return min(candidates, key=lambda c: float(np.max(np.abs(c - q_ready))))


def solve_swing(kin: ArmKinematics, times: np.ndarray, p_knots: np.ndarray, n_knots: np.ndarray,
                face: Face, q_first: np.ndarray, qd_first: np.ndarray, q_hit: np.ndarray,
                t_hit: float, ik: KnotIkParams, at_knot_tolerances: bool = False,
                retries: np.ndarray | None = None, improving: bool = False,
                clamp: bool = False, abandon_jumps: bool = False) -> JointTrajectory:
    """IK of the swing's knots (the first fixed to q_first) and the C2 spline through them.

    Args:
        kin: The arm's kinematics.
        times: Knot times, shape (K,) [s].
        p_knots: Blade-centre targets, shape (K, 3) [m], W.
        n_knots: Face normals, shape (K, 3).
        face: The striking face.
        q_first: Joint angles of the first knot (the current reference), shape (7,) [rad].
        qd_first: Joint velocity there, shape (7,) [rad/s] (the spline ends at rest).
        q_hit: Joint angles at the impact, shape (7,) [rad].
        t_hit: Impact time [s].
        ik: Tolerances and joint-limit push.
        at_knot_tolerances: A knot the refinement misses is solved by Drake's full IK to the
            knot's own tolerances (the approach's away from the impact), not the IK's.
        retries: Second starts of the knots' refinement (`swing_guide`), or None.
        improving: A knot's full IK tries its warm start only (`_refinement`).
        clamp: The cheap try: a stalled refinement goes on with the joints at a limit held
            (``ik.clamp_first`` iterations), and no knot goes to the full IK (`_refinement`).
        abandon_jumps: Before a knot goes to the full IK, the knots so far are checked for a
            jump (`knot_speed_violation`); one that jumps raises `KnotJumpError` (the swing would
            jump whatever the rest of its knots).

    Returns:
        The knots and spline.

    Raises:
        UnreachablePoseError: A knot no solver reaches.
        KnotJumpError: With ``abandon_jumps``, the knots jump before a knot of the full IK.

    """
    guide = swing_guide(times, q_first, q_hit, t_hit, ik, retries)
    if abandon_jumps:
        guide = dataclasses.replace(guide, before_full=jump_check(times, kin, ik))
    return trajectory_ik(kin, times, p_knots, n_knots, face, qd_start=qd_first,
                         q_first=q_first, guide=guide,
                         refinement=_refinement(kin, ik, at_knot_tolerances, improving, clamp))


def _hit_near(kin: ArmKinematics, q_seed: np.ndarray, p_goal_W: np.ndarray, n_W: np.ndarray,
              face: Face, ik: KnotIkParams) -> np.ndarray | None:
    """An impact posture near q_seed: DLS from it, else Drake's full IK seeded there, or None."""
    q, ok = _refine(kin, q_seed, p_goal_W, n_W, face, q_seed, ik)
    if ok and kin.is_clear(q):
        return q
    try:
        return kin.solve_pose(p_goal_W, n_W, face, q_seed=q_seed, q_previous=q_seed)
    except UnreachablePoseError:
        return None


def swing_on_branch(kin: ArmKinematics, trajectory: JointTrajectory,
                    knots: tuple[np.ndarray, np.ndarray, np.ndarray], face: Face,
                    qd_first: np.ndarray, t_hit: float, ik: KnotIkParams
                    ) -> tuple[np.ndarray, JointTrajectory] | None:
    """The swing again with another impact posture, when its knots jump before the impact.

    A jump between knots k and k + 1 up to the impact means the approach ran onto another IK
    branch than the impact posture chosen alone (`solve_hit`), or into a joint limit where
    only the other branch goes on. The impact posture is solved again near knot k (the
    approach's branch), then near knot k + 1 (the branch the knots jumped to), and the knots
    with it (`solve_swing`, abandoned once they jump); the first swing without a jump is
    returned. None when the jump lies after the impact, or every candidate still jumps or
    has no posture.

    Args:
        kin: The arm's kinematics.
        trajectory: The swing that jumps (`solve_swing`).
        knots: Its knot times (K,) [s], blade centres (K, 3) [m] and normals (K, 3), W; the
            impact is the knot at t_hit.
        face: The striking face.
        qd_first: Joint velocity at the first knot, shape (7,) [rad/s].
        t_hit: Impact time [s].
        ik: Tolerances, joint-limit push and the jump factor.

    Returns:
        (q_hit (7,) [rad], the swing) or None.

    Raises:
        UnreachablePoseError: A knot of a candidate swing no solver reaches (before the
            candidate's knots jump: one that jumps first is abandoned and the next tried).

    """
    jump = largest_jump(trajectory, kin.limits.velocity, ik.knot_speed_factor)
    if jump is None or trajectory.times[jump[0] + 1] > t_hit + 1e-9:
        return None
    times, p_knots, n_knots = knots
    i_hit = int(np.argmin(np.abs(times - t_hit)))
    for q_seed in trajectory.q_knots[jump[0]:jump[0] + 2]:
        q_hit = _hit_near(kin, q_seed, p_knots[i_hit], n_knots[i_hit], face, ik)
        if q_hit is None:
            continue
        try:
            swing = solve_swing(kin, times, p_knots, n_knots, face, trajectory.q_knots[0],
                                qd_first, q_hit, t_hit, ik, abandon_jumps=True)
        except KnotJumpError:
            continue
        if largest_jump(swing, kin.limits.velocity, ik.knot_speed_factor) is None:
            return q_hit, swing
    return None


def strike_swing(kin: ArmKinematics, knots: tuple[np.ndarray, np.ndarray, np.ndarray],
                 face: Face, q_first: np.ndarray, qd_first: np.ndarray, q_hit: np.ndarray,
                 t_hit: float, ik: KnotIkParams, at_knot_tolerances: bool = True,
                 retries: np.ndarray | None = None, improving: bool = False
                 ) -> tuple[np.ndarray, JointTrajectory] | str:
    """The swing to an impact posture, or why there is none.

    With ``ik.clamp_first``, unless ``improving``, the knots are tried cheaply first
    (`solve_swing` with ``clamp``: a refinement that stalls at a joint limit goes on with that
    joint held, no knot goes to Drake's full IK); that swing is returned unless it jumps or
    misses a knot. Then (or without the cheap try) the knots are solved (`solve_swing`); a
    swing whose knots jump between IK branches is tried once more with another impact
    posture (`swing_on_branch`). When neither gives a swing (a jump, or a knot the full IK
    does not reach at the IK's tolerances) and
    ``at_knot_tolerances``, the knots are solved once more with the full IK of a missed knot
    at that knot's own tolerances: away from the impact the approach's, whose slack (the face
    normal may lag by ``approach_angle_tol``) keeps the arm on its branch where a joint limit
    binds. That swing stalls there and catches up after (more torque): a last resort. The
    first swing without a jump is returned.

    Args:
        kin: The arm's kinematics.
        knots: The knot times (K,) [s], blade centres (K, 3) [m] and normals (K, 3), W.
        face: The striking face.
        q_first: Joint angles of the first knot, shape (7,) [rad].
        qd_first: Joint velocity there, shape (7,) [rad/s].
        q_hit: The impact posture (`solve_hit`), shape (7,) [rad].
        t_hit: Impact time [s].
        ik: Tolerances, joint-limit push and the jump factor.
        at_knot_tolerances: Try the knots at their own tolerances last.
        retries: Second starts of the first swing's knots (`swing_guide`; e.g. the plan in
            force at the knots' times), or None.
        improving: The attempt improves a plan in force that meets the ball: a knot's full IK
            tries its warm start only, and a swing that jumps is not tried on another branch.

    Returns:
        (q_hit (7,) [rad], the swing), or the reason of the first attempt: ``"ik_jump: ..."``
        or ``"unreachable: ..."``.

    """
    limits = kin.limits.velocity
    if ik.clamp_first > 0 and not improving:
        try:
            traj = solve_swing(kin, *knots, face, q_first, qd_first, q_hit, t_hit, ik,
                               retries=retries, clamp=True)
            if knot_speed_violation(traj, limits, ik.knot_speed_factor) is None:
                return q_hit, traj
        except UnreachablePoseError:
            pass
    try:
        traj = solve_swing(kin, *knots, face, q_first, qd_first, q_hit, t_hit, ik,
                           retries=retries, improving=improving)
        reason = knot_speed_violation(traj, limits, ik.knot_speed_factor)
        if reason is None or improving:
            return (q_hit, traj) if reason is None else reason
        retry = swing_on_branch(kin, traj, knots, face, qd_first, t_hit, ik)
        if retry is not None:
            return retry
    except UnreachablePoseError as err:
        reason = f"unreachable: {err}"
    if not at_knot_tolerances:
        return reason
    try:
        traj = solve_swing(kin, *knots, face, q_first, qd_first, q_hit, t_hit, ik,
                           at_knot_tolerances=True, abandon_jumps=True)
    except (UnreachablePoseError, KnotJumpError):
        return reason
    if knot_speed_violation(traj, limits, ik.knot_speed_factor) is None:
        return q_hit, traj
    return reason
