"""Where a fresh clone's first run spends its compilation: numba's compile events, by module.

Run it with an empty numba cache, e.g.
``NUMBA_CACHE_DIR=$(mktemp -d) python tests/benchmarks/bench_compile.py``: it runs
``pingpong run --count 1`` in this process with numba's ``numba:compile`` events recorded,
then prints the process's CPU time and each module's and function's exclusive compile time
(a compile's wall time less that of the compiles nested in it), and the pingpong functions
compiled more than once with the argument types that differ between their compiles (a
constant argument, ``f(x, 2)`` or ``f(x, True)``, is typed as its value: each value compiles
another copy; so does each array layout, contiguous or strided).
"""

from __future__ import annotations

import argparse
import collections
import time


def _exclusive(buffer: list) -> tuple[collections.Counter, collections.Counter]:
    """Exclusive seconds and compile counts per function from a recorder's (time, event) list."""
    stack: list[list] = []
    seconds: collections.Counter = collections.Counter()
    counts: collections.Counter = collections.Counter()
    for ts, ev in buffer:
        func = ev.data["dispatcher"].py_func
        name = f"{func.__module__}.{func.__qualname__}"
        if ev.is_start:
            stack.append([name, ts, 0.0])
            continue
        name, start, nested = stack.pop()
        seconds[name] += ts - start - nested
        counts[name] += 1
        if stack:
            stack[-1][2] += ts - start
    return seconds, counts


def _specialisations(buffer: list) -> dict[str, list[tuple]]:
    """Per pingpong function compiled more than once: each compile's argument types."""
    args: dict[str, list[tuple]] = collections.defaultdict(list)
    for _, ev in buffer:
        func = ev.data["dispatcher"].py_func
        if ev.is_start and func.__module__.startswith("pingpong"):
            args[f"{func.__module__}.{func.__qualname__}"].append(tuple(ev.data["args"]))
    return {name: sigs for name, sigs in args.items() if len(sigs) > 1}


def _differences(sigs: list[tuple]) -> str:
    """The argument positions whose types differ between the compiles, and those types."""
    if len({len(sig) for sig in sigs}) > 1:
        return "argument counts differ"
    cols = [f"#{i}: " + " / ".join(sorted({str(sig[i]) for sig in sigs}))
            for i in range(len(sigs[0])) if len({str(sig[i]) for sig in sigs}) > 1]
    return "; ".join(cols)


def main() -> None:
    """Run one ball with the compile events recorded and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rally")
    parser.add_argument("--most", type=int, default=25, help="rows of each table")
    args = parser.parse_args()
    from numba.core import event

    recorder = event.RecordingListener()
    event.register("numba:compile", recorder)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    from pingpong.cli import main as pingpong_main

    try:
        pingpong_main(["run", args.scenario, "--count", "1"])
    except SystemExit:
        pass
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    seconds, counts = _exclusive(recorder.buffer)
    by_module: collections.Counter = collections.Counter()
    for name, s in seconds.items():
        by_module[name.rsplit(".", 1)[0]] += s
    print(f"pingpong run {args.scenario} --count 1: CPU time {cpu:.1f} s, wall time {wall:.1f} s, "
          f"compile events {sum(seconds.values()):.1f} s")
    print("\n| module | exclusive compile time [s] |\n|---|---:|")
    for name, s in by_module.most_common(args.most):
        print(f"| `{name}` | {s:.1f} |")
    print("\n| function | compiles | exclusive compile time [s] |\n|---|---:|---:|")
    for name, s in seconds.most_common(args.most):
        print(f"| `{name}` | {counts[name]} | {s:.1f} |")
    print("\n| function compiled more than once | compiles | argument types that differ |"
          "\n|---|---:|---|")
    for name, sigs in sorted(_specialisations(recorder.buffer).items()):
        print(f"| `{name}` | {len(sigs)} | {_differences(sigs)} |")


if __name__ == "__main__":
    main()
