"""Saved models: valid files load bit for bit, inconsistent ones raise ModelFileError by field."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from sadmp_fixtures import demo_3d, two_style_demos

import sadmp
from sadmp import ModelFileError

Doc = dict
Corruption = Callable[[Doc], object]  # returns the new document, or bytes to write verbatim

_DELETE = object()


@pytest.fixture(scope="module")
def documents() -> dict[str, Doc]:
    """The saved documents of a fitted SADMP (10 and 15 kernels per DoF) and a 3-D DMP."""
    sad = sadmp.StyleAdaptiveDMP(n_kernels=[10, 15], nearest_scale=[1.0, 2.0])
    sad.fit(two_style_demos()[0])
    dmp = sadmp.DMP(n_kernels=12, final_velocity=True).fit(*demo_3d())
    docs = {}
    for kind, model in (("sadmp", sad), ("dmp", dmp)):
        docs[kind] = {"format": sadmp.io.FORMAT, "version": sadmp.io.VERSION,
                      "type": type(model).__name__, "model": model.to_dict()}
    return docs


def _walk(doc: Doc, path: str) -> tuple[object, str | int]:
    """The container holding the dotted ``path`` (integers index arrays) and the last key."""
    keys: list[str | int] = [int(k) if k.isdigit() else k for k in path.split(".")]
    node: object = doc
    for key in keys[:-1]:
        node = node[key]  # type: ignore[index]
    return node, keys[-1]


def edit(path: str, change: Callable[[object], object] | object) -> Corruption:
    """A corruption replacing the value at ``path`` by ``change(old)`` (or by ``change``)."""

    def corrupt(doc: Doc) -> Doc:
        node, key = _walk(doc, path)
        if change is _DELETE:
            del node[key]  # type: ignore[union-attr]
        else:
            old = node[key]  # type: ignore[index]
            node[key] = change(old) if callable(change) else change  # type: ignore[index]
        return doc

    return corrupt


def shrink_kernels(dof: int) -> Corruption:
    """Drop the last kernel of ``dof`` consistently (centres, widths, n_kernels) only."""

    def corrupt(doc: Doc) -> Doc:
        model = doc["model"]
        k = model["system"]["kernels"][dof]
        k["centers"], k["widths"] = k["centers"][:-1], k["widths"][:-1]
        model["n_kernels"][dof] -= 1
        return doc

    return corrupt


def goal_at_start(doc: Doc) -> Doc:
    """Make the DMP's goal equal to its start (a demonstration that does not move)."""
    doc["model"]["goal"] = list(doc["model"]["start"])
    return doc


def raw(data: bytes) -> Corruption:
    """A corruption replacing the whole file by ``data``."""
    return lambda doc: data


def _set_entry(index: tuple[int, ...], value: float) -> Callable[[object], object]:
    def change(array: object) -> object:
        node = array
        for i in index[:-1]:
            node = node[i]  # type: ignore[index]
        node[index[-1]] = value  # type: ignore[index]
        return array

    return change


