"""The paddle's Cartesian path of a swing: DMP rollout, knots, re-plan correction, face normals.

The swing is a moving-target DMP rollout from the swing start to the blade-centre goal p_WP*,
arriving with the paddle velocity v_WP_W at t_S (weights by the strike method). Its knots
``knot_dt`` apart end exactly at the goal; a re-plan adds a quintic correction that starts at the
current reference's paddle position and velocity and vanishes at t_S, so the reference stays
continuous in both. After the impact the paddle decelerates to rest in ``follow_through`` s on a
quintic (as in the demonstrations). The face normal turns from the current normal to n_W with
the swing's minimum-jerk timing, then part of the way back to the ready normal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import sadmp
from pingpong.robot import Face
from sadmp import StyleAdaptiveDMP

from ._methods import StrikeMethod
from ._params import FollowThroughParams

__all__ = ["DmpPath", "approach_knots", "dmp_path", "follow_through_knots", "normal_knots",
           "replan_correction"]


@dataclasses.dataclass(frozen=True)
class DmpPath:
    """A DMP rollout of the blade centre.

    Attributes:
        t: Times from the swing start, shape (T,) [s].
        x: Blade-centre positions, shape (T, 3) [m], W.
        xd: Their velocities, shape (T, 3) [m/s], W.

    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray

    def position(self, t: np.ndarray) -> np.ndarray:
        """Linear interpolation of the positions at times t (K,) [s], shape (K, 3) [m]."""
        return np.column_stack([np.interp(t, self.t, self.x[:, k]) for k in range(3)])

    def velocity(self, t: float) -> np.ndarray:
        """Linear interpolation of the velocity at time t [s], shape (3,) [m/s]."""
        return np.array([np.interp(t, self.t, self.xd[:, k]) for k in range(3)])


def dmp_path(model: StyleAdaptiveDMP, method: StrikeMethod, p_goal_W: np.ndarray,
             v_goal_W: np.ndarray, x0: np.ndarray, tau: float, face: Face, dt_max: float,
             t_start: float = 0.0) -> DmpPath:
    """The swing's moving-target DMP rollout, on a grid that ends exactly at ``tau``.

    Args:
        model: The strike model.
        method: The strike method (its weights for the goal).
        p_goal_W: Blade-centre goal, shape (3,) [m], W.
        v_goal_W: Paddle velocity at the goal, shape (3,) [m/s], W.
        x0: Blade centre at the swing start, shape (3,) [m], W.
        tau: Duration of the swing [s].
        face: The striking face.
        dt_max: Longest grid step [s].
        t_start: Time of the swing start [s] (added to the rollout's times).

    Returns:
        The rollout on [t_start, t_start + tau].

    Raises:
        SADMPError: A degenerate request (e.g. a NaN or a non-positive duration).

    """
    n = max(2, int(round(tau / dt_max)))
    w = method.weights(model, p_goal_W, face)
    r = model.system_.rollout(w, x0, p_goal_W, tau, tau / n, goal_velocity=v_goal_W)
    t, x, xd = np.asarray(r.t), np.asarray(r.x), np.asarray(r.xd)
    keep = t <= tau + 1e-9
    return DmpPath(t[keep] + t_start, x[keep], xd[keep])


def approach_knots(path: DmpPath, t_first: float, t_S: float, knot_dt: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Knots from the spline start to the impact, at most ``knot_dt`` apart (at least 3).

    Args:
        path: The swing's rollout.
        t_first: Time of the first knot [s].
        t_S: Impact time [s].
        knot_dt: Longest time between knots [s].

    Returns:
        (times (K,) [s], blade-centre positions on the rollout (K, 3) [m]).

    """
    n = max(2, int(math.ceil((t_S - t_first) / knot_dt)))
    times = np.linspace(t_first, t_S, n + 1)
    return times, path.position(times)


def replan_correction(times: np.ndarray, p_knots: np.ndarray, path: DmpPath, p_WP_now: np.ndarray,
                      v_WP_now: np.ndarray) -> np.ndarray:
    """Quintic offsets that move a re-plan's path onto the current reference at times[0].

    Args:
        times: Knot times from now to the impact, shape (K,) [s].
        p_knots: The new path's positions there, shape (K, 3) [m].
        path: The new rollout (its velocity now).
        p_WP_now: The current reference's blade centre, shape (3,) [m].
        v_WP_now: Its velocity, shape (3,) [m/s].

    Returns:
        Offsets, shape (K, 3) [m]: the reference's position and velocity now, zero offset,
        velocity and acceleration at the impact.

    """
    zero = np.zeros(3)
    c = sadmp.quintic(p_WP_now - p_knots[0], v_WP_now - path.velocity(times[0]), zero, zero,
                      zero, zero, times[-1] - times[0])
    return c.evaluate(times - times[0])[0]


def follow_through_knots(p_goal_W: np.ndarray, v_WP_W: np.ndarray, duration: float,
                         knot_dt: float, follow: FollowThroughParams
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Knots of the follow-through: the paddle from the impact to rest on a quintic.

    The first knot is ``knot_dt`` after the impact (it shapes the spline's velocity at t_S),
    the rest about twice as sparse (the arm decelerates).

    Args:
        p_goal_W: Blade centre at the impact, shape (3,) [m].
        v_WP_W: Paddle velocity at the impact, shape (3,) [m/s].
        duration: Length of the follow-through [s].
        knot_dt: Time between the approach's knots [s].
        follow: The follow-through's geometry.

    Returns:
        (times after the impact (F,) [s], blade-centre positions (F, 3) [m]).

    """
    dt1 = min(knot_dt, 0.5 * duration)
    n = max(1, int(math.ceil((duration - dt1) / (2.0 * knot_dt))))
    times = np.concatenate([[dt1], np.linspace(dt1, duration, n + 1)[1:]])
    p_end = p_goal_W + follow.travel * duration * v_WP_W * np.array([1.0, 0.0, 1.0]) - np.array(
        [0.0, follow.pull_back, 0.0])
    zero = np.zeros(3)
    c = sadmp.quintic(p_goal_W, v_WP_W, zero, p_end, zero, zero, duration)
    return times, c.evaluate(times)[0]


def normal_knots(n_first: np.ndarray, n_W: np.ndarray, n_ready: np.ndarray,
                 phase_approach: np.ndarray, phase_follow: np.ndarray, normal_return: float
                 ) -> np.ndarray:
    """Face normals at the knots of the approach and of the follow-through.

    Args:
        n_first: Face normal at the first knot (unit), shape (3,).
        n_W: Required normal at the impact (unit), shape (3,).
        n_ready: The face's normal in the ready posture (unit), shape (3,).
        phase_approach: Swing phase of the approach knots, (t - t_start) / tau, shape (K,).
        phase_follow: Phase of the follow-through knots, time after the impact / its length,
            shape (F,).
        normal_return: Fraction of the way back from n_W to n_ready at the end [-].

    Returns:
        Unit normals, shape (K + F, 3): slerp n_first -> n_W with the swing's minimum-jerk
        timing (restarted at the first knot), then n_W -> the end normal.

    """
    m = sadmp.minimum_jerk(phase_approach)
    s = (m - m[0]) / max(1.0 - m[0], 1e-9)
    n_end = sadmp.slerp(n_W, n_ready, normal_return)[0]
    return np.vstack([sadmp.slerp(n_first, n_W, s),
                      sadmp.slerp(n_W, n_end, sadmp.minimum_jerk(phase_follow))])
