"""Benchmark: striking-point prediction error vs time to impact, ball filter vs a linear one.

Real rally states (shared file if present, else the bundled subset) are flown in our physics,
seen by the default camera (150 Hz, 2 mm, 10 ms latency, 2 % dropouts, 0.5 % outliers), filtered
by `BallEstimator` (the Gaussian-sum filter with drag, lift, spin states and the bounce
model) and by a gravity-only linear filterpy `KalmanFilter` with a frictionless bounce
reflection. At a grid of times before the true crossing of y = y_strike each filter predicts the
striking point from the newest sample available. Prints a markdown table and writes a PNG plot.

Run: ``python tests/benchmarks/bench_predictor.py [--count 200] [--out bench_predictor.png]``
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from filterpy.kalman import KalmanFilter  # noqa: E402

from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, simulate, state_from_record  # noqa: E402  # noqa: E402
from pingpong.perception import (  # noqa: E402  # noqa: E402
    BallEstimator,  # noqa: E402
    CameraParams,
    PredictorParams,
    cross_plane,
    measure,
    predict_strike,
)

# The full rally file, in the shared folder beside the checkout (the bundled subset otherwise).
SHARED = Path(__file__).resolve().parents[3] / "shared" / "data" / "deepmind_rallies.json"
TAUS = np.array([0.5, 0.45, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15, 0.1, 0.05])


class LinearBaseline:
    """Gravity-only constant-acceleration KF on [p, v] with a frictionless bounce reflection."""

    def __init__(self, params: BallParams, sigma: float) -> None:
        self.params = params
        self.kf = KalmanFilter(dim_x=6, dim_z=3)
        self.kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
        self.kf.R = np.eye(3) * sigma**2
        self.t: float | None = None
        self.first: tuple[float, np.ndarray] | None = None
        self.bounced = False

    def _fly(self, x: np.ndarray, dt: float) -> tuple[np.ndarray, bool]:
        g, R = self.params.gravity, self.params.radius
        p, v = x[0:3].copy(), x[3:6].copy()
        z_new = p[2] + v[2] * dt - 0.5 * g * dt * dt
        if z_new < R <= p[2] and v[2] ** 2 + 2 * g * (p[2] - R) >= 0:
            tb = (v[2] + np.sqrt(v[2] ** 2 + 2 * g * (p[2] - R))) / g
            p = p + v * tb
            p[2] = R
            v[2] = -self.params.table_restitution * (v[2] - g * tb)
            rest = dt - tb
            p = p + v * rest
            p[2] += -0.5 * g * rest * rest
            v[2] -= g * rest
            return np.concatenate([p, v]), True
        p = p + v * dt
        p[2] += -0.5 * g * dt * dt
        v[2] -= g * dt
        return np.concatenate([p, v]), False

    def update(self, t: float, z: np.ndarray) -> None:
        if not np.all(np.isfinite(z)):
            return
        if self.t is None:
            if self.first is None:
                self.first = (t, z)
                return
            t1, z1 = self.first
            dt = t - t1
            self.kf.x = np.concatenate([z, (z - z1) / dt])[:, None]
            self.kf.P = np.diag([4e-6] * 3 + [1.0] * 3)
            self.t = t
            return
        dt = t - self.t
        F = np.eye(6)
        F[0:3, 3:6] = np.eye(3) * dt
        x_new, bounced = self._fly(self.kf.x[:, 0], dt)
        self.bounced |= bounced
        Q = np.zeros((6, 6))
        qa = 4.0  # (m/s^2)^2 s: drag and Magnus are unmodelled
        Q[0:3, 0:3] = np.eye(3) * qa * dt**3 / 3
        Q[0:3, 3:6] = Q[3:6, 0:3] = np.eye(3) * qa * dt**2 / 2
        Q[3:6, 3:6] = np.eye(3) * qa * dt
        self.kf.x = x_new[:, None]
        self.kf.P = F @ self.kf.P @ F.T + Q
        self.t = t
        y = z - self.kf.x[0:3, 0]
        S = self.kf.P[0:3, 0:3] + self.kf.R
        if y @ np.linalg.solve(S, y) > 16.27:
            return
        self.kf.update(z)

    def predict(self, y_strike: float) -> np.ndarray | None:
        x = self.kf.x[:, 0].copy()
        bounced = self.bounced
        for _ in range(400):
            x_new, b = self._fly(x, 0.005)
            bounced |= b
            if (x[1] - y_strike) * (x_new[1] - y_strike) <= 0:
                s = (x[1] - y_strike) / (x[1] - x_new[1])
                return x[0:3] + s * (x_new[0:3] - x[0:3]) if bounced else None
            x = x_new
        return None


def run(count: int, out: Path, seed: int) -> None:
    logging.getLogger("pingpong").setLevel(logging.ERROR)
    source = SHARED if SHARED.exists() else DEFAULT_SUBSET
    records = [r for r in load_ball_states(source) if r["vel_y"] < 0]
    rng = np.random.default_rng(seed)
    records = [records[i] for i in rng.choice(len(records), min(count, len(records)), False)]
    bp = BallParams()
    pp = PredictorParams()
    cam = CameraParams()
    err_ekf = np.full((len(records), TAUS.size), np.nan)
    err_lin = np.full((len(records), TAUS.size), np.nan)
    t_update: list[float] = []
    t_predict: list[float] = []
    used = 0
    for b, record in enumerate(records):
        x0 = state_from_record(record)
        truth = cross_plane(x0[None], pp.y_strike, bp, step=0.001)
        if not truth.valid[0]:
            continue
        used += 1
        t_S, p_S = float(truth.t[0]), truth.X[0, 0:3]
        t, X, _ = simulate(x0, t_S, 0.001, bp)
        m = measure(t, X[:, 0:3], rng, cam)
        est = BallEstimator(bp)
        lin = LinearBaseline(bp, cam.sigma)
        k = 0
        n = m.t_capture.size
        for j, tau in enumerate(TAUS):
            t_query = t_S - tau
            while k < n and m.t_available[k] <= t_query:
                t0 = time.perf_counter()
                est.update(m.t_capture[k], m.p_meas[k])
                t_update.append(time.perf_counter() - t0)
                lin.update(m.t_capture[k], m.p_meas[k])
                k += 1
            if not est.initialized:
                continue
            t0 = time.perf_counter()
            xs, Ps, w = est.components
            pred = predict_strike(xs, Ps, est.t, bp, pp, bounced_before=est.n_bounces > 0,
                                  weights=w)
            t_predict.append(time.perf_counter() - t0)
            if pred is not None:
                err_ekf[b, j] = np.linalg.norm(pred.p_WS - p_S)
            p_lin = lin.predict(pp.y_strike) if lin.t is not None else None
            if p_lin is not None:
                err_lin[b, j] = np.linalg.norm(p_lin - p_S)
    med_ekf = np.nanmedian(err_ekf, axis=0) * 1e3
    med_lin = np.nanmedian(err_lin, axis=0) * 1e3
    p90_ekf = np.nanpercentile(err_ekf, 90, axis=0) * 1e3
    print(f"source: {source.name}, balls with a post-bounce crossing: {used}/{len(records)}, "
          f"camera {cam}")
    print("\n| time to impact [ms] | filter median [mm] | filter 90 % [mm] | filter valid | "
          "linear KF median [mm] | linear valid |")
    print("|---|---|---|---|---|---|")
    for j, tau in enumerate(TAUS):
        print(f"| {tau * 1e3:.0f} | {med_ekf[j]:.1f} | {p90_ekf[j]:.1f} | "
              f"{np.isfinite(err_ekf[:, j]).sum()} | {med_lin[j]:.1f} | "
              f"{np.isfinite(err_lin[:, j]).sum()} |")
    j300, j150 = int(np.argmin(abs(TAUS - 0.3))), int(np.argmin(abs(TAUS - 0.15)))
    print("\n| metric | target | Gaussian-sum filter | linear KF |")
    print("|---|---|---|---|")
    print(f"| striking-point error median at 300 ms | <= 10 mm | {med_ekf[j300]:.1f} mm | "
          f"{med_lin[j300]:.1f} mm |")
    print(f"| striking-point error median at 150 ms | <= 5 mm | {med_ekf[j150]:.1f} mm | "
          f"{med_lin[j150]:.1f} mm |")
    print(f"| one filter update (median) | <= 0.2 ms | {np.median(t_update) * 1e3:.3f} ms | - |")
    print(f"| prediction to striking point (median) | <= 1 ms | "
          f"{np.median(t_predict) * 1e3:.3f} ms | - |")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(TAUS * 1e3, med_ekf, "o-",
                label="Gaussian-sum filter (drag, lift, spin, bounce) median")
    ax.semilogy(TAUS * 1e3, p90_ekf, "o:", label="Gaussian-sum filter 90th percentile")
    ax.semilogy(TAUS * 1e3, med_lin, "s--", label="linear gravity-only KF median")
    ax.axhline(10, color="gray", lw=0.5)
    ax.axhline(5, color="gray", lw=0.5)
    ax.invert_xaxis()
    ax.set_xlabel("time to impact [ms]")
    ax.set_ylabel("striking-point error [mm]")
    ax.set_title(f"Prediction at y = {pp.y_strike} m, {used} rally balls")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"\nplot: {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("bench_predictor.png"))
    args = parser.parse_args()
    run(args.count, args.out, args.seed)


if __name__ == "__main__":
    main()
