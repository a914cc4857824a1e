"""Benchmark of issue 11 ("Aim"): landing errors over a 3 x 3 grid of landing targets.

Run: ``python tests/benchmarks/bench_aim.py [--count 20] [--jobs 2] [--out DIR]``. Every target
``planner.landing_target = (x, y, 0)`` of x in {-0.5, 0, 0.5} m and y in {0.35, 0.8, 1.2} m
(the opponent's half, inside the aim margins) is one cell of a `pingpong.evaluation` sweep over
the scenario's first ``count`` balls (all cells in one worker pool). Prints a markdown table per
target (balls, hit and return rates, median landing error, median signed error along x and y
of the returned balls) and writes ``DIR/aim_grid.png`` (the landing points of every target,
the targets marked) and ``DIR/aim_grid.json`` (the rows).

``--measure N [--first K]`` instead runs N balls (from record K of the rally file) at the
scenario's own target in this process and prints the median paddle velocity at contact minus
the plan's commanded ``v_WP_W`` (the ``striking.paddle_velocity_bias`` the current swing
needs): the paddle velocity is the central difference of the logged blade centre at the start
of the ball system's contact step. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pingpong.cli import resolve_scenario  # noqa: E402
from pingpong.evaluation import (  # noqa: E402
    StrikeSimulation,
    ball_seed,
    balls_for,
    load_strike_model,
    run_sweep,
    sweep_cells,
    table_figure,
)
from pingpong.scenario import Scenario  # noqa: E402

GRID_X = (-0.5, 0.0, 0.5)  # m, x of the targets in W
GRID_Y = (0.35, 0.8, 1.2)  # m, y of the targets in W


def grid_rows(scenario: Scenario, count: int, jobs: int) -> list[dict]:
    """Evaluate the grid; per target its row of the table and its landing points.

    Args:
        scenario: The scenario (its balls, method and everything but the target).
        count: Balls per target.
        jobs: Worker processes of the sweep.

    Returns:
        Per target: ``target`` (x, y) [m], ``balls``, ``hit_rate``, ``return_rate``,
        ``median_error_m``, ``median_dx_m``, ``median_dy_m`` (returned balls; NaN if none)
        and ``landings`` ((x, y) [m] of every ball that landed, ``returned`` flags).
    """
    overrides = {"planner.landing_target[0]": [str(x) for x in GRID_X],
                 "planner.landing_target[1]": [str(y) for y in GRID_Y]}
    cells = sweep_cells(scenario, [scenario.method], overrides, count)
    print(f"bench_aim: {len(cells)} targets x {count} balls, {jobs} job(s)", file=sys.stderr)
    rows = []
    for cell, result in zip(cells, run_sweep(cells, jobs=jobs), strict=True):
        target = np.array(cell.scenario.planner.landing_target[:2])
        balls = result["balls"]
        landed = [b for b in balls if b["p_W_landing"] is not None]
        errors = np.array([np.array(b["p_W_landing"][:2]) - target
                           for b in balls if b["returned"]]).reshape(-1, 2)
        median = np.median(errors, axis=0) if len(errors) else np.full(2, math.nan)
        rows.append({
            "target": target.tolist(), "balls": len(balls),
            "hit_rate": sum(b["hit"] for b in balls) / len(balls),
            "return_rate": sum(b["returned"] for b in balls) / len(balls),
            "median_error_m": float(np.median(np.hypot(*errors.T))) if len(errors) else math.nan,
            "median_dx_m": float(median[0]), "median_dy_m": float(median[1]),
            "landings": [b["p_W_landing"][:2] for b in landed],
            "returned": [bool(b["returned"]) for b in landed]})
    return rows


def print_table(rows: list[dict]) -> None:
    """The grid as a markdown table on stdout (errors in cm), with the pooled medians."""
    print("| target x, y [m] | balls | hit | returned | median error [cm] | "
          "median dx [cm] | median dy [cm] |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['target'][0]:+.2f}, {r['target'][1]:.2f} | {r['balls']} | "
              f"{100 * r['hit_rate']:.0f} % | {100 * r['return_rate']:.0f} % | "
              f"{100 * r['median_error_m']:.1f} | {100 * r['median_dx_m']:+.1f} | "
              f"{100 * r['median_dy_m']:+.1f} |")
    n = sum(r["balls"] for r in rows)
    hit = sum(r["hit_rate"] * r["balls"] for r in rows) / n
    ret = sum(r["return_rate"] * r["balls"] for r in rows) / n
    print(f"| all | {n} | {100 * hit:.1f} % | {100 * ret:.1f} % | median of the targets "
          f"{100 * np.nanmedian([r['median_error_m'] for r in rows]):.1f} | "
          f"{100 * np.nanmedian([r['median_dx_m'] for r in rows]):+.1f} | "
          f"{100 * np.nanmedian([r['median_dy_m'] for r in rows]):+.1f} |")


def plot_grid(rows: list[dict], path: Path, title: str) -> Path:
    """Top view of the opponent's half: each target's landing points in its own colour.

    Args:
        rows: The rows of `grid_rows`.
        path: Output PNG.
        title: Figure title.

    Returns:
        The written path.
    """
    fig, ax = table_figure((7.5, 7.0))
    colours = plt.get_cmap("tab10")
    for k, r in enumerate(rows):
        colour = colours(k % 10)
        pts = np.array(r["landings"]).reshape(-1, 2)
        ok = np.array(r["returned"], dtype=bool)
        ax.scatter(pts[ok, 0], pts[ok, 1], s=12, color=colour, alpha=0.7)
        ax.scatter(pts[~ok, 0], pts[~ok, 1], s=22, color=colour, marker="x")
        tx, ty = r["target"]
        ax.scatter([tx], [ty], marker="*", s=150, color=colour, edgecolor="k", lw=0.6,
                   zorder=5)
        if math.isfinite(r["median_dx_m"]):
            head = (tx + r["median_dx_m"], ty + r["median_dy_m"])
            ax.annotate("", head, (tx, ty), zorder=6,
                        arrowprops={"arrowstyle": "-", "color": "k", "lw": 1.5})
            ax.scatter(*head, s=14, color="k", zorder=6)
        ax.text(tx + 0.04, ty + 0.04, f"{100 * r['median_error_m']:.1f} cm\n"
                f"{100 * r['return_rate']:.0f} % ret.", fontsize=7, zorder=7)
    ax.set_xlim(-0.9, 0.9)
    ax.set_ylim(-0.1, 1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x in W [m]")
    ax.set_ylabel("y in W [m]")
    ax.set_title(title, fontsize=10)
    fig.text(0.5, 0.0, "stars: targets; dots: landings of the returned balls (x: landed, not "
             "returned), in the target's colour;\nblack line to a black dot: median signed "
             "error (landing minus target); labels: median error and return rate",
             fontsize=7, ha="center", va="top")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def measure_bias(scenario: Scenario, count: int) -> np.ndarray:
    """Paddle velocity at contact minus the last plan's v_WP_W, per struck ball, (M, 3) [m/s].

    The paddle velocity is the central difference of the logged blade centre (1 ms log) at the
    start of the contact's step (the velocity the ball system samples there).
    """
    model = load_strike_model(scenario)
    simulation = StrikeSimulation(scenario, model)
    out = []
    for i, (ball_id, state) in enumerate(balls_for(scenario, count=count)):
        res = simulation.run(ball_id, state, ball_seed(scenario.random_seed, i))
        context = simulation.player.strike_context(simulation.simulator.get_context())
        plans = simulation.strike.record(context).plans
        print(f"bench_aim: ball {i + 1}/{count} {ball_id} hit={res.hit}", file=sys.stderr)
        if not res.hit or not plans:
            continue
        k = int(np.searchsorted(res.t_log, res.t_contact, side="right")) - 1
        h = res.t_log[k + 1] - res.t_log[k - 1]
        v_paddle = (res.p_WP_log[k + 1] - res.p_WP_log[k - 1]) / h
        base = plans[-1].base_reference(res.t_contact)  # [b, b-dot, b-double-dot] (2 each)
        out.append(v_paddle - plans[-1].v_WP_W - np.array([base[2], base[3], 0.0]))
    return np.array(out).reshape(-1, 3)


def main() -> None:
    """Parse the arguments, run the grid (or the measurement) and report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally", help="scenario name (strike.yaml)")
    parser.add_argument("--count", type=int, default=20, help="balls per target")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("bench_aim_out"), help="output folder")
    parser.add_argument("--measure", type=int, default=0, metavar="N",
                        help="measure the paddle-velocity bias on N balls instead")
    parser.add_argument("--first", type=int, default=None,
                        help="with --measure: first record of the rally file (other balls "
                             "than the evaluation's)")
    args = parser.parse_args()
    name, scenario = resolve_scenario(args.scenario, None, None)
    if args.first is not None:
        scenario = dataclasses.replace(
            scenario, balls=dataclasses.replace(scenario.balls, first=args.first))
    if args.measure:
        d = measure_bias(scenario, args.measure)
        median = np.median(d, axis=0)
        mad = np.median(np.abs(d - median), axis=0)
        print(f"paddle velocity at contact - commanded v_WP_W over {len(d)} balls: median "
              f"{np.round(median, 3).tolist()} m/s (MAD {np.round(mad, 3).tolist()}); "
              f"striking.paddle_velocity_bias in use {scenario.striking.paddle_velocity_bias}")
        return
    rows = grid_rows(scenario, args.count, args.jobs)
    print_table(rows)
    bias = getattr(scenario.striking, "paddle_velocity_bias", None)  # (None: before issue 11)
    png = plot_grid(rows, args.out / "aim_grid.png",
                    f"{name}: {args.count} balls per target, paddle_velocity_bias {bias} m/s")
    (args.out / "aim_grid.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {png} and {args.out / 'aim_grid.json'}", file=sys.stderr)


if __name__ == "__main__":
    main()
