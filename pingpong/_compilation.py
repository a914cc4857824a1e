"""numba's cache kept to the current sources, and a log line while a subpackage compiles.

numba checks a cached kernel against its own file only: a kernel that calls one of another
file (`inner`) keeps the callee's old machine code after that file changes. So each cache
folder carries a stamp, the digest of every kernel source of the package; where the stamp
differs (or is missing), `note_compilation` deletes the folder's cached kernels before its
subpackage imports them, and they compile again from the sources.

The first import of `pingpong.ball`, `pingpong.robot`, `pingpong.strike` and
`pingpong.evaluation` after a fresh clone (or after their cache was deleted) compiles their
kernels, most of a first run's time; later imports load them from numba's cache. Each
subpackage calls `note_compilation` before importing its modules, so that the wait is named.

`inner` is the decorator of a kernel called only from kernels: one given signature, no Python
entry point. numba compiles a callee once per distinct argument types (a constant argument,
``f(x, 0)``, is typed as its value; a read-only array is another type), and each compile
optimises and generates machine code again for everything the callee calls; one signature
each keeps one copy.
"""

from __future__ import annotations

import functools
import hashlib
import logging
from collections.abc import Callable
from pathlib import Path

__all__ = ["inner", "note_compilation"]

_LOG = logging.getLogger(__name__)


def _cache_directory(py_file: Path) -> Path | None:
    """Where numba caches the kernels of ``py_file``'s directory (None: it cannot tell)."""
    try:
        from numba.core.caching import (
            InTreeCacheLocator,
            UserProvidedCacheLocator,
            UserWideCacheLocator,
        )
    except ImportError:  # (another numba layout: say nothing)
        return None
    for cls in (UserProvidedCacheLocator, InTreeCacheLocator, UserWideCacheLocator):
        locator = cls.from_function(note_compilation, str(py_file))
        if locator is not None:
            return Path(locator.get_cache_path())
    return None


_STAMP = "pingpong-kernels.stamp"


@functools.cache
def kernel_sources_digest() -> str:
    """The digest of every module of the package that uses numba (its path and text)."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if b"numba" in text:
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def _keep_current(directory: Path) -> None:
    """Delete the cached kernels of ``directory`` unless its stamp is the sources' digest."""
    stamp, digest = directory / _STAMP, kernel_sources_digest()
    try:
        if stamp.read_text(encoding="ascii") == digest:
            return
    except (OSError, UnicodeDecodeError):
        pass
    try:
        stale = list(directory.glob("*.nb[ic]")) if directory.is_dir() else []
        for path in stale:
            path.unlink(missing_ok=True)
        if stale:
            _LOG.info("numba cache %s: %d files compiled from other sources deleted",
                      directory, len(stale))
        directory.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="ascii")
    except OSError as err:  # (a read-only cache: numba itself then compiles in memory)
        _LOG.debug("numba cache %s: stamp not kept (%s)", directory, err)


def note_compilation(package_file: str, what: str) -> bool:
    """Log that a subpackage's kernels compile now, if numba's cache has none of its modules.

    First the cache folder is checked against the sources (module docstring).

    Args:
        package_file: The subpackage's ``__init__.py`` (``__file__``).
        what: What its kernels compute (the log line names it).

    Returns:
        Whether the line was logged.
    """
    package = Path(package_file).resolve().parent
    directory = _cache_directory(package / "__init__.py")
    if directory is None:
        return False
    _keep_current(directory)
    stems = {p.stem for p in package.glob("*.py")}
    if directory.is_dir() and any(p.name.split(".", 1)[0] in stems
                                  for p in directory.glob("*.nbi")):
        return False
    _LOG.info("compiling the numba kernels of pingpong.%s (%s): once, then cached in %s",
              package.name, what, directory)
    return True


def inner(signature: str) -> Callable:
    """``numba.njit`` of a kernel called only from kernels: this one signature, no Python entry.

    Args:
        signature: numba's signature, e.g. ``"float64(float64[::1], int64)"``.

    Returns:
        The decorator (cached, ``nogil``, without the CPython and C wrappers).
    """
    import numba

    return numba.njit(signature, cache=True, nogil=True, no_cpython_wrapper=True,
                      no_cfunc_wrapper=True)
