"""RoboCup SSL experiment: parameters are documented dataclass fields passed through the API."""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import math
import pkgutil
import re
from pathlib import Path

import numpy as np
import pytest

import pingpong.robocup as rc
from pingpong.robocup import config

PACKAGE = Path(rc.__file__).parent
DATACLASSES = [config.FieldParams, config.StyleShape, config.DemoParams, config.Tolerances,
               config.ExecutionParams, config.ExperimentParams]


def test_public_api_is_importable_from_the_package() -> None:
    for name in rc.__all__:
        assert getattr(rc, name) is not None
    assert sorted(rc.__all__) == sorted(set(rc.__all__))


@pytest.mark.parametrize("cls", DATACLASSES, ids=lambda c: c.__name__)
def test_every_field_has_a_comment_with_its_unit(cls: type) -> None:
    """Each field is preceded by a ``#:`` comment; leaf fields name a unit in brackets."""
    lines = inspect.getsource(cls).splitlines()
    for f in dataclasses.fields(cls):
        i = next(k for k, line in enumerate(lines) if re.match(rf"\s+{f.name}:", line))
        comment = []
        k = i - 1
        while lines[k].strip().startswith("#:"):
            comment.insert(0, lines[k].strip())
            k -= 1
        assert comment, f"{cls.__name__}.{f.name} has no #: comment"
        if f.name not in ("field", "tolerances", "execution", "styles"):  # nested dataclasses
            assert re.search(r"\[[^\]]+\]", " ".join(comment)), f"{f.name}: no [unit]"


def test_no_numeric_module_constants() -> None:
    """No module of the package holds a number or array at module level (CLI bound aside)."""
    for info in pkgutil.iter_modules([str(PACKAGE)]):
        if info.name == "__main__":
            continue
        mod = importlib.import_module(f"pingpong.robocup.{info.name}")
        for name, value in vars(mod).items():
            if (name.startswith("__") or inspect.ismodule(value)
                    or (info.name, name) == ("cli", "MAX_SHOTS")):
                continue
            assert not isinstance(value, int | float | np.ndarray), f"{info.name}.{name}"


def test_function_bodies_and_modules_are_short() -> None:
    for path in PACKAGE.glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert len(text.splitlines()) <= 400, path.name
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                body = node.body[1:] if ast.get_docstring(node) else node.body
                n = body[-1].end_lineno - body[0].lineno + 1
                assert n <= 60, f"{path.name}:{node.name} body has {n} lines"


def test_field_params_flow_through_the_geometry() -> None:
    """A wider pose gap and a finer grid change the pose and the grid points."""
    f = rc.FieldParams(pose_gap=0.04, grid_spacing=0.25)
    ball = rc.grid_point("B1", f).position
    assert np.allclose(ball, [-3 * 0.25, 0.4 + 0.25])
    pose = rc.shooting_pose(ball, f)
    assert np.linalg.norm(pose[:2] - ball) == pytest.approx(0.09 + 0.0213 + 0.04)
    assert f.shoot_distance == pytest.approx(0.09 + 0.0213 + 0.04)
    assert rc.FieldParams().shoot_distance == pytest.approx(0.1263)


def test_execution_params_flow_through_the_kick() -> None:
    """A round kicker (normal_blend 1) from a pose 2 cm to the side kicks along the normal."""
    ball = np.array([0.0, 1.0])
    pose = np.array([[0.02, 1.0 + 0.1263, -math.pi / 2]])
    flat = rc.kick_margins(pose, ball, np.zeros(1), rc.ExecutionParams(normal_blend=0.0))
    round_ = rc.kick_margins(pose, ball, np.zeros(1), rc.ExecutionParams(normal_blend=1.0))
    assert flat[0] == pytest.approx(0.5 - 0.0213)
    assert round_[0] == pytest.approx(0.5 - 0.0213 - 0.02 / 0.1263, abs=1e-6)


@pytest.mark.parametrize("kwargs,word", [({"shots": 0}, "shots"), ({"seed": -1}, "seed"),
                                         ({"grid": "half"}, "grid"), ({"dt": 0.0}, "dt")])
def test_experiment_params_reject_bad_values(kwargs: dict, word: str) -> None:
    with pytest.raises(config.ConfigError, match=word):
        config.ExperimentParams(**kwargs)


def test_demo_params_defaults_generate_the_bundled_data_and_vary_with_the_seed() -> None:
    a = rc.generate_demos(rc.DemoParams(n_per_goal=2))
    b = rc.generate_demos(rc.DemoParams(n_per_goal=2, seed=7))
    assert [d.ball for d in a] == ["B1", "B1", "H4", "H4"]
    assert a[0].x.shape != b[0].x.shape or not np.allclose(a[0].x, b[0].x)
