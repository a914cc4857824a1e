"""Compare two ``pingpong evaluate`` outputs ball by ball: hit, returned, landing within 1 mm.

Run:  python tests/benchmarks/compare_evaluations.py BEFORE.json AFTER.json [--tolerance 0.001]
Prints one line per ball that differs (its id, the fields and their values) and a summary;
exits 1 if any ball differs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def _landing_gap(a: list[float] | None, b: list[float] | None) -> float:
    """The distance between two landing points [m] (0 if neither landed, inf if one did)."""
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return math.inf
    return math.dist(a, b)


def main() -> int:
    """Parse the arguments, compare, print; the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--tolerance", type=float, default=1e-3, help="landing [m]")
    args = parser.parse_args()
    with open(args.before) as f:
        before = {b["id"]: b for b in json.load(f)["balls"]}
    with open(args.after) as f:
        after = {b["id"]: b for b in json.load(f)["balls"]}
    if before.keys() != after.keys():
        print(f"ball ids differ: {sorted(before.keys() ^ after.keys())}")
        return 1
    differ, worst = 0, 0.0
    for ball_id, a in before.items():
        b = after[ball_id]
        gap = _landing_gap(a.get("p_W_landing"), b.get("p_W_landing"))
        worst = max(worst, gap) if math.isfinite(gap) else worst
        fields = [k for k in ("hit", "returned", "skipped_reason") if a.get(k) != b.get(k)]
        if fields or gap > args.tolerance:
            differ += 1
            print(f"ball {ball_id}: " + ", ".join(f"{k} {a.get(k)} -> {b.get(k)}" for k in fields)
                  + f" landing {a.get('p_W_landing')} -> {b.get('p_W_landing')} ({gap:.4g} m)")
    print(f"{len(before)} balls, {differ} differ (hit, returned, skip reason or landing by more "
          f"than {args.tolerance} m); largest landing change among the rest {worst:.3g} m")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
