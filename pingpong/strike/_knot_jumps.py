"""Whether a swing's knots jump between IK branches: a joint faster than its limit between knots.

`knot_speed_violation` names the fastest joint move between knots over ``knot_speed_factor`` x
its velocity limit (`largest_jump`, compiled); `jump_check` applies the same test to the knots
settled so far, before the full IK of the next (`pingpong.robot.GuideArrays.before_full`), and
raises `KnotJumpError` where they jump already.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np

from pingpong.robot import ArmKinematics, JointTrajectory

from ._params import KnotIkParams

__all__ = ["KnotJumpError", "jump_check", "knot_speed_violation", "largest_jump"]


@numba.njit("Tuple((int64, int64, float64))(float64[::1], float64[:, ::1], float64[::1], "
            "float64)", cache=True, nogil=True)
def _jump_kernel(times: np.ndarray, q: np.ndarray, limits: np.ndarray, factor: float
                 ) -> tuple[int, int, float]:
    """`largest_jump` compiled: (k, j, speed) of the first largest speed / limit, k = -1 if none.

    Speed |q[k+1, j] - q[k, j]| / (t[k+1] - t[k]) and its ratio to limits[j], as numpy's
    elementwise ops round them; none when the largest ratio is not over ``factor`` (a NaN
    ratio included, like ``np.max``).
    """
    best, bk, bj, bspeed = -np.inf, -1, -1, 0.0
    for k in range(q.shape[0] - 1):
        dt = times[k + 1] - times[k]
        for j in range(q.shape[1]):
            speed = abs(q[k + 1, j] - q[k, j]) / dt
            ratio = speed / limits[j]
            if np.isnan(ratio):
                return -1, -1, 0.0
            if ratio > best:
                best, bk, bj, bspeed = ratio, k, j, speed
    if not best > factor:
        return -1, -1, 0.0
    return bk, bj, bspeed


def largest_jump(trajectory: JointTrajectory, velocity_limits: np.ndarray, factor: float
                 ) -> tuple[int, int, float] | None:
    """The fastest joint move between knots over ``factor`` x its limit: (knot k, joint, speed)."""
    k, j, speed = _jump_kernel(np.ascontiguousarray(trajectory.times, dtype=float),
                               np.ascontiguousarray(trajectory.q_knots, dtype=float),
                               np.ascontiguousarray(velocity_limits, dtype=float), float(factor))
    return None if k < 0 else (int(k), int(j), float(speed))


class KnotJumpError(Exception):
    """A candidate swing's knots jump between IK branches before all are solved (`solve_swing`).

    Args:
        reason: ``"ik_jump: ..."`` of the knots so far (`knot_speed_violation`).
    """


def jump_check(times: np.ndarray, kin: ArmKinematics, ik: KnotIkParams
               ) -> Callable[[np.ndarray], None]:
    """`GuideArrays.before_full` raising `KnotJumpError` where the knots so far (k, 7) jump.

    The first k knot times of ``times`` (K,) [s] with them; `knot_speed_violation`'s test.
    """
    times = np.ascontiguousarray(times, dtype=float)

    def check(q_knots: np.ndarray) -> None:
        k = q_knots.shape[0]
        jump = _jump_kernel(times[:k], np.ascontiguousarray(q_knots, dtype=float),
                            np.ascontiguousarray(kin.limits.velocity, dtype=float),
                            float(ik.knot_speed_factor))
        if jump[0] >= 0:
            raise KnotJumpError(_jump_reason(jump, ik.knot_speed_factor))

    return check


def knot_speed_violation(trajectory: JointTrajectory, velocity_limits: np.ndarray,
                         factor: float) -> str | None:
    """Why a knot sequence jumps between IK branches, or None if it does not.

    Args:
        trajectory: The knots.
        velocity_limits: Joint velocity limits, shape (7,) [rad/s].
        factor: The largest accepted joint speed between knots over its limit [-].

    Returns:
        ``"ik_jump: ..."`` naming the joint and knots, or None.

    """
    jump = largest_jump(trajectory, velocity_limits, factor)
    return None if jump is None else _jump_reason(jump, factor)


def _jump_reason(jump: tuple[int, int, float], factor: float) -> str:
    """``"ik_jump: ..."`` of a jump (knot k, joint j, speed [rad/s]) over ``factor``."""
    k, j, speed = jump
    return (f"ik_jump: joint {j} moves {speed:.1f} rad/s between knots {k} and {k + 1} "
            f"(> {factor} x its velocity limit)")
