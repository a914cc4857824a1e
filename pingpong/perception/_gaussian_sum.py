"""The Gaussian sums of the ball filter: the split spin prior, the update, pruning and merging."""

from __future__ import annotations

import numpy as np

from pingpong.ball import BallModelError

__all__ = ["as_components", "measure_components", "moments", "reduce_components",
           "split_spin"]

# The split of N(0, 1) into seven N(mu_i, 0.4^2), mu_i = 0.7464 (i - 3), weights proportional
# to exp(-mu_i^2 / (2 0.935^2)): the sum's variance 0.9998, its integrated squared difference
# to N(0, 1) 8e-5 (spacing and weights fitted with the variance kept). Five components per
# axis (the variance 0.9994) left the NEES of tests/test_estimator.py at 10.8, three 16.0
# (docs/physics.md).
_SPLIT_SD = 0.4
_SPLIT_MEANS = 0.7464 * np.arange(-3.0, 4.0)
_SPLIT_WEIGHTS = np.exp(-_SPLIT_MEANS**2 / (2.0 * 0.935**2))
_SPLIT_WEIGHTS /= _SPLIT_WEIGHTS.sum()
_PRUNE = 1e-4  # -, a component below this fraction of the total weight is dropped
_MERGE = 1.0  # -, components within this squared Mahalanobis distance of a heavier one merge


