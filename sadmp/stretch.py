"""The ``"local"`` blend in trajectory space (``local_space="trajectory"``).

The stretched-nearest baseline keeps a demonstration's exact shape y_j(s) on normalised time
s = t/τ and moves it to a new start x₀ and goal g along straight lines,
y_j(s) + (1 − s)(x₀ − y_j(0)) + s(g − y_j(1)). With ``local_space="trajectory"`` the
``"local"`` blend's coefficients c (:class:`sadmp.generalize.LocalBlend`, Σⱼ cⱼ = 1) blend
these stretched demonstrations themselves instead of their DMP weights:

    x(s) = Σⱼ cⱼ [y_j(s) + (1 − s)(x₀ − y_j(0)) + s(g − y_j(1))],

so that a bandwidth h → 0 (c one-hot on the nearest goal) *is* the stretched nearest
demonstration, exactly, and the leave-one-out choice of (h, ρ) is taken on the same formula.
The result is not a DMP rollout: no kernels, no attractor, no start velocity.

With ``local_space="both"`` (:func:`fit_spaces`) the space is one more dimension of the
candidates: every (h, ρ) is tried in both spaces, each with its own leave-one-out error (the
same units: summed squares on 50 points of s, DoFs divided by their ranges), all are averaged
with the weights of :func:`sadmp.generalize.average_weights`, and the rollout is the
π-weighted sum of the two spaces' rollouts (:func:`combine`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from ._checks import grid_steps, positive
from .canonical import time_grid
from .exceptions import InvalidParameterError
from .generalize import LocalBlend, LocalMixture, average_weights, goal_scale
from .system import Rollout

__all__ = ["LOO_STRIDE", "SPACES", "combine", "fit_spaces", "loo_stretched_error",
           "on_normalised_time", "stretched_blend", "stretched_rollout"]

#: Where ``method="local"`` blends: the DMP weights (``"weights"``, a DMP rollout), the
#: stretched demonstrations on normalised time (``"trajectory"``, this module), or both,
#: averaged by their leave-one-out errors (``"both"``, :func:`fit_spaces`).
SPACES = ("weights", "trajectory", "both")

#: Every LOO_STRIDE-th point of the grid enters the leave-one-out error.
LOO_STRIDE = 4


def on_normalised_time(demos: Sequence[tuple[np.ndarray, np.ndarray]], n_points: int
                       ) -> np.ndarray:
    """Each demonstration ``(t, x)`` linearly resampled on s = t/τ ∈ [0, 1], (n, P, D)."""
    s = np.linspace(0.0, 1.0, n_points)
    out = []
    for t, x in demos:
        u = (t - t[0]) / (t[-1] - t[0])
        out.append(np.stack([np.interp(s, u, x[:, d]) for d in range(x.shape[1])], axis=1))
    return np.stack(out)


def stretched_blend(C: np.ndarray, x0: np.ndarray, goal: np.ndarray, Y: np.ndarray
                    ) -> np.ndarray:
    """Σⱼ cⱼ of the demonstrations stretched to (x₀, g) along straight lines.

    Args:
        C: Coefficients, (n,) or (B, n), each row summing to 1.
        x0: New starts, (D,) or (B, D).
        goal: New goals, (D,) or (B, D).
        Y: y_j on normalised time, (n, P, D).

    Returns:
        x(s), (P, D) or (B, P, D).
    """
    s = np.linspace(0.0, 1.0, Y.shape[1])[:, None]
    P = np.einsum("...j,jpd->...pd", C, Y)
    start = (np.asarray(x0, dtype=float) - P[..., 0, :])[..., None, :]
    end = (np.asarray(goal, dtype=float) - P[..., -1, :])[..., None, :]
    return P + (1.0 - s) * start + s * end


def loo_stretched_error(Y: np.ndarray) -> Callable[[np.ndarray], float]:
    """C (n, n) → the summed squared error of :func:`stretched_blend` to each y_j.

    Row j of C predicts demonstration j to its own start and goal; the squared differences
    (every :data:`LOO_STRIDE`-th point of s, each DoF divided by its range over Y) are summed:
    the ``loo_error`` of :meth:`sadmp.generalize.LocalBlend.fit`.
    """
    spread = np.maximum(np.ptp(Y.reshape(-1, Y.shape[2]), axis=0), 1e-12)

    def error(C: np.ndarray) -> float:
        P = stretched_blend(C, Y[:, 0], Y[:, -1], Y)
        return float(np.sum(((P - Y)[:, ::LOO_STRIDE] / spread) ** 2))
    return error


def stretched_rollout(x: np.ndarray, tau: float, dt: float, extra_time: float = 0.0
                      ) -> Rollout:
    """x(s) (P, D) or (B, P, D) on the grid t_i = i·dt of [0, τ] (cubic spline in s).

    Velocities and accelerations are the spline's derivatives over τ and τ²; after τ
    (``extra_time``) the trajectory rests at x(1).

    Raises:
        InvalidParameterError: on a τ or dt not > 0, an ``extra_time`` < 0 or not finite, or
            a grid of more steps than ``sadmp._checks.MAX_STEPS``.
    """
    tau, dt = positive(tau, "duration"), positive(dt, "dt")
    if not (np.isfinite(extra_time) and extra_time >= 0.0):
        raise InvalidParameterError(f"extra_time must be >= 0, got {extra_time!r}")
    grid_steps(tau + float(extra_time), dt)  # refuses an absurd grid before allocating
    t = time_grid(tau + float(extra_time), dt)
    s = np.minimum(t / tau, 1.0)
    spline = CubicSpline(np.linspace(0.0, 1.0, x.shape[-2]), x, axis=-2)
    late = (t > tau)[:, None]
    xd = np.where(late, 0.0, spline(s, 1) / tau)
    xdd = np.where(late, 0.0, spline(s, 2) / tau**2)
    return Rollout(t, spline(s), xd, xdd)


def fit_spaces(goals: np.ndarray, errors: dict[str, Callable[[np.ndarray], float]],
               ridges: Sequence[float], bandwidths: Sequence[float], average: bool
               ) -> LocalMixture:
    """Every (space, h, ρ) candidate of the ``"local"`` blend, averaged or the best one.

    Args:
        goals: g_j, shape (n, D), n ≥ 2.
        errors: Per space (``"trajectory"``, ``"weights"``), the leave-one-out error of the
            coefficients (n, n) (:func:`loo_stretched_error`,
            :func:`sadmp.generalize.loo_rollout_error`).
        ridges: Candidates for ρ.
        bandwidths: Candidates for h.
        average: True: π of :func:`sadmp.generalize.average_weights` over all candidates of
            both spaces; False: π one-hot on the least error (of equal ones the first).

    Returns:
        The mixture, its ``spaces`` naming each member's space.
    """
    goals = np.asarray(goals, dtype=float)
    scale = goal_scale(goals)
    blends = [LocalBlend(goals, scale, float(h), float(r)) for h in bandwidths for r in ridges]
    loo = [b.leave_one_out() for b in blends]
    members, spaces, errs = [], [], []
    for space, error in errors.items():
        members += blends
        spaces += [space] * len(blends)
        errs += [float(error(c)) for c in loo]
    e = np.array(errs)
    e[~np.isfinite(e)] = np.inf  # a failed candidate never wins nor weighs
    if average:
        pi = average_weights(e, goals.shape[0])
    else:
        pi = np.zeros(e.size)
        pi[int(np.argmin(e))] = 1.0
    return LocalMixture(members, pi, tuple(spaces))


def combine(parts: Sequence[tuple[float, Rollout]]) -> Rollout:
    """Σ share·rollout of rollouts on the same grid (the shares summing to 1)."""
    t = parts[0][1].t
    if any(r.t.shape != t.shape for _, r in parts):
        raise InvalidParameterError("rollouts to combine must share their time grid")
    return Rollout(t, *(sum(w * getattr(r, k) for w, r in parts) for k in ("x", "xd", "xdd")))
