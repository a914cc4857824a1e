"""Profile the closed loop: cProfile over N balls of a scenario, in this process (1 worker).

Two balls are evaluated first and not profiled (the first plan of a process compiles and
caches). Prints the functions by their own time and by cumulative time, and writes the raw
profile for ``python -m pstats`` or snakeviz.

Run:  python tests/benchmarks/profile_balls.py [--scenario rally] [--count 10]
          [--out profile.out] [--top 30]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pingpong.evaluation import balls_for, evaluate, load_strike_model  # noqa: E402
from pingpong.scenario import load_scenario  # noqa: E402


def main() -> None:
    """Profile ``--count`` balls after two warm-up balls and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--count", type=int, default=10, help="balls profiled")
    parser.add_argument("--out", type=Path, default=Path("profile.out"))
    parser.add_argument("--top", type=int, default=30, help="rows per table")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    balls = balls_for(scenario, count=args.count + 2)
    model = load_strike_model(scenario)
    evaluate(scenario, balls[:2], jobs=1, progress=False, scenario_name=args.scenario,
             model=model)
    profile = cProfile.Profile()
    profile.enable()
    evaluate(scenario, balls[2:], jobs=1, progress=False, scenario_name=args.scenario,
             model=model)
    profile.disable()
    profile.dump_stats(args.out)
    stats = pstats.Stats(str(args.out))
    stats.sort_stats("tottime").print_stats(args.top)
    stats.sort_stats("cumtime").print_stats(args.top)


if __name__ == "__main__":
    main()
