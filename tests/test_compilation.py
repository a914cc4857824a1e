"""The compilation note, and numba's cache kept to the current kernel sources."""

from __future__ import annotations

import logging
from pathlib import Path

import numba.core.config
import pytest

import pingpong.ball
from pingpong._compilation import kernel_sources_digest, note_compilation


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


def test_kernels_cached_from_other_sources_are_deleted(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch,
                                                       caplog: pytest.LogCaptureFixture) -> None:
    """A cache folder stamped with another digest (or none) loses its cached kernels, and is
    stamped with the current one; other files stay; a current stamp deletes nothing."""
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", str(tmp_path))
    note_compilation(pingpong.ball.__file__, "its flight")
    (directory,) = tmp_path.iterdir()
    stamp = directory / "pingpong-kernels.stamp"
    assert stamp.read_text() == kernel_sources_digest()
    cached = [directory / "_kernels.rk4_row-57.py311.nbi",
              directory / "_kernels.rk4_row-57.py311.1.nbc"]
    other = directory / "notes.txt"
    for path in (*cached, other):
        path.touch()
    note_compilation(pingpong.ball.__file__, "its flight")
    assert all(p.exists() for p in (*cached, other))  # the same sources: kept
    for old in ("0" * 64, None):
        for path in cached:
            path.touch()
        if old is None:
            stamp.unlink()
        else:
            stamp.write_text(old)
        caplog.clear()
        with caplog.at_level(logging.INFO, logger="pingpong._compilation"):
            assert note_compilation(pingpong.ball.__file__, "its flight")  # (now cold)
        assert not any(p.exists() for p in cached) and other.exists()
        assert stamp.read_text() == kernel_sources_digest()
        assert "2 files compiled from other sources deleted" in caplog.messages[0]
