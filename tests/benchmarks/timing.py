"""The benchmarks' shared pieces: the timing wrapper, and the command line of a run over balls.

A callable whose wall time (and calls) add up under a key (`timed`), and the
``[--scenario NAME] [--count N]`` command line of a benchmark that times a scenario's balls,
with that scenario and its strike model (`scenario_and_model`).
"""

from __future__ import annotations

import argparse
import collections
import functools
import time
from collections.abc import Callable


def timed(f: Callable, totals: collections.Counter, key: str,
          calls: collections.Counter | None = None) -> Callable:
    """f with its wall time [s] added to totals[key] (and 1 to calls[key], if given)."""
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - t0
            if calls is not None:
                calls[key] += 1
    return wrapper


def scenario_and_model(doc: str, count: int) -> tuple[argparse.Namespace, object, object]:
    """Parse ``[--scenario rally] [--count N]`` (N >= 1 balls timed, default ``count``).

    Args:
        doc: The benchmark's module docstring (its first line describes the command).
        count: The default of ``--count``.

    Returns:
        (the parsed arguments, the scenario, its strike model).
    """
    from pingpong.evaluation import load_strike_model
    from pingpong.scenario import load_scenario

    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--count", type=int, default=count, help="balls timed")
    args = parser.parse_args()
    if args.count < 1:
        parser.error(f"--count: must be an integer >= 1, got {args.count}")
    scenario = load_scenario(args.scenario)
    return args, scenario, load_strike_model(scenario)
