"""pingpong._interrupts: what counts as an interruption, and where a signal is raised."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from pingpong._interrupts import Terminated, interrupt_of


def test_a_signal_as_a_compiled_call_returns_is_the_interruption() -> None:
    """The SystemError a numba call raises when a signal's handler runs as it returns (the
    KeyboardInterrupt its cause) is that interruption; any other SystemError is not."""
    for stop in (KeyboardInterrupt(), Terminated()):
        try:
            try:
                raise stop
            except KeyboardInterrupt as inner:
                try:
                    raise SystemError("_numba_unpickle returned a result with an exception "
                                      "set") from inner
                except SystemError as unpickle:
                    raise SystemError("CPUDispatcher returned a result with an exception "
                                      "set") from unpickle
        except SystemError as err:
            assert interrupt_of(err) is stop
        assert interrupt_of(stop) is stop
    assert interrupt_of(SystemError("other")) is None
    assert interrupt_of(ValueError("x")) is None


#: A child that signals itself inside deferred_signals (or held_signals), from a thread started
#: before the block (as a queue's feeder thread is: the kernel may hand a process-wide signal to
#: it), then from the main thread.
_DEFERRED = textwrap.dedent("""
    import os, signal, sys, threading, time
    from pingpong._interrupts import Terminated, deferred_signals, held_signals, interrupts
    signum = getattr(signal, sys.argv[1])
    block = held_signals if sys.argv[2] == "held" else deferred_signals
    signal.signal(signal.SIGINT, signal.default_int_handler)
    steps = []
    go = threading.Event()  # (the thread starts before the block: it keeps its signal mask)
    sender = threading.Thread(target=lambda: go.wait() and os.kill(os.getpid(), signum))
    sender.start()
    with interrupts():
        for by in ("thread", "main"):
            try:
                with block():
                    if by == "thread":
                        go.set()
                        sender.join()
                    else:
                        os.kill(os.getpid(), signum)
                    time.sleep(0.2)
                    steps.append("inside")
                steps.append("not-raised")
            except KeyboardInterrupt as stop:
                steps.append(type(stop).__name__)
    print(" ".join(steps))
""")


@pytest.mark.parametrize(("signame", "raised"), [("SIGINT", "KeyboardInterrupt"),
                                                   ("SIGTERM", "Terminated")])
def test_a_signal_within_deferred_signals_is_raised_as_the_block_ends(signame: str,
                                                                      raised: str) -> None:
    """The block runs to its end; then the signal takes its usual path (Ctrl-C's
    KeyboardInterrupt, SIGTERM's Terminated under interrupts()), whichever thread it reached."""
    out = subprocess.run([sys.executable, "-c", _DEFERRED, signame, "deferred"],
                         capture_output=True, text=True, timeout=120, check=True).stdout.split()
    assert out == ["inside", raised, "inside", raised]


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_within_held_signals_is_dropped(signame: str) -> None:
    """The block runs to its end and the signal is not raised, whichever thread it reached."""
    out = subprocess.run([sys.executable, "-c", _DEFERRED, signame, "held"],
                         capture_output=True, text=True, timeout=120, check=True).stdout.split()
    assert out == ["inside", "not-raised", "inside", "not-raised"]
