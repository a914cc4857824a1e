"""Options beyond the paper that generalize better to held-out demonstrations.

Each function changes one step of the paper's goal-to-style mechanism (§4.2.2); the paper's own
rule, eq. 13, stays in :mod:`.style` and is what ``method="sadmp"`` always uses.

* :func:`scaled_coefficients` (``method="scaled"``): eq. 9–13 with one distance over all DoFs,
  each divided by its spread, instead of one sort and one distance per DoF.
* :func:`choose_n_styles` (``n_styles="auto"``): the number of styles M by the silhouette
  criterion on the PDM's first two principal components, instead of a fixed M.
* :class:`LocalBlend` (``method="local"``): locally weighted linear regression of the weights
  of *every* demonstration on its goal, instead of eq. 13 between the M principal
  trajectories; its bandwidth is chosen by leave-one-out over the demonstrations, or
  (:class:`LocalMixture`, ``local_average=True``) every candidate bandwidth's blend is averaged
  with weights from its leave-one-out error (:func:`average_weights`).
* :func:`line_weights` (``local_frame="line"``): the blended demonstrations are moved to a
  new start and goal along straight lines in normalised time, not by the DMP's own response.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.cluster import KMeans
from sklearn.metrics import silhouette_score

from .exceptions import InvalidParameterError
from .learning import least_squares
from .system import DMPSystem

__all__ = ["BANDWIDTHS", "FRAMES", "RIDGES", "LocalBlend", "LocalMixture", "average_weights",
           "blended_weights", "choose_n_styles", "goal_scale", "line_weights",
           "loo_rollout_error", "scaled_coefficients"]

#: How ``method="local"`` moves the blended demonstrations to a new start and goal: by the
#: DMP's own response to the changed x₀ and g (``"dmp"``), or along straight lines in
#: normalised time (``"line"``, :func:`line_weights`).
FRAMES = ("dmp", "line")

#: Bandwidths h tried by the leave-one-out choice of :class:`LocalBlend`, in units of the
#: scaled goal distance (``inf``: every demonstration weighs alike).
BANDWIDTHS = (0.05, 0.1, 0.15, 0.25, 0.4, 0.6, 1.0, 1.6, 2.5, np.inf)
#: Ridges ρ tried by the same choice (relative to Σk).
RIDGES = (0.005, 0.05, 0.3, 2.0)


def goal_scale(goals: np.ndarray) -> np.ndarray:
    """Per-DoF spread s_d of goals (n, D): their standard deviation, floored, shape (D,).

    The floor (1e-3 of the largest spread, and > 0) keeps a DoF whose goals all agree from
    dividing by zero.
    """
    s = np.std(np.asarray(goals, dtype=float), axis=0)
    return np.maximum(s, max(1e-3 * float(s.max()), 1e-12))


def scaled_coefficients(principal_goals: np.ndarray, goals: np.ndarray,
                        scale: np.ndarray) -> np.ndarray:
    """Eq. 9–13 with a scaled distance over all DoFs, the same coefficients for every DoF.

    With z = g/s (s the per-DoF spread of :func:`goal_scale`), d(g) = ‖z − z_new‖ replaces
    eq. 9's per-DoF |g_new − g|. The pair (g_k, g_l) of eq. 13's first case is the segment
    nearest to g_new among those onto which g_new projects inside (λ = ⟨z_new − z_k,
    z_l − z_k⟩/‖z_l − z_k‖² ∈ [0, 1]; in 1-D: the two goals around g_new), and every DoF
    gets w_new = (d(g_k) w_l + d(g_l) w_k)/(d(g_k) + d(g_l)). Where g_new projects inside no
    segment, the nearest style alone is used, as eq. 13 clamps below g_1 and above g_M.

    Args:
        principal_goals: g_k, shape (M, D), M ≥ 2.
        goals: New goals, shape (D,) or (B, D).
        scale: s, shape (D,), > 0.

    Returns:
        Coefficients, shape (D, M) or (B, D, M) (each DoF's row the same).
    """
    G = np.asarray(principal_goals, dtype=float) / scale
    g = np.asarray(goals, dtype=float)
    single = g.ndim == 1
    z = np.atleast_2d(g) / scale
    if not np.all(np.isfinite(z)):
        raise InvalidParameterError(f"goal must be finite, got {g.tolist()}")
    M = G.shape[0]
    dist = np.linalg.norm(z[:, None, :] - G[None], axis=2)  # (B, M)
    coeff = np.zeros((z.shape[0], M))
    coeff[np.arange(z.shape[0]), np.argmin(dist, axis=1)] = 1.0  # no segment: nearest style
    best = np.full(z.shape[0], np.inf)  # distance of g_new to the chosen segment
    best_len = np.full(z.shape[0], np.inf)
    for k in range(M):
        for m in range(k + 1, M):
            seg = G[m] - G[k]
            lam = (z - G[k]) @ seg / max(float(seg @ seg), 1e-300)
            off = np.linalg.norm(z - G[k] - np.outer(lam, seg), axis=1)
            length = float(np.sqrt(seg @ seg))
            tie = np.abs(off - best) <= 1e-12 * (1.0 + best)  # the shorter segment wins
            use = (lam >= 0.0) & (lam <= 1.0) & ((off < best) & ~tie | tie & (length < best_len))
            dk, dm = dist[use, k], dist[use, m]
            total = np.where(dk + dm > 0.0, dk + dm, 1.0)
            coeff[use] = 0.0
            coeff[use, m] = dk / total
            coeff[use, k] = dm / total
            best[use] = off[use]
            best_len[use] = length
    out = np.repeat(coeff[:, None, :], G.shape[1], axis=1)
    return out[0] if single else out


def choose_n_styles(embedding: np.ndarray, max_styles: int, seed: int, n_init: int = 4) -> int:
    """The number of styles M in 2..max_styles of the best silhouette of seeded k-means.

    Args:
        embedding: PDM coordinates of the demonstrations, shape (n, ≥ 2); the first two
            components are clustered, as the PDM does.
        max_styles: Largest M tried (at most n − 1).
        seed: k-means seed.
        n_init: k-means restarts.

    Returns:
        M (2 when fewer than 4 demonstrations).
    """
    X = np.asarray(embedding, dtype=float)[:, :2]
    best, best_score = 2, -np.inf
    for m in range(2, min(int(max_styles), X.shape[0] - 1) + 1):
        labels = KMeans(n_clusters=m, n_init=n_init, random_state=seed).fit_predict(X)
        if np.bincount(labels, minlength=m).min() == 0 or len(set(labels)) < 2:
            continue
        score = float(silhouette_score(X, labels))
        if score > best_score:
            best, best_score = m, score
    return best


@dataclass
class LocalBlend:
    """Locally weighted linear regression of the demonstrations' weights on their goals.

    For a new goal g with z_j = (g_j − g)/s (s from :func:`goal_scale`) and kernel
    k_j = exp(−‖z_j‖²/(2h²)), the weights are w_new = Σ_j c_j w_j with c the intercept row of
    the weighted least-squares fit w_j ≈ a + B z_j (ridge ``ridge``·Σk on B, so that few or
    clustered goals stay well posed):

        c = e₁ᵀ (Xᵀ K X + R)⁻¹ Xᵀ K,   X_j = [1, z_jᵀ],   K = diag(k),   R = diag(0, ρΣk, …).

    This replaces eq. 13's blend of two principal weights by a blend of all demonstrations:
    h → 0 gives the nearest demonstration's weights, h → ∞ a global linear trend of the
    weights over the goals. Σ_j c_j = 1, so a goal-independent forcing term is reproduced.

    Attributes:
        goals: g_j, shape (n, D).
        scale: s, shape (D,).
        bandwidth: h, in scaled-goal units (``inf``: k ≡ 1).
        ridge: ρ (relative to Σk).
    """

    goals: np.ndarray
    scale: np.ndarray
    bandwidth: float
    ridge: float = 0.05

    def coefficients(self, goal: np.ndarray, exclude: int | np.ndarray | None = None
                     ) -> np.ndarray:
        """C for goals (D,) → (n,), or (B, D) → (B, n); ``exclude`` drops one demonstration."""
        g = np.asarray(goal, dtype=float)
        if not np.all(np.isfinite(g)):
            raise InvalidParameterError(f"goal must be finite, got {g.tolist()}")
        z = (self.goals[None] - np.atleast_2d(g)[:, None, :]) / self.scale  # (B, n, D)
        d2 = np.einsum("bnd,bnd->bn", z, z)
        if exclude is not None:  # one index, or one a goal row
            d2[np.arange(d2.shape[0]), exclude] = np.inf
        # Shifted by the nearest demonstration's distance: the same c, and no underflow.
        k = (np.isfinite(d2).astype(float) if np.isinf(self.bandwidth) else np.exp(
            -0.5 * (d2 - d2.min(axis=1, keepdims=True)) / self.bandwidth**2))
        X = np.concatenate([np.ones(z.shape[:2] + (1,)), z], axis=2)  # (B, n, 1 + D)
        XtK = np.swapaxes(X * k[:, :, None], 1, 2)  # (B, 1 + D, n)
        A = XtK @ X
        reg = np.full(X.shape[2], self.ridge)
        reg[0] = 0.0
        A += k.sum(axis=1)[:, None, None] * np.diag(reg)[None]
        c = np.linalg.solve(A, XtK)[:, 0, :]  # (B, n)
        return c[0] if g.ndim == 1 else c

    def leave_one_out(self) -> np.ndarray:
        """Row j: the coefficients of demonstration j's goal from the others', shape (n, n)."""
        return self.coefficients(self.goals, exclude=np.arange(self.goals.shape[0]))

    @classmethod
    def fit(cls, goals: np.ndarray, loo_error: Callable[[np.ndarray], float],
            ridges: Sequence[float] = RIDGES, bandwidths: Sequence[float] = BANDWIDTHS,
            average: bool = False) -> LocalBlend | LocalMixture:
        """Choose h and ρ by leave-one-out, or average every candidate by its error.

        Args:
            goals: g_j, shape (n, D), n ≥ 2.
            loo_error: The error of predicting every demonstration with the coefficients of
                :meth:`leave_one_out` (n, n) (e.g. the summed squared error of the
                rollouts to each demonstration's start, goal and duration).
            ridges: Candidates for ρ.
            bandwidths: Candidates for h.
            average: False: the blend of the (h, ρ) of the least leave-one-out error; True:
                the :class:`LocalMixture` of all candidates, weighted by
                :func:`average_weights` of their errors.

        Returns:
            The chosen blend, or the mixture.
        """
        goals = np.asarray(goals, dtype=float)
        scale = goal_scale(goals)
        blends = [cls(goals, scale, float(h), float(r)) for h in bandwidths for r in ridges]
        errors = np.array([float(loo_error(b.leave_one_out())) for b in blends])
        errors[~np.isfinite(errors)] = np.inf  # a failed candidate never wins nor weighs
        if average:
            return LocalMixture(blends, average_weights(errors, goals.shape[0]))
        return blends[int(np.argmin(errors))]  # of equal errors the first


def average_weights(errors: np.ndarray, n_demos: int) -> np.ndarray:
    """Model-averaging weights π_c ∝ (E_c/E_min)^(−n/2) of candidates of LOO errors E_c.

    The pseudo-Bayesian model average of leave-one-out predictions (Akaike-type weights):
    with Gaussian residuals whose variance is estimated from the candidate's own error, its
    leave-one-out log-likelihood is −(n/2) ln E_c + const, n the number of demonstrations
    (one independent observation each: the samples of one demonstration are strongly
    correlated), and π_c ∝ exp(log-likelihood_c). The best candidate weighs most; one twice
    as bad with n = 6 weighs 1/8 of it.

    Args:
        errors: E_c > 0, shape (c,) (summed squared leave-one-out errors).
        n_demos: n ≥ 1.

    Returns:
        π, shape (c,), ≥ 0, summing to 1.
    """
    e = np.maximum(np.asarray(errors, dtype=float), 1e-300)
    log_w = -0.5 * n_demos * (np.log(e) - np.log(e.min()))
    w = np.exp(log_w)
    return w / w.sum()


@dataclass
class LocalMixture:
    """The average of :class:`LocalBlend` candidates: c = Σ_c π_c c^(c) (``local_average``).

    Every rollout is linear in the coefficients (the weights of :func:`blended_weights` and
    the blended final velocity are, and Σ π_c = 1), so this is the π-weighted average of the
    candidates' rollouts, computed as one rollout.

    Attributes:
        members: The candidates, same goals and scale.
        weights: π_c, shape (len(members),), summing to 1 (:func:`average_weights`).
        spaces: Where each member blends (``local_space="both"``: ``"trajectory"`` or
            ``"weights"``, :func:`sadmp.stretch.fit_spaces`), or None (one space).
    """

    members: list[LocalBlend]
    weights: np.ndarray
    spaces: tuple[str, ...] | None = None

    def part(self, space: str) -> tuple[float, LocalMixture | None]:
        """The share Σ π_c of the members of ``space`` and their mixture, renormalised."""
        keep = [i for i, s in enumerate(self.spaces or ()) if s == space]
        share = float(sum(self.weights[i] for i in keep))
        if share <= 0.0:
            return 0.0, None
        return share, LocalMixture([self.members[i] for i in keep],
                                   np.array([self.weights[i] for i in keep]) / share)

    @property
    def goals(self) -> np.ndarray:
        """g_j, shape (n, D)."""
        return self.members[0].goals

    def coefficients(self, goal: np.ndarray, exclude: int | np.ndarray | None = None
                     ) -> np.ndarray:
        """Σ_c π_c of the members' :meth:`LocalBlend.coefficients`, (n,) or (B, n)."""
        return sum(p * m.coefficients(goal, exclude) for p, m in zip(self.weights,
                                                                     self.members, strict=True))

    def leave_one_out(self) -> np.ndarray:
        """Row j: the coefficients of demonstration j's goal from the others', shape (n, n)."""
        return self.coefficients(self.goals, exclude=np.arange(self.goals.shape[0]))


def line_weights(system: DMPSystem, n_samples: int = 400) -> np.ndarray:
    """Weights (D, N) of the forcing term of a straight-line change of a movement's extent.

    A demonstration y (start x₀ⱼ, goal gⱼ) rolled out with its own weights to a new x₀ and g
    becomes y plus the DMP's response to Δx₀ = x₀ − x₀ⱼ and Δg = g − gⱼ. Adding
    Δ·f_line to its forcing term, Δ = (g − x₀) − (gⱼ − x₀ⱼ) per DoF, makes the change the
    straight lines y + (1 − s)Δx₀ + sΔg of the stretched demonstration instead (s = t/τ).
    From eq. 6, f_line(s) = D/K + u − 1 + s in the paper's form, and
    f_line(s) = (−q″(s) + D(1 − q′(s)) + K(s − q(s)))/K with q = 10s³ − 15s⁴ + 6s⁵ in the
    moving-target form (whose target already moves by q). Fitted on the shared kernels by
    least squares (λ = 1e-8).

    Args:
        system: The equations and kernels.
        n_samples: Points of s in [0, 1] the fit uses.

    Returns:
        Weights, shape (D, N_max).
    """
    s = np.linspace(0.0, 1.0, n_samples)
    u = system.canonical.phase(s, 1.0)
    K, D = system.K, system.D
    if system.final_velocity:
        q = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        dq = 30.0 * s**2 * (1.0 - s) ** 2
        ddq = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s**2)
        f = (-ddq + D * (1.0 - dq) + K * (s - q)) / K
    else:
        f = D / K + u - 1.0 + s
    return least_squares(system.kernels, u, np.repeat(f[:, None], system.n_dims, axis=1), 1e-8)


def blended_weights(C: np.ndarray, x0: np.ndarray, goal: np.ndarray, weights: np.ndarray,
                    goals: np.ndarray, starts: np.ndarray, line: np.ndarray | None
                    ) -> np.ndarray:
    """w_new = Σⱼ cⱼ wⱼ, plus the straight-line frame's term when ``line`` is given.

    With the frame (:func:`line_weights`): w_new = Σⱼ cⱼ wⱼ + ((g − x₀) − Σⱼ cⱼ (gⱼ − x₀ⱼ))
    f_line per DoF, i.e. Σⱼ cⱼ of each demonstration moved to (x₀, g) along straight lines.

    Args:
        C: Coefficients, (n,) or (B, n).
        x0: New starts, (D,) or (B, D).
        goal: New goals, (D,) or (B, D).
        weights: wⱼ, (n, D, N).
        goals: gⱼ, (n, D).
        starts: x₀ⱼ, (n, D).
        line: f_line's weights (D, N), or None (the DMP's own response).

    Returns:
        Weights, (D, N) or (B, D, N).
    """
    w = np.einsum("...j,jdn->...dn", C, weights)
    if line is None:
        return w
    extent = (np.asarray(goal, dtype=float) - x0) - C @ (goals - starts)  # (..., D)
    return w + extent[..., None] * line


def loo_rollout_error(system: DMPSystem, demos: Sequence[tuple[np.ndarray, np.ndarray]],
                      durations: np.ndarray,
                      weights_of: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
                      goal_velocities: np.ndarray) -> Callable[[np.ndarray], float]:
    """The leave-one-out error of blended demonstration weights (for :meth:`LocalBlend.fit`).

    Demonstration j is rolled out with the weights ``weights_of(C, x0, g)`` (e.g.
    :func:`blended_weights`: Σ_i C[j, i] w_i) and the final velocity Σ_i C[j, i] ġ_i to its
    own start, goal and duration; the error is the summed squared
    difference on normalised time (50 points), each DoF divided by its range over the
    demonstrations.

    Args:
        system: The fitted equations and kernels.
        demos: The demonstrations ``(t, x)`` as learned (t from 0 [s], x (T, D)).
        durations: τ_j [s], shape (n,).
        weights_of: Coefficients (n, n), starts (n, D) and goals (n, D) → weights (n, D, N).
        goal_velocities: ġ_j [units/s], shape (n, D).

    Returns:
        C (n, n) → error.
    """
    s = np.linspace(0.0, 1.0, 50)
    truth = np.stack([np.stack([np.interp(s, t / t[-1], x[:, d]) for d in range(x.shape[1])],
                               axis=1) for t, x in demos])
    spread = np.maximum(np.ptp(np.concatenate([x for _, x in demos]), axis=0), 1e-12)
    x0, g = truth[:, 0], truth[:, -1]
    tau = np.asarray(durations, dtype=float)[:, None]

    def error(C: np.ndarray) -> float:
        gd = (C @ goal_velocities) * tau if system.final_velocity else None  # per unit s
        r = system.rollout(weights_of(C, x0, g), x0, g, 1.0, 1.0 / 49, goal_velocity=gd)
        return float(np.sum(((r.x[:, :50] - truth) / spread) ** 2))
    return error
