"""Designed strokes: the kinematic stand-in of a demonstrator's forehand and backhand.

A stroke is a blade-centre path in W on a 20 ms knot grid, relative to a robot's ready pose and
comfortable striking points (`RobotDescription`): a rest-to-rest quintic from the ready pose to
a backswing point behind the striking point, a quintic from rest to the striking point arriving
with the impact velocity (zero acceleration), and a quintic follow-through that comes to rest.
The face normal turns from the ready normal to the impact normal (slerp, minimum-jerk timing),
and 40 % of the way back in the follow-through. The draws vary as a human's repetitions do:
phase durations +-10 %, backswing +-15 %, impact speed, striking point (2 cm per axis), impact
normal (about 3 deg). A stroke is feasible when `trajectory_ik` solves it with no IK branch jump
(no joint faster than twice its velocity limit).

The design's timing suits a fast arm. An arm whose joints are slower (`stroke_time_scale`, from
its own velocity limits) gets the same paths in space, slowed: every phase lasts longer and the
impact is slower by the same factor, and the knots lie at the same points of the path (20 ms
times the factor apart), so that every joint speed is divided by that factor.

`pingpong.learning.generate_demonstrations` records feasible strokes as demonstrations;
`describe_robot` tries them to choose another arm's ready pose.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

import sadmp
from pingpong.exceptions import UnreachablePoseError

from ._advice import UnreachableStrokeError, placement_advice
from ._description import RobotDescription
from ._kinematics import ArmKinematics
from ._model import Face
from ._trajectory import JointTrajectory, trajectory_ik

__all__ = ["KNOT_DT", "MAX_TIME_SCALE", "QD_FACTOR", "STROKE_STYLES", "designed_stroke",
           "feasible_stroke", "stroke_design", "stroke_time_scale"]

KNOT_DT = 0.02  # s between IK knots of a demonstration
QD_FACTOR = 2.0  # -, a draw faster than this times a joint's velocity limit is an IK jump
TIME_SCALE_MARGIN = 1.3  # -, a slowed nominal stroke stays this far below QD_FACTOR (the draws)
MAX_TIME_SCALE = 8.0  # -, the most a designed stroke is slowed (the Panda at its placement: > 4)
_SCALE_STEPS = 3  # nominal strokes solved to find the time scale, at most
_SCALES: dict[tuple, float] = {}  # time scales found, by style, robot and ready pose
_LOG = logging.getLogger(__name__)
STROKE_STYLES = {
    # backswing offset from the striking point [m], impact direction (unit), speed range [m/s],
    # impact face normal (before jitter), phase durations (ready->backswing, ->impact,
    # follow-through) [s].
    "forehand": dict(backswing=[0.18, -0.12, -0.10], direction=[-0.35, 0.85, 0.40],
                     speed=(2.4, 3.2), normal=[-0.20, 0.95, 0.25], durations=(0.25, 0.22, 0.15)),
    "backhand": dict(backswing=[-0.22, -0.18, -0.05], direction=[0.70, 0.55, 0.35],
                     speed=(2.2, 3.0), normal=[0.15, 0.95, 0.25], durations=(0.25, 0.22, 0.15)),
}


def stroke_design() -> list:
    """The constants the designed strokes are drawn and slowed with, as JSON values.

    A robot's cached description and demonstrations are keyed on them, so a change of the
    stroke design re-derives them instead of reading strokes made by the former one.
    """
    return [KNOT_DT, QD_FACTOR, TIME_SCALE_MARGIN, MAX_TIME_SCALE, _SCALE_STEPS,
            {k: {f: list(np.ravel(v)) for f, v in d.items()} for k, d in STROKE_STYLES.items()}]


def _unit(v: Sequence[float] | np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _quintic(p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray, T: float,
             t: np.ndarray) -> np.ndarray:
    """Quintic with zero end accelerations: positions at times t in [0, T], shape (len(t), 3)."""
    z = np.zeros(3)
    return sadmp.quintic(p0, v0, z, p1, v1, z, T).evaluate(t)[0]


def designed_stroke(style: str, rng: np.random.Generator | None, robot: RobotDescription,
                    time_scale: float = 1.0
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """A designed stroke on the 20 ms knot grid: times (K,), p_WP (K, 3), n_W (K, 3), t_impact.

    Args:
        style: ``"forehand"`` or ``"backhand"``.
        rng: The draws' generator; None gives the nominal stroke (no jitter, mid ranges).
        robot: The robot's ready pose and comfortable striking points.
        time_scale: Every phase lasts this many times longer and the impact is this many times
            slower: the same path in space, its joint speeds divided by it (`stroke_time_scale`).

    """
    spec = STROKE_STYLES[style]
    face = Face.FOREHAND if style == "forehand" else Face.BACKHAND
    if rng is None:
        jitter, uni = (lambda s, k: np.zeros(k)), (lambda lo, hi: 0.5 * (lo + hi))
    else:
        jitter, uni = (lambda s, k: rng.normal(0.0, s, k)), rng.uniform
    p_S = robot.comfort[face] + jitter(0.02, 3)
    T1, T2, T3 = (time_scale * d * uni(0.9, 1.1) for d in spec["durations"])
    p_B = p_S + uni(0.85, 1.15) * np.asarray(spec["backswing"])
    v_S = uni(*spec["speed"]) / time_scale * _unit(np.asarray(spec["direction"])
                                                   + jitter(0.05, 3))
    # The follow-through decelerates within the arm's forward reach: it ends 30 % of the
    # free-flight distance further sideways and up, 5 cm nearer the robot than the impact.
    p_F = p_S + 0.3 * T3 * v_S * np.array([1.0, 0.0, 1.0]) - np.array([0.0, 0.05, 0.0])
    n_S = _unit(np.asarray(spec["normal"]) + jitter(0.05, 3))
    sign = 1.0 if style == "forehand" else -1.0
    n_R = sign * robot.ready_n_forehand_W
    t_impact = T1 + T2
    # (a slowed stroke keeps the knots where they were on its path, KNOT_DT * time_scale apart)
    n_knots = int(np.ceil((T1 + T2 + T3) / (KNOT_DT * time_scale)))
    grid = np.linspace(0.0, T1 + T2 + T3, n_knots + 1)
    # (a grid time within 1 us of the impact is the impact: no near-empty spline interval)
    times = np.unique(np.concatenate([grid[np.abs(grid - t_impact) > 1e-6], [t_impact]]))
    p = np.zeros((times.size, 3))
    z3 = np.zeros(3)
    m1, m2, m3 = times <= T1, (times > T1) & (times <= t_impact), times > t_impact
    p[m1] = _quintic(robot.ready_p_WP, z3, p_B, z3, T1, times[m1])
    p[m2] = _quintic(p_B, z3, p_S, v_S, T2, times[m2] - T1)
    p[m3] = _quintic(p_S, v_S, p_F, z3, T3, times[m3] - t_impact)
    s = np.clip(times / t_impact, 0.0, 1.0)
    n = sadmp.slerp(n_R, n_S, sadmp.minimum_jerk(s))
    # Follow-through: the wrist relaxes, the normal turns 40 % of the way back to the ready one.
    s_f = (times[m3] - t_impact) / T3
    n[m3] = sadmp.slerp(n_S, sadmp.slerp(n_S, n_R, 0.4)[0], sadmp.minimum_jerk(s_f))
    return times, p, n, t_impact


def _peak_speed_ratio(kin: ArmKinematics, traj: JointTrajectory) -> float:
    """The stroke's largest joint speed over that joint's velocity limit (200 samples)."""
    t_fine = np.linspace(traj.times[0], traj.times[-1], 200)
    qd = np.array([traj.qd(t) for t in t_fine])
    return float(np.max(np.abs(qd) / kin.limits.velocity))


def stroke_time_scale(kin: ArmKinematics, style: str, face: Face, q_ready: np.ndarray,
                      robot: RobotDescription) -> float:
    """How much slower an arm's designed strokes of a style are made, from its own limits.

    The nominal stroke (`designed_stroke` without jitter) is solved; if a joint of it is faster
    than ``QD_FACTOR`` times its velocity limit, the stroke is slowed (`designed_stroke`'s
    ``time_scale``) to ``TIME_SCALE_MARGIN`` below that, re-solved and slowed again while it
    is not (``_SCALE_STEPS`` times at most, a factor ``MAX_TIME_SCALE`` at most). An arm whose
    nominal stroke is within the limits (or which does not reach it: `feasible_stroke` then
    advises) keeps the design's own timing (scale 1).

    Returns:
        The time scale (>= 1) [-].

    """
    key = (style, robot.key, robot.ready_p_WP.tobytes(), robot.ready_n_forehand_W.tobytes(),
           robot.comfort[face].tobytes(), np.asarray(q_ready, dtype=float).tobytes())
    if key in _SCALES:
        return _SCALES[key]
    scale = 1.0
    for _ in range(_SCALE_STEPS):
        times, p, n, _t = designed_stroke(style, None, robot, scale)
        try:
            ratio = _peak_speed_ratio(kin, trajectory_ik(kin, times, p, n, face,
                                                         q_seed=q_ready))
        except UnreachablePoseError:
            break
        if ratio <= QD_FACTOR / (TIME_SCALE_MARGIN if scale > 1.0 else 1.0):
            break
        scale = min(MAX_TIME_SCALE, scale * ratio * TIME_SCALE_MARGIN / QD_FACTOR)
        _LOG.info("%s: the nominal %s is %.1f times a joint's velocity limit: strokes "
                  "slowed by %.2f", robot.name, style, ratio, scale)
    _SCALES[key] = scale
    return scale


def feasible_stroke(kin: ArmKinematics, style: str, face: Face, q_ready: np.ndarray,
                     rng: np.random.Generator, robot: RobotDescription, max_draws: int = 50,
                     advise: bool = True, time_scale: float | None = None
                     ) -> tuple[JointTrajectory, float]:
    """Draw designed strokes until one is reachable with no IK branch jump (joint speeds).

    The strokes are slowed by ``time_scale`` (None: `stroke_time_scale` of the arm).

    Raises:
        UnreachableStrokeError: No draw is feasible; with ``advise``, the message names the
            field to change (`placement_advice` at the last draw's impact).

    """
    if time_scale is None:
        time_scale = stroke_time_scale(kin, style, face, q_ready, robot)
    slowest = np.inf  # the least peak speed ratio of the draws the IK reached
    for _ in range(max_draws):
        times, p, n, t_impact = designed_stroke(style, rng, robot, time_scale)
        try:
            traj = trajectory_ik(kin, times, p, n, face, q_seed=q_ready)
        except UnreachablePoseError:
            continue
        slowest = min(slowest, _peak_speed_ratio(kin, traj))
        if slowest <= QD_FACTOR:
            return traj, t_impact
    k = int(np.argmin(np.abs(times - t_impact)))
    advice = placement_advice(kin, p[k], n[k], face) if advise else "no advice asked"
    if np.isfinite(slowest):
        advice += (f"; the draws the arm reaches need at least {slowest:.1f} x a joint's "
                   f"velocity limit, {QD_FACTOR:g} allowed, with the strokes slowed "
                   f"{time_scale:.2f} x (at most {MAX_TIME_SCALE:g}): if robot.velocity_limits "
                   "are the arm's real ones, it is too slow for the designed strokes")
    raise UnreachableStrokeError(style, max_draws, advice)


