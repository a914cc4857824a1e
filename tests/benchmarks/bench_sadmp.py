"""Benchmark sadmp against movement_primitives on one machine, in one run.

The workload of the sadmp issue: one 3-D, 1 s, 500-sample demonstration, 30 kernels per DoF,
rollouts on a 2 ms grid (500 steps). Baseline: movement_primitives' ``DMP`` (the same
transformation system with ``smooth_scaling=True``; its default Euler integration at
``int_dt`` = 1 ms). Every figure is the median of repeated timings; ratios are baseline/ours
measured in the same run.

Run:  python tests/benchmarks/bench_sadmp.py [--repeats 7] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sadmp_fixtures import demo_3d, reaching_demo  # noqa: E402

import sadmp  # noqa: E402


def median_time(fn: Callable[[], object], number: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of ``number`` calls, in seconds."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return float(np.median(out))


def twenty_demos(seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """10 + 10 demonstrations of two styles (3-D, 1 s, 500 samples), seeded."""
    rng = np.random.default_rng(seed)
    demos = []
    for goal, bump in [([0.4, 0.1, -0.2], [0.05, 0.3, 0.1]), ([0.1, 0.5, 0.2], [-0.2, 0.0, 0.2])]:
        for _ in range(10):
            t = np.linspace(0.0, 1.0, 500)
            demos.append((t, reaching_demo(t, np.zeros(3), np.array(goal) + rng.normal(0, .01, 3),
                                           np.array(bump) * rng.uniform(0.9, 1.1))))
    return demos


def main() -> None:
    """Run the benchmark and print a markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    from movement_primitives.dmp import DMP as MPDMP

    t, x = demo_3d(500, 1.0)
    rep = args.repeats
    rows: list[tuple[str, float, float | None, str]] = []

    # Fit one demonstration.
    ours_fit = median_time(lambda: sadmp.DMP(n_kernels=30).fit(t, x), 200, rep)

    def mp_fit() -> MPDMP:
        m = MPDMP(n_dims=3, execution_time=1.0, dt=0.002, n_weights_per_dim=30,
                  smooth_scaling=True)
        m.imitate(t, x)
        return m

    theirs_fit = median_time(mp_fit, 20, rep)
    rows.append(("fit one demonstration", ours_fit, theirs_fit, "≤ 1 ms"))

    # One rollout to a new goal.
    ours = sadmp.DMP(n_kernels=30).fit(t, x)
    mp = mp_fit()
    goal = x[-1] + np.array([0.1, -0.05, 0.08])
    ours_roll = median_time(lambda: ours.rollout(goal=goal, dt=0.002), 2000, rep)
    mp.configure(start_y=x[0], goal_y=goal)
    theirs_roll = median_time(mp.open_loop, 5, rep)
    rows.append(("one rollout (500 steps)", ours_roll, theirs_roll, "≤ 0.1 ms, ≥ 100×"))

    # 1,000 blended rollouts to different goals.
    demos = twenty_demos()
    model = sadmp.StyleAdaptiveDMP(n_kernels=30).fit(demos)
    rng = np.random.default_rng(1)
    g0, g1 = model.principal_goals
    goals = g0 + np.outer(rng.uniform(-0.2, 1.2, 1000), g1 - g0) + rng.normal(0, 0.02, (1000, 3))
    ours_batch = median_time(lambda: model.rollout(goals, dt=0.002), 3, rep)
    ours_loop = median_time(lambda: [model.rollout(g, dt=0.002) for g in goals[:100]], 1, rep)
    theirs_each = median_time(mp.open_loop, 3, max(3, rep // 2))
    rows.append(("1,000 blended rollouts (batched)", ours_batch, 1000 * theirs_each,
                 "≤ 50 ms (baseline: 1,000 × its one rollout, unblended)"))
    rows.append(("1,000 blended rollouts (a Python loop)", 10 * ours_loop, 1000 * theirs_each,
                 "(measured on 100, ×10)"))

    # PDM plus fitting of 20 demonstrations.
    ours_pdm = median_time(lambda: sadmp.StyleAdaptiveDMP(n_kernels=30).fit(demos), 5, rep)

    def mp_fit_20() -> None:
        for td, xd in demos:
            m = MPDMP(n_dims=3, execution_time=1.0, dt=0.002, n_weights_per_dim=30,
                      smooth_scaling=True)
            m.imitate(td, xd)

    theirs_20 = median_time(mp_fit_20, 1, rep)
    rows.append(("PDM + fit of 20 demonstrations", ours_pdm, theirs_20,
                 "≤ 50 ms (baseline: fitting the 20 without PDM)"))

    # Reproduction error with the same kernels.
    r = ours.rollout(dt=t[1] - t[0])
    err_ours = float(np.abs(r.x - x).max())
    mp_rep = MPDMP(n_dims=3, execution_time=float(t[-1]), dt=float(t[1] - t[0]),
                   n_weights_per_dim=30, smooth_scaling=True)
    mp_rep.imitate(t, x)
    mp_rep.configure(start_y=x[0], goal_y=x[-1])
    _, y = mp_rep.open_loop()
    n = min(len(y), len(x))
    err_theirs = float(np.abs(y[:n] - x[:n]).max())

    print("| measurement | sadmp | movement_primitives | ratio | target |")
    print("|---|---:|---:|---:|---|")
    out = {}
    for name, a, b, target in rows:
        ratio = f"{b / a:.0f}×" if b else "—"
        print(f"| {name} | {a * 1e3:.3f} ms | {b * 1e3:.1f} ms | {ratio} | {target} |")
        out[name] = {"sadmp_s": a, "baseline_s": b}
    print(f"| reproduction error (max) | {err_ours * 1e3:.3f} mm | {err_theirs * 1e3:.3f} mm | "
          f"— | no worse than the baseline |")
    out["reproduction_error_m"] = {"sadmp": err_ours, "baseline": err_theirs}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
