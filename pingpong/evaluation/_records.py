"""Results files that survive an interruption: a per-ball JSON-lines log, atomic JSON writes.

``OUT.jsonl`` (beside ``OUT.json``) starts with a header line that identifies the run (scenario,
method, seed and the balls, as a fingerprint) and gets one line per finished ball, written and
flushed as the ball finishes: ``{"index": i, "record": {...}, "planning_latency_s": [...]}``.
Resuming reads it back, skips the balls it holds and appends the others; a half-written last
line (the run was killed while writing it) is dropped. Final files are written to a temporary
file and renamed over the target (``os.replace``), so a reader never sees half a file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
from pathlib import Path

from pingpong.exceptions import PingpongError, ScenarioError

from ._results import BallResult

__all__ = ["BallLog", "EvaluationInterrupted", "ball_line", "check_output_dir",
           "check_output_file", "log_path_for", "run_fingerprint", "summary_lines",
           "write_json_atomic"]

_FORMAT = "pingpong-evaluation-log"


class EvaluationInterrupted(PingpongError):  # noqa: N818 - it is not an error of the input
    """Ctrl-C stopped an evaluation; carries what finished.

    Attributes:
        summary: The summary of the finished balls (``"interrupted": true``).
        balls: The finished balls (``EvaluatedBall``), in ball order.
    """

    def __init__(self, summary: dict, balls: list) -> None:
        super().__init__(f"interrupted after {summary['balls']} of "
                         f"{summary['balls_requested']} balls")
        self.summary, self.balls = summary, balls


def log_path_for(json_path: str | Path) -> Path:
    """The per-ball log beside an output JSON: ``OUT.json`` -> ``OUT.jsonl``."""
    path = Path(json_path)
    return path.with_suffix(".jsonl") if path.suffix == ".json" else Path(f"{path}.jsonl")


def _probe_dir(path: Path, what: str, given: Path) -> None:
    """Raise ScenarioError unless files can be created in ``path``'s nearest existing folder."""
    folder = path
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise ScenarioError(f"{what}: {str(folder)!r} is a file, not a folder, "
                            f"got {str(given)!r}")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pingpong-probe-")
    except OSError as err:
        raise ScenarioError(f"{what}: cannot create files in {str(folder)!r} "
                            f"({err.strerror}), got {str(given)!r}") from None
    os.close(fd)
    os.unlink(probe)


def check_output_file(path: str | Path, what: str) -> Path:
    """Check, before anything runs, that a file can be written at ``path``.

    Args:
        path: The output file (its missing parent folders will be created).
        what: The option or field named in the message (``--json``).

    Returns:
        The absolute path.

    Raises:
        ScenarioError: ``path`` is a folder, lies below a file, or its folder is not writable.
    """
    path = Path(path).absolute()
    if path.is_dir() or str(path).endswith(os.sep):
        raise ScenarioError(f"{what}: is a folder, expected a file name, got {str(path)!r}")
    _probe_dir(path.parent, what, path)
    return path


def check_output_dir(path: str | Path, what: str) -> Path:
    """Check, before anything runs, that ``path`` is or can become a writable folder.

    Args:
        path: The output folder.
        what: The option named in the message (``--plots``).

    Returns:
        The absolute path.

    Raises:
        ScenarioError: ``path`` is an existing file, or no files can be created there.
    """
    path = Path(path).absolute()
    if path.exists() and not path.is_dir():
        raise ScenarioError(f"{what}: is an existing file, expected a folder, got {str(path)!r}")
    _probe_dir(path, what, path)
    return path


def write_json_atomic(path: str | Path, data: object, indent: int | None = 1) -> Path:
    """Write JSON to a temporary file beside ``path``, then rename it over ``path``.

    NaN and infinity are refused (undefined values must be None).

    Args:
        path: The target file (missing parent folders are created).
        data: JSON-serialisable data.
        indent: ``json.dumps`` indentation.

    Returns:
        The path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(data, indent=indent, allow_nan=False) + "\n"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0o22)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; a normal file is wanted
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def run_fingerprint(scenario: object, balls: list[tuple[str, dict]]) -> str:
    """A digest of everything that decides the per-ball outcomes (scenario and balls)."""
    text = json.dumps([repr(dataclasses.asdict(scenario)), balls], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _result_from_line(line: dict) -> BallResult:
    """The parts of a BallResult that summaries need, from a log line."""
    r = line["record"]
    names = {f.name for f in dataclasses.fields(BallResult)}
    result = BallResult(**{k: v for k, v in r.items() if k in names})
    result.planning_latency_s = list(line.get("planning_latency_s", []))
    return result


class BallLog:
    """The per-ball JSON-lines log of one evaluation (see the module docstring).

    Args:
        path: The log file.
        header: What identifies the run (scenario, method, seed, ``fingerprint``).
        resume: Read the balls already in the file (it must be of the same run); False starts
            a new file.

    Raises:
        ScenarioError: Resuming a log of another run, or a damaged line before the last.
    """

    def __init__(self, path: str | Path, header: dict, resume: bool) -> None:
        self.path = Path(path)
        self.previous: dict[int, dict] = {}
        if resume and self.path.is_file() and self.path.stat().st_size:
            self._read(header)
            self._file = self.path.open("a", encoding="utf-8")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("w", encoding="utf-8")
            self._write({"format": _FORMAT, **header})

    def _read(self, header: dict) -> None:
        """Load the finished balls; drop a half-written last line."""
        raw = self.path.read_bytes()
        good = raw[: raw.rfind(b"\n") + 1]  # bytes after the last newline: half a line
        lines = good.decode("utf-8").splitlines()
        try:
            first = json.loads(lines[0]) if lines else {}
            balls = [json.loads(line) for line in lines[1:]]
        except json.JSONDecodeError as err:
            raise ScenarioError(f"--resume: {str(self.path)!r} is damaged ({err})") from None
        if first.get("format") != _FORMAT or any(first.get(k) != v for k, v in header.items()):
            raise ScenarioError(f"--resume: {str(self.path)!r} is the log of another run "
                                f"(scenario, method, seed or balls differ), got "
                                f"{ {k: first.get(k) for k in header} }")
        self.previous = {int(b["index"]): b for b in balls}
        if len(good) < len(raw):
            with self.path.open("r+b") as f:
                f.truncate(len(good))

    def results(self) -> dict[int, tuple[dict, BallResult]]:
        """The balls read on resuming: index -> (JSON record, summary-ready BallResult)."""
        return {i: (line["record"], _result_from_line(line)) for i, line in self.previous.items()}

    def _write(self, data: dict) -> None:
        self._file.write(json.dumps(data, allow_nan=False) + "\n")
        self._file.flush()

    def append(self, index: int, record: dict, result: BallResult) -> None:
        """Log one finished ball (flushed at once)."""
        self._write({"index": index, "record": record,
                     "planning_latency_s": list(result.planning_latency_s)})

    def close(self) -> None:
        """Close the file (idempotent)."""
        self._file.close()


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