# (model, corruption, regular expression the message must match: the field and the problem)
CASES = [
    # -- the file itself
    pytest.param("sadmp", raw(b"\x89PNG\r\n\x1a\n\xff\xfe garbage"), "not UTF-8", id="garbage"),
    pytest.param("sadmp", raw(b""), "the file is empty", id="empty-file"),
    pytest.param("sadmp", raw(b"  \n"), "the file is empty", id="blank-file"),
    pytest.param("sadmp", raw(b'{"format": "sadmp-model", "model": {'), "not valid JSON",
                 id="truncated-json"),
    pytest.param("sadmp", lambda doc: [doc], "expected a JSON object", id="json-list"),
    pytest.param("sadmp", lambda doc: 3.5, "expected a JSON object", id="json-number"),
    pytest.param("sadmp", edit("format", "other"), "format: not a sadmp-model file",
                 id="wrong-format"),
    pytest.param("sadmp", edit("version", 2), "version: 2, expected 1", id="wrong-version"),
    pytest.param("sadmp", edit("version", True), "version: true", id="boolean-version"),
    pytest.param("sadmp", edit("type", "QuaternionDMP"), "type: unknown model type",
                 id="unknown-type"),
    pytest.param("sadmp", edit("type", _DELETE), "type: missing field",
                 id="missing-type"),
    pytest.param("sadmp", edit("type", ["DMP"]), "type: unknown model type an array",
                 id="type-array"),
    pytest.param("sadmp", edit("model", _DELETE), "model: missing field", id="missing-model"),
    pytest.param("sadmp", edit("model", [1, 2]), "model: expected a JSON object",
                 id="model-not-object"),
    # -- the issue's cases
    pytest.param("sadmp", edit("model.principal_weights", lambda w: w[:1]),
                 r"principal_weights: expected 2 styles \(n_styles\), got 1",
                 id="one-style-weights"),
    pytest.param("sadmp", edit("model.start", None), "start: expected an array of 2 DoFs, "
                 "got null", id="start-null"),
    pytest.param("dmp", edit("model.start", None), "start: expected an array of 3 DoFs",
                 id="dmp-start-null"),
    pytest.param("sadmp", edit("model.principal_weights", _set_entry((1, 0, 4), math.nan)),
                 r"principal_weights\[1, 0, 4\]: expected a finite number, got nan",
                 id="nan-weight"),
    pytest.param("dmp", edit("model.weights", _set_entry((2, 0), math.nan)),
                 r"weights\[2, 0\]: expected a finite number, got nan", id="dmp-nan-weight"),
    pytest.param("sadmp", edit("model.principal_goals", _set_entry((0, 1), math.inf)),
                 r"principal_goals\[0, 1\]: expected a finite number, got inf",
                 id="inf-goal"),
    pytest.param("dmp", edit("model.goal", _set_entry((0,), -math.inf)),
                 r"goal\[0\]: expected a finite number, got -inf", id="dmp-inf-goal"),
    pytest.param("sadmp", edit("model.principal_goals", lambda g: [row + [0.5] for row in g]),
                 r"principal_goals\[0\]: expected 2 DoFs .*, got 3", id="goals-wrong-dofs"),
    pytest.param("dmp", edit("model.goal", lambda g: g[:2]), r"goal: expected 3 DoFs .*, got 2",
                 id="dmp-goal-wrong-dofs"),
    # -- missing fields and wrong types
    pytest.param("sadmp", edit("model.principal_goals", _DELETE),
                 "principal_goals: missing field", id="missing-goals"),
    pytest.param("sadmp", edit("model.system.alpha", _DELETE), "system.alpha: missing field",
                 id="missing-alpha"),
    pytest.param("sadmp", edit("model.pdm.labels", _DELETE), "pdm.labels: missing field",
                 id="missing-pdm-labels"),
    pytest.param("dmp", edit("model.duration", _DELETE), "duration: missing field",
                 id="dmp-missing-duration"),
    pytest.param("sadmp", edit("model.system.K", "156.25"),
                 "system.K: expected a number, got the string '156.25'", id="K-string"),
    pytest.param("sadmp", edit("model.system.final_velocity", "yes"),
                 "system.final_velocity: expected true or false", id="flag-string"),
    pytest.param("sadmp", edit("model.n_styles", 2.0), "n_styles: expected an integer",
                 id="n-styles-float"),
    pytest.param("sadmp", edit("model.principal_goals", _set_entry((1, 1), "0.3")),
                 r"principal_goals\[1, 1\]: expected a number", id="goal-entry-string"),
    pytest.param("sadmp", edit("model.principal_goals", _set_entry((1, 1), True)),
                 r"principal_goals\[1, 1\]: expected a number, got true", id="goal-entry-bool"),
    pytest.param("sadmp", edit("model.learning", "sgd"), "learning: expected one of",
                 id="unknown-learning"),
    pytest.param("sadmp", edit("model.smoothing", "lots"), "smoothing: expected null",
                 id="bad-smoothing"),
    pytest.param("sadmp", edit("model.system.kernels", {}), "system.kernels: expected a "
                 "non-empty array", id="kernels-object"),
    # -- positive parameters
    pytest.param("sadmp", edit("model.system.K", -1.0), "system.K: expected a number > 0",
                 id="negative-K"),
    pytest.param("sadmp", edit("model.system.D", 0.0), "system.D: expected a number > 0",
                 id="zero-D"),
    pytest.param("dmp", edit("model.system.alpha", math.nan),
                 "system.alpha: expected a finite number, got nan", id="nan-alpha"),
    pytest.param("dmp", edit("model.duration", 0), "duration: expected a number > 0",
                 id="zero-duration"),
    pytest.param("sadmp", edit("model.principal_durations", _set_entry((1,), -0.8)),
                 r"principal_durations\[1\]: expected a duration > 0", id="negative-tau"),
    pytest.param("sadmp", edit("model.system.kernels.1.widths", _set_entry((3,), 0.0)),
                 r"system.kernels\[1\].widths\[3\]: expected a width > 0", id="zero-width"),
    pytest.param("sadmp", edit("model.system.kernels.0.centers", _set_entry((2,), 1.5)),
                 r"system.kernels\[0\].centers\[2\]: expected a phase in \(0, 1\]",
                 id="centre-outside-phase"),
    pytest.param("sadmp", edit("model.overlap", 1.0), r"overlap: expected a number in \(0",
                 id="overlap-one"),
    pytest.param("sadmp", edit("model.nearest_scale", [1.0, -2.0]),
                 r"nearest_scale\[1\]: expected a number > 0", id="negative-scale"),
    # -- kernel counts and shapes
    pytest.param("sadmp", edit("model.n_kernels", [10, 14]),
                 r"n_kernels\[1\]: 14 kernels, but system.kernels\[1\] has 15",
                 id="wrong-kernel-count"),
    pytest.param("sadmp", edit("model.system.kernels.0.widths", lambda h: h[:-1]),
                 r"system.kernels\[0\].widths: expected 10 kernel widths", id="widths-short"),
    pytest.param("sadmp", shrink_kernels(0),
                 "principal_weights: DoF 0 has 9 kernels .* non-zero weights past them",
                 id="kernel-dropped"),
    pytest.param("sadmp", shrink_kernels(1),
                 r"principal_weights\[0, 0\]: expected 14 weights", id="kernel-dropped-widest"),
    pytest.param("dmp", edit("model.weights", lambda w: [row[:-1] for row in w]),
                 r"weights\[0\]: expected 12 weights", id="dmp-weights-short"),
    pytest.param("sadmp", edit("model.system.kernels", lambda k: k[:1]),
                 r"n_kernels: expected 1 DoFs", id="kernels-one-dof"),
    pytest.param("sadmp", edit("model.principal_goal_velocities", lambda v: v + v),
                 r"principal_goal_velocities: expected 2 styles \(n_styles\), got 4",
                 id="velocities-four-styles"),
    pytest.param("sadmp", edit("model.principal_weights.0.1", 1.0),
                 r"principal_weights\[0, 1\]: expected an array of 15 weights, got 1.0",
                 id="weights-row-scalar"),
    pytest.param("sadmp", edit("model.nearest_scale", [1.0]),
                 "nearest_scale: expected 2 DoFs", id="scale-wrong-dofs"),
    pytest.param("dmp", goal_at_start, "goal: equals start", id="dmp-goal-equals-start"),
    # -- the PDM
    pytest.param("sadmp", edit("model.pdm.n_styles", 3), "pdm.n_styles: 3, but n_styles is 2",
                 id="pdm-styles"),
    pytest.param("sadmp", edit("model.pdm.n_points", 100), "pdm.n_points: 100, but n_points",
                 id="pdm-points"),
    pytest.param("sadmp", edit("model.pdm.labels", _set_entry((0,), 2)),
                 r"pdm.labels\[0\]: style 2 is not in 0..1", id="pdm-label-range"),
    pytest.param("sadmp", edit("model.pdm.labels", lambda lab: [0] * len(lab)),
                 "pdm.labels: style 1 has no member", id="pdm-empty-style"),
    pytest.param("sadmp", edit("model.pdm.embedding", lambda e: e[:-1]),
                 r"pdm.embedding: expected 20 demonstrations", id="pdm-embedding-rows"),
    pytest.param("sadmp", edit("model.pdm.pca_components", _set_entry((1, 7), math.nan)),
                 r"pdm.pca_components\[1, 7\]: expected a finite number", id="pdm-nan"),
    pytest.param("sadmp", edit("model.pdm.common_start", [0.0, 0.0, 0.0]),
                 "pdm.common_start: expected 2 DoFs", id="pdm-start-dofs"),
    pytest.param("sadmp", edit("model.pdm.principal_trajectories", lambda p: p[:1]),
                 r"pdm.principal_trajectories: expected 2 styles \(n_styles\), got 1",
                 id="pdm-one-trajectory"),
    pytest.param("sadmp", edit("model.pdm.principal_trajectories.1.1", lambda x: x[:-1]),
                 r"pdm.principal_trajectories\[1\]\[1\]: expected 200 samples",
                 id="pdm-trajectory-short"),
]


