"""pingpong._interrupts without subprocesses: what counts as an interruption."""

from __future__ import annotations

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
