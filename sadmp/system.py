"""The DMP equations: forcing targets (eq. 6) and batched rollouts (eq. 1–4).

Shared by :class:`~sadmp.DMP`, :class:`~sadmp.StyleAdaptiveDMP` and
:class:`~sadmp.QuaternionDMP`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import positive
from .canonical import CanonicalSystem, time_grid
from .derivatives import derivatives
from .exceptions import InvalidParameterError
from .kernels import KernelBank
from .transformation import discretize, quintic, solve

__all__ = ["DMPSystem", "Rollout", "DEFAULT_K"]

#: Default spring constant K (the damping D defaults to critical, 2√K).
DEFAULT_K = 156.25


@dataclass(frozen=True)
class Rollout:
    """A generated trajectory on an integer-step grid.

    Attributes:
        t: Time stamps, shape (T,), in seconds, t_i = i·dt.
        x: Positions, shape (T, D) (or (B, T, D) for a batch).
        xd: Velocities ẋ, same shape, in units/s.
        xdd: Accelerations ẍ, same shape, in units/s².
    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray

    def __iter__(self):  # noqa: D105 - allows ``t, x, xd, xdd = rollout``
        return iter((self.t, self.x, self.xd, self.xdd))


@dataclass(frozen=True)
class DMPSystem:
    """Transformation + canonical system with fixed constants and kernels.

    Attributes:
        K: Spring constant K (eq. 1), > 0.
        D: Damping D (eq. 1), > 0.
        canonical: The shared canonical system (α).
        kernels: The per-DoF kernel bank (shared by every style).
        final_velocity: False: the paper's eq. 1–2 (Pastor et al. 2009); True: the moving
            target that passes the goal with a requested velocity (Kober et al. 2010, in the
            fifth-order-polynomial form of Mülling et al. 2013).
    """

    K: float
    D: float
    canonical: CanonicalSystem
    kernels: KernelBank
    final_velocity: bool = False

    @classmethod
    def create(
        cls,
        n_dims: int,
        n_kernels: int | tuple[int, ...] | list[int],
        K: float,
        D: float | None,
        alpha: float,
        overlap: float,
        final_velocity: bool,
    ) -> DMPSystem:
        """Build with time-spaced kernels; ``D=None`` means critical damping 2√K."""
        K = positive(K, "K")
        D = 2.0 * math.sqrt(K) if D is None else positive(D, "D")
        canonical = CanonicalSystem(alpha)
        return cls(K, D, canonical, KernelBank.build(n_dims, n_kernels, alpha, overlap),
                   bool(final_velocity))

    @property
    def n_dims(self) -> int:
        """D, the number of DoFs."""
        return self.kernels.n_dims

    # -- learning ---------------------------------------------------------------------------
    def forcing_target(self, t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """f_target of one demonstration and the phases it is sampled at.

        Eq. 6 for the paper's form: f_target = (τv̇ + Dv)/K + (g − x₀)u − (g − x), with
        v = τẋ, x₀ = x(0), g = x(T), τ = t_T − t_0. For the moving target:
        f_target = (τ²(ẍ − g̈_m) + Dτ(ẋ − ġ_m) + K(x − g_m))/K.

        Args:
            t: Validated time stamps (T,) in seconds.
            x: Validated samples (T, D).

        Returns:
            (f_target (T, D), u (T,)).
        """
        t = t - t[0]
        tau = float(t[-1])
        xd, xdd = derivatives(t, x)
        u = self.canonical.phase(t, tau)
        if self.final_velocity:
            zeros = np.zeros(x.shape[1])
            gm = quintic(x[0], xd[0], zeros, x[-1], xd[-1], zeros, tau)
            p, v, a = gm.evaluate(t)
            e, ed, edd = x - p, xd - v, xdd - a
            f = (tau**2 * edd + self.D * tau * ed + self.K * e) / self.K
        else:
            g, x0 = x[-1], x[0]
            f = (tau**2 * xdd + self.D * tau * xd) / self.K + np.outer(u, g - x0) - (g - x)
        return f, u

    # -- generation -------------------------------------------------------------------------
    def rollout(
        self,
        weights: np.ndarray,
        x0: np.ndarray,
        goal: np.ndarray,
        duration: float,
        dt: float,
        v0: np.ndarray | None = None,
        goal_velocity: np.ndarray | None = None,
        extra_time: float = 0.0,
    ) -> Rollout:
        """Integrate eq. 1–3 exactly on t_i = i·dt over ``duration + extra_time``.

        Args:
            weights: Shape (D, N) or a batch (B, D, N).
            x0: Start positions (D,) or (B, D).
            goal: Goals g (D,) or (B, D).
            duration: τ in seconds, > 0 (the movement reaches the goal at t = τ).
            dt: Grid step in seconds, > 0.
            v0: Start velocities ẋ(0) in units/s (default 0).
            goal_velocity: Final-velocity form only: ġ at t = τ (default 0).
            extra_time: Also integrate this long after τ (settling or follow-through), ≥ 0.

        Returns:
            A :class:`Rollout` with arrays (T, D), or (B, T, D) for batched input.
        """
        tau = positive(duration, "duration")
        if extra_time < 0 or not np.isfinite(extra_time):
            raise InvalidParameterError(f"extra_time must be >= 0, got {extra_time!r}")
        batched = np.ndim(weights) == 3
        w = np.asarray(weights, dtype=float).reshape(-1, *np.shape(weights)[-2:])
        nb = w.shape[0]
        x0 = np.broadcast_to(np.asarray(x0, dtype=float), (nb, self.n_dims))
        goal = np.broadcast_to(np.asarray(goal, dtype=float), (nb, self.n_dims))
        v0 = np.zeros_like(x0) if v0 is None else np.broadcast_to(np.asarray(v0, float), x0.shape)
        t = time_grid(tau + extra_time, dt)
        u = self.canonical.phase(t, tau)
        f = self.kernels.forcing(u, w)  # (T, B, D)
        disc = discretize(self.K, self.D, tau, float(dt))
        if self.final_velocity:
            gd = (np.zeros_like(goal) if goal_velocity is None
                  else np.broadcast_to(np.asarray(goal_velocity, float), goal.shape))
            zeros = np.zeros_like(goal)
            p, v, a = quintic(x0, v0, zeros, goal, gd, zeros, tau).evaluate(t)
            e, ed, edd = solve(disc, np.zeros_like(goal), np.zeros_like(goal), f)
            x, xd, xdd = p + e, v + ed, a + edd
        else:
            r = f - u[:, None, None] * (goal - x0)[None]
            e, ed, edd = solve(disc, x0 - goal, v0, r)
            x, xd, xdd = goal[None] + e, ed, edd
        if batched:
            x, xd, xdd = (np.moveaxis(arr, 0, 1) for arr in (x, xd, xdd))  # (B, T, D)
        else:
            x, xd, xdd = x[:, 0], xd[:, 0], xdd[:, 0]
        return Rollout(t, x, xd, xdd)

    # -- persistence ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form (exact: floats are written with full precision)."""
        return {
            "K": self.K,
            "D": self.D,
            "alpha": self.canonical.alpha,
            "final_velocity": self.final_velocity,
            "kernels": [
                {"centers": k.centers.tolist(), "widths": k.widths.tolist()}
                for k in self.kernels.kernels
            ],
        }

    @classmethod
    def from_dict(cls, data: dict) -> DMPSystem:
        """Inverse of :meth:`to_dict`."""
        from .kernels import GaussianKernels

        bank = KernelBank([
            GaussianKernels(np.array(k["centers"]), np.array(k["widths"]))
            for k in data["kernels"]
        ])
        return cls(float(data["K"]), float(data["D"]), CanonicalSystem(float(data["alpha"])),
                   bank, bool(data["final_velocity"]))
