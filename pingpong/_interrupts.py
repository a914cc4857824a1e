"""Ctrl-C and SIGTERM stop a run the same way; finished work is streamed to a log for --resume.

- :func:`interrupts` turns SIGTERM into :class:`Terminated` (a ``KeyboardInterrupt``), so Ctrl-C
  and SIGTERM take one path: the command writes its partial result and exits ``128 + signal``
  (130 for SIGINT, 143 for SIGTERM).
- :class:`Interrupted` carries what finished from the run to the command.
- :func:`held_signals` drops both signals while the partial result is being written;
  :func:`deferred_signals` delays them to the end of a block, so that a finished item is
  logged and counted in the partial result as one step (one mechanism, `_noting_signals`).
- :class:`JsonLinesLog` streams finished work, one flushed JSON line per item, and reads it back
  for ``--resume``.
"""

from __future__ import annotations

import contextlib
import json
import signal
import textwrap
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pingpong._outputs import OutputError, os_error
from pingpong.exceptions import PingpongError

__all__ = ["Interrupted", "JsonLinesLog", "Terminated", "deferred_signals", "exit_code",
           "held_signals", "interrupts", "resume_help", "signal_of"]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt."""


class Interrupted(PingpongError):  # noqa: N818 - not an error of the input
    """A run stopped by Ctrl-C or SIGTERM; carries what finished.

    Attributes:
        partial: What finished (each command's own type).
        signum: The signal (SIGINT or SIGTERM).
    """

    def __init__(self, message: str, partial: object, signum: int) -> None:
        super().__init__(message)
        self.partial, self.signum = partial, signum

    @property
    def exit_code(self) -> int:
        """``128 + signal``: 130 for Ctrl-C, 143 for SIGTERM."""
        return 128 + self.signum


def exit_code(stop: BaseException) -> int:
    """The exit code of an interruption: 143 for SIGTERM, 130 for Ctrl-C."""
    if isinstance(stop, Interrupted):
        return stop.exit_code
    return 128 + (signal.SIGTERM if isinstance(stop, Terminated) else signal.SIGINT)


def interrupt_of(err: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or SIGTERM behind ``err``, or None when there is none.

    ``err`` itself, or the cause of the ``SystemError`` (or chain of them) that a compiled
    (numba) call raises when the signal's handler runs as the call returns (CPython:
    "returned a result with an exception set"): both are the interruption, and partial
    results are written for them.
    """
    while isinstance(err, SystemError):  # (numba may wrap it twice: unpickling, the call)
        cause = err.__cause__ or err.__context__
        if cause is None:
            return None
        err = cause
    return err if isinstance(err, KeyboardInterrupt) else None


def signal_of(stop: BaseException) -> int:
    """The signal behind a KeyboardInterrupt (SIGTERM for :class:`Terminated`)."""
    return int(signal.SIGTERM if isinstance(stop, Terminated) else signal.SIGINT)


def resume_help(item: str, out: str, log: str) -> str:
    """The help paragraph of a command that streams its work: the same words for each.

    Args:
        item: What finishes one at a time (``ball``, ``rally``, ``cell ball``).
        out: The result file or folder (``OUT.json``).
        log: The log beside it (``OUT.jsonl``).
    """
    return textwrap.fill(
        f"Each finished {item} is appended to {log} as it completes. On Ctrl-C (exit code 130) "
        f"or SIGTERM (143) the partial result is written to {out} atomically with "
        f'"interrupted": true, and every worker is stopped; --resume (same command line) '
        f"continues from {log} and gives the result of an uninterrupted run, wall-clock fields "
        f"aside. A second run on the same {out} refuses at start while the first runs.",
        width=95) + "\n"


def _raise_terminated(signum: int, _frame: object) -> None:
    raise Terminated(f"signal {signum}")


@contextlib.contextmanager
def interrupts() -> Iterator[None]:
    """Within the block SIGTERM raises :class:`Terminated` (in the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def held_signals() -> contextlib.AbstractContextManager[None]:
    """Ctrl-C and SIGTERM within the block are dropped (the partial results are being written).

    The command exits after them: `_noting_signals` without raising them again.
    """
    return _noting_signals(raise_after=False)


def deferred_signals() -> contextlib.AbstractContextManager[None]:
    """Ctrl-C and SIGTERM that arrive within the block are raised as it ends, not inside it.

    Used where a finished item is logged and stored in the partial result: both happen or
    neither does (`_noting_signals`, the first noted signal raised again after the block, so
    it takes its usual path).
    """
    return _noting_signals(raise_after=True)


@contextlib.contextmanager
def _noting_signals(raise_after: bool) -> Iterator[None]:
    """Within the block the Python handlers of SIGINT and SIGTERM only note a signal.

    They run in the main thread whichever thread the signal reaches (a blocked signal mask
    would hold it back only in the thread that blocks it). At the block's end the previous
    handlers are back (a handler installed outside Python comes back as the default) and,
    with ``raise_after``, the first noted signal is raised again. Outside the main thread
    (where no handler can be set) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: noted.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        if noted and raise_after:
            signal.raise_signal(noted[0])


class JsonLinesLog:
    """Finished work streamed to a JSON-lines file: a header line, then one line per item.

    Every line is written and flushed as its item finishes. Resuming reads the items back
    (by their ``key`` field), checks that the header is the same run's, drops a half-written
    last line (the run was killed while writing it) and appends the next items.

    Args:
        path: The log file (its folder must exist).
        header: What identifies the run (compared on resuming); ``format`` names the log kind.
        resume: Read the items already in the file; False starts a new file.
        what: The option named in messages (``--json``, ``--out``).
        key: The field of an item line that identifies it.

    Raises:
        OutputError: The file cannot be opened or written.
        PingpongError: Resuming a log of another run, or a damaged line before the last.
    """

    def __init__(self, path: str | Path, header: dict, resume: bool, what: str = "--resume",
                 key: str = "index") -> None:
        self.path, self.what, self.key = Path(path), what, key
        self.previous: dict[Any, dict] = {}
        try:
            if resume and self.path.is_file() and self.path.stat().st_size:
                self._read(header)
                self._file = self.path.open("a", encoding="utf-8")
            else:
                self._file = self.path.open("w", encoding="utf-8")
                self.write(header)
        except OSError as err:
            raise OutputError(os_error(err, what, self.path)) from None

    def _read(self, header: dict) -> None:
        raw = self.path.read_bytes()
        good = raw[: raw.rfind(b"\n") + 1]  # bytes after the last newline: half a line
        try:
            lines = good.decode("utf-8").splitlines()
            first = json.loads(lines[0]) if lines else {}
            items = [json.loads(line) for line in lines[1:]]
            self.previous = {_hashable(item[self.key]): item for item in items}
        except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as err:
            raise PingpongError(f"--resume: {str(self.path)!r} is damaged ({err})") from None
        first = first if isinstance(first, dict) else {}
        if any(first.get(k) != v for k, v in header.items()):
            got = {k: first.get(k) for k in header}
            raise PingpongError(f"--resume: {str(self.path)!r} is the log of another run "
                                f"(its settings or inputs differ), got {got}")
        if len(good) < len(raw):
            with self.path.open("r+b") as f:
                f.truncate(len(good))

    def write(self, line: dict) -> None:
        """Append one line and flush it."""
        try:
            self._file.write(json.dumps(line, allow_nan=False) + "\n")
            self._file.flush()
        except OSError as err:
            raise OutputError(os_error(err, self.what, self.path)) from None

    def close(self) -> None:
        """Close the file (idempotent)."""
        with contextlib.suppress(OSError):
            self._file.close()


def _hashable(key: object) -> object:
    """A JSON key as a dict key (lists become tuples)."""
    return tuple(_hashable(k) for k in key) if isinstance(key, list) else key

