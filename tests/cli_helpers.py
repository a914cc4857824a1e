"""Helpers of the command-line tests: how to start ``pingpong``, and JSON without timings."""

from __future__ import annotations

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
