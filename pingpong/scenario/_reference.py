"""The scenario's field reference: every field with its default, rule, unit and comment.

Read off the dataclasses themselves (their fields, their rules from ``pingpong._validation``,
and the comment written beside each field in the source), so the reference cannot drift from
the code. ``docs/scenarios.md`` is its output (``python -m pingpong.scenario._reference``).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import typing
from functools import cache

from pingpong._validation import Bound, Rule, rule_of, shown

from ._scenario import Scenario

#: The ball sources, alternatives of one tagged field (``balls: !Launcher {...}``).
_TAGGED = typing.get_args(typing.get_type_hints(Scenario)["balls"])

__all__ = ["field_reference"]


@cache
def _comments(cls: type) -> dict[str, str]:
    """Each field's comment in ``cls``'s source: the lines above it and the one beside it."""
    try:
        lines, _ = inspect.getsourcelines(cls)
    except (OSError, TypeError):
        return {}
    tree = ast.parse(inspect.cleandoc("\n".join(line.rstrip("\n") for line in lines)) + "\n")
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    text = inspect.cleandoc("".join(lines)).splitlines()
    out: dict[str, str] = {}
    for node in body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        above, i = [], node.lineno - 2
        while i >= 0 and text[i].strip().startswith("#"):
            above.insert(0, text[i].strip().lstrip("#:").strip())
            i -= 1
        last = text[node.end_lineno - 1]
        beside = last.split("  # ", 1)[1].strip() if "  # " in last else ""
        out[node.target.id] = " ".join(part for part in (*above, beside) if part)
    return out


def _rule_text(rule: Rule | None) -> str:
    """A rule as the reference writes it: range (per component), choices, order."""
    if rule is None:
        return ""
    parts = []
    if rule.bound != Bound():
        parts.append(rule.bound.text())
    parts += [f"[{i}] {b.text()}" for i, b in enumerate(rule.parts)]
    if rule.length is not None:
        parts.append(f"{rule.length} numbers")
    if rule.choices:
        parts.append("one of " + ", ".join(rule.choices))
    if rule.at_most:
        parts.append(f"<= {rule.at_most}")
    return "; ".join(parts)


def _default(field: dataclasses.Field) -> str:
    if field.default is not dataclasses.MISSING:
        value = field.default
    elif field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
    else:
        return "(required)"
    if dataclasses.is_dataclass(value):
        return f"!{type(value).__name__}" if isinstance(value, _TAGGED) else "(section)"
    text = shown(value) if isinstance(value, int | float | list | tuple) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _sections(cls: type, path: str) -> list[tuple[str, type]]:
    """``cls`` and every dataclass below it, with their dotted paths (union members too)."""
    out = [(path, cls)]
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        kinds = [k for k in (typing.get_args(hints[f.name]) or (hints[f.name],))
                 if dataclasses.is_dataclass(k)]
        for kind in kinds:
            where = f"{path}.{f.name}" if path else f.name
            tag = f" (!{kind.__name__})" if kind in _TAGGED else ""
            out += _sections(kind, where + tag)
    return out


def field_reference() -> str:
    """The Markdown reference of every scenario section and field.

    Returns:
        One table per section: field, default, rule (range, choices, order), unit, comment.
    """
    out = ["# Scenario reference", "",
           "Every field of a scenario, section by section: its default, the rule it is checked "
           "against when the object is made (from YAML or from Python), its unit and the "
           "comment written beside it in the code. Generated from the dataclasses by "
           "`python -m pingpong.scenario._reference` (a test keeps it current).", ""]
    seen: set[str] = set()
    for path, cls in _sections(Scenario, ""):
        if path in seen:
            continue
        seen.add(path)
        comments = _comments(cls)
        rows = []
        for f in dataclasses.fields(cls):
            if f.name.startswith("_"):
                continue
            value = f.default_factory() if f.default_factory is not dataclasses.MISSING else None
            if dataclasses.is_dataclass(value) and not isinstance(value, _TAGGED):
                continue  # a section of its own, below
            rule = rule_of(f)
            cells = [f"`{f.name}`", f"`{_default(f)}`", _rule_text(rule),
                     rule.unit if rule else "", comments.get(f.name, "")]
            rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        if not rows:
            continue
        out += [f"## `{path or 'scenario'}` — {cls.__name__}", "",
                "| field | default | rule | unit | comment |", "|---|---|---|---|---|",
                *rows, ""]
    return "\n".join(out)


if __name__ == "__main__":
    print(field_reference())
