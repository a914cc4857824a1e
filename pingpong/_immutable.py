"""The mixin of values a Drake Context holds and never changes: its copies may share them."""

from __future__ import annotations

from typing import Self

__all__ = ["Immutable"]


class Immutable:
    """Mixin of values never changed after construction: a copy of a Context may share them."""

    def __copy__(self) -> Immutable:
        return self

    def __deepcopy__(self, memo: dict) -> Immutable:
        return self

    def replaced(self, **changes: object) -> Self:
        """``dataclasses.replace(self, **changes)``, for a frozen dataclass.

        The same fields, shared, with ``changes`` set, in a third of ``replace``'s time (the
        state's copies are made at every planning attempt). For a dataclass without
        ``__post_init__`` and without fields outside ``__init__``, as this mixin's are.

        Raises:
            TypeError: A name that is not one of the dataclass's fields.

        """
        fields = type(self).__dataclass_fields__  # type: ignore[attr-defined]
        unknown = [name for name in changes if name not in fields]
        if unknown:
            raise TypeError(f"{type(self).__name__} has no field {unknown[0]!r}")
        new = object.__new__(type(self))
        state = new.__dict__
        state.update(self.__dict__)
        state.update(changes)
        return new
