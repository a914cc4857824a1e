"""The transformation system, solved exactly on a time grid (paper eq. 1–2).

Both DMP forms in :mod:`sadmp` reduce to one linear, time-invariant spring–damper driven by a
known input r(t) (the same for every DoF up to the input itself):

    τ² ë = −K e − D τ ė + K r(t)

* Pastor et al. 2009 form (the paper's eq. 1–2, with v = τẋ): e = x − g and
  r = f(u) − (g − x₀) u, since τv̇ = K(g − x) − Dv − K(g − x₀)u + K f(u).
* Moving target / final velocity (Kober et al. 2010, in the form of Mülling et al. 2013, eq. 6):
  e = x − g_m(t) with g_m a fifth-order polynomial from the start state to the goal position and
  velocity, and r = f(u), since τ²ẍ = K(g_m − x) + Dτ(ġ_m − ẋ) + τ²g̈_m + K f(u).

Because r(t) is known in advance, the system is discretised exactly for an input that is
linear between samples (first-order hold, :func:`discretize`) and the whole rollout is one
second-order IIR filter per output (``scipy.signal.lfilter``), vectorised over DoFs and over
batches of rollouts. There is no Euler drift and no per-step Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

__all__ = [
    "Discretization",
    "discretize",
    "solve",
    "step",
    "quintic",
    "quintic_mt",
    "QuinticCoefficients",
]


@dataclass(frozen=True)
class Discretization:
    """Exact discrete form of the transformation system for one (K, D, τ, h).

    z_{k+1} = Φ z_k + B0 r_k + B1 r_{k+1} for z = [e, ė]. For whole trajectories the same
    system is run as one all-pole filter w_k = r_k − a₁w_{k−1} − a₂w_{k−2} followed by the
    numerators ``b_e`` (output e) and ``b_v`` (output ė); ``init`` maps the initial outputs
    (e₀ − b_e0 r₀, ė₀ − b_v0 r₀) to the filter's past values (w_{−1}, w_{−2}).
    """

    K: float
    D: float
    tau: float
    h: float
    Phi: np.ndarray  # (2, 2)
    B0: np.ndarray  # (2,)
    B1: np.ndarray  # (2,)
    a: np.ndarray  # (3,)
    b_e: np.ndarray  # (3,)
    b_v: np.ndarray  # (3,)
    init: np.ndarray  # (2, 2)


@lru_cache(maxsize=256)
def discretize(K: float, D: float, tau: float, h: float) -> Discretization:
    """Discretise τ²ë = −Ke − Dτė + Kr exactly for a piecewise-linear r, step h seconds."""
    Ac = np.array([[0.0, 1.0], [-K / tau**2, -D / tau]])
    Bc = np.array([0.0, K / tau**2])
    M = np.zeros((4, 4))
    M[:2, :2] = Ac
    M[:2, 2] = Bc
    M[2, 3] = 1.0
    E = expm(M * h)
    Phi = E[:2, :2]
    gamma_a, gamma_b = E[:2, 2], E[:2, 3]
    B1 = gamma_b / h
    B0 = gamma_a - B1
    # ξ_k = z_k − B1 r_k obeys ξ_{k+1} = Φ ξ_k + B r_k and z_k = ξ_k + B1 r_k; the transfer
    # function from r to output c·z is (c adj(zI − Φ) B + c·B1 det(zI − Φ)) / det(zI − Φ).
    B = Phi @ B1 + B0
    tr = Phi[0, 0] + Phi[1, 1]
    det = Phi[0, 0] * Phi[1, 1] - Phi[0, 1] * Phi[1, 0]
    Q = np.array([[-Phi[1, 1], Phi[0, 1]], [Phi[1, 0], -Phi[0, 0]]])
    a = np.array([1.0, -tr, det])

    def numerator(c: np.ndarray) -> np.ndarray:
        dd = float(c @ B1)
        return np.array([dd, float(c @ B) - dd * tr, float(c @ Q @ B) + dd * det])

    b_e, b_v = numerator(np.array([1.0, 0.0])), numerator(np.array([0.0, 1.0]))
    # y_0 − b0 r_0 = (b1 − b0 a1) w_{−1} + (b2 − b0 a2) w_{−2} for each output.
    rows = np.array([[b[1] - b[0] * a[1], b[2] - b[0] * a[2]] for b in (b_e, b_v)])
    return Discretization(K=K, D=D, tau=tau, h=h, Phi=Phi, B0=B0, B1=B1, a=a, b_e=b_e,
                          b_v=b_v, init=np.linalg.inv(rows))


def solve(
    disc: Discretization, e0: np.ndarray, ed0: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve the transformation system on the grid t_k = k·h from (e0, ė0).

    Args:
        disc: From :func:`discretize`.
        e0: Initial e, shape (M,) (one entry per DoF and batch member).
        ed0: Initial ė in units/s, shape (M,).
        r: Input on the grid, shape (M, T) (time along the last axis).

    Returns:
        (e, ė, ë), each shape (M, T), in units, units/s and units/s².
    """
    be, bv, a = disc.b_e, disc.b_v, disc.a
    r0 = r[:, 0]
    s1, s2 = disc.init @ np.stack([e0 - be[0] * r0, ed0 - bv[0] * r0])  # w_{−1}, w_{−2}
    zi = np.stack([-a[1] * s1 - a[2] * s2, -a[2] * s1], axis=1)
    W = np.empty((r.shape[0], r.shape[1] + 2))
    W[:, 0], W[:, 1] = s2, s1
    W[:, 2:], _ = lfilter(_ONE, a, r, axis=-1, zi=zi)
    # [e, ė]_k = Σ_j b_j w_{k−j}, in place to keep memory traffic low.
    w0, w1, w2 = W[:, 2:], W[:, 1:-1], W[:, :-2]
    tmp = np.empty_like(r)
    e = np.multiply(w0, be[0])
    e += np.multiply(w1, be[1], out=tmp)
    e += np.multiply(w2, be[2], out=tmp)
    ed = np.multiply(w0, bv[0])
    ed += np.multiply(w1, bv[1], out=tmp)
    ed += np.multiply(w2, bv[2], out=tmp)
    edd = np.subtract(r, e)
    edd *= disc.K / disc.tau**2
    edd -= np.multiply(ed, disc.D / disc.tau, out=tmp)
    return e, ed, edd


