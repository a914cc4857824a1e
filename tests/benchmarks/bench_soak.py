"""Soak test: one evaluation of many balls (default 1,000) through the real command line.

Balls: the 928 incoming balls of the shipped rally subset, cycled until ``--count`` (a repeat
gets the id ``<id>~2``, ``<id>~3``, ... and, by its position, its own camera-noise seed), written
to a ``--balls`` file, then ``pingpong evaluate rally --balls FILE --count N --jobs J``.

Checks (exit code 1 if one fails):

* no crash: the command exits 0;
* memory: the summed RSS (``VmRSS`` in ``/proc/<pid>/status``) of the worker processes (the
  command's own process with ``--jobs 1``) grows by at most ``--max-growth`` (10 %) between ball
  ``--rss-from`` (100; ``count // 5`` when fewer balls) and the last sample taken while the
  same workers are alive (the last balls);
* nothing lost: the JSON has one record per ball, ids in ball order, and ``OUT.jsonl`` one line
  per ball with every index once.

Usage (Linux; not run by pytest)::

    python tests/benchmarks/bench_soak.py                 # 1,000 balls, 2 workers
    python tests/benchmarks/bench_soak.py --count 60      # smoke run
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pingpong.ball import DEFAULT_SUBSET, load_ball_states

_SCRIPT = Path(sys.executable).with_name("pingpong")
_CMD = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "pingpong.cli"]


def soak_balls(count: int) -> list[dict]:
    """``count`` ball states: the subset's incoming balls, cycled, repeats with new ids."""
    incoming = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0.0]
    out = []
    for k, record in enumerate(itertools.islice(itertools.cycle(incoming), count)):
        lap = k // len(incoming) + 1
        out.append({**record, "id": record["id"] if lap == 1 else f"{record['id']}~{lap}"})
    return out


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _rss_kb(pid: int) -> int | None:
    """VmRSS of a process in kB (None once it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _workers(pid: int, jobs: int) -> list[int]:
    """The processes that simulate balls: the spawned workers, or the command itself."""
    if jobs == 1:
        return [pid]
    return sorted(c for c in _children(pid) if "spawn_main" in _cmdline(c))


def _count_lines(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)  # minus the header line
    except OSError:
        return 0


def _monitor(proc: subprocess.Popen, log: Path, jobs: int, period: float) -> list[dict]:
    """Samples of (balls done, worker pids, their RSS) until the command exits."""
    samples = []
    while proc.poll() is None:
        pids = _workers(proc.pid, jobs)
        rss = {p: _rss_kb(p) for p in pids}
        if pids and all(v is not None for v in rss.values()):
            samples.append({"t": time.monotonic(), "done": _count_lines(log), "rss": rss})
        time.sleep(period)
    return samples


def _rss_growth(samples: list[dict], at_ball: int) -> tuple[dict, dict]:
    """The sample at ``at_ball`` and the last one with the same workers alive."""
    start = next(s for s in samples if s["done"] >= at_ball)
    same = [s for s in samples if set(s["rss"]) == set(start["rss"])]
    return start, same[-1]


def _check_records(out: Path, log: Path, balls: list[dict]) -> list[str]:
    """What was lost or duplicated (empty: nothing)."""
    problems = []
    data = json.loads(out.read_text())
    ids = [str(b["id"]) for b in balls]
    got = [str(r["id"]) for r in data["balls"]]
    if got != ids:
        problems.append(f"JSON: {len(got)} records for {len(ids)} balls (or out of order)")
    if data["summary"]["balls"] != len(ids) or data["summary"].get("interrupted"):
        problems.append(f"summary: balls {data['summary']['balls']}, interrupted "
                        f"{data['summary'].get('interrupted')}")
    indices = [json.loads(line)["index"] for line in log.read_text().splitlines()[1:]]
    if sorted(indices) != list(range(len(ids))):
        problems.append(f"OUT.jsonl: {len(indices)} lines, {len(set(indices))} distinct indices "
                        f"for {len(ids)} balls")
    return problems


def main() -> int:
    """Run the soak and print a markdown table; exit code 1 if a check fails."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=1000, help="balls (default 1000)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--rss-from", type=int, default=100,
                    help="ball at which the reference RSS is taken (default 100)")
    ap.add_argument("--max-growth", type=float, default=0.10, help="allowed RSS growth")
    ap.add_argument("--out", type=Path, help="folder for the balls file, JSON and log")
    ap.add_argument("--period", type=float, default=0.5, help="RSS sampling period, s")
    args = ap.parse_args()
    if not sys.platform.startswith("linux"):
        raise SystemExit("bench_soak.py reads /proc: Linux only")
    folder = args.out or Path(tempfile.mkdtemp(prefix="pingpong-soak-"))
    folder.mkdir(parents=True, exist_ok=True)
    balls = soak_balls(args.count)
    balls_file, out = folder / "soak_balls.json", folder / "soak.json"
    balls_file.write_text(json.dumps(balls))
    rss_from = min(args.rss_from, max(1, args.count // 5))
    t0 = time.monotonic()
    proc = subprocess.Popen([*_CMD, "evaluate", "rally", "--balls", str(balls_file), "--count",
                             str(args.count), "--jobs", str(args.jobs), "--json", str(out),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    samples = _monitor(proc, out.with_suffix(".jsonl"), args.jobs, args.period)
    stderr = proc.stderr.read()
    wall = time.monotonic() - t0
    failures = [] if proc.returncode == 0 else [f"exit code {proc.returncode}: {stderr[-2000:]}"]
    rows = [("balls", f"{args.count} ({len(set(b['id'] for b in balls))} distinct ids, "
                      f"{args.jobs} workers)"), ("wall time", f"{wall:.0f} s")]
    if not failures:
        failures += _check_records(out, out.with_suffix(".jsonl"), balls)
        rows.append(("time per ball (summary median)",
                     f"{json.loads(out.read_text())['summary']['time_per_ball_s']} s"))
    if samples and any(s["done"] >= rss_from for s in samples):
        start, end = _rss_growth(samples, rss_from)
        a, b = sum(start["rss"].values()), sum(end["rss"].values())
        growth = b / a - 1.0
        rows += [(f"worker RSS at ball {start['done']}", f"{a / 1024:.0f} MiB"),
                 (f"worker RSS at ball {end['done']}", f"{b / 1024:.0f} MiB"),
                 ("RSS growth", f"{100 * growth:+.1f} % (limit {100 * args.max_growth:.0f} %)")]
        if growth > args.max_growth:
            failures.append(f"RSS grew {100 * growth:.1f} % > {100 * args.max_growth:.0f} %")
    else:
        failures.append(f"no RSS sample at ball {rss_from}")
    print("| soak | result |\n|---|---|")
    for name, value in rows:
        print(f"| {name} | {value} |")
    lost = any("JSON" in f or "jsonl" in f for f in failures)
    print(f"| nothing lost | {'NO' if lost else 'yes'} |")
    print(f"\nfiles in {folder}")
    for failure in failures:
        print(f"FAILED: {failure}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
