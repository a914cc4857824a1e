"""Unit-quaternion DMP for orientation, sharing the canonical system with position.

Quaternions are (w, x, y, z), Hamilton convention. The movement is learned in the tangent
space of the goal (the formulation of Koutras & Doulgeri 2020, "A correct formulation for the
orientation dynamic movement primitives for robot control in the Cartesian space", CoRL,
which avoids the inconsistency of the earlier Ude et al. 2014 form):

    e(t) = 2 log(q(t) ⊗ ḡ) ∈ ℝ³  (the rotation vector from g to q, shortest path)

e obeys the paper's transformation system (eq. 1–2) with goal 0 and start
e₀ = 2 log(q₀ ⊗ ḡ); the orientation is q(t) = exp(e(t)/2) ⊗ g. Because the logarithm is
taken on the shortest path (w ≥ 0), q and −q — demonstrations, starts or goals — give the
same rotations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_demo, positive
from ._learner import Learner
from .derivatives import derivatives
from .exceptions import InvalidDemonstrationError, InvalidParameterError, NotFittedError

__all__ = ["QuaternionDMP", "QuaternionRollout", "quat_multiply", "quat_conjugate",
           "quat_log", "quat_exp"]


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p ⊗ q for arrays (..., 4)."""
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    ], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """q̄ for arrays (..., 4)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_log(q: np.ndarray) -> np.ndarray:
    """2 log(q) on the shortest path: the rotation vector (..., 3) in radians of q (..., 4)."""
    q = np.where(q[..., :1] < 0.0, -q, q)
    v = q[..., 1:]
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(n, q[..., :1])
    scale = np.where(n > 1e-12, angle / np.maximum(n, 1e-300), 2.0)
    return v * scale


def quat_exp(r: np.ndarray) -> np.ndarray:
    """exp(r/2): the unit quaternion (..., 4) of rotation vector r (..., 3) in radians."""
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-300), 0.5)
    return np.concatenate([np.cos(half), r * scale], axis=-1)


def _unit(q: object, name: str) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 4 or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite quaternions (..., 4), got {arr.shape}")
    norm = np.linalg.norm(arr, axis=-1, keepdims=True)
    if np.any(np.abs(norm - 1.0) > 1e-6):
        raise InvalidParameterError(f"{name} must be unit quaternions, norms {norm.ravel()[:3]}")
    return arr / norm


@dataclass(frozen=True)
class QuaternionRollout:
    """An orientation trajectory.

    Attributes:
        t: Time stamps (T,), seconds.
        q: Unit quaternions (T, 4), (w, x, y, z).
        omega: Angular velocity in the world frame (T, 3), rad/s.
    """

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray

    def __iter__(self):  # noqa: D105 - allows ``t, q, omega = rollout``
        return iter((self.t, self.q, self.omega))


class QuaternionDMP(Learner):
    """Orientation DMP with the paper's transformation system in the goal's tangent space.

    Args:
        n_kernels, K, D, alpha, overlap, final_velocity, learning, regularization,
        lms_iterations, smoothing: The equations' and the learning's options, as
            :class:`sadmp.DMP` takes them, for the rotation vector e(t) (use the position
            DMP's α so that both share the canonical system).
    """

    weights_: np.ndarray | None = None

    def fit(self, t: object, q: object) -> QuaternionDMP:
        """Learn from one demonstration: t (T,), q (T, 4) unit quaternions (either sign).

        Eq. 6 on the rotation vector e(t) = 2 log(q(t) ⊗ ḡ), whose goal is 0.
        """
        t_arr, q_arr = as_demo(t, q, "orientation demonstration")
        if q_arr.shape[1] != 4:
            raise InvalidDemonstrationError(f"q must have shape (T, 4), got {q_arr.shape}")
        q_arr = _unit(q_arr, "q")
        self.goal_ = q_arr[-1].copy()
        self.start_ = q_arr[0].copy()
        e = quat_log(quat_multiply(q_arr, quat_conjugate(self.goal_)))
        e[-1] = 0.0  # the goal itself (rounding aside)
        self.system_ = self._create_system(3)
        self.weights_ = self._learn_weights(t_arr, e)
        self.duration_ = float(t_arr[-1] - t_arr[0])
        self.goal_velocity_ = derivatives(t_arr - t_arr[0], e, self.smoothing)[1][-1]
        return self

    def rollout(
        self,
        q0: object | None = None,
        goal: object | None = None,
        duration: float | None = None,
        dt: float = 0.002,
        *,
        extra_time: float = 0.0,
    ) -> QuaternionRollout:
        """Orientation trajectory from ``q0`` to ``goal`` (unit quaternions, either sign)."""
        if self.weights_ is None:
            raise NotFittedError("QuaternionDMP is not fitted: call fit(t, q) first")
        q0 = self.start_ if q0 is None else _unit(q0, "q0")
        g = self.goal_ if goal is None else _unit(goal, "goal")
        tau = self.duration_ if duration is None else positive(duration, "duration")
        e0 = quat_log(quat_multiply(q0, quat_conjugate(g)))
        r = self.system_.rollout(self.weights_, e0, np.zeros(3), tau, dt, extra_time=extra_time,
                                goal_velocity=self.goal_velocity_ if self.final_velocity else None)
        q = quat_multiply(quat_exp(r.x), g)
        q = np.where(q[:, :1] < 0.0, -q, q) if goal is None else q
        # ω = 2 q̇ ⊗ q̄ (world frame); q̇ by second-order differences on the grid.
        qd = np.gradient(q, r.t, axis=0, edge_order=2)
        omega = 2.0 * quat_multiply(qd, quat_conjugate(q))[:, 1:]
        return QuaternionRollout(r.t, q, omega)
