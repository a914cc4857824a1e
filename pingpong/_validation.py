"""The one validation layer: each parameter field declares its rule beside its default.

A field written ``radius: float = param(0.02, gt=0.0, le=0.1, unit="m")`` carries its range,
unit, length (lists), choices (strings) and order (``at_most``: a field it must not exceed) in
its ``dataclasses.field`` metadata. A class that inherits :class:`Checked` checks them in
``__post_init__``, so every object is checked where it is made: by the Python API and by the
scenario reader alike (which builds each section by calling its class). The message names the
class and the field (``BallParams.mass: must be in (0, 1] kg, got -1.0 kg``); the scenario
reader puts the field's path in place of the class (:func:`renamed`). A number must also be
finite, and of its type (an integer field refuses 1.5, a number field refuses ``"30"``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Sequence
from typing import Any

__all__ = ["Bound", "Checked", "Rule", "check_fields", "param", "renamed", "rule_of", "shown"]

_KEY = "pingpong.rule"  # the metadata key of a field's rule


@dataclasses.dataclass(frozen=True)
class Bound:
    """An interval of admitted numbers, each end open or closed (infinite ends are open)."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = True
    high_open: bool = True

    @classmethod
    def of(cls, gt: float | None = None, ge: float | None = None, lt: float | None = None,
           le: float | None = None) -> Bound:
        """The interval ``> gt`` or ``>= ge``, and ``< lt`` or ``<= le``."""
        low = -math.inf if gt is None and ge is None else (gt if ge is None else ge)
        high = math.inf if lt is None and le is None else (lt if le is None else le)
        return cls(low=float(low), high=float(high), low_open=ge is None, high_open=le is None)

    def admits(self, value: float) -> bool:
        """Whether ``value`` lies in the interval."""
        return ((self.low < value if self.low_open else self.low <= value)
                and (value < self.high if self.high_open else value <= self.high))

    def text(self) -> str:
        """The interval as a message writes it: ``> 0``, ``<= 1`` or ``in (0, 0.1]``."""
        lo, hi = (shown(int(b) if b.is_integer() else b) for b in (self.low, self.high))
        if math.isinf(self.high):
            return f"{'>' if self.low_open else '>='} {lo}"
        if math.isinf(self.low):
            return f"{'<' if self.high_open else '<='} {hi}"
        return f"in {'(' if self.low_open else '['}{lo}, {hi}{')' if self.high_open else ']'}"


_ANY = Bound()  # every number


@dataclasses.dataclass(frozen=True)
class Rule:
    """What a field admits (see :func:`param`)."""

    kind: type = float  # float, int, bool, str, list (of numbers) or object (not checked)
    bound: Bound = _ANY
    parts: tuple[Bound, ...] = ()  # per component of a list (else ``bound`` for each)
    length: int | None = None
    choices: tuple[str, ...] = ()
    at_most: str = ""  # a field of the same object this one must not exceed
    unit: str = ""
    note: str = ""  # said after the range, e.g. what a list's components are


def param(default: Any = dataclasses.MISSING, *, factory: Any = dataclasses.MISSING,
          gt: float | None = None, ge: float | None = None, lt: float | None = None,
          le: float | None = None, parts: Sequence[Bound] = (), length: int | None = None,
          choices: Sequence[str] = (), at_most: str = "", unit: str = "", note: str = "",
          kind: type | None = None) -> Any:
    """A dataclass field with its rule; a list default is copied for each object.

    The kind is the default's type unless given (``int`` fields refuse non-integers; a list of
    numbers has its ``length``, and each component ``parts[i]`` or the common bound; a list of
    strings is ``kind=list`` with ``choices`` empty and no bound).
    """
    value = default if factory is dataclasses.MISSING else factory()
    if kind is None:
        kind = (bool if isinstance(value, bool) else int if isinstance(value, int)
                else float if isinstance(value, float) else str if isinstance(value, str)
                else list if isinstance(value, list) else object)
    rule = Rule(kind=kind, bound=Bound.of(gt, ge, lt, le), parts=tuple(parts), length=length,
                choices=tuple(choices), at_most=at_most, unit=unit, note=note)
    if isinstance(default, list):
        factory, default = (lambda d=tuple(default): list(d)), dataclasses.MISSING
    return dataclasses.field(default=default, default_factory=factory, metadata={_KEY: rule})


def rule_of(field: dataclasses.Field) -> Rule | None:
    """The rule a dataclass field declares with :func:`param` (None for any other field)."""
    return field.metadata.get(_KEY)


