"""Gaussian kernels ψ_i(u) (paper eq. 4–5), one set per DoF, shared by every style of that DoF.

The paper's §4.2.1 rule: within one DoF all principal trajectories use *the same* kernels
(number, centres, widths) so that their weights can be blended; different DoFs may use
different kernels (its Figure 4: 15 kernels for X, 10 for Y). :class:`KernelBank` holds one
:class:`GaussianKernels` per DoF, zero-padded to a rectangular (D, N) array so that every
computation is vectorised; padded slots have ψ ≡ 0 and weight 0.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ._checks import kernel_count, positive
from .exceptions import InvalidParameterError

__all__ = ["GaussianKernels", "KernelBank"]

# Phase grids whose basis is kept (rollouts of the same τ and dt reuse it): a planner's
# normalised-time rollouts use one grid per step count, about a hundred of them (a few MB).
_CACHE_SIZE = 128


@dataclass(frozen=True)
class GaussianKernels:
    """Centres c_i and widths h_i of N Gaussian kernels in phase space (eq. 5).

    Attributes:
        centers: c_i, shape (N,), phase values in (0, 1].
        widths: h_i, shape (N,), > 0.
    """

    centers: np.ndarray
    widths: np.ndarray

    def __post_init__(self) -> None:
        c = np.asarray(self.centers, dtype=float).reshape(-1)
        h = np.asarray(self.widths, dtype=float).reshape(-1)
        if c.shape != h.shape or c.size < 1:
            raise InvalidParameterError(
                f"kernel centers {c.shape} and widths {h.shape} must be equal non-empty shapes"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(h)) and np.all(h > 0)):
            raise InvalidParameterError("kernel centers must be finite and widths finite and > 0")
        object.__setattr__(self, "centers", c)
        object.__setattr__(self, "widths", h)

    @property
    def n_kernels(self) -> int:
        """N, the number of kernels."""
        return int(self.centers.size)

    @classmethod
    def spaced_in_time(
        cls, n_kernels: int, alpha: float, overlap: float = 0.8
    ) -> GaussianKernels:
        """N kernels whose centres are equally spaced in *time* over [0, τ].

        c_i = exp(−α i/(N−1)), and h_i is chosen so that kernel i has the value ``overlap``
        at the next centre: h_i = −ln(overlap)/(c_{i+1} − c_i)² (the last copies its
        neighbour). The layout depends on α only, not on τ, so it is the same for every
        duration and every style.

        Args:
            n_kernels: N ≥ 2.
            alpha: α of the canonical system.
            overlap: Value in (0, 1) of a kernel at its neighbour's centre.
        """
        n = kernel_count(n_kernels)
        positive(alpha, "alpha")
        if not 0.0 < overlap < 1.0:
            raise InvalidParameterError(f"overlap must be in (0, 1), got {overlap!r}")
        centers = np.exp(-alpha * np.arange(n) / (n - 1))
        widths = np.empty(n)
        widths[:-1] = -math.log(overlap) / np.diff(centers) ** 2
        widths[-1] = widths[-2]
        return cls(centers, widths)

    def activations(self, u: np.ndarray) -> np.ndarray:
        """Normalised activations ψ_i(u)/Σ_j ψ_j(u), shape (T, N), for phases ``u`` (T,)."""
        psi = np.exp(-self.widths * (np.asarray(u)[:, None] - self.centers) ** 2)
        return psi / psi.sum(axis=1, keepdims=True)


class KernelBank:
    """One :class:`GaussianKernels` per DoF, padded to shape (D, N_max).

    Args:
        kernels: One kernel set per DoF.
    """

    def __init__(self, kernels: Sequence[GaussianKernels]) -> None:
        if len(kernels) < 1:
            raise InvalidParameterError("a KernelBank needs kernels for at least one DoF")
        self.kernels: tuple[GaussianKernels, ...] = tuple(kernels)
        n_max = max(k.n_kernels for k in self.kernels)
        d = len(self.kernels)
        self.centers = np.zeros((d, n_max))
        self.widths = np.ones((d, n_max))
        self.mask = np.zeros((d, n_max), dtype=bool)
        for i, k in enumerate(self.kernels):
            self.centers[i, : k.n_kernels] = k.centers
            self.widths[i, : k.n_kernels] = k.widths
            self.mask[i, : k.n_kernels] = True
        # DoFs with identical kernels share one evaluation (the common case).
        groups: dict[tuple[bytes, bytes], list[int]] = {}
        for i, k in enumerate(self.kernels):
            groups.setdefault((k.centers.tobytes(), k.widths.tobytes()), []).append(i)
        self._groups = [(self.kernels[dofs[0]], np.array(dofs)) for dofs in groups.values()]
        self._cache: OrderedDict[bytes, list[np.ndarray]] = OrderedDict()

    @classmethod
    def build(
        cls, n_dims: int, n_kernels: int | Sequence[int], alpha: float, overlap: float = 0.8
    ) -> KernelBank:
        """Time-spaced kernels for ``n_dims`` DoFs; ``n_kernels`` an int or one int per DoF."""
        counts = [n_kernels] * n_dims if np.isscalar(n_kernels) else list(n_kernels)  # type: ignore[list-item]
        if len(counts) != n_dims:
            raise InvalidParameterError(
                f"n_kernels has {len(counts)} entries but the demonstrations have {n_dims} DoFs"
            )
        return cls([GaussianKernels.spaced_in_time(n, alpha, overlap) for n in counts])

    @property
    def n_dims(self) -> int:
        """D, the number of DoFs."""
        return len(self.kernels)

    @property
    def n_max(self) -> int:
        """N_max, the padded number of kernels."""
        return int(self.centers.shape[1])

    @property
    def n_kernels(self) -> tuple[int, ...]:
        """Number of kernels of each DoF."""
        return tuple(k.n_kernels for k in self.kernels)

    def _group_bases(self, u: np.ndarray) -> list[np.ndarray]:
        """Per kernel group, ψ_i(u) u / Σ_j ψ_j(u), shape (T, N_g); memoised by the phases."""
        key = u.tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        out = []
        for kern, _ in self._groups:
            diff = u[:, None] - kern.centers
            psi = np.exp(-kern.widths * (diff * diff))
            psi *= (u / psi.sum(axis=1))[:, None]
            psi.flags.writeable = False
            out.append(psi)
        self._cache[key] = out
        if len(self._cache) > _CACHE_SIZE:
            self._cache.popitem(last=False)
        return out

    def groups(self, u: np.ndarray) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """DoFs sharing identical kernels: (N_g, DoF indices, design matrix (T, N_g)) each."""
        u = np.ascontiguousarray(u, dtype=float)
        return [(kern.n_kernels, dofs, b)
                for (kern, dofs), b in zip(self._groups, self._group_bases(u), strict=True)]

    def forcing_mt(self, u: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Forcing term f(u) (eq. 4) for a batch, time last: weights (B, D, N) → (B, D, T)."""
        u = np.ascontiguousarray(u, dtype=float)
        nb = weights.shape[0]
        bases = self._group_bases(u)
        if len(self._groups) == 1:  # one matrix product for the whole batch
            n = self._groups[0][0].n_kernels
            w = weights[:, :, :n].reshape(nb * self.n_dims, n)
            return (w @ bases[0].T).reshape(nb, self.n_dims, u.shape[0])
        f = np.empty((nb, self.n_dims, u.shape[0]))
        for (kern, dofs), b in zip(self._groups, bases, strict=True):
            f[:, dofs, :] = weights[:, dofs, : kern.n_kernels] @ b.T
        return f

    def basis(self, u: np.ndarray) -> np.ndarray:
        """Design matrix of eq. 4, shape (D, T, N_max): ψ_i(u) u / Σ_j ψ_j(u).

        Padded slots are exactly 0, so f_d(u) = basis[d] @ w[d] for weights w (D, N_max).
        """
        u = np.ascontiguousarray(u, dtype=float)
        out = np.zeros((self.n_dims, u.shape[0], self.n_max))
        for (kern, dofs), b in zip(self._groups, self._group_bases(u), strict=True):
            out[dofs, :, : kern.n_kernels] = b
        return out

    def forcing(self, u: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Forcing term f(u) of eq. 4.

        Args:
            u: Phases, shape (T,).
            weights: Shape (D, N_max), or a batch (B, D, N_max).

        Returns:
            f, shape (T, D), or (T, B, D) for batched weights.
        """
        u = np.ascontiguousarray(u, dtype=float)
        w = np.asarray(weights, dtype=float)
        f = np.empty((u.shape[0],) + w.shape[:-1])
        for (kern, dofs), b in zip(self._groups, self._group_bases(u), strict=True):
            wg = w[..., dofs, : kern.n_kernels]  # (D_g, N_g) or (B, D_g, N_g)
            f[..., dofs] = b @ wg.reshape(-1, kern.n_kernels).T if wg.ndim == 2 else (
                (b @ wg.reshape(-1, kern.n_kernels).T).reshape(u.shape[0], *wg.shape[:-1]))
        return f
