"""Helpers of the command-line tests: how to start ``pingpong``, and JSON without timings."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

_SCRIPT = Path(sys.executable).with_name("pingpong")
#: The ``pingpong`` command of this environment (the console script, else the module).
PINGPONG = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "pingpong.cli"]
#: Wall-clock values differ between runs; everything else must not.
TIMING_KEYS = {"wall_time_s", "time_per_ball_s", "planning_latency_median_s",
               "planning_latency_p95_s"}


def without_timing(data: object) -> object:
    """``data`` (parsed JSON) with every wall-clock field removed, at any depth."""
    if isinstance(data, dict):
        return {k: without_timing(v) for k, v in data.items() if k not in TIMING_KEYS}
    if isinstance(data, list):
        return [without_timing(v) for v in data]
    return data


def default_sigint() -> None:
    """In the child before exec: SIGINT at its default, as in a terminal (not ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def worker_pids(pid: int) -> list[int]:
    """The worker processes among the children of ``pid`` (Linux /proc)."""
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
        return [int(c) for c in children
                if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]
    except OSError:
        return []


def alive(pid: int) -> bool:
    """The process runs (an exited zombie waiting to be reaped does not)."""
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
