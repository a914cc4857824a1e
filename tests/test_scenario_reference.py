"""docs/scenarios.md is the field reference the dataclasses give, and it covers every field."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pingpong.scenario import Scenario
from pingpong.scenario._reference import field_reference

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"


def test_docs_scenarios_md_is_current() -> None:
    """The committed reference equals the one generated from the code (regenerate it with
    ``python -m pingpong.scenario._reference > docs/scenarios.md``)."""
    assert DOC.read_text() == field_reference() + "\n"


def test_every_leaf_field_of_every_section_is_listed() -> None:
    """Every non-section field of the scenario and of each section has a row."""
    text = field_reference()
    missing = []

    def walk(obj: object) -> None:
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                walk(value)
            elif f"| `{f.name}` |" not in text:
                missing.append(f"{type(obj).__name__}.{f.name}")

    walk(Scenario())
    assert not missing