@pytest.mark.parametrize(("kind", "corrupt", "match"), CASES)
def test_inconsistent_file_raises_model_file_error_naming_the_field(
    documents: dict[str, Doc], tmp_path: Path, kind: str, corrupt: Corruption, match: str
) -> None:
    """A file corrupted in one field raises ModelFileError whose message names that field."""
    out = corrupt(copy.deepcopy(documents[kind]))
    path = tmp_path / "model.json"
    path.write_bytes(out if isinstance(out, bytes) else json.dumps(out).encode())
    with pytest.raises(ModelFileError, match=match) as info:
        sadmp.load_model(path)
    assert str(path) in str(info.value)


def test_unreadable_path_raises_model_file_error(tmp_path: Path) -> None:
    """A missing file or a directory raises ModelFileError, not OSError."""
    with pytest.raises(ModelFileError, match="cannot read model file"):
        sadmp.load_model(tmp_path / "absent.json")
    with pytest.raises(ModelFileError, match="cannot read model file"):
        sadmp.load_model(tmp_path)


def test_issue_message_for_one_style_weights(documents: dict[str, Doc]) -> None:
    """The issue's case gives exactly the message naming the field, the count and its source."""
    doc = copy.deepcopy(documents["sadmp"]["model"])
    doc["principal_weights"] = doc["principal_weights"][:1]
    with pytest.raises(ModelFileError) as info:
        sadmp.StyleAdaptiveDMP.from_dict(doc)
    assert str(info.value) == "principal_weights: expected 2 styles (n_styles), got 1"


@pytest.mark.parametrize("kind", ["sadmp", "dmp"])
def test_valid_file_loads_bit_for_bit(documents: dict[str, Doc], tmp_path: Path,
                                      kind: str) -> None:
    """Validation accepts every saved model and the loaded model saves to the same file."""
    path = tmp_path / "model.json"
    path.write_text(json.dumps(documents[kind]))
    loaded = sadmp.load_model(path)
    assert json.dumps(loaded.to_dict()) == json.dumps(documents[kind]["model"])
    sadmp.save_model(loaded, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == path.read_text()


def test_valid_file_with_byte_order_mark_and_without_optional_fields(
    documents: dict[str, Doc], tmp_path: Path
) -> None:
    """A UTF-8 BOM and absent optional fields (smoothing, nearest_scale) still load."""
    doc = copy.deepcopy(documents["sadmp"])
    del doc["model"]["smoothing"], doc["model"]["nearest_scale"]
    path = tmp_path / "model.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(doc).encode())
    model = sadmp.load_model(path)
    assert model.nearest_scale is None
    np.testing.assert_array_equal(model.principal_weights_,
                                  documents["sadmp"]["model"]["principal_weights"])
