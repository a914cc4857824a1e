"""The unscented transform of the ball predictor: Merwe's scaled sigma points, batched over K.

`sigma_points` spreads each of K Gaussians into 2 n + 1 points (filterpy's
`MerweScaledSigmaPoints`, the same bits), `unscented_moments` takes each one's points after
the flight back to a mean and covariance.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints

__all__ = ["SigmaWeights", "merwe_sigma_points", "sigma_points", "sigma_weights",
           "unscented_moments"]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class SigmaWeights:
    """Merwe scaled sigma points' constants for one (dim, alpha), beta 2 and kappa 0.

    Attributes:
        scale: lambda + n, the factor of P whose Cholesky factor spreads the points.
        Wm: Weights of the mean, shape (2 dim + 1,).
        Wc: Weights of the covariance, shape (2 dim + 1,).

    """

    scale: float
    Wm: np.ndarray
    Wc: np.ndarray


@functools.lru_cache(maxsize=8)
def sigma_weights(dim: int, alpha: float) -> SigmaWeights:
    """Filterpy's `MerweScaledSigmaPoints` (beta 2, kappa 0) constants, cached.

    Args:
        dim: State dimension n.
        alpha: Spread alpha.

    Returns:
        The `SigmaWeights`; scale is computed as filterpy computes it (the same bits).

    """
    points = MerweScaledSigmaPoints(dim, alpha=alpha, beta=2.0, kappa=0.0)
    lambda_ = points.alpha**2 * (points.n + points.kappa) - points.n
    points.Wm.setflags(write=False)  # shared by every call
    points.Wc.setflags(write=False)
    return SigmaWeights(lambda_ + points.n, points.Wm, points.Wc)


def merwe_sigma_points(x: np.ndarray, P: np.ndarray, scale: float, width: int) -> np.ndarray:
    """Filterpy's `MerweScaledSigmaPoints.sigma_points` with its default scipy Cholesky.

    The same operations (scipy's finiteness check, LAPACK ``potrf`` of scale P, upper,
    cleaned, as numpy's batched ``cholesky(upper=True)`` calls it; x - (-U[k]) and x - U[k]),
    hence the same bits, for K means at once.

    Args:
        x: Mean, shape (n,), float; or K means, shape (K, n).
        P: Covariance, shape (n, n), float, exactly symmetric; or K of them, (K, n, n).
        scale: `SigmaWeights.scale`.
        width: Columns of the result (>= n); columns n: are zero.

    Returns:
        The sigma points, shape (2n + 1, width) (or (K, 2n + 1, width)): the mean, then
        x + U[k], then x - U[k].

    Raises:
        ValueError: P contains infs or NaNs (as scipy raises).
        LinAlgError: scale P (one of them) is not positive definite.

    """
    n = x.shape[-1]
    A = scale * P
    if not np.isfinite(A).all():
        raise ValueError("array must not contain infs or NaNs")
    U = np.linalg.cholesky(A, upper=True)  # raises LinAlgError if not positive definite
    xc = x[..., None, :]
    sigmas = np.zeros((*x.shape[:-1], 2 * n + 1, width))
    sigmas[..., 0, :n] = x
    np.subtract(xc, -U, out=sigmas[..., 1:n + 1, :n])
    np.subtract(xc, U, out=sigmas[..., n + 1:, :n])
    return sigmas


def sigma_points(xs: np.ndarray, Ps: np.ndarray, scale: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The components' sigma points (K, 2 n + 1, 9) and which are their mean alone (K,) bool.

    A component whose covariance is not positive definite is flown as its mean alone (every
    row of its block is the mean; a warning is logged).
    """
    k, dim = xs.shape
    P_sym = Ps + np.swapaxes(Ps, 1, 2)
    P_sym *= 0.5  # 0.5 (P + P^T), in place
    single = np.zeros(k, dtype=bool)
    try:
        return merwe_sigma_points(xs, P_sym, scale, 9), single
    except np.linalg.LinAlgError:
        sigmas = np.zeros((k, 2 * dim + 1, 9))
        for i in range(k):  # find the components that are not positive definite
            try:
                sigmas[i] = merwe_sigma_points(xs[i], P_sym[i], scale, 9)
            except np.linalg.LinAlgError:
                _LOG.warning("predict_strike: covariance is not positive definite; using the "
                             "mean only")
                sigmas[i, :, :dim] = xs[i]
                single[i] = True
        return sigmas, single


def unscented_moments(Y: np.ndarray, valid: np.ndarray, single: np.ndarray, sw: SigmaWeights,
               dim: int) -> tuple[np.ndarray, np.ndarray]:
    """The unscented means (K, 7) and covariances (K, 7, 7) of the components' flown points.

    Y is (K, 2 dim + 1, 7), valid (K, 2 dim + 1) the points that reached the plane. A
    component flown as its mean alone (``single``) has no spread; with points that did not
    reach the plane, the mean is the flown mean and only the pairs that both reached spread.
    Rows of components whose mean did not reach the plane are NaN.
    """
    full = valid.all(axis=1) & ~single
    if full.all():  # every point of every component reached the plane
        means = np.matmul(sw.Wm, Y)
        dev = Y - means[:, None]
        return means, np.matmul(np.swapaxes(sw.Wc[:, None] * dev, 1, 2), dev)
    means = Y[:, 0].copy()
    covs = np.zeros((Y.shape[0], 7, 7))
    if full.any():
        means[full] = np.matmul(sw.Wm, Y[full])
        dev = Y[full] - means[full][:, None]
        covs[full] = np.matmul(np.swapaxes(sw.Wc[:, None] * dev, 1, 2), dev)
    for i in np.flatnonzero(valid[:, 0] & ~full & ~single):
        ok = valid[i].copy()
        pair = ok[1:1 + dim] & ok[1 + dim:]
        ok[1:1 + dim] = pair
        ok[1 + dim:] = pair
        dev = Y[i, ok] - means[i]
        covs[i] = (sw.Wc[ok][:, None] * dev).T @ dev
    return means, covs
