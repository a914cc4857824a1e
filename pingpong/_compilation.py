"""A log line while numba compiles a subpackage's kernels (its cache holds none of them yet).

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


def note_compilation(package_file: str, what: str) -> bool:
    """Log that a subpackage's kernels compile now, if numba's cache has none of its modules.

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