def split_spin(x: np.ndarray, P: np.ndarray, sigma: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The components of a spin prior N(0, sigma^2 I) split across the velocity x[3:6].

    Returns (means (49, 9), covariances (49, 9, 9), weights (49,)): the 7 x 7 grid of
    `_SPLIT_MEANS` sigma along two axes across the velocity, sd `_SPLIT_SD` sigma along them
    and sigma along the velocity (the spin along v does not lift: only a bounce tells it).
    """
    v_hat = x[3:6] / max(float(np.linalg.norm(x[3:6])), 1e-9)
    e1 = np.cross(v_hat, [0.0, 0.0, 1.0])
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.cross(v_hat, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(v_hat, e1)
    a, b = np.meshgrid(_SPLIT_MEANS, _SPLIT_MEANS, indexing="ij")
    xs = np.repeat(x[None], a.size, axis=0)
    xs[:, 6:9] = sigma * (a.reshape(-1, 1) * e1 + b.reshape(-1, 1) * e2)
    spin = sigma**2 * (_SPLIT_SD**2 * (np.outer(e1, e1) + np.outer(e2, e2))
                       + np.outer(v_hat, v_hat))
    Ps = np.repeat(P[None], a.size, axis=0)
    Ps[:, 6:9, 6:9] = spin
    w = np.outer(_SPLIT_WEIGHTS, _SPLIT_WEIGHTS).reshape(-1)
    return xs, Ps, w


def moments(xs: np.ndarray, Ps: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (n,) and covariance (n, n) of the weighted sum of N(xs[k], Ps[k])."""
    mean = w @ xs
    d = xs - mean
    return mean, np.einsum("k,kij->ij", w, Ps) + (d * w[:, None]).T @ d


def measure_components(xs: np.ndarray, Ps: np.ndarray, w: np.ndarray, z: np.ndarray, R: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each component's position update (Kalman) and the weights times the likelihoods.

    Returns (means (K', 9), covariances (K', 9, 9), weights (K',)) without the components
    below `_PRUNE` of the total weight, the near ones merged (`_merge`: within a squared
    Mahalanobis distance `_MERGE` of a heavier one).
    """
    y = z - xs[:, 0:3]  # (K, 3)
    S = Ps[:, 0:3, 0:3] + R  # (K, 3, 3)
    S_inv = np.linalg.inv(S)
    gain = Ps[:, :, 0:3] @ S_inv  # (K, 9, 3)
    xs = xs + (gain @ y[:, :, None])[:, :, 0]
    Ps = Ps - gain @ Ps[:, 0:3, :]  # (I - K H) P, H = [I 0]
    Ps += np.swapaxes(Ps, 1, 2)
    Ps *= 0.5  # made exactly symmetric
    log_like = -0.5 * (np.sum((S_inv @ y[:, :, None])[:, :, 0] * y, axis=1)
                       + np.log(np.linalg.det(S)))
    log_w = np.log(w) + log_like
    w = np.exp(log_w - log_w.max())
    w /= w.sum()
    keep = w >= _PRUNE
    xs, Ps, w = xs[keep], Ps[keep], w[keep] / w[keep].sum()
    if len(w) == 1:
        return xs, Ps, w
    order = np.argsort(-w)
    xs, Ps, w = xs[order], Ps[order], w[order]
    return _merge(xs, Ps, w, _near(xs, Ps, _MERGE))


def reduce_components(xs: np.ndarray, Ps: np.ndarray, w: np.ndarray, max_cost: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sum with the components whose merging costs less than ``max_cost`` merged.

    The cost of merging component k into a heavier one i is 0.5 w_i w_k / (w_i + w_k) d^2,
    d^2 the squared Mahalanobis distance of k's mean under P_i: for near components of
    equal covariances, Runnalls' (2007) bound on the Kullback-Leibler divergence of the sum
    merged from the sum, to first order. Light components far out thus merge, heavy ones
    only when close; each merge keeps the merged components' weight, mean and covariance.

    Args:
        xs: Means (K, n).
        Ps: Covariances (K, n, n).
        w: Weights (K,), summing to 1.
        max_cost: The largest cost merged, nats (>= 0).

    Returns:
        (means (K', n), covariances (K', n, n), weights (K',)), heaviest first.
    """
    if len(w) == 1:
        return xs, Ps, w
    order = np.argsort(-w)
    xs, Ps, w = xs[order], Ps[order], w[order]
    if max_cost <= 0.0:
        return xs, Ps, w
    harmonic = w[:, None] * w[None, :] / (w[:, None] + w[None, :])
    return _merge(xs, Ps, w, _near(xs, Ps, 2.0 * max_cost / harmonic))


def _near(xs: np.ndarray, Ps: np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """Whether d2[i, k] < limit (K, K): d2 the squared Mahalanobis distance of mean k under P_i.

    ``limit`` is a positive number or (K, K) of them. d2 is at least the largest squared
    distance in one coordinate over its variance (a marginal's), so d2 is solved only for the
    pairs that this bound leaves below the limit.
    """
    d = xs[None, :] - xs[:, None]  # d[i, k] = x_k - x_i
    near = np.max(d * d / np.diagonal(Ps, axis1=1, axis2=2)[:, None, :], axis=-1) < limit
    rows = np.flatnonzero(near.sum(axis=1) > 1)  # (the diagonal is near)
    if rows.size:
        d2 = np.sum((d[rows] @ np.linalg.inv(Ps[rows])) * d[rows], axis=-1)
        near[rows] &= d2 < (limit if np.ndim(limit) == 0 else limit[rows])
    return near


def _merge(xs: np.ndarray, Ps: np.ndarray, w: np.ndarray, near: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Components (heaviest first) merged into the heaviest one left where ``near`` (K, K).

    Each merge keeps the merged components' weight, mean and covariance (Salmond's joining);
    a component merged with none is kept as it is.
    Returns (means (K', n), covariances (K', n, n), weights (K',)), heaviest first.
    """
    k = len(w)
    if near.sum() == k:
        return xs, Ps, w  # none near another
    if near[0].all():  # all into the heaviest
        mean, cov = moments(xs, Ps, w / w.sum())
        return mean[None], cov[None], np.array([w.sum()])
    label = np.empty(k, dtype=int)
    left = np.ones(k, dtype=bool)
    n = 0
    for i in range(k):
        if left[i]:
            group = left & near[i]
            label[group] = n
            left &= ~group
            n += 1
    member = np.zeros((n, k))
    member[label, np.arange(k)] = w  # each group's members' weights
    out_w = member.sum(axis=1)
    out_x = member @ xs / out_w[:, None]
    d = xs - out_x[label]
    out_P = np.tensordot(member, Ps + d[:, :, None] * d[:, None, :], axes=1) / out_w[:, None, None]
    alone = np.flatnonzero(np.bincount(label, minlength=n)[label] == 1)
    out_x[label[alone]], out_P[label[alone]], out_w[label[alone]] = xs[alone], Ps[alone], w[alone]
    return out_x, out_P, out_w


def as_components(x: np.ndarray, P: np.ndarray, weights: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The estimate as components: means (K, n), covariances (K, n, n), weights (K,)."""
    x = np.asarray(x, float)
    P = np.asarray(P, float)
    xs, Ps = (x[None], P[None]) if x.ndim == 1 else (x, P)
    if (xs.ndim != 2 or xs.shape[1] not in (6, 9)
            or Ps.shape != (xs.shape[0], xs.shape[1], xs.shape[1])):
        raise BallModelError(f"x must have 6 or 9 entries (or K rows of them) and P match, got "
                             f"{x.shape}, {P.shape}")
    k = xs.shape[0]
    w = np.full(k, 1.0 / k) if weights is None else np.asarray(weights, float).reshape(-1)
    if w.shape != (k,) or not np.all(np.isfinite(w)) or np.any(w < 0.0) or w.sum() <= 0.0:
        raise BallModelError(f"weights must be {k} finite non-negative numbers with a positive "
                             f"sum, got {weights!r}")
    return xs, Ps, w / w.sum()
