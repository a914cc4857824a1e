"""Learning the kernel weights w from f_target (paper §4.2.1, eq. 7–8).

Both learners minimise J = Σ_t (f_target(u_t) − f(u_t))² per DoF with the design matrix
Φ_ti = ψ_i(u_t) u_t / Σ_j ψ_j(u_t) of eq. 4:

* :func:`least_squares` — the closed form (ΦᵀΦ + λI) w = Φᵀ f_target, batched over DoFs.
* :func:`batch_lms` — the paper's batch gradient descent, eq. 8:
  w_i ← w_i + α_r Σ_t (f_target − f) ψ_i u / Σ_j ψ_j. It converges to the least-squares
  solution; the sum over t is formed once as a Gram matrix so an iteration costs O(N²).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidParameterError
from .kernels import KernelBank

__all__ = ["least_squares", "batch_lms", "LMSReport"]

_log = logging.getLogger(__name__)


def least_squares(
    kernels: KernelBank, u: np.ndarray, f_target: np.ndarray, regularization: float
) -> np.ndarray:
    """Regularised least-squares weights, one solve per group of DoFs sharing kernels.

    Args:
        kernels: The per-DoF kernels.
        u: Phases of the samples, shape (T,).
        f_target: Shape (T, D).
        regularization: λ ≥ 0 (ridge term, relative to the mean diagonal of ΦᵀΦ).

    Returns:
        Weights, shape (D, N_max); padded slots are 0.
    """
    if regularization < 0 or not np.isfinite(regularization):
        raise InvalidParameterError(f"regularization must be >= 0, got {regularization!r}")
    w = np.zeros((kernels.n_dims, kernels.n_max))
    for n, dofs, B in kernels.groups(u):
        G = B.T @ B
        G[np.diag_indices(n)] += regularization * np.trace(G) / n
        w[dofs, :n] = np.linalg.solve(G, B.T @ f_target[:, dofs]).T
    return w


@dataclass(frozen=True)
class LMSReport:
    """How batch LMS ended.

    Attributes:
        iterations: Sweeps over the data that were run.
        relative_gradient: ‖Σ_t (f_target − f) Φ_t‖ / ‖Σ_t f_target Φ_t‖ at the end, the
            largest over DoFs (0 at the least-squares solution).
        converged: Whether it fell below the tolerance.
    """

    iterations: int
    relative_gradient: float
    converged: bool


def batch_lms(
    kernels: KernelBank,
    u: np.ndarray,
    f_target: np.ndarray,
    learning_rate: float | None = None,
    max_iterations: int = 200_000,
    tolerance: float = 1e-6,
) -> tuple[np.ndarray, LMSReport]:
    """The paper's batch LMS (eq. 8), from w = 0.

    Plain gradient descent converges slowly along the directions where overlapping kernels
    make ΦᵀΦ ill-conditioned; the least-squares solve is the fast default.

    Args:
        kernels: The per-DoF kernels.
        u: Phases of the samples, shape (T,).
        f_target: Shape (T, D).
        learning_rate: α_r; by default 1/λ_max(ΦᵀΦ) (half the largest step that is
            guaranteed to converge).
        max_iterations: Stop after this many sweeps over the data.
        tolerance: Stop when the relative gradient (see :class:`LMSReport`) is below this.

    Returns:
        Weights (D, N_max) and an :class:`LMSReport`.
    """
    if learning_rate is not None and not learning_rate > 0:
        raise InvalidParameterError(f"learning_rate must be > 0, got {learning_rate!r}")
    w_all = np.zeros((kernels.n_dims, kernels.n_max))
    worst, total_it, ok = 0.0, 0, True
    for n, dofs, B in kernels.groups(u):
        G = B.T @ B
        b = B.T @ f_target[:, dofs]  # (N, D_g)
        rate = (1.0 / np.linalg.eigvalsh(G)[-1] if learning_rate is None
                else float(learning_rate))
        b_norm = np.maximum(np.linalg.norm(b, axis=0), 1e-300)
        w = np.zeros_like(b)
        rel = np.inf
        it = 0
        for it in range(1, max_iterations + 1):  # noqa: B007 - the count is reported
            grad = b - G @ w  # Σ_t (f_target − f) ψ_i u / Σψ over the whole batch (eq. 8)
            if it % 25 == 1:
                rel = float((np.linalg.norm(grad, axis=0) / b_norm).max())
                if rel < tolerance:
                    break
            w += rate * grad
        w_all[dofs, :n] = w.T
        worst, total_it, ok = max(worst, rel), max(total_it, it), ok and rel < tolerance
    if not ok:
        _log.warning("batch LMS stopped after %d iterations (relative gradient %.2e)",
                     total_it, worst)
    return w_all, LMSReport(total_it, worst, ok)
