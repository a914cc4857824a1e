"""Results files that survive an interruption: a per-ball JSON-lines log, atomic JSON writes.

``OUT.jsonl`` (beside ``OUT.json``) starts with a header line that identifies the run (scenario,
method, seed and the balls, as a fingerprint) and gets one line per finished ball, written and
flushed as the ball finishes: ``{"index": i, "record": {...}, "planning_latency_s": [...]}``.
Resuming reads it back, skips the balls it holds and appends the others; a half-written last
line (the run was killed while writing it) is dropped. Final files are written by
``pingpong._outputs`` (atomically for a regular file), so a reader never sees half a file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path

from pingpong._interrupts import Interrupted, JsonLinesLog
from pingpong._outputs import check_output_dir, check_output_file, is_special, write_json

from ._results import BallResult

__all__ = ["BallLog", "EvaluationInterrupted", "ball_line", "ball_line_of", "check_output_dir",
           "check_output_file", "log_path_for", "result_from_line", "run_fingerprint",
           "summary_lines", "write_json_atomic"]

_FORMAT = "pingpong-evaluation-log"


class EvaluationInterrupted(Interrupted):
    """Ctrl-C or SIGTERM stopped an evaluation; carries what finished.

    Attributes:
        summary: The summary of the finished balls (``"interrupted": true``).
        balls: The finished balls (``EvaluatedBall``), in ball order.
        signum: The signal (SIGINT: exit code 130, SIGTERM: 143).
    """

    def __init__(self, summary: dict, balls: list, signum: int = 2) -> None:
        super().__init__(f"interrupted after {summary['balls']} of "
                         f"{summary['balls_requested']} balls", balls, signum)
        self.summary, self.balls = summary, balls


def log_path_for(json_path: str | Path) -> Path:
    """The per-ball log beside an output JSON: ``OUT.json`` -> ``OUT.jsonl``.

    A device or FIFO output (``/dev/stdout``) has no folder of its own to put a log beside:
    its log is ``os.devnull`` (nothing to resume from).
    """
    path = Path(json_path)
    if is_special(path):
        return Path(os.devnull)
    return path.with_suffix(".jsonl") if path.suffix == ".json" else Path(f"{path}.jsonl")


def write_json_atomic(path: str | Path, data: object, indent: int | None = 1,
                      what: str = "output") -> Path:
    """Write JSON with ``pingpong._outputs.write_json`` (atomic for a regular file).

    NaN and infinity are refused (undefined values must be None). The folder must exist.
    """
    return write_json(path, data, what, indent)


def run_fingerprint(scenario: object, balls: list[tuple[str, dict]]) -> str:
    """A digest of everything that decides the per-ball outcomes (scenario and balls)."""
    text = json.dumps([repr(dataclasses.asdict(scenario)), balls], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def result_from_line(line: dict) -> BallResult:
    """The parts of a BallResult that summaries need, from a log line (record and latencies)."""
    r = line["record"]
    names = {f.name for f in dataclasses.fields(BallResult)}
    result = BallResult(**{k: v for k, v in r.items() if k in names})
    result.planning_latency_s = list(line.get("planning_latency_s", []))
    return result


def ball_line_of(record: dict, result: BallResult) -> dict:
    """A log line of one finished ball: its record and its planning latencies."""
    return {"record": record, "planning_latency_s": list(result.planning_latency_s)}


class BallLog(JsonLinesLog):
    """The per-ball JSON-lines log of one evaluation (see the module docstring).

    Args:
        path: The log file.
        header: What identifies the run (scenario, method, seed, ``fingerprint``).
        resume: Read the balls already in the file (it must be of the same run); False starts
            a new file.
        what: The option named in messages.

    Raises:
        PingpongError: Resuming a log of another run, or a damaged line before the last.
        OutputError: The log cannot be written.
    """

    def __init__(self, path: str | Path, header: dict, resume: bool,
                 what: str = "--json") -> None:
        super().__init__(path, {"format": _FORMAT, **header}, resume, what)

    def results(self) -> dict[int, tuple[dict, BallResult]]:
        """The balls read on resuming: index -> (JSON record, summary-ready BallResult)."""
        return {int(i): (line["record"], result_from_line(line))
                for i, line in self.previous.items()}

    def append(self, index: int, record: dict, result: BallResult) -> None:
        """Log one finished ball (flushed at once)."""
        self.write({"index": index, **ball_line_of(record, result)})


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100.0 * v:.1f} %"


def _milli(v: float | None, unit: str) -> str:
    return "n/a" if v is None else f"{1e3 * v:.1f} {unit}"


def summary_lines(summary: dict) -> list[str]:
    """The headline numbers of a summary, as printed by the command line."""
    s, le = summary, summary["landing_error_median_m"]
    return [
        f"scenario {s['scenario']}  method {s['method']}  seed {s['seed']}",
        f"balls {s['balls']}  in reach {s['reachable']}  swung {s['swung']}  touched after "
        "no or two bounces (not hits) "
        + (", ".join(f"{k} {v}" for k, v in s.get("contact_faults", {}).items()) or "none"),
        f"hit rate     {_pct(s['hit_rate'])} of all, {_pct(s['hit_rate_reachable'])} of "
        "those in reach",
        f"return rate  {_pct(s['return_rate'])} of all, {_pct(s['return_rate_reachable'])} "
        "of those in reach",
        f"landing error median {'n/a' if le is None else f'{le:.3f} m'}  contact offset "
        f"median {_milli(s['contact_offset_median_m'], 'mm')}  timing error median "
        f"{_milli(s['timing_error_median_s'], 'ms')}",
        f"planning latency median {_milli(s['planning_latency_median_s'], 'ms')} (p95 "
        f"{_milli(s['planning_latency_p95_s'], 'ms')})  time per ball {s['time_per_ball_s']} s"
        f"  wall time {s['wall_time_s']} s",
        f"camera samples lost {s['camera_dropouts']}, gated by the filter "
        f"{s['samples_gated']}",
    ]


def ball_line(r: dict) -> str:
    """One ball's outcome in words (``in the arm's reach`` is the geometric criterion)."""
    def yes(flag: bool) -> str:
        return "yes" if flag else "no"

    landing = "n/a" if r["landing_error_m"] is None else f"{r['landing_error_m']:.3f} m"
    reach = "yes" if r["reachable"] else f"no ({r.get('reachable_reason', '')})"
    fault = f" (touched after {r['contact_fault']})" if r.get("contact_fault") else ""
    return (f"ball {r['id']}: hit {yes(r['hit'])}{fault}, returned {yes(r['returned'])}, face "
            f"{r['face']}, landing error {landing}, {r['skipped_reason'] or 'swung'}; "
            f"in the arm's reach: {reach}")
