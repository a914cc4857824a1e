"""Benchmark: the ball physics against measurements (docs/physics.md).

Prints, as markdown:

1. the measured launcher flights of tests/data/pam/ (BSD-3, MPI-IS): a drag scan on the
   flights before the bounce, the measured bounces per set-up (vertical restitution and
   horizontal speed ratio, from fits before and after the bounce), the lab table's e and mu
   fitted on the three training set-ups, and its errors on the held-out set-up
   (``new_ball_gun``) beside the old table (e 0.97, mu 0.1) and the defaults: the velocity
   after the bounce, and the flight's positions up to 0.25 s after it;
2. the DeepMind conversion check: each bundled rally and serve state flown with DeepMind's
   own model (linear lift, its table) against its converted state in the project's model:
   first and second bounce position and time differences;
3. the EKF on simulated elite strokes (`pingpong.ball.Strokes`): spin and striking-point
   errors 300 and 150 ms before the ball crosses the striking plane;

and writes a PNG of C_D and C_L against the spin parameter S beside the reference points.

Run: ``python tests/benchmarks/bench_physics.py [--strokes 20] [--out bench_physics.png]``
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import least_squares, minimize_scalar  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import pam_helpers as ph  # noqa: E402

from pingpong.ball import (  # noqa: E402
    DEFAULT_SUBSET,
    BallParams,
    Strokes,
    deepmind_params,
    impulse_rebound,
    load_ball_states,
    rk4_step,
    simulate,
    state_from_record,
    stroke_balls,
)
from pingpong.perception import (  # noqa: E402
    BallEstimator,
    CameraParams,
    EstimatorParams,
    measure,
)

SERVES = Path(__file__).resolve().parents[2] / "scenarios" / "data" / "serves.json"
TRAIN = ("ball_gun_pos_1", "ball_gun_pos_2", "ball_gun_pos_3")


def _state_at(x: np.ndarray, dt: float, params: BallParams) -> np.ndarray:
    """The free flight of x (9,) dt [s] later (or earlier, dt < 0)."""
    X = x[None].copy()
    n = max(1, int(abs(dt) / 0.0005))
    for _ in range(n):
        X = rk4_step(X, dt / n, params)
    return X[0]


def measured_bounce(f: ph.Flight, params: BallParams) -> tuple[np.ndarray, np.ndarray, float]:
    """(state just before, state just after the bounce (9,), gap [m]) of a measured flight.

    The flights before and after the bounce fitted apart (`pam_helpers.fit_before`); the
    bounce time where they come nearest.
    """
    xa = ph.fit_before(f, params)
    ia = np.arange(f.bounce + 1, min(f.bounce + 1 + ph.AFTER, len(f.t)))
    xb = ph.fit_before(ph.Flight(f.name, f.t[ia] - f.t[ia[0]], f.p[ia], ia.size + 1), params)
    r = minimize_scalar(lambda tb: float(np.linalg.norm(
        _state_at(xa, tb - f.t[0], params)[0:3] - _state_at(xb, tb - f.t[ia[0]], params)[0:3])),
        bounds=(f.t[f.bounce - 1], f.t[f.bounce + 1]), method="bounded")
    return (_state_at(xa, r.x - f.t[0], params), _state_at(xb, r.x - f.t[ia[0]], params),
            float(r.fun))


def launcher_report(params: BallParams) -> dict:
    """Section 1: drag scan, measured bounces, the table fit and the held-out errors."""
    flights = ph.load()
    train = [f for s in TRAIN for f in flights[s]]
    test = flights[ph.HELD_OUT]
    print("## Launcher flights (tests/data/pam, BSD-3)\n")
    print(f"camera frame {ph.FRAME_PERIOD * 1e3:.3f} ms; training flights {len(train)}, "
          f"held-out ({ph.HELD_OUT}) {len(test)}\n")
    print("| k_drag [1/m] | C_D | median RMS before the bounce [mm] |\n|---|---|---|")
    for kd in (0.10, 0.11, 0.12, 0.13):
        base = dataclasses.replace(params, max_substep=0.002, k_drag=kd)
        rms = []
        for f in train:
            x = ph.fit_before(f, base)
            k = f.bounce - 1
            e = np.linalg.norm(ph.fly_free(x[None], f.t[:k], base)[0] - f.p[:k], axis=1)
            rms.append(float(np.sqrt(np.mean(e ** 2))))
        print(f"| {kd:.2f} | {kd / base.k_aero:.3f} | {1e3 * np.median(rms):.2f} |")
    base = dataclasses.replace(params, max_substep=0.002, **ph.LAB_TABLE)
    rows = {name: [measured_bounce(f, base) for f in fl] for name, fl in flights.items()}
    print("\n| set-up | flights | v_z before median [m/s] | e_z median (IQR) | "
          "horizontal after/before median | gap of the fits median [mm] |\n"
          "|---|---|---|---|---|---|")
    for name, r in rows.items():
        vb, va = np.array([a[3:6] for a, _, _ in r]), np.array([b[3:6] for _, b, _ in r])
        ez = -va[:, 2] / vb[:, 2]
        ratio = np.linalg.norm(va[:, 0:2], axis=1) / np.linalg.norm(vb[:, 0:2], axis=1)
        q = np.percentile(ez, [25, 50, 75])
        print(f"| {name} | {len(r)} | {np.median(vb[:, 2]):.2f} | {q[1]:.3f} ({q[0]:.3f}-"
              f"{q[2]:.3f}) | {np.median(ratio):.3f} | {1e3 * np.median([g for *_, g in r]):.1f} |")

    def predicted(q: np.ndarray, r: list) -> np.ndarray:
        n = np.array([0.0, 0.0, 1.0])
        return np.array([impulse_rebound(a[None, 3:6], a[None, 6:9], n[None], np.zeros((1, 3)),
                                         (q[0], 0.0, q[1], 0.0), params.radius)[0][0]
                         for a, _, _ in r])

    tr = [x for name in TRAIN for x in rows[name]]
    va_tr = np.array([b[3:6] for _, b, _ in tr])
    sol = least_squares(lambda q: (predicted(q, tr) - va_tr).ravel(), [0.93, 0.2],
                        bounds=([0.5, 0.0], [1.0, 2.0]))
    print(f"\nlab table fit on the training set-ups (velocity after the bounce): e "
          f"{sol.x[0]:.3f}, mu {sol.x[1]:.3f}\n")
    va_te = np.array([b[3:6] for _, b, _ in rows[ph.HELD_OUT]])
    print("| table | held-out velocity after the bounce, error median [m/s] | p90 | "
          "held-out flight after the bounce, error median [mm] | p90 [mm] |\n"
          "|---|---|---|---|---|")
    for name, e, mu in (("lab fit", *sol.x), ("old: e 0.97, mu 0.1", 0.97, 0.1),
                        ("defaults (elite)", params.table_restitution, params.table_friction)):
        dv = np.linalg.norm(predicted(np.array([e, mu]), rows[ph.HELD_OUT]) - va_te, axis=1)
        table = dataclasses.replace(base, table_restitution=float(e), table_friction=float(mu))
        pos = np.concatenate([ph.after_errors(f, ph.fit_before(f, table), table) for f in test])
        print(f"| {name} | {np.median(dv):.3f} | {np.percentile(dv, 90):.3f} | "
              f"{1e3 * np.median(pos):.1f} | {1e3 * np.percentile(pos, 90):.1f} |")
    print()
    return {"e": float(sol.x[0]), "mu": float(sol.x[1])}


def _bounces(x: np.ndarray, params: BallParams) -> list:
    """The first two bounces (table, then table or floor) (time [s], position (3,) [m])."""
    _, _, events = simulate(x, 2.0, 0.002, params)
    return [(e.t, e.p_WB) for e in events if e.kind in ("table", "floor")][:2]


def conversion_report(params: BallParams, count: int) -> None:
    """Section 2: DeepMind's model with the recorded state against the converted state.

    Rally balls bounce first on the robot's half (the fit's end), then on the floor; serves
    bounce first on the server's half, then on the robot's half (the fit's end).
    """
    dm = deepmind_params(params)
    print("## DeepMind conversion check (bundled states)\n")
    print("| balls | bounce | n | position median [mm] | p90 [mm] | time median [ms] |\n"
          "|---|---|---|---|---|---|")
    for name, path in (("rally", DEFAULT_SUBSET), ("serves", SERVES)):
        records = [r for r in load_ball_states(path) if r["vel_y"] < 0.0][:count]
        gaps: dict[int, list] = {0: [], 1: []}
        for r in records:
            ref = _bounces(state_from_record({**r, "spin_source": "measured"}), dm)
            new = _bounces(state_from_record(r, params), params)
            for k in (0, 1):
                if len(ref) > k and len(new) > k:
                    gaps[k].append((np.linalg.norm(ref[k][1] - new[k][1]),
                                    abs(ref[k][0] - new[k][0])))
        for k, which in ((0, "first"), (1, "second")):
            g = np.array(gaps[k]).reshape(-1, 2)
            if not len(g):
                print(f"| {name} | {which} | 0 | - | - | - |")
                continue
            print(f"| {name} ({len(records)}) | {which} | {len(g)} | "
                  f"{1e3 * np.median(g[:, 0]):.1f} | {1e3 * np.percentile(g[:, 0], 90):.1f} | "
                  f"{1e3 * np.median(g[:, 1]):.1f} |")
    print()


def ekf_report(params: BallParams, count: int, y_strike: float = -1.5) -> None:
    """Section 3: EKF spin and striking-point errors 300 / 150 ms before the plane."""
    balls = stroke_balls(Strokes(count=count), params, 0)
    rng = np.random.default_rng(5)
    estimator = EstimatorParams(init_spin_sigma=240.0)  # the elite scenario's
    rows: dict[float, list] = {0.3: [], 0.15: []}
    for b in balls:
        x0 = state_from_record(b.state, params)
        t, X, _ = simulate(x0, 2.0, 0.001, params)
        cross = np.flatnonzero(X[:, 1] < y_strike)
        if cross.size == 0:
            continue
        t_S = t[cross[0]]
        m = measure(t, X[:, 0:3], rng, CameraParams())
        est = BallEstimator(params, estimator)
        done: set[float] = set()
        for tc, z, ta in zip(m.t_capture, m.p_meas, m.t_available, strict=True):
            for lead in rows:
                if lead not in done and ta > t_S - lead:
                    done.add(lead)
                    if est.t is not None and np.all(np.isfinite(est.x)):
                        x_S, _ = est.predict_to(t_S)
                        k = int(round(est.t / 0.001))
                        rows[lead].append((np.linalg.norm(est.x[6:9] - X[k, 6:9]),
                                           np.linalg.norm(x_S[0:3] - X[cross[0], 0:3]),
                                           np.linalg.norm(X[k, 6:9])))
            est.update(tc, z)
    print(f"## EKF on simulated elite strokes ({len(balls)} strokes, plane y = {y_strike} m)\n")
    print("| before the strike | n | spin error median [rad/s] | spin median [rad/s] | "
          "striking point error median [mm] | p90 [mm] |\n|---|---|---|---|---|---|")
    for lead, r in rows.items():
        a = np.array(r)
        print(f"| {1e3 * lead:.0f} ms | {len(a)} | {np.median(a[:, 0]):.0f} | "
              f"{np.median(a[:, 2]):.0f} | {1e3 * np.median(a[:, 1]):.1f} | "
              f"{1e3 * np.percentile(a[:, 1], 90):.1f} |")
    print()


def plot(params: BallParams, out: Path) -> None:
    """C_D and C_L against S: the model's curves beside the reference points."""
    s = np.linspace(0.0, 1.5, 200)
    c_l = params.lift_max * s / (s + params.lift_half_spin)
    c_d = np.full_like(s, params.k_drag / params.k_aero)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(s, c_l, "C0-", label="C_L(S) model")
    ax.plot(s, c_d, "C1-", label=f"C_D model ({c_d[0]:.2f})")
    ax.plot([0.05], [0.11 / params.k_aero], "C1o", label="launcher flights: best drag of the scan")
    ax.plot(s, 0.008 * s / (params.k_aero * params.radius), "C0:",
            label="old linear lift k_m = 0.008")
    for k_m in (0.0015, 0.002):  # best linear k_m on elite balls at S ~ 0.6 (docs/physics.md)
        ax.plot([0.6], [k_m * 0.6 / (params.k_aero * params.radius)], "ks")
    ax.plot([], [], "ks", label="elite balls: best linear k_m 0.0015-0.002 at S 0.6")
    ax.plot([0.0], [0.47], "r^", label="C_D 0.47 (k_d 0.13, earlier fits)")
    ax.set_xlabel("spin parameter S = r|w_perp|/|v|")
    ax.set_ylabel("coefficient")
    ax.set_ylim(0.0, 1.0)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot: {out}")


def main() -> None:
    """Run the three reports and the plot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", type=int, default=20)
    parser.add_argument("--conversions", type=int, default=60)
    parser.add_argument("--out", type=Path, default=Path("bench_physics.png"))
    args = parser.parse_args()
    params = BallParams()
    launcher_report(params)
    conversion_report(params, args.conversions)
    ekf_report(params, args.strokes)
    plot(params, args.out)


if __name__ == "__main__":
    main()
