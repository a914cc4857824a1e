"""One check of a parameter dataclass's numbers: finite, and positive, non-negative or in [0, 1]."""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["check_fields"]


def check_fields(obj: object, error: type[Exception], positive: Iterable[str] = (),
                 nonnegative: Iterable[str] = (), unit_interval: Iterable[str] = ()) -> None:
    """Raise ``error`` naming the first field of ``obj`` outside its range, with its value.

    Args:
        obj: A parameter object (its class name prefixes the field in the message).
        error: The exception class to raise.
        positive: Fields that must be finite and > 0.
        nonnegative: Fields that must be finite and >= 0.
        unit_interval: Fields that must lie in [0, 1].

    """
    what = type(obj).__name__
    rules = ((positive, lambda v: math.isfinite(v) and v > 0.0, "finite and > 0"),
             (nonnegative, lambda v: math.isfinite(v) and v >= 0.0, "finite and >= 0"),
             (unit_interval, lambda v: 0.0 <= v <= 1.0, "in [0, 1]"))
    for names, ok, text in rules:
        for name in names:
            value = getattr(obj, name)
            if not ok(value):
                raise error(f"{what}.{name} must be {text}, got {value!r}")