def shown(value: object) -> str:
    """A value as messages write it (a float as Python writes it, a list of them)."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(map(shown, value)) + "]"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def _number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _check_number(where: str, value: object, rule: Rule, bound: Bound, integer: bool) -> str:
    """The complaint about one number (empty if it is fine)."""
    kind = type(value)
    if (kind is int or (kind is float and not integer)) and bound.admits(value) and (
            math.isfinite(value)):
        return ""  # the common case, quickly
    unit = f" {rule.unit}" if rule.unit else ""
    if integer and not (isinstance(value, numbers.Integral) and not isinstance(value, bool)):
        return f"{where}: expected an integer, got {value!r}"
    if not _number(value):
        return f"{where}: expected a number, got {value!r}"
    got = f"{shown(value if integer else float(value))}{unit}"
    if not math.isfinite(value):
        return f"{where}: must be finite{rule.note}, got {got}"
    if not bound.admits(value):
        return f"{where}: must be {bound.text()}{unit}{rule.note}, got {got}"
    return ""


def _complaint(obj: object, where: str, value: object, rule: Rule) -> str:
    """What is wrong with ``value`` under ``rule`` (empty if nothing)."""
    if rule.kind in (int, float):
        return _check_number(where, value, rule, rule.bound, rule.kind is int)
    if rule.kind is bool:
        return "" if isinstance(value, bool) else f"{where}: expected true or false, got {value!r}"
    if rule.kind is str:
        if not isinstance(value, str):
            return f"{where}: expected a string, got {value!r}"
        if rule.choices and value not in rule.choices:
            return f"{where}: must be one of {', '.join(rule.choices)}, got {value!r}"
        return ""
    if rule.kind is list:
        return _list_complaint(where, value, rule)
    return ""


def _list_complaint(where: str, value: object, rule: Rule) -> str:
    """A list of names (no bound, no length) or of numbers (length, per-component range)."""
    names = rule.length is None and not rule.parts and rule.bound == _ANY
    if isinstance(value, str) or not isinstance(value, Sequence):
        what = "a list of names" if names else "a list of numbers"
        return f"{where}: expected {what}, got {value!r}"
    if names:
        bad = [v for v in value if not isinstance(v, str)]
        return f"{where}: expected a list of names, got {value!r}" if bad else ""
    length = rule.length if rule.length is not None else len(value)
    if len(value) != length:
        unit = f" {rule.unit}" if rule.unit else ""
        got = [float(v) if _number(v) else v for v in value]
        return f"{where}: needs {length} numbers{rule.note}, got {shown(got)}{unit}"
    for i, v in enumerate(value):
        bound = rule.parts[i] if rule.parts else rule.bound
        text = _check_number(f"{where}[{i}]", v, rule, bound, False)
        if text:
            return text
    return ""


def _order_complaint(obj: object, name: str, rule: Rule) -> str:
    """``name`` exceeds the field it must not exceed (component by component for lists)."""
    low, high = getattr(obj, name), getattr(obj, rule.at_most)
    pairs = zip(low, high, strict=False) if isinstance(low, Sequence) else [(low, high)]
    if not any(a > b for a, b in pairs):
        return ""
    what, unit = type(obj).__name__, f" {rule.unit}" if rule.unit else ""
    every = " in every component" if isinstance(low, Sequence) else ""
    return (f"{what}.{name}: must be <= {what}.{rule.at_most} ({shown(high)}{unit}){every}, "
            f"got {shown(low)}{unit}")


@functools.cache
def _rules(cls: type) -> tuple[tuple[str, Rule], ...]:
    """``(field name, rule)`` of the fields of dataclass ``cls`` that have a rule."""
    return tuple((f.name, f.metadata[_KEY]) for f in dataclasses.fields(cls) if _KEY in f.metadata)


def check_fields(obj: object, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming the first field of dataclass ``obj`` that breaks its rule.

    An integer given to a number field becomes a float (a list's components too).
    """
    what = type(obj).__name__
    rules = _rules(type(obj))
    for name, rule in rules:
        value = getattr(obj, name)
        text = _complaint(obj, f"{what}.{name}", value, rule)
        if text:
            raise error(text)
        if rule.kind is float and isinstance(value, int):
            object.__setattr__(obj, name, float(value))
        elif rule.kind is list and rule.length is not None and any(
                isinstance(v, int) for v in value):
            object.__setattr__(obj, name, [float(v) for v in value])
    for name, rule in rules:
        text = _order_complaint(obj, name, rule) if rule.at_most else ""
        if text:
            raise error(text)


def renamed(err: Exception, cls: type, path: str) -> str:
    """The message of ``err`` (raised by checks of ``cls``) with ``path`` in place of the class.

    ``path`` is where the object sits in a scenario (``"ball"``; empty for the scenario itself).
    """
    return str(err).replace(f"{cls.__name__}.", f"{path}." if path else "")


class Checked:
    """Mixin of a parameter dataclass: its fields' rules are checked at construction.

    ``_error`` is the exception raised; ``_check_more`` holds rules between fields that
    ``param`` cannot state (override it). ``validate()`` checks again (an object changed after
    construction) and returns the object.
    """

    _error: type[Exception] = ValueError

    def __post_init__(self) -> None:
        check_fields(self, self._error)
        self._check_more()

    def _check_more(self) -> None:
        """Rules that tie several fields together (none by default)."""

    def validate(self) -> Any:
        """Check every field again, nested parameter objects first; return self."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, Checked):
                try:
                    value.validate()
                except (ValueError, TypeError) as err:
                    raise self._error(renamed(err, type(value),
                                              f"{type(self).__name__}.{f.name}")) from err
        self.__post_init__()
        return self
