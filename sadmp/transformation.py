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

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

try:  # a dependency of scikit-learn; without it expm simply runs with the BLAS's own threads
    from threadpoolctl import ThreadpoolController
except ImportError:  # pragma: no cover
    ThreadpoolController = None

__all__ = [
    "Discretization",
    "QuinticBasis",
    "discretize",
    "filter_start",
    "quintic",
    "quintic_basis",
    "quintic_mt",
    "quintic_mt_stacked",
    "serial_blas",
    "solve",
    "solve_stacked",
    "step",
    "QuinticCoefficients",
]

_BLAS_LOCK = threading.Lock()
_BLAS_LIBS: list = []  # threadpoolctl controllers of the loaded BLAS libraries, found once
_BLAS_FOUND = False


@contextmanager
def serial_blas() -> Iterator[None]:
    """Run the body with every loaded BLAS limited to one thread, then restore the counts.

    For tiny matrices only: OpenBLAS hands the 4×4 solve inside ``scipy.linalg.expm`` to its
    thread pool, whose wake-up costs up to milliseconds on a busy machine; the result is the
    same to the bit (each thread solves whole right-hand-side columns).
    """
    global _BLAS_FOUND
    with _BLAS_LOCK:
        if not _BLAS_FOUND:
            _BLAS_FOUND = True
            try:
                if ThreadpoolController is not None:
                    _BLAS_LIBS.extend(lib for lib in ThreadpoolController().lib_controllers
                                      if lib.user_api == "blas")
            except Exception:  # a library threadpoolctl cannot handle: leave the threads alone
                _BLAS_LIBS.clear()
        saved = [(lib, lib.num_threads) for lib in _BLAS_LIBS]
        saved = [(lib, n) for lib, n in saved if n > 1]
        for lib, _ in saved:
            lib.set_num_threads(1)
        try:
            yield
        finally:
            for lib, n in saved:
                lib.set_num_threads(n)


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
    b_ev: np.ndarray  # (2, 3, 1, 1): b_e and b_v, to broadcast over (M, T)


@lru_cache(maxsize=256)
def discretize(K: float, D: float, tau: float, h: float) -> Discretization:
    """Discretise τ²ë = −Ke − Dτė + Kr exactly for a piecewise-linear r, step h seconds."""
    Ac = np.array([[0.0, 1.0], [-K / tau**2, -D / tau]])
    Bc = np.array([0.0, K / tau**2])
    M = np.zeros((4, 4))
    M[:2, :2] = Ac
    M[:2, 2] = Bc
    M[2, 3] = 1.0
    with serial_blas():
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
                          b_v=b_v, init=np.linalg.inv(rows),
                          b_ev=np.stack([b_e, b_v])[:, :, None, None])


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
    out = solve_stacked(disc, e0, ed0, r)
    return out[0], out[1], out[2]


def filter_start(disc: Discretization, e0: np.ndarray, ed0: np.ndarray, r0: np.ndarray
                 ) -> np.ndarray:
    """The all-pole filter's past values (w_{−1}, w_{−2}) for the start state, shape (2, M).

    Args:
        disc: From :func:`discretize`.
        e0: Initial e, shape (M,).
        ed0: Initial ė in units/s, shape (M,).
        r0: Input at t = 0, shape (M,).

    Returns:
        Row 0 w_{−1}, row 1 w_{−2}; :func:`solve` runs the filter from them.
    """
    y0 = np.empty((2, r0.shape[0]))  # (e0 − b_e0 r0, ė0 − b_v0 r0)
    np.subtract(e0, np.multiply(disc.b_e[0], r0, out=y0[0]), out=y0[0])
    np.subtract(ed0, np.multiply(disc.b_v[0], r0, out=y0[1]), out=y0[1])
    return disc.init @ y0


