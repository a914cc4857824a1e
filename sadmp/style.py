"""The adaptive goal-to-style mechanism (paper §4.2.2, eq. 9–13), per DoF.

For one DoF with principal goals sorted g_1 < … < g_M (each DoF has its own sort order) and a
new goal g_new:

* if g_k ≤ g_new ≤ g_{k+1}: with d(g) = |g_new − g| (eq. 9),
  w_new = (d(g_k) w_{k+1} + d(g_{k+1}) w_k) / (d(g_k) + d(g_{k+1}))   (eq. 13, first case);
* if g_new < g_1: w_new = w_1; if g_new > g_M: w_new = w_M              (eq. 13, other cases).

The blend is linear in the weights, so the same convex coefficients also blend the forcing
terms (eq. 10–12). The coefficients are continuous in g_new.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from .exceptions import InvalidParameterError

__all__ = ["style_coefficients", "blend"]


def style_coefficients(principal_goals: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Convex coefficients of eq. 13 for every DoF and every new goal.

    Args:
        principal_goals: g_k, shape (M, D), M ≥ 2 styles.
        goals: New goals, shape (D,) or (B, D).

    Returns:
        Coefficients c, shape (D, M) or (B, D, M): w_new[d] = Σ_k c[d, k] w_k[d].
    """
    G = np.asarray(principal_goals, dtype=float)
    if G.ndim != 2 or G.shape[0] < 2:
        raise InvalidParameterError(f"principal_goals must be (M >= 2, D), got {G.shape}")
    g = np.asarray(goals, dtype=float)
    if g.shape == (G.shape[1],):
        fast = _one_goal(G, g)
        if fast is not None:
            return fast
    single = g.ndim == 1
    g = np.atleast_2d(g)
    if g.shape[1] != G.shape[1]:
        raise InvalidParameterError(f"goal has {g.shape[1]} DoFs, the model has {G.shape[1]}")
    if not np.all(np.isfinite(g)):
        raise InvalidParameterError(f"goal must be finite, got {g.tolist()}")
    n_b, n_d = g.shape
    M = G.shape[0]
    coeff = np.zeros((n_b, n_d, M))
    rows = np.arange(n_b)
    for d in range(n_d):
        order = np.argsort(G[:, d], kind="stable")  # this DoF's own sort order
        gs = G[order, d]
        gn = g[:, d]
        below, above = gn <= gs[0], gn >= gs[-1]
        k = np.clip(np.searchsorted(gs, gn, side="right") - 1, 0, M - 2)
        d_lo = np.abs(gn - gs[k])  # d(g_k), eq. 9
        d_hi = np.abs(gn - gs[k + 1])  # d(g_{k+1})
        total = d_lo + d_hi
        same = total == 0.0  # g_k = g_{k+1} = g_new: both styles equally
        safe = np.where(same, 1.0, total)
        c_hi = np.where(same, 0.5, d_lo / safe)  # weight of w_{k+1}
        c_lo = np.where(same, 0.5, d_hi / safe)  # weight of w_k
        c = np.zeros((n_b, M))
        c[rows, order[k]] += c_lo
        c[rows, order[k + 1]] += c_hi
        c[below] = 0.0
        c[below, order[0]] = 1.0  # eq. 13: g_new < g_1 → w_1
        c[above & ~below] = 0.0
        c[above & ~below, order[-1]] = 1.0  # eq. 13: g_new > g_M → w_M
        coeff[:, d, :] = c
    return coeff[0] if single else coeff


def _one_goal(G: np.ndarray, g: np.ndarray) -> np.ndarray | None:
    """:func:`style_coefficients` of one goal g (D,) in scalar arithmetic, shape (D, M).

    The same IEEE operations as the vectorised form, so the same bits; None for a non-finite
    goal or principal goal (the vectorised form reports or handles those). Each DoF's sorted
    principal goals are kept per principal-goal array (`_sorted_goals`).
    """
    goal = g.tolist()
    if not all(math.isfinite(v) for v in goal):
        return None
    columns = _sorted_goals(G)
    if columns is None:
        return None
    M = G.shape[0]
    rows = []
    for gn, (gs, order) in zip(goal, columns, strict=True):
        row = [0.0] * M
        if gn <= gs[0]:
            row[order[0]] = 1.0  # eq. 13: g_new < g_1 → w_1
        elif gn >= gs[-1]:
            row[order[-1]] = 1.0  # eq. 13: g_new > g_M → w_M
        else:
            k = min(max(bisect_right(gs, gn) - 1, 0), M - 2)
            d_lo, d_hi = abs(gn - gs[k]), abs(gn - gs[k + 1])  # d(g_k), d(g_{k+1}), eq. 9
            total = d_lo + d_hi
            if total == 0.0:  # g_k = g_{k+1} = g_new: both styles equally
                row[order[k]] = row[order[k + 1]] = 0.5
            else:
                row[order[k]], row[order[k + 1]] = d_hi / total, d_lo / total
        rows.append(row)
    return np.array(rows)


_SORTED: dict[tuple[tuple[int, ...], bytes], list[tuple[list[float], list[int]]] | None] = {}
_SORTED_SIZE = 16  # principal-goal arrays kept


def _sorted_goals(G: np.ndarray) -> list[tuple[list[float], list[int]]] | None:
    """Per DoF of G (M, D): its principal goals sorted and their stable sort order.

    None if G is not finite. Kept for the last ``_SORTED_SIZE`` arrays (keyed by their bytes).
    """
    key = (G.shape, G.tobytes())
    if key in _SORTED:
        return _SORTED[key]
    cols = G.T.tolist()  # (D, M)
    out = None
    if all(math.isfinite(v) for col in cols for v in col):
        out = [([col[i] for i in order], order) for col, order in
               zip(cols, np.argsort(G, axis=0, kind="stable").T.tolist(), strict=True)]
    if len(_SORTED) >= _SORTED_SIZE:
        _SORTED.clear()
    _SORTED[key] = out
    return out


def blend(coefficients: np.ndarray, principal_weights: np.ndarray) -> np.ndarray:
    """w_new (eq. 13) from coefficients (D, M) or (B, D, M) and weights (M, D, N)."""
    return np.einsum("...dm,mdn->...dn", coefficients, principal_weights)
