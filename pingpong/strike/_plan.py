"""A strike plan (the joint reference of one strike) and the outcome of a planning attempt."""

from __future__ import annotations

import dataclasses

import numpy as np

from pingpong.perception import StrikePrediction
from pingpong.robot import Face, HermiteSpline
from sadmp import QuinticCoefficients

from ._footwork import BaseMotion

__all__ = ["PlanOutcome", "StrikePlan"]


@dataclasses.dataclass
class StrikePlan:
    """A joint reference: hold, swing spline (to the end of the follow-through), return, hold.

    With a stepping base the plan also moves the base to its stance; the arm's paddle targets
    (``p_WP_target``, ``p_WP_path``, ``swing_start``) are then in the nominal-stance frame:
    W shifted by the stance (add `offset_W` for W). ``p_WS`` is always in W.

    Attributes:
        t_start: Start of the swing spline [s].
        t_hit: Planned impact time t_S [s].
        t_end: End of the follow-through (start of the return) [s].
        spline: Joint spline on [t_start, t_end] (7 rows).
        q_hold: Posture held before ``t_start``, shape (7,) [rad].
        return_coefficients: Joint quintic of the return (7 joints), time from ``t_end``.
        return_time: Duration of the return [s].
        q_ready: Posture held after the return, shape (7,) [rad].
        p_WS: Predicted striking point (ball centre), shape (3,) [m].
        p_WP_target: Blade-centre goal at t_S, shape (3,) [m].
        v_WP_W: Paddle velocity required at t_S, shape (3,) [m/s].
        n_W: Required face normal at t_S, shape (3,).
        face: The striking face.
        p_WP_path: Planned blade-centre path at the knots, shape (K, 3) [m].
        t_knots: Knot times, shape (K,) [s].
        swing_start: The swing's start (DMP phase 0) [s] and blade centre there, shape (3,).
        style_coefficients: Eq. 13 coefficients of the goal, shape (D, M).
        v_out_guess: The outgoing velocity found (warm start of the next plan), shape (3,).
        q_hit: Joint angles at the impact knot (warm start of the next plan), shape (7,) [rad].
        base: The stepping base's move to the stance, or None (a fixed base).
        joint_space: A slow arm's swing in joint space (`pingpong.strike._joint_swing`), not
            along the paddle path: its re-plans stay in joint space.

    """

    t_start: float
    t_hit: float
    t_end: float
    spline: HermiteSpline
    q_hold: np.ndarray
    return_coefficients: QuinticCoefficients
    return_time: float
    q_ready: np.ndarray
    p_WS: np.ndarray
    p_WP_target: np.ndarray
    v_WP_W: np.ndarray
    n_W: np.ndarray
    face: Face
    p_WP_path: np.ndarray
    t_knots: np.ndarray
    swing_start: tuple[float, np.ndarray]
    style_coefficients: np.ndarray
    v_out_guess: np.ndarray
    q_hit: np.ndarray | None = None
    base: BaseMotion | None = None
    joint_space: bool = False

    @property
    def offset_W(self) -> np.ndarray:
        """The stance as a translation of W, shape (3,) [m] (zeros for a fixed base)."""
        return np.zeros(3) if self.base is None else self.base.offset_W

    def base_reference(self, t: float) -> np.ndarray:
        """The base's reference at time t [s] (6,), with a lean's after it (9,).

        [b (2) m, b-dot (2) m/s, b-double-dot (2) m/s^2], then [theta rad, theta-dot rad/s,
        theta-double-dot rad/s^2] if the robot leans.
        """
        return np.zeros(6) if self.base is None else self.base.reference(t)

    def swing_at(self, times: np.ndarray, face: Face) -> np.ndarray:
        """The swing's joint angles at ``times`` (K,) [s], shape (K, 7) [rad].

        Rows outside the swing [t_start, t_end], and every row for another face, are NaN.
        """
        q = np.full((len(times), 7), np.nan)
        if face is not self.face:
            return q
        inside = np.flatnonzero((np.asarray(times) >= self.t_start)
                                & (np.asarray(times) <= self.t_end))
        if inside.size:
            q[inside] = self.spline.vector_values(np.asarray(times, dtype=float)[inside]).T
        return q

    def reference(self, t: float) -> np.ndarray:
        """Joint reference [q (7) rad, q-dot (7) rad/s, q-double-dot (7) rad/s^2] at time t [s].

        The hold before ``t_start``, the swing spline, the return quintic, the ready posture.
        """
        if t < self.t_start:
            return np.concatenate([self.q_hold, np.zeros(14)])
        if t <= self.t_end:
            return self.spline.reference(t)
        s = t - self.t_end
        if s <= self.return_time:
            q, qd, qdd = self.return_coefficients.evaluate(np.array([s]))
            return np.concatenate([q[0], qd[0], qdd[0]])
        return np.concatenate([self.q_ready, np.zeros(14)])


@dataclasses.dataclass
class PlanOutcome:
    """Result of one planning attempt.

    Attributes:
        plan: The new plan, or None.
        reason: Why no plan was made (None if planned).
        latency_s: Wall-clock time of the attempt [s].
        prediction: The prediction used, or None.
        posture: (face, impact posture (7,) [rad]) of an attempt that only solved a cold
            impact posture (``defer_cold``: the plan follows at the next attempt), or None.

    """

    plan: StrikePlan | None
    reason: str | None
    latency_s: float
    prediction: StrikePrediction | None = None
    posture: tuple[Face, np.ndarray] | None = None
