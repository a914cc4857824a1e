"""``python -m pingpong.robocup --out DIR [--seed N] [--shots 10] [--grid full|reduced]``."""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from tqdm import tqdm

from .config import ExperimentParams
from .demos import DEFAULT_DEMOS, load_demos
from .experiment import METHODS, experiment_points, run_experiment
from .plots import plot_demos, plot_pca, plot_score_maps, plot_spread


def main(argv: list[str] | None = None) -> int:
    """Run the experiment, write ``summary.json`` and the figures into ``--out``."""
    ap = argparse.ArgumentParser(prog="python -m pingpong.robocup", description=__doc__)
    ap.add_argument("--out", type=Path, required=True, help="output directory")
    ap.add_argument("--seed", type=int, default=0, help="seed of k-means and the trials")
    ap.add_argument("--shots", type=int, default=10, help="noisy trials per grid point")
    ap.add_argument("--grid", choices=("full", "reduced"), default="full")
    ap.add_argument("--demos", type=Path, default=DEFAULT_DEMOS, help="demonstrations JSON")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    params = ExperimentParams(seed=args.seed, shots=args.shots, grid=args.grid)
    t0 = time.perf_counter()
    demos = load_demos(args.demos)
    with tqdm(total=len(experiment_points(params)) * len(METHODS), desc="runs",
              unit="run") as bar:
        result = run_experiment(demos, params, progress=bar.update)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(result.summary, indent=1) + "\n",
                                           encoding="utf-8")
    figs = [plot_score_maps(result, args.out / "fig8_scores.png"),
            plot_spread(result, args.out / "fig8_spread.png"),
            plot_pca(result, args.out / "fig9_pca.png"),
            plot_demos(result, args.out / "fig7_demos.png")]
    for m in METHODS:
        info = result.summary["methods"][m]
        print(f"{m:8s} mean score {info['mean_score_percent']:6.2f} % (s.e. "
              f"{info['standard_error_percent']:.2f} %), graded points "
              f"{info['n_graded_points']}, trials {info['trial_outcomes']}")
    print(f"wrote {args.out / 'summary.json'}, " + ", ".join(str(f) for f in figs))
    print(f"run time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