_ONE = np.array([1.0])


def step(
    disc: Discretization, e: np.ndarray, ed: np.ndarray, r0: np.ndarray, r1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One exact step of length h: (e, ė) at t → at t + h, for r linear from r0 to r1."""
    z = np.stack([e, ed])
    z1 = disc.Phi @ z + np.outer(disc.B0, r0) + np.outer(disc.B1, r1)
    return z1[0], z1[1]


@dataclass(frozen=True)
class QuinticCoefficients:
    """p(s) = Σ_j c_j s^j on s ∈ [0, T] per DoF; coefficients shape (6, ...); T in seconds."""

    coefficients: np.ndarray
    T: float
    p1: np.ndarray  # end position (...,)
    v1: np.ndarray  # end velocity (...,)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at times ``t`` (T_,), each (T_, ...).

        After the end time the target keeps moving at its end velocity (a moving target,
        Kober et al. 2010): g_m(t) = p1 + v1 (t − T).
        """
        t = np.asarray(t, dtype=float)
        c = self.coefficients
        s = np.minimum(t, self.T).reshape((-1,) + (1,) * (c.ndim - 1))
        p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
        v = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
        acc = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
        late = t > self.T
        if np.any(late):
            dt = (t[late] - self.T).reshape((-1,) + (1,) * (c.ndim - 1))
            p[late] = self.p1 + self.v1 * dt
            v[late] = self.v1
            acc[late] = 0.0
        return p, v, acc


def quintic_mt(
    p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray, T: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-(p1, v1) quintic (zero start and end acceleration) evaluated on ``t``.

    Same polynomial as :func:`quintic` with a0 = a1 = 0, continued after T as the moving
    target p1 + v1 (t − T), in the (M, T_) layout: inputs (M,), outputs (M, T_).
    """
    s = np.minimum(t, T) / T  # normalised time
    # Basis of p(s) in terms of (p0, v0·T, p1, v1·T): Hermite quintic with zero accelerations.
    s2, s3 = s * s, s * s * s
    h_p1 = s3 * (10 - 15 * s + 6 * s2)
    h_v0 = s * (1 - s2 * (6 - 8 * s + 3 * s2))
    h_v1 = s3 * (-4 + 7 * s - 3 * s2)
    dh_p1 = 30 * s2 * (1 - s) ** 2
    dh_v0 = 1 - s2 * (18 - 32 * s + 15 * s2)
    dh_v1 = s2 * (-12 + 28 * s - 15 * s2)
    ddh_p1 = 60 * s * (1 - 3 * s + 2 * s2)
    ddh_v0 = -s * (36 - 96 * s + 60 * s2)
    ddh_v1 = s * (-24 + 84 * s - 60 * s2)
    dp, v0T, v1T = (p1 - p0)[:, None], (v0 * T)[:, None], (v1 * T)[:, None]
    p = p0[:, None] + dp * h_p1 + v0T * h_v0 + v1T * h_v1
    v = (dp * dh_p1 + v0T * dh_v0 + v1T * dh_v1) / T
    acc = (dp * ddh_p1 + v0T * ddh_v0 + v1T * ddh_v1) / T**2
    late = t > T
    if np.any(late):
        p[:, late] = p1[:, None] + v1[:, None] * (t[late] - T)
        v[:, late] = v1[:, None]
        acc[:, late] = 0.0
    return p, v, acc


def quintic(
    p0: np.ndarray,
    v0: np.ndarray,
    a0: np.ndarray,
    p1: np.ndarray,
    v1: np.ndarray,
    a1: np.ndarray,
    T: float,
) -> QuinticCoefficients:
    """Fifth-order polynomial from (p0, v0, a0) at 0 to (p1, v1, a1) at T, per entry (...,)."""
    c0, c1, c2 = p0, v0, a0 / 2.0
    dp = p1 - (c0 + c1 * T + c2 * T**2)
    dv = v1 - (c1 + 2 * c2 * T)
    da = a1 - 2 * c2
    c3 = (10 * dp - 4 * dv * T + 0.5 * da * T**2) / T**3
    c4 = (-15 * dp + 7 * dv * T - da * T**2) / T**4
    c5 = (6 * dp - 3 * dv * T + 0.5 * da * T**2) / T**5
    return QuinticCoefficients(np.stack([c0, c1, c2, c3, c4, c5]), float(T), p1.copy(), v1.copy())
