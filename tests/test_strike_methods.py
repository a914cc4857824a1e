"""The strike-method registry: names, unknown names, each method's face and weights."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.exceptions import PingpongError, ScenarioError
from pingpong.robot import Face, paper_striking_points_W
from pingpong.scenario import METHODS as SCENARIO_METHODS
from pingpong.strike import (
    METHOD_NAMES,
    METHODS,
    FixedFaceMethod,
    NearestDmpMethod,
    SadmpMethod,
    StrikeMethod,
    strike_method,
)


def test_registry_names_every_method_once() -> None:
    """METHODS maps each name to a method of that name; METHOD_NAMES are the scenario's."""
    assert METHOD_NAMES == ("sadmp", "nearest_dmp", "forehand_only", "backhand_only")
    assert set(METHOD_NAMES) == set(SCENARIO_METHODS)
    for name, method in METHODS.items():
        assert isinstance(method, StrikeMethod) and method.name == name
        assert strike_method(name) is method
    assert isinstance(METHODS["sadmp"], SadmpMethod)
    assert isinstance(METHODS["nearest_dmp"], NearestDmpMethod)


def test_unknown_method_lists_the_choices() -> None:
    """An unknown name raises a ScenarioError (a ValueError and a PingpongError) that names it
    and lists every registered method."""
    with pytest.raises(ScenarioError, match="'nearest' is not a strike method") as info:
        strike_method("nearest")
    for name in METHOD_NAMES:
        assert name in str(info.value)
    assert isinstance(info.value, ValueError) and isinstance(info.value, PingpongError)


@pytest.mark.parametrize("name", sorted(paper_striking_points_W()))
def test_each_methods_face_choice(strike_model, name: str) -> None:
    """sadmp: the face of the style whose goal is nearest along x (computed here by hand);
    nearest_dmp: the nearest style's face; forehand_only/backhand_only: their face."""
    goal = paper_striking_points_W()[name]
    goals_x = strike_model.principal_goals[:, 0]
    by_x = strike_model.style_faces_[int(np.argmin(np.abs(goals_x - goal[0])))]
    nearest = strike_model.style_faces_[int(strike_model.nearest_style(goal))]
    assert strike_method("sadmp").face(strike_model, goal) is by_x
    assert strike_method("nearest_dmp").face(strike_model, goal) is nearest
    assert strike_method("forehand_only").face(strike_model, goal) is Face.FOREHAND
    assert strike_method("backhand_only").face(strike_model, goal) is Face.BACKHAND


def test_each_methods_weights(strike_model) -> None:
    """sadmp blends by eq. 13, nearest_dmp takes the nearest style's, a fixed face its style's."""
    goal = paper_striking_points_W()["new_2"]
    np.testing.assert_array_equal(strike_method("sadmp").weights(strike_model, goal, Face.FOREHAND),
                                  strike_model.blend_weights(goal))
    np.testing.assert_array_equal(
        strike_method("nearest_dmp").weights(strike_model, goal, Face.FOREHAND),
        strike_model.nearest_weights(goal))
    for face in Face:
        k = max(i for i, f in enumerate(strike_model.style_faces_) if f is face)
        w = FixedFaceMethod(face).weights(strike_model, goal, face)
        np.testing.assert_array_equal(w, strike_model.principal_weights_[k])


def test_a_new_method_is_one_class(strike_model) -> None:
    """A subclass with a name, a face rule and weights is a strike method (passes through)."""

    class HighBackhand(StrikeMethod):
        @property
        def name(self) -> str:
            return "high_backhand"

        def face(self, model, p_goal_W):
            return Face.BACKHAND if p_goal_W[2] > 0.3 else Face.FOREHAND

        def weights(self, model, p_goal_W, face):
            return model.blend_weights(p_goal_W)

    method = HighBackhand()
    assert strike_method(method) is method
    assert method.face(strike_model, np.array([0.0, -1.5, 0.4])) is Face.BACKHAND
    with pytest.raises(TypeError):
        StrikeMethod()  # abstract
