"""Gaussian-sum Kalman filter of the ball state [p, v, w] with the ball's flight and bounce.

The spin acts on the track only through the lift, and the lift saturates with the spin
parameter: above S of about 1, spins several hundred rad/s apart fly almost alike, so the
likelihood of the spin across the velocity is flat and skewed, and a single Gaussian filter
started at zero spin locks onto a spin far below the truth with a covariance that claims
otherwise. The filter therefore carries a weighted sum of Gaussians (a Gaussian-sum filter,
Alspach and Sorenson 1972): the spin prior N(0, init_spin_sigma^2 I) is split, across the
first velocity, into a 7 x 7 grid of narrower components (`._gaussian_sum.split_spin`), each
a Kalman filter whose linearisation holds over its own width. Each component predicts with
its estimate and 18 sigma points at +-3 standard deviations flown through the ball's flight
and table rebound (`pingpong.ball.advance`, all components' points in one call): the
predicted mean is its estimate flown, the covariance the points' spread about it. Its
measurement update is linear (positions), its weight is multiplied by its measurement
likelihood; components below 1e-4 of the total weight are dropped and near ones merged
(`._gaussian_sum.measure_components`). The estimate `x`, `P` is the sum's mean and
covariance (the components' spread included). NaN samples (camera dropouts, an expected event)
are rejected and counted (`n_nan`; logged at debug level) and outliers are gated by their
Mahalanobis distance under the sum's predicted position (`n_rejected`); an evaluation's
ball record reports both up to the paddle's contact (``camera_dropouts``, ``samples_gated``:
after it the filter, which knows no paddle, gates the struck ball's samples).
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass

import numpy as np

from pingpong._validation import Checked, param
from pingpong.ball import (
    BallEvent,
    BallModelError,
    BallParams,
    advance,
    free_flight,
)

from ._gaussian_sum import measure_components, moments, split_spin

__all__ = ["BallEstimator", "EstimatorParams", "propagate_state"]

_LOG = logging.getLogger(__name__)
_SPREAD = 3.0  # -, the sigma points' distance in standard deviations (sqrt of the 9 states)
_POINTS = 19  # a component's estimate and its 18 sigma points


@dataclass
class EstimatorParams(Checked):
    """Tuning of the ball filter (each a scenario parameter)."""

    _error = BallModelError

    # m, per-axis measurement noise assumed by the filter (camera)
    meas_sigma: float = param(0.002, gt=0.0, le=0.1, unit="m")
    # m/s^2/sqrt(Hz), white-acceleration noise density (model error)
    accel_noise: float = param(0.05, ge=0.0, unit="m/s^2/sqrt(Hz)")
    # rad/s/sqrt(s), random-walk density of the spin
    spin_noise: float = param(0.5, ge=0.0, unit="rad/s/sqrt(s)")
    # rad/s, prior of each spin component: their RMS over the 928 incoming bundled rally
    # balls (466; docs/physics.md)
    init_spin_sigma: float = param(470.0, gt=0.0, unit="rad/s")
    # m/s, extra velocity uncertainty added at a bounce
    bounce_vel_sigma: float = param(0.02, ge=0.0, unit="m/s")
    # rad/s, extra spin uncertainty added at a bounce
    bounce_spin_sigma: float = param(30.0, ge=0.0, unit="rad/s")
    gate_chi2: float = param(16.27, gt=0.0)  # -, Mahalanobis gate: chi-square(3) at p = 0.999
    # consecutive gated samples before the filter restarts
    max_rejections: int = param(8, ge=1)
    max_step: float = param(0.01, gt=0.0, le=0.1, unit="s")  # longest RK4 step of the prediction
    # m/s, a faster two-sample start is taken as an outlier
    max_init_speed: float = param(30.0, gt=0.0, unit="m/s")


def propagate_state(
    x: np.ndarray, duration: float, ball_params: BallParams, max_step: float = 0.01
) -> tuple[np.ndarray, bool]:
    """Propagate one state through flight and table bounces.

    Args:
        x: State [p, v, w], shape (9,).
        duration: Time, s (>= 0).
        ball_params: Ball coefficients.
        max_step: Longest RK4 step, s.

    Returns:
        (state after ``duration`` shape (9,), whether it bounced on the table).
    """
    x = np.asarray(x, float)
    if duration > 0.0:  # an uneventful flight in one compiled call, with the same bits
        n = max(1, int(math.ceil(duration / max_step - 1e-9)))
        x_new = free_flight(x, n, duration / n, ball_params)
        if x_new is not None:
            return x_new, False
    X, bounced = _propagate_batch(x[None], duration, ball_params, max_step)
    return X[0], bool(bounced[0])


def _propagate_batch(
    X: np.ndarray, duration: float, ball_params: BallParams, max_step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Propagate states of shape (N, 9); returns them and which rows bounced on the table (N,)."""
    n = max(1, int(math.ceil(duration / max_step - 1e-9)))
    h = duration / n
    alive = np.ones(X.shape[0], dtype=bool)
    events: list[BallEvent] = []
    for _ in range(n):
        X = advance(X, h, ball_params, alive, events=events)
    bounced = np.zeros(X.shape[0], dtype=bool)
    bounced[[e.row for e in events if e.kind == "table"]] = True
    return X, bounced


