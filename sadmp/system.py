"""The DMP equations: forcing targets (eq. 6) and batched rollouts (eq. 1–4).

Shared by :class:`~sadmp.DMP`, :class:`~sadmp.StyleAdaptiveDMP` and
:class:`~sadmp.QuaternionDMP`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ._checks import finite_vector, grid_steps, positive
from ._schema import check_system
from .canonical import CanonicalSystem, time_grid
from .derivatives import Smoothing, derivatives
from .exceptions import InvalidParameterError
from .kernels import KernelBank
from .transformation import (
    Discretization,
    QuinticBasis,
    discretize,
    quintic,
    quintic_basis,
    quintic_mt_stacked,
    solve_stacked,
)

__all__ = ["DMPSystem", "Grid", "Rollout", "DEFAULT_K", "FADE_ALPHA", "forcing_fade"]

_GRID_CACHE_SIZE = 128  # grids kept per system (a planner's rollouts: one per step count)

#: Default spring constant K (the damping D defaults to critical, 2√K).
DEFAULT_K = 156.25

_CHUNK = 32  # batch members solved together (keeps large batches inside the CPU cache)

#: After t = τ, where no demonstration constrains the forcing term, it is faded out as
#: exp(−FADE_ALPHA (t − τ)/τ), so that extra time converges to the goal (Pastor form) or the
#: moving target (final-velocity form) instead of extrapolating the last kernels' weights.
FADE_ALPHA = 20.0


def forcing_fade(t: np.ndarray | float, tau: float) -> np.ndarray:
    """Fade factor of the forcing term: 1 up to τ, exp(−FADE_ALPHA (t − τ)/τ) after it."""
    return np.exp(-FADE_ALPHA * np.maximum(np.asarray(t, dtype=float) - tau, 0.0) / tau)


@dataclass(frozen=True)
class Grid:
    """What a rollout needs of its (τ, dt, extra time) alone, computed once per key.

    Attributes:
        tau: τ, the movement's duration, seconds.
        t: Time stamps, shape (T,), seconds, read-only.
        u: Phases u(t), shape (T,), read-only.
        late: Samples after τ, boolean, shape (T,).
        fade: :func:`forcing_fade` at those samples if the last sample is late, else None.
    """

    tau: float
    t: np.ndarray
    u: np.ndarray
    late: np.ndarray
    fade: np.ndarray | None

    @cached_property
    def quintic(self) -> QuinticBasis:
        """The moving target's quintic basis on the grid (final-velocity form), memoised."""
        return quintic_basis(self.tau, self.t)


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
    def forcing_target(
        self, t: np.ndarray, x: np.ndarray, smoothing: Smoothing = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """f_target of one demonstration and the phases it is sampled at.

        Eq. 6 for the paper's form: f_target = (τv̇ + Dv)/K + (g − x₀)u − (g − x), with
        v = τẋ, x₀ = x(0), g = x(T), τ = t_T − t_0. For the moving target:
        f_target = (τ²(ẍ − g̈_m) + Dτ(ẋ − ġ_m) + K(x − g_m))/K.

        Args:
            t: Validated time stamps (T,) in seconds.
            x: Validated samples (T, D).
            smoothing: How derivatives are taken (see :data:`sadmp.derivatives.Smoothing`).

        Returns:
            (f_target (T, D), u (T,)).
        """
        t = t - t[0]
        tau = float(t[-1])
        x, xd, xdd = derivatives(t, x, smoothing)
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

        Raises:
            InvalidParameterError: if any argument is NaN or inf (naming it and the entry),
                or ``duration``/``dt`` are not > 0 or ``extra_time`` < 0.
        """
        tau = positive(duration, "duration")
        dt = positive(dt, "dt")
        if extra_time != 0.0 and (extra_time < 0 or not np.isfinite(extra_time)):
            raise InvalidParameterError(f"extra_time must be >= 0, got {extra_time!r}")
        grid_steps(tau + float(extra_time), dt)  # refuses an absurd grid before allocating
        w = finite_vector(np.asarray(weights, dtype=float), "weights")
        batched = w.ndim == 3
        w = w[None] if not batched else w
        nb, nd = w.shape[0], self.n_dims

        def flat(value: object, name: str) -> np.ndarray:
            arr = finite_vector(np.asarray(value, dtype=float), name)
            return arr if arr.shape == (nb * nd,) else np.broadcast_to(arr, (nb, nd)).ravel()

        x0, goal = flat(x0, "x0"), flat(goal, "goal")
        v0 = np.zeros_like(x0) if v0 is None else flat(v0, "v0")
        grid = self.grid(tau, dt, float(extra_time))
        disc = discretize(self.K, self.D, tau, dt)
        gd = None
        if self.final_velocity:
            gd = np.zeros_like(goal) if goal_velocity is None else flat(goal_velocity,
                                                                        "goal_velocity")
        n_t = grid.t.shape[0]
        if nb <= _CHUNK:
            out = self._solve_rows(disc, w, x0, goal, v0, gd, grid)
            shape = (nb, nd, n_t) if batched else (nd, n_t)
            x, xd, xdd = (np.swapaxes(arr.reshape(shape), -1, -2) for arr in out)
            return Rollout(grid.t.copy(), x, xd, xdd)
        # Large batches: work through blocks of rows that stay in the CPU cache.
        outs = [np.empty((nb, nd, n_t)) for _ in range(3)]  # time last, contiguous
        for b0 in range(0, nb, _CHUNK):
            b1 = min(b0 + _CHUNK, nb)
            rows = slice(b0 * nd, b1 * nd)
            res = self._solve_rows(disc, w[b0:b1], x0[rows], goal[rows], v0[rows],
                                   None if gd is None else gd[rows], grid)
            for out, arr in zip(outs, res, strict=True):
                out[b0:b1] = arr.reshape(b1 - b0, nd, -1)
        return Rollout(grid.t.copy(), *(np.swapaxes(out, 1, 2) for out in outs))

    def _solve_rows(
        self,
        disc: Discretization,
        w: np.ndarray,
        x0: np.ndarray,
        goal: np.ndarray,
        v0: np.ndarray,
        gd: np.ndarray | None,
        grid: Grid,
    ) -> np.ndarray:
        """[x, ẋ, ẍ] with time last, (3, B·D, T), for weights (B, D, N) and flat (B·D,) states."""
        f = self.forcing_rows(w, grid)
        if gd is not None:  # moving target: x = g_m(t) + e, e driven by f alone
            out = quintic_mt_stacked(grid.quintic, x0, v0, goal, gd)
            zero = np.zeros_like(goal)
            out += solve_stacked(disc, zero, zero, f)
            return out
        f -= (goal - x0)[:, None] * grid.u  # r = f(u) − (g − x₀)u
        out = solve_stacked(disc, x0 - goal, v0, f)
        out[0] += goal[:, None]
        return out

    def forcing_rows(self, w: np.ndarray, grid: Grid) -> np.ndarray:
        """Forcing terms f(u) on a grid, faded after τ, one row per batch member and DoF.

        Args:
            w: Weights, shape (B, D, N).
            grid: From :meth:`grid`.

        Returns:
            f, shape (B·D, T), time last.
        """
        f = self.kernels.forcing_mt(grid.u, w).reshape(w.shape[0] * self.n_dims, -1)
        if grid.fade is not None:
            f[:, grid.late] *= grid.fade
        return f

    def grid(self, tau: float, dt: float, extra: float = 0.0) -> Grid:
        """The :class:`Grid` of (τ, dt, extra time) in seconds, memoised (up to 128 keys)."""
        key = (tau, dt, extra)
        cache = self.__dict__.setdefault("_grid_cache", {})
        hit = cache.get(key)
        if hit is None:
            t = time_grid(tau + extra, dt)
            u = self.canonical.phase(t, tau)
            t.flags.writeable = False
            u.flags.writeable = False
            late = t > tau
            hit = Grid(tau, t, u, late, forcing_fade(t[late], tau) if late[-1] else None)
            if len(cache) >= _GRID_CACHE_SIZE:
                cache.clear()
            cache[key] = hit
        return hit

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
        """Inverse of :meth:`to_dict`.

        Raises:
            ModelFileError: on a missing field, a wrong type, a non-finite or non-positive
                constant or kernel centres and widths of different lengths, naming the field.
        """
        from .kernels import GaussianKernels

        check_system(data)
        bank = KernelBank([
            GaussianKernels(np.array(k["centers"]), np.array(k["widths"]))
            for k in data["kernels"]
        ])
        return cls(float(data["K"]), float(data["D"]), CanonicalSystem(float(data["alpha"])),
                   bank, bool(data["final_velocity"]))
