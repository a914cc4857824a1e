"""Benchmark: where the ball filter's 9-state NEES exceeds its chi-square band (docs/physics.md).

The set-up of `tests/test_estimator.py::test_nees_before_bounce_is_within_chi_square_band`
(the first 40 incoming rally balls, clean 150 Hz camera, seed 11, accel_noise and spin_noise
1e-3, 30 samples). Prints, as markdown, the mean and median NEES of the whole state, of the
blocks p, v, w and (p, v), over all balls and split at a true spin of 550 rad/s, and per
ball the conditional spin given (p, v): its standard deviations (eigenvalues of the Schur
complement) and the residual along each eigenvector.

``--strike N`` instead runs N incoming rally balls with the default camera (seed 3) to their
crossing of y = -1.5 m and prints the spin error |w_est - w| at 150 and 50 ms before it
(median, p90) beside the true spin, with the filter's mean update time.

``--known`` starts the filter (after its two-sample start) with part of the true spin known
(1 rad/s standard deviation): ``all`` the whole spin, ``perp`` its part perpendicular to the
velocity, ``par`` its part along it; ``none`` is the filter as it runs.

Run: ``python tests/benchmarks/bench_nees.py [--known none] [--balls 40] [--per-ball 0]
[--spin-prior S] [--strike N]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, simulate, state_from_record
from pingpong.perception import (
    BallEstimator,
    CameraParams,
    EstimatorParams,
    PredictorParams,
    cross_plane,
    measure,
)

_FAST = BallParams(max_substep=0.002)
_CLEAN = CameraParams(dropout_prob=0.0, outlier_prob=0.0, latency=0.0)
_BLOCKS = {"p": slice(0, 3), "v": slice(3, 6), "w": slice(6, 9), "pv": slice(0, 6)}


def _know(est: BallEstimator, x_true: np.ndarray, known: str, sigma: float) -> None:
    """Give the started filter the known part of the true spin (1 rad/s), as one component."""
    x, P = est.x, est.P
    v_hat = x_true[3:6] / np.linalg.norm(x_true[3:6])
    along = np.outer(v_hat, v_hat)
    w_par = (x_true[6:9] @ v_hat) * v_hat
    part = {"all": (x_true[6:9], np.eye(3)),
            "perp": (x_true[6:9] - w_par, np.eye(3) - along),
            "par": (w_par, along)}[known]
    x[6:9] += part[0]
    P[6:9, 6:9] = part[1] * 1.0 + (np.eye(3) - part[1]) * sigma**2
    P[6:9, 0:6] = P[0:6, 6:9] = 0.0
    est._xs, est._Ps, est._w = x[None], P[None], np.ones(1)


def _run(known: str, n_balls: int, per_ball: int, spin_prior: float) -> None:
    rng = np.random.default_rng(11)
    params = EstimatorParams(accel_noise=1e-3, spin_noise=1e-3, init_spin_sigma=spin_prior)
    records = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0][:n_balls]
    rows = []
    for k, record in enumerate(records):
        t, X, _ = simulate(state_from_record(record), 0.4, 0.002, _FAST)
        m = measure(t, X[:, 0:3], rng, _CLEAN)
        est = BallEstimator(_FAST, params)
        started = False
        for tc, z in zip(m.t_capture[:31], m.p_meas[:31], strict=True):
            est.update(tc, z)
            if est.initialized and not started:
                started = True
                if known != "none":
                    x_now = np.array([np.interp(est.t, t, X[:, j]) for j in range(9)])
                    _know(est, x_now, known, params.init_spin_sigma)
        x_true = np.array([np.interp(est.t, t, X[:, j]) for j in range(9)])
        e, P = est.x - x_true, est.P
        rows.append([float(e @ np.linalg.solve(P, e))]
                    + [float(e[s] @ np.linalg.solve(P[s, s], e[s])) for s in _BLOCKS.values()]
                    + [float(np.linalg.norm(x_true[6:9]))])
        if k < per_ball:
            gain = P[6:9, 0:6] @ np.linalg.inv(P[0:6, 0:6])
            vals, vecs = np.linalg.eigh(P[6:9, 6:9] - gain @ P[0:6, 6:9])
            r = e[6:9] - gain @ e[0:6]
            print(f"ball {k}: |w| {rows[-1][-1]:.0f} rad/s, conditional sd "
                  f"{np.sqrt(vals).round(1)} rad/s, residual {(vecs.T @ r).round(1)} rad/s")
    R = np.array(rows)
    print(f"\nknown spin: {known}\n\n| balls | n | NEES 9 mean / median | p | v | w | (p, v) |")
    print("|---|---|---|---|---|---|---|")
    for name, sel in (("all", R[:, -1] >= 0.0), ("|w| < 550", R[:, -1] < 550.0),
                      ("|w| >= 550", R[:, -1] >= 550.0)):
        if not sel.any():
            continue
        mean, med = R[sel, :5].mean(0), np.median(R[sel, :5], 0)
        cells = " | ".join(f"{a:.1f} / {b:.1f}" for a, b in zip(mean, med, strict=True))
        print(f"| {name} | {int(sel.sum())} | {cells} |")


def _strike(n_balls: int) -> None:
    """The spin error before the crossing of y = -1.5 m (module docstring)."""
    rng = np.random.default_rng(3)
    pp = PredictorParams()
    errors: dict[float, list] = {0.15: [], 0.05: []}
    truths: dict[float, list] = {0.15: [], 0.05: []}
    updates, seconds = 0, 0.0
    for record in [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0][:n_balls]:
        x0 = state_from_record(record)
        truth = cross_plane(x0[None], pp.y_strike, _FAST)
        if not truth.valid[0] or truth.X[0, 2] <= 0.0:
            continue
        t, X, _ = simulate(x0, 1.5, 0.002, _FAST)
        m = measure(t, X[:, 0:3], rng, CameraParams())
        est = BallEstimator(_FAST)
        done: set[float] = set()
        for tc, z in zip(m.t_capture, m.p_meas, strict=True):
            t0 = time.perf_counter()
            est.update(tc, z)
            seconds += time.perf_counter() - t0
            updates += 1
            for ahead, rows in errors.items():
                if est.t is not None and ahead not in done and truth.t[0] - est.t < ahead:
                    done.add(ahead)
                    x_true = np.array([np.interp(est.t, t, X[:, j]) for j in range(9)])
                    rows.append(float(np.linalg.norm(est.x[6:9] - x_true[6:9])))
                    truths[ahead].append(float(np.linalg.norm(x_true[6:9])))
    print("| before the crossing | balls | spin error median [rad/s] | p90 | true spin median |")
    print("|---|---|---|---|---|")
    for ahead, rows in errors.items():
        print(f"| {ahead * 1000:.0f} ms | {len(rows)} | {np.median(rows):.0f} | "
              f"{np.percentile(rows, 90):.0f} | {np.median(truths[ahead]):.0f} |")
    print(f"\nmean update {seconds / updates * 1e6:.0f} us over {updates} samples")


def main() -> None:
    """Parse the arguments and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--known", choices=("none", "all", "perp", "par"), default="none")
    ap.add_argument("--balls", type=int, default=40)
    ap.add_argument("--per-ball", type=int, default=0)
    ap.add_argument("--spin-prior", type=float, default=EstimatorParams().init_spin_sigma,
                    help="the filter's init_spin_sigma [rad/s]")
    ap.add_argument("--strike", type=int, default=0,
                    help="run this many balls to the crossing instead (spin errors)")
    a = ap.parse_args()
    if a.strike:
        _strike(a.strike)
    else:
        _run(a.known, a.balls, a.per_ball, a.spin_prior)


if __name__ == "__main__":
    main()
