"""A fresh clone's first ``pingpong run --count 1`` against the same command run again (warm).

The first run gets an empty numba cache (``NUMBA_CACHE_DIR`` a new temporary directory), so it
compiles every kernel it uses, as after a fresh clone; the second run, the baseline measured in
the same process, loads them from that cache. Each run is a child process
(``python -m pingpong.cli run SCENARIO --count 1``); its CPU time (user + sys of the child,
``resource.getrusage``) and wall time are measured, and numba's compile events in it are
counted per function (a function compiled more than once is compiled once per distinct
argument types: a constant argument is typed as its value, a read-only array is another type).
The first run must log the line that names the compilation (``compiling the numba kernels``).

Run:  python tests/benchmarks/bench_first_run.py [--scenario rally] [--repeat 1]
Prints a Markdown table (stdout); the runs' own output is discarded.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# The child: numba's compile events counted per function, written as JSON at exit.
_CHILD = """
import atexit, collections, json, os, sys
from numba.core import event
counts = collections.Counter()
class Count(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        counts[f.__module__ + "." + f.__qualname__] += 1
    def on_end(self, ev):
        pass
event.register("numba:compile", Count())
def write():
    with open(os.environ["BENCH_COMPILES"], "w") as out:
        json.dump(counts, out)
atexit.register(write)
from pingpong.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _run(scenario: str, cache: Path, counts_file: Path) -> dict:
    """One child run: wall and CPU time [s], its stderr, and its compiles per function."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), BENCH_COMPILES=str(counts_file))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _CHILD, "run", scenario, "--count", "1"],
                          env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"pingpong run {scenario} exited {proc.returncode}: {proc.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "stderr": proc.stderr,
            "compiles": collections.Counter(json.loads(counts_file.read_text()))}


def main() -> None:
    """Run the first and the warm run ``--repeat`` times each and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--repeat", type=int, default=1, help="first/warm pairs (each a new cache)")
    args = parser.parse_args()
    rows = []
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
            cache, counts = Path(tmp) / "cache", Path(tmp) / "compiles.json"
            first = _run(args.scenario, cache, counts)
            warm = _run(args.scenario, cache, counts)
        if "compiling the numba kernels" not in first["stderr"]:
            raise SystemExit("the first run did not log 'compiling the numba kernels'")
        rows.append((first, warm))
        print(f"pair {i + 1}: first CPU {first['cpu']:.1f} s wall {first['wall']:.1f} s, warm CPU "
              f"{warm['cpu']:.1f} s wall {warm['wall']:.1f} s", file=sys.stderr)
    print(f"`pingpong run {args.scenario} --count 1`, {args.repeat} pair(s), load average "
          f"{os.getloadavg()[0]:.1f} at the end\n")
    print("| run | CPU time (user + sys) [s] | wall time [s] | compiles (pingpong functions) |"
          "\n|---|---:|---:|---:|")
    for first, warm in rows:
        for name, run in (("first (empty cache)", first), ("warm (cache filled)", warm)):
            mine = sum(n for f, n in run["compiles"].items() if f.startswith("pingpong"))
            print(f"| {name} | {run['cpu']:.1f} | {run['wall']:.1f} | "
                  f"{sum(run['compiles'].values())} ({mine}) |")
        print(f"| first / warm | {first['cpu'] / warm['cpu']:.2f} | "
              f"{first['wall'] / warm['wall']:.2f} | |")
    first = rows[-1][0]["compiles"]
    again = {f: n for f, n in first.items() if f.startswith("pingpong") and n > 1}
    print(f"\npingpong functions compiled in the first run: "
          f"{sum(1 for f in first if f.startswith('pingpong'))}; compiled more than once: "
          + (", ".join(f"`{f}` {n}" for f, n in sorted(again.items())) or "none"))


if __name__ == "__main__":
    main()
