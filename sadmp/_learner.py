"""What every learner of :mod:`sadmp` shares: the DMP equations' options and eq. 6–8 (private).

:class:`~sadmp.DMP`, :class:`~sadmp.StyleAdaptiveDMP` and :class:`~sadmp.QuaternionDMP`
take the same options for the transformation system, the kernels and the learning of the
weights; this base class checks them once and learns one trajectory's weights.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypedDict

import numpy as np

from ._checks import kernel_counts, positive
from .canonical import DEFAULT_ALPHA
from .derivatives import Smoothing
from .exceptions import InvalidParameterError
from .learning import LMSReport, batch_lms, least_squares
from .system import DEFAULT_K, DMPSystem

__all__ = ["Learner", "LearnerOptions"]


class LearnerOptions(TypedDict, total=False):
    """The keyword options of :class:`Learner` (for subclasses that pass them on)."""

    overlap: float
    final_velocity: bool
    learning: str
    regularization: float
    lms_iterations: int
    smoothing: Smoothing


class Learner:
    """The equations' and the learning's options, checked.

    Args:
        n_kernels: N, kernels per DoF — one int for all DoFs or one per DoF (default 30).
        K: Spring constant (default 156.25, as movement_primitives' α_y·β_y = 25·6.25).
        D: Damping (default ``None``: critical damping 2√K = 25 for the default K).
        alpha: α of the canonical system u(t) = exp(−α t/τ), τ the duration
            (default −ln 0.01 ≈ 4.605: u(τ) = 0.01).
        overlap: Kernel value at the neighbouring centre (default 0.8).
        final_velocity: Use the moving-target form (Kober et al. 2010) that arrives at the goal
            with a requested velocity at t = τ (default False: the paper's eq. 1–2).
        learning: ``"lstsq"`` (regularised least squares, default) or ``"lms"`` (eq. 8).
        regularization: Ridge λ of the least-squares solve, relative (default 1e-8).
        lms_iterations: Iteration cap of batch LMS (default 200000).
        smoothing: Derivatives of the demonstrations: ``None`` finite differences (default),
            ``"auto"`` or a penalty for a smoothing spline (noisy data); see
            :data:`sadmp.derivatives.Smoothing`.
    """

    def __init__(
        self,
        n_kernels: int | Sequence[int] = 30,
        K: float = DEFAULT_K,
        D: float | None = None,
        alpha: float = DEFAULT_ALPHA,
        *,
        overlap: float = 0.8,
        final_velocity: bool = False,
        learning: str = "lstsq",
        regularization: float = 1e-8,
        lms_iterations: int = 200_000,
        smoothing: Smoothing = None,
    ) -> None:
        if learning not in ("lstsq", "lms"):
            raise InvalidParameterError(f"learning must be 'lstsq' or 'lms', got {learning!r}")
        self.n_kernels = kernel_counts(n_kernels)
        self.K = positive(K, "K")
        self.D = None if D is None else positive(D, "D")
        self.alpha = positive(alpha, "alpha")
        self.overlap = overlap
        self.final_velocity = bool(final_velocity)
        self.learning = learning
        self.regularization = regularization
        self.lms_iterations = lms_iterations
        self.smoothing = smoothing
        self.system_: DMPSystem | None = None
        self.lms_report_: LMSReport | None = None

    def _create_system(self, n_dims: int) -> DMPSystem:
        """The equations and kernels for ``n_dims`` DoFs with these options."""
        return DMPSystem.create(n_dims, self.n_kernels, self.K, self.D, self.alpha,
                                self.overlap, self.final_velocity)

    def _learn_weights(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Weights (D, N) of one validated trajectory (t (T,) [s], x (T, D)) on ``system_``.

        Eq. 6's forcing target, then eq. 8 (batch LMS, its report kept in ``lms_report_``)
        or the regularised least squares.
        """
        f, u = self.system_.forcing_target(t, x, self.smoothing)
        if self.learning == "lstsq":
            return least_squares(self.system_.kernels, u, f, self.regularization)
        w, self.lms_report_ = batch_lms(self.system_.kernels, u, f,
                                        max_iterations=self.lms_iterations)
        return w
