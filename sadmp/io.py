"""Saving and loading learned models to a plain JSON file, with an exact round trip.

JSON floats are written with Python's shortest round-tripping representation, so every
weight, goal and kernel parameter reads back bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path

from .dmp import DMP
from .exceptions import ModelFileError
from .sadmp import StyleAdaptiveDMP

__all__ = ["save_model", "load_model", "FORMAT", "VERSION"]

FORMAT = "sadmp-model"
VERSION = 1
_TYPES = {"DMP": DMP, "StyleAdaptiveDMP": StyleAdaptiveDMP}


def save_model(model: DMP | StyleAdaptiveDMP, path: str | Path) -> None:
    """Write a fitted model to ``path`` (JSON)."""
    kind = type(model).__name__
    if kind not in _TYPES:
        raise ModelFileError(f"cannot save a {kind}; supported: {sorted(_TYPES)}")
    doc = {"format": FORMAT, "version": VERSION, "type": kind, "model": model.to_dict()}
    Path(path).write_text(json.dumps(doc))


def load_model(path: str | Path) -> DMP | StyleAdaptiveDMP:
    """Read a model written by :func:`save_model`."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ModelFileError(f"cannot read model file {path}: {err}") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not a {FORMAT} file (format={doc.get('format')!r})"
                             if isinstance(doc, dict) else f"{path}: not a {FORMAT} file")
    if doc.get("version") != VERSION:
        raise ModelFileError(f"{path}: version {doc.get('version')!r}, expected {VERSION}")
    kind = doc.get("type")
    if kind not in _TYPES:
        raise ModelFileError(f"{path}: unknown model type {kind!r}")
    try:
        return _TYPES[kind].from_dict(doc["model"])
    except KeyError as err:
        raise ModelFileError(f"{path}: missing field {err}") from err
