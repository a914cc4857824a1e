"""Ctrl-C and SIGTERM lose no finished work, in every command that streams its work.

Each row starts a short real job as a subprocess, waits until the first finished item is in
its log, and sends a real signal. The command must exit 130 (SIGINT) or 143 (SIGTERM) without
a traceback or a leaked-semaphore warning, leave no worker process, and have written its
partial result (``"interrupted": true``) holding exactly the logged items. Then ``--resume``
finishes the job and its result equals an uninterrupted run's, wall-clock fields aside.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, TIMING_KEYS, alive, default_sigint, worker_pids

#: Long end-to-end runs: in the slow group that .ci/run also runs.
pytestmark = pytest.mark.slow

ROBOCUP = [sys.executable, "-m", "pingpong.robocup"]
_WAIT_S = 400  # s, at most, for a job's first item on a loaded machine





def _timeless(data: object) -> object:
    """``data`` without wall-clock fields (a rally run's ``wall_time_total_s`` too)."""
    if isinstance(data, dict):
        return {k: _timeless(v) for k, v in data.items()
                if k not in TIMING_KEYS | {"wall_time_total_s"}}
    if isinstance(data, list):
        return [_timeless(v) for v in data]
    return data


def _lines(log: Path) -> list[dict]:
    """The complete item lines of a log (its header dropped)."""
    text = log.read_text() if log.exists() else ""
    return [json.loads(line) for line in text.split("\n")[1:-1]]


def _evaluate(tmp: Path) -> tuple[list[str], Path, Callable[[Path], list]]:
    out = tmp / "e.json"
    return ([*PINGPONG, "evaluate", "rally", "--count", "4", "--jobs", "2", "--json", str(out),
             "--no-progress"], tmp / "e.jsonl",
            lambda _: [json.loads(out.read_text())])


def _rally(tmp: Path) -> tuple[list[str], Path, Callable[[Path], list]]:
    out = tmp / "r.json"
    return ([*PINGPONG, "rally", "--count", "2", "--max-hits", "1", "--json", str(out),
             "--no-progress"], tmp / "r.jsonl", lambda _: [json.loads(out.read_text())])


def _cells(folder: Path) -> list:
    return [json.loads(p.read_text()) for p in sorted(folder.glob("sadmp*.json"))]


def _sweep(tmp: Path) -> tuple[list[str], Path, Callable[[Path], list]]:
    out = tmp / "sweep"
    return ([*PINGPONG, "sweep", "rally", "--methods", "sadmp", "--count", "2", "--out",
             str(out), "--no-progress"], out / "sweep.jsonl", lambda _: _cells(out))


def _robocup(tmp: Path) -> tuple[list[str], Path, Callable[[Path], list]]:
    out = tmp / "robocup"
    return ([*ROBOCUP, "--out", str(out), "--grid", "reduced", "--shots", "25"],
            out / "experiment.jsonl", lambda _: [json.loads((out / "summary.json").read_text())])


def _items(command: str, results: list) -> int:
    """The finished items a partial result holds."""
    if command == "robocup":
        return sum(m["n_points"] for m in results[0]["methods"].values())
    key = "rallies" if command == "rally" else "balls"
    return sum(len(r[key]) for r in results)


#: (command, job(tmp) -> (argv, log, read result), signal, expected exit code, resume?)
CASES = [
    ("evaluate", _evaluate, signal.SIGTERM, 143, False),  # SIGINT + resume: test_errors.py
    ("rally", _rally, signal.SIGINT, 130, True),
    ("sweep", _sweep, signal.SIGTERM, 143, True),
    ("robocup", _robocup, signal.SIGINT, 130, True),
    ("robocup", _robocup, signal.SIGTERM, 143, False),
]


def _interrupt(argv: list[str], log: Path, signum: int) -> tuple[subprocess.Popen, str, list]:
    """Start the job, signal it after its first logged item; (process, stderr, workers)."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    deadline, workers = time.monotonic() + _WAIT_S, set()
    while not _lines(log):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        workers |= set(worker_pids(proc.pid))
        time.sleep(0.02)
    workers |= set(worker_pids(proc.pid))
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)
    return proc, stderr, sorted(workers)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize(("command", "job", "signum", "code", "resume"), CASES,
                         ids=[f"{c[0]}-{c[2].name}" for c in CASES])
def test_a_signal_writes_the_finished_work_and_resume_completes_it(
        command: str, job, signum: int, code: int, resume: bool, tmp_path: Path) -> None:
    """Exit 128 + signal, partial result = logged items, no worker left; --resume = full run."""
    argv, log, read = job(tmp_path / "cut")
    (tmp_path / "cut").mkdir()
    proc, stderr, workers = _interrupt(argv, log, signum)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "leaked semaphore" not in stderr, stderr
    assert "interrupted after" in stderr and "--resume continues" in stderr, stderr
    partial = read(log)
    assert all((r if command == "robocup" else r["summary"])["interrupted"] for r in partial)
    assert 1 <= _items(command, partial) == len(_lines(log))
    assert not [pid for pid in workers if alive(pid)]
    if not resume:
        return
    done = subprocess.run([*argv, "--resume"], capture_output=True, text=True, timeout=_WAIT_S)
    assert done.returncode == 0, done.stderr
    argv_full, log_full, read_full = job(tmp_path / "full")
    (tmp_path / "full").mkdir()
    full = subprocess.run(argv_full, capture_output=True, text=True, timeout=_WAIT_S)
    assert full.returncode == 0, full.stderr
    resumed, uninterrupted = _timeless(read(log)), _timeless(read_full(log_full))
    assert resumed == uninterrupted
    assert len(_lines(log)) == len(_lines(log_full))  # each item logged once

