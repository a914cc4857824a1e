"""Tests of the synthetic strike demonstrations and the SADMP learned from them."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix

from pingpong.learning import (
    DEMO_RATE_HZ,
    DemonstrationError,
    approach,
    attach_style_faces,
    demonstration_face,
    generate_demonstrations,
)
from pingpong.robot import PAPER_STRIKING_POINTS_R, Face, p_W_from_R


@pytest.fixture()
def demos(demonstrations):
    """The shipped demonstrations (the session fixture)."""
    return demonstrations


@pytest.fixture()
def model(strike_model):
    """The strike model learned from the shipped demonstrations (the session fixture)."""
    return strike_model


def test_shipped_file_has_ten_per_style_at_125_hz(demos) -> None:
    """At least 10 strokes per style, sampled at 125 Hz, with unit quaternions."""
    labels = [d.label for d in demos]
    assert labels.count("forehand") >= 10 and labels.count("backhand") >= 10
    for d in demos:
        np.testing.assert_allclose(np.diff(d.t), 1.0 / DEMO_RATE_HZ, atol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(d.quat_WP, axis=1), 1.0, atol=1e-5)
        assert d.t[0] < d.t_impact < d.t[-1] - 0.05  # follow-through after the impact


def test_strokes_reach_the_papers_points_with_an_impact_speed(demos) -> None:
    """Each approach ends within a few cm of its paper striking point at 2-4 m/s toward +y."""
    for d in demos:
        t, p = approach(d)
        goal = p_W_from_R(PAPER_STRIKING_POINTS_R[d.label])
        assert np.linalg.norm(p[-1] - goal) < 0.08
        v = (p[-1] - p[-3]) / (t[-1] - t[-3])
        assert 1.5 < np.linalg.norm(v) < 4.5 and v[1] > 0.5


def test_strokes_are_reachable_by_the_arm(demos, arm_kinematics) -> None:
    """A few samples of each of four strokes are solved by the arm's IK (position and normal)."""
    kin = arm_kinematics
    for d in (demos[0], demos[5], demos[-1], demos[-6]):
        face = demonstration_face(d)
        for k in (0, len(d.t) // 3, int(np.argmin(np.abs(d.t - d.t_impact)))):
            w, x, y, z = d.quat_WP[k]
            n_W = (1.0 if face is Face.FOREHAND else -1.0) * RotationMatrix(
                Quaternion(w, x, y, z)).matrix()[:, 2]
            q = kin.solve_pose(d.p_WP[k], n_W, face)
            dp, angle = kin.residuals(q, d.p_WP[k], n_W, face)
            assert dp < 1e-3 and angle < 0.01


def test_pdm_finds_the_two_styles_without_labels(demos, model) -> None:
    """PDM's two clusters are exactly the forehand and backhand strokes (labels unseen)."""
    labels = model.pdm_.labels_
    truth = np.array([d.label == "forehand" for d in demos])
    assert len(set(labels[truth])) == 1 and len(set(labels[~truth])) == 1
    assert labels[truth][0] != labels[~truth][0]


def test_style_faces_come_from_the_orientation(demos, model) -> None:
    """The forehand style hits with the forehand face, the backhand style with the backhand."""
    for k, face in enumerate(model.style_faces_):
        members = [d for d, label in zip(demos, model.pdm_.labels_, strict=True) if label == k]
        assert all(d.label == face.value for d in members)
        assert all(demonstration_face(d) is face for d in members)


def test_principal_goals_are_the_papers_points(model) -> None:
    """The principal goals lie within 2 cm of the paper's demonstrated striking points."""
    for k, face in enumerate(model.style_faces_):
        goal = p_W_from_R(PAPER_STRIKING_POINTS_R[face.value])
        assert np.linalg.norm(model.principal_goals[k] - goal) < 0.02


def test_generation_is_deterministic() -> None:
    """Same seed, same strokes; another seed, other strokes; n_per_style < 2 is refused."""
    a = generate_demonstrations(3, 2)
    b = generate_demonstrations(3, 2)
    c = generate_demonstrations(4, 2)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.p_WP, y.p_WP)
    assert not np.allclose(a[0].p_WP[-1], c[0].p_WP[-1])
    with pytest.raises(DemonstrationError, match="n_per_style"):
        generate_demonstrations(0, 1)


def test_saved_model_gets_its_faces_back(demos, model, tmp_path) -> None:
    """A model saved and loaded with sadmp gets the same style faces from its demonstrations."""
    from sadmp import load_model, save_model

    path = tmp_path / "model.json"
    save_model(model, path)
    loaded = attach_style_faces(load_model(path), demos)
    assert loaded.style_faces_ == model.style_faces_
    with pytest.raises(DemonstrationError, match="demos"):
        attach_style_faces(load_model(path), demos[:3])
