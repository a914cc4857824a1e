"""Saving and loading learned models to a plain JSON file, with an exact round trip.

JSON floats are written with Python's shortest round-tripping representation, so every
weight, goal and kernel parameter reads back bit for bit. Loading validates the file against
its model type first (see :mod:`sadmp._schema`): an inconsistent file raises
:class:`~sadmp.exceptions.ModelFileError` naming the field instead of loading.
"""

from __future__ import annotations

import json
from pathlib import Path

from ._schema import describe
from .dmp import DMP
from .exceptions import ModelFileError, SADMPError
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
    target = Path(path)
    if str(path).endswith(("/", "\\")) or target.is_dir():
        raise ModelFileError(f"cannot save to {str(path)!r}: it names a folder, not a file")
    doc = {"format": FORMAT, "version": VERSION, "type": kind, "model": model.to_dict()}
    try:
        target.write_text(json.dumps(doc))
    except OSError as err:
        raise ModelFileError(f"cannot write {str(path)!r}: {err.strerror or err}") from err


def load_model(path: str | Path) -> DMP | StyleAdaptiveDMP:
    """Read a model written by :func:`save_model`.

    The file is validated before anything is built: every field must be present with the
    right type, every number finite (and K, D, α, durations and kernel widths > 0), and every
    array's shape must agree with the model's DoF count (one ``system.kernels`` entry per
    DoF), kernel counts, ``n_styles`` and ``n_points``. A valid file loads bit for bit.

    Args:
        path: The JSON file.

    Returns:
        The model, of the type recorded in the file.

    Raises:
        ModelFileError: if the file cannot be read, is not UTF-8 JSON holding an object, has
            the wrong format, version or model type, or any field is missing or
            inconsistent; the message names the path and the field.
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise ModelFileError(f"cannot read model file {path}: {err}") from err
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ModelFileError(f"{path}: not a {FORMAT} file: not UTF-8 text ({err})") from err
    if not text.strip():
        raise ModelFileError(f"{path}: not a {FORMAT} file: the file is empty")
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as err:  # JSONDecodeError, or an over-long integer
        raise ModelFileError(f"{path}: not a {FORMAT} file: not valid JSON ({err})") from err
    if not isinstance(doc, dict):
        raise ModelFileError(f"{path}: not a {FORMAT} file: expected a JSON object with the "
                             f"fields format, version, type and model, got {describe(doc)}")
    if doc.get("format") != FORMAT:
        raise ModelFileError(f"{path}: format: not a {FORMAT} file "
                             f"(format={doc.get('format')!r})")
    version = doc.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version != VERSION:
        raise ModelFileError(f"{path}: version: {describe(version)}, expected {VERSION}")
    if "type" not in doc:
        raise ModelFileError(f"{path}: type: missing field (one of {sorted(_TYPES)})")
    kind = doc["type"]
    if not isinstance(kind, str) or kind not in _TYPES:
        what = repr(kind) if isinstance(kind, str) else describe(kind)
        raise ModelFileError(f"{path}: type: unknown model type {what}, "
                             f"expected one of {sorted(_TYPES)}")
    if "model" not in doc:
        raise ModelFileError(f"{path}: model: missing field")
    try:
        return _TYPES[kind].from_dict(doc["model"])
    except ModelFileError as err:
        raise ModelFileError(f"{path}: {err}") from err
    except (SADMPError, KeyError, TypeError, ValueError, IndexError) as err:  # a safety net
        raise ModelFileError(f"{path}: model: inconsistent data ({err!r})") from err