def solve_stacked(disc: Discretization, e0: np.ndarray, ed0: np.ndarray, r: np.ndarray
                  ) -> np.ndarray:
    """:func:`solve` with its three outputs in one array [e, ė, ë], shape (3, M, T)."""
    a = disc.a
    m, n_t = r.shape
    s1, s2 = filter_start(disc, e0, ed0, r[:, 0])
    zi = np.empty((m, 2))
    np.multiply(-a[1], s1, out=zi[:, 0])
    zi[:, 0] -= a[2] * s2
    np.multiply(-a[2], s1, out=zi[:, 1])
    W = np.empty((m, n_t + 2))
    W[:, 0], W[:, 1] = s2, s1
    W[:, 2:], _ = lfilter(_ONE, a, r, axis=-1, zi=zi)
    # [e, ė]_k = Σ_j b_j w_{k−j}, summed in the order j = 0, 1, 2, both outputs at once.
    b = disc.b_ev
    out = np.empty((3, m, n_t))
    ev, edd = out[:2], out[2]
    np.multiply(W[:, 2:], b[:, 0], out=ev)
    tmp = np.multiply(W[:, 1:-1], b[:, 1])
    ev += tmp
    ev += np.multiply(W[:, :-2], b[:, 2], out=tmp)
    np.subtract(r, out[0], out=edd)
    edd *= disc.K / disc.tau**2
    edd -= np.multiply(out[1], disc.D / disc.tau, out=tmp[0])
    return out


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


#: (a, b, c) of the quadratics a + b s + c s² inside the Hermite basis functions, in the order
#: h_p1, h_v0, h_v1, dh_v0, dh_v1, ddh_p1, ddh_v0, ddh_v1 (dh_p1 has none).
_QUADRATICS = np.array([[10.0, -15.0, 6.0], [6.0, -8.0, 3.0], [-4.0, 7.0, -3.0],
                        [18.0, -32.0, 15.0], [-12.0, 28.0, -15.0], [1.0, -3.0, 2.0],
                        [36.0, -96.0, 60.0], [-24.0, 84.0, -60.0]])


@dataclass(frozen=True)
class QuinticBasis:
    """The rest-to-(p1, v1) quintic's Hermite basis on a grid, for :func:`quintic_mt_stacked`.

    Attributes:
        T: End time in seconds.
        basis: Shape (3, 3, T_): rows position, velocity·T, acceleration·T² of the basis
            functions of (p1 − p0, v0·T, v1·T) at the normalised times min(t, T)/T.
        late: Grid samples after T, boolean, shape (T_,).
        dt_late: t − T at those samples, seconds.
    """

    T: float
    basis: np.ndarray
    late: np.ndarray
    dt_late: np.ndarray


def quintic_basis(T: float, t: np.ndarray) -> QuinticBasis:
    """The :class:`QuinticBasis` of end time ``T`` [s] on times ``t`` (T_,) [s]."""
    s = np.minimum(t, T) / T  # normalised time
    s2 = s * s
    s3 = s2 * s
    # The eight quadratics a + b s + c s² of the basis (a − b s is a + (−b) s in IEEE
    # arithmetic, so the signs live in _QUADRATICS), summed left to right.
    q = _QUADRATICS[:, 1:2] * s
    q += _QUADRATICS[:, :1]
    q += _QUADRATICS[:, 2:] * s2
    basis = np.empty((3, 3, s.shape[0]))
    (h_p1, h_v0, h_v1), (dh_p1, dh_v0, dh_v1), (ddh_p1, ddh_v0, ddh_v1) = basis
    np.multiply(s3, q[0], out=h_p1)  # s³ (10 − 15 s + 6 s²)
    np.subtract(1.0, np.multiply(s2, q[1], out=h_v0), out=h_v0)
    h_v0 *= s  # s (1 − s² (6 − 8 s + 3 s²))
    np.multiply(s3, q[2], out=h_v1)  # s³ (−4 + 7 s − 3 s²)
    np.subtract(1.0, s, out=dh_p1)
    np.multiply(dh_p1, dh_p1, out=dh_p1)
    dh_p1 *= 30 * s2  # 30 s² (1 − s)²
    np.subtract(1.0, np.multiply(s2, q[3], out=dh_v0), out=dh_v0)  # 1 − s² (18 − 32 s + 15 s²)
    np.multiply(s2, q[4], out=dh_v1)  # s² (−12 + 28 s − 15 s²)
    np.multiply(60 * s, q[5], out=ddh_p1)  # 60 s (1 − 3 s + 2 s²)
    np.multiply(-s, q[6], out=ddh_v0)  # −s (36 − 96 s + 60 s²)
    np.multiply(s, q[7], out=ddh_v1)  # s (−24 + 84 s − 60 s²)
    late = t > T
    return QuinticBasis(T, basis, late, t[late] - T)


