"""The compilation note: logged where numba's cache holds none of a subpackage's kernels."""

from __future__ import annotations

import logging
from pathlib import Path

import numba.core.config
import pytest

import pingpong.ball
from pingpong._compilation import note_compilation


def test_a_cold_cache_is_named_and_a_warm_one_is_not(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    caplog: pytest.LogCaptureFixture) -> None:
    """An empty cache directory: one INFO line naming the subpackage, what it compiles and the
    directory; an index file of one of its modules there: no line."""
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", str(tmp_path))
    with caplog.at_level(logging.INFO, logger="pingpong._compilation"):
        assert note_compilation(pingpong.ball.__file__, "its flight")
    (line,) = caplog.messages
    assert "pingpong.ball (its flight)" in line and str(tmp_path) in line
    (directory,) = tmp_path.iterdir()
    (directory / "_advance.simulate-285.py311.nbi").touch()
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="pingpong._compilation"):
        assert not note_compilation(pingpong.ball.__file__, "its flight")
    assert caplog.messages == []
