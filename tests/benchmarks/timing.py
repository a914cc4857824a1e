"""The benchmarks' timing wrapper: a callable whose wall time (and calls) add up under a key."""

from __future__ import annotations

import collections
import functools
import time
from collections.abc import Callable


def timed(f: Callable, totals: collections.Counter, key: str,
          calls: collections.Counter | None = None) -> Callable:
    """f with its wall time [s] added to totals[key] (and 1 to calls[key], if given)."""
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - t0
            if calls is not None:
                calls[key] += 1
    return wrapper