class BallEstimator:
    """Gaussian-sum ball filter with bounce propagation, gating and NaN rejection.

    Call `update(t, z)` with each camera sample (capture time, position); `x` and `P` are the
    estimate at `t` (the sum's mean and covariance). `predict_to(t)` returns the propagated
    estimate without changing the filter.
    """

    def __init__(
        self, ball_params: BallParams | None = None, params: EstimatorParams | None = None
    ) -> None:
        self.ball_params = ball_params or BallParams()
        self.params = params or EstimatorParams()
        self.R = np.eye(3) * self.params.meas_sigma**2
        self.t: float | None = None
        self.initialized = False
        self.t_rejected: list[float] = []  # s, the capture times of the gated samples
        self.t_nan: list[float] = []  # s, the capture times of the non-finite samples
        self.n_bounces = 0  # table bounces propagated since the filter started
        self.n_bounces_near = 0  # of them, bounces on the robot's half (y < 0 of W)
        self._consecutive_rejections = 0
        self._first: tuple[float, np.ndarray] | None = None
        self._xs = np.zeros((1, 9))  # the components' means (K, 9)
        self._Ps = np.eye(9)[None]  # their covariances (K, 9, 9)
        self._w = np.ones(1)  # their weights (K,), summing to 1

    @property
    def x(self) -> np.ndarray:
        """Estimated state [p, v, w] at `t`, shape (9,)."""
        return self._w @ self._xs

    @property
    def P(self) -> np.ndarray:
        """Covariance of `x`, shape (9, 9)."""
        return moments(self._xs, self._Ps, self._w)[1]

    @property
    def components(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The Gaussian sum at `t`: (means (K, 9), covariances (K, 9, 9), weights (K,))."""
        return self._xs.copy(), self._Ps.copy(), self._w.copy()

    @property
    def n_components(self) -> int:
        """Number of Gaussian components carried."""
        return len(self._w)

    @property
    def n_nan(self) -> int:
        """Non-finite samples rejected since the filter was made."""
        return len(self.t_nan)

    @property
    def n_rejected(self) -> int:
        """Samples the gate rejected since the filter was made."""
        return len(self.t_rejected)

    def reset(self) -> None:
        """Forget the estimate; the next two valid samples start the filter again."""
        self.initialized = False
        self.n_bounces = 0
        self.n_bounces_near = 0
        self._first = None
        self._consecutive_rejections = 0

    def _start(self, t: float, z: np.ndarray) -> None:
        """Start from two samples: position from the second, velocity from the difference."""
        if self._first is None:
            self._first = (t, z)
            return
        t1, z1 = self._first
        dt = t - t1
        if dt <= 0.0:
            self._first = (t, z)
            return
        v = (z - z1) / dt
        v[2] -= 0.5 * self.ball_params.gravity * dt  # velocity at t, not at the mid-point
        if np.linalg.norm(v) > self.params.max_init_speed:
            self._first = (t, z)
            return
        s2 = self.params.meas_sigma**2
        P = np.zeros((9, 9))
        P[0:3, 0:3] = np.eye(3) * s2
        P[0:3, 3:6] = P[3:6, 0:3] = np.eye(3) * s2 / dt
        # Velocity variance of the difference plus the unmodelled drag/Magnus over dt.
        P[3:6, 3:6] = np.eye(3) * (2.0 * s2 / dt**2 + (8.0 * dt) ** 2)
        self._xs, self._Ps, self._w = split_spin(
            np.concatenate([z, v, np.zeros(3)]), P, self.params.init_spin_sigma)
        self.t = t
        self.initialized = True
        self._consecutive_rejections = 0

    def _transition(self, xs: np.ndarray, Ps: np.ndarray, dt: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each component's sigma-point prediction over dt (module docstring).

        Returns (means (K, 9), covariances (K, 9, 9) with Q, whether each component's
        estimate bounced on the table (K,) bool).
        """
        k = len(xs)
        sym = (Ps + np.swapaxes(Ps, 1, 2)) / 2.0
        try:
            root = np.linalg.cholesky(sym)
        except np.linalg.LinAlgError:
            vals, vecs = np.linalg.eigh(sym)
            root = vecs * np.sqrt(np.clip(vals, 0.0, None))[:, None, :]
        offsets = _SPREAD * np.swapaxes(root, 1, 2)  # (K, 9 columns, 9)
        X = np.concatenate([xs[:, None], xs[:, None] + offsets, xs[:, None] - offsets],
                           axis=1).reshape(k * _POINTS, 9)
        X, rows_bounced = _propagate_batch(X, dt, self.ball_params, self.params.max_step)
        X = X.reshape(k, _POINTS, 9)
        bounced = rows_bounced.reshape(k, _POINTS)[:, 0]  # each component's estimate
        D = X[:, 1:] - X[:, :1]  # the sigma points about the propagated estimate
        P_new = np.swapaxes(D, 1, 2) @ D / (2 * _SPREAD**2)
        P_new += np.where(bounced[:, None, None], self._process_noise(dt, True),
                          self._process_noise(dt, False))
        return X[:, 0], P_new, bounced

    def _process_noise(self, dt: float, bounced: bool) -> np.ndarray:
        """Discrete process noise Q over dt, shape (9, 9) (read only: shared, memoised)."""
        p = self.params
        return _process_noise(float(dt), bool(bounced), p.accel_noise, p.spin_noise,
                              p.bounce_vel_sigma, p.bounce_spin_sigma)

    def predict_to(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Estimate propagated to time t without changing the filter.

        Args:
            t: Time, s (>= `t`).

        Returns:
            (x (9,), P (9, 9)) at t: the propagated sum's mean and covariance.

        Raises:
            BallModelError: The filter has not started or t is before its time.
        """
        if not self.initialized or self.t is None:
            raise BallModelError("BallEstimator.predict_to: the filter has not started")
        dt = t - self.t
        if dt < 0.0:
            raise BallModelError(f"predict_to: t={t!r} is before the estimate time {self.t!r}")
        if dt == 0.0:
            return self.x, self.P
        xs, Ps, _ = self._transition(self._xs, self._Ps, dt)
        return moments(xs, Ps, self._w)

    def update(self, t: float, z: np.ndarray) -> bool:
        """Process one camera sample.

        Args:
            t: Capture time, s (non-decreasing).
            z: Measured position p_WB, shape (3,), m; NaN entries mark a failed sample.

        Returns:
            True if the sample was used, False if rejected (NaN, gated, or out of order).
        """
        z = np.asarray(z, float).reshape(3)
        if not np.all(np.isfinite(z)):
            self.t_nan.append(float(t))
            _LOG.debug("BallEstimator: rejected non-finite measurement z=%s at t=%.4f s", z, t)
            return False
        if not self.initialized:
            self._start(t, z)
            return True
        assert self.t is not None
        dt = t - self.t
        if dt < 0.0:
            _LOG.warning("BallEstimator: out-of-order sample at t=%.4f s (< %.4f s)", t, self.t)
            return False
        if dt > 0.0:
            self._xs, self._Ps, bounced = self._transition(self._xs, self._Ps, dt)
            self.t = t
            if self._w @ bounced > 0.5:  # the sum's estimate bounced
                self.n_bounces += 1
                self.n_bounces_near += int(self.x[1] < 0.0)
        mean, cov = moments(self._xs[:, 0:3], self._Ps[:, 0:3, 0:3], self._w)
        y = z - mean
        d2 = float(y @ np.linalg.solve(cov + self.R, y))
        if d2 > self.params.gate_chi2:
            self.t_rejected.append(float(t))
            self._consecutive_rejections += 1
            _LOG.debug("BallEstimator: gated sample at t=%.4f s (d2=%.1f)", t, d2)
            if self._consecutive_rejections >= self.params.max_rejections:
                _LOG.warning("BallEstimator: %d samples gated in a row; restarting",
                             self._consecutive_rejections)
                self.reset()
                self._start(t, z)
            return False  # the prediction to t is kept, the sample is not used
        self._xs, self._Ps, self._w = measure_components(self._xs, self._Ps, self._w, z, self.R)
        self._consecutive_rejections = 0
        return True


@functools.lru_cache(maxsize=512)
def _process_noise(dt: float, bounced: bool, accel_noise: float, spin_noise: float,
                   bounce_vel_sigma: float, bounce_spin_sigma: float) -> np.ndarray:
    """Discrete process noise Q over dt [s], shape (9, 9), read only (see `EstimatorParams`)."""
    qa = accel_noise**2
    Q = np.zeros((9, 9))
    i3 = np.eye(3)
    Q[0:3, 0:3] = i3 * qa * dt**3 / 3.0
    Q[0:3, 3:6] = Q[3:6, 0:3] = i3 * qa * dt**2 / 2.0
    Q[3:6, 3:6] = i3 * qa * dt
    Q[6:9, 6:9] = i3 * spin_noise**2 * dt
    if bounced:
        Q[3:6, 3:6] += i3 * bounce_vel_sigma**2
        Q[6:9, 6:9] += i3 * bounce_spin_sigma**2
    Q.flags.writeable = False
    return Q
