"""The mixin of values a Drake Context holds and never changes: its copies may share them."""

from __future__ import annotations

__all__ = ["Immutable"]


class Immutable:
    """Mixin of values never changed after construction: a copy of a Context may share them."""

    def __copy__(self) -> Immutable:
        return self

    def __deepcopy__(self, memo: dict) -> Immutable:
        return self