def quintic_mt(
    p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray, T: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest-to-(p1, v1) quintic (zero start and end acceleration) evaluated on ``t``.

    Same polynomial as :func:`quintic` with a0 = a1 = 0, continued after T as the moving
    target p1 + v1 (t − T), in the (M, T_) layout: inputs (M,), outputs (M, T_).
    """
    out = quintic_mt_stacked(quintic_basis(T, t), p0, v0, p1, v1)
    return out[0], out[1], out[2]


def quintic_mt_stacked(basis: QuinticBasis, p0: np.ndarray, v0: np.ndarray, p1: np.ndarray,
                       v1: np.ndarray) -> np.ndarray:
    """:func:`quintic_mt` on a precomputed basis, outputs stacked [p, ṗ, p̈], shape (3, M, T_).

    Args:
        basis: From :func:`quintic_basis` (end time T and the grid).
        p0: Start positions, shape (M,).
        v0: Start velocities, shape (M,), units/s.
        p1: End positions, shape (M,).
        v1: End velocities, shape (M,), units/s.

    Returns:
        Position, velocity (units/s) and acceleration (units/s²), shape (3, M, T_).
    """
    T = basis.T
    coef = np.empty((3, p0.shape[0]))  # dp, v0·T, v1·T
    np.subtract(p1, p0, out=coef[0])
    np.multiply(v0, T, out=coef[1])
    np.multiply(v1, T, out=coef[2])
    terms = coef[None, :, :, None] * basis.basis[:, :, None, :]  # (3, 3, M, T_)
    out = np.empty((3,) + terms.shape[2:])
    # Each output sums its three terms left to right: p0 + dp h_p1 + v0T h_v0 + v1T h_v1.
    np.add(p0[:, None], terms[0, 0], out=out[0])
    out[0] += terms[0, 1]
    out[0] += terms[0, 2]
    np.add(terms[1:, 0], terms[1:, 1], out=out[1:])
    out[1:] += terms[1:, 2]
    out[1] /= T
    out[2] /= T**2
    late = basis.late
    if basis.dt_late.size:
        out[0][:, late] = p1[:, None] + v1[:, None] * basis.dt_late
        out[1][:, late] = v1[:, None]
        out[2][:, late] = 0.0
    return out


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
    args = (p0, v0, a0, p1, v1, a1)
    if all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1
           and a.shape == p0.shape for a in args) and T**5 != 0.0:
        rows = _quintic_entries(*(a.tolist() for a in args), T, T**2, T**3, T**4, T**5)
        return QuinticCoefficients(np.array(rows), float(T), p1.copy(), v1.copy())
    c0, c1, c2 = p0, v0, a0 / 2.0
    dp = p1 - (c0 + c1 * T + c2 * T**2)
    dv = v1 - (c1 + 2 * c2 * T)
    da = a1 - 2 * c2
    c3 = (10 * dp - 4 * dv * T + 0.5 * da * T**2) / T**3
    c4 = (-15 * dp + 7 * dv * T - da * T**2) / T**4
    c5 = (6 * dp - 3 * dv * T + 0.5 * da * T**2) / T**5
    return QuinticCoefficients(np.stack([c0, c1, c2, c3, c4, c5]), float(T), p1.copy(), v1.copy())


def _quintic_entries(p0: list[float], v0: list[float], a0: list[float], p1: list[float],
                     v1: list[float], a1: list[float], T: float, T2: float, T3: float,
                     T4: float, T5: float) -> list[list[float]]:
    """:func:`quintic`'s coefficient rows c0..c5 (6 lists of the entries) in Python floats.

    The same IEEE operations, in the same order, as its array form (so the same bits); T2..T5
    are T's powers as that form takes them (T5 nonzero).
    """
    c2 = [a / 2.0 for a in a0]
    rows: list[list[float]] = [list(p0), list(v0), c2, [], [], []]
    for x0, x1, x2, y0, y1, y2 in zip(p0, v0, c2, p1, v1, a1, strict=True):
        dp = y0 - (x0 + x1 * T + x2 * T2)
        dv = y1 - (x1 + 2 * x2 * T)
        da = y2 - 2 * x2
        rows[3].append((10 * dp - 4 * dv * T + 0.5 * da * T2) / T3)
        rows[4].append((-15 * dp + 7 * dv * T - da * T2) / T4)
        rows[5].append((6 * dp - 3 * dv * T + 0.5 * da * T2) / T5)
    return rows
